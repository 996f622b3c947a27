"""Solved designs kept on disk between runs of the reproduction: a run interrupted after its
designs were solved, run again with the same ``--out``, loads them (each verified again on
load) instead of solving them again.

A design is kept under a key of the synthesis function, its arguments and the library's
version, so that a design is reused only for exactly the problem that produced it.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import multiprocessing
import os
from pathlib import Path

from .._version import __version__
from ..errors import SuspensionError
from ..synthesis import Design
from ..synthesis.design_file import encode
from ..synthesis.lmi import can_fork

FOLDER: Path | None = None
"""Where solved designs are kept; None keeps none (every design is solved)."""

COUNTS = {"solved": 0, "reused": 0, "repeated": 0}
"""How many designs this process solved, how many it loaded from ``FOLDER`` as an earlier run
left them, and how many it loaded again because two experiments pose the same problem."""

_WRITTEN: set[Path] = set()
"""The design files this process wrote."""


def key(function, args: tuple, kwargs: dict) -> str:
    """The file name of the design ``function(*args, **kwargs)`` returns.

    Parameters
    ----------
    function : callable
        The synthesis or analysis function.
    args, kwargs
        Its arguments.
    """
    problem = [function.__name__, encode(list(args)), encode(kwargs), __version__]
    digest = hashlib.sha256(json.dumps(problem, sort_keys=True).encode()).hexdigest()
    return f"{function.__name__}-{digest[:16]}.json"


def designed(function, *args, **kwargs) -> Design:
    """``function(*args, **kwargs)``, the design kept in :data:`FOLDER` when there is one
    (loaded and verified again), solved and kept there otherwise.

    Parameters
    ----------
    function : callable
        A synthesis or analysis function of :mod:`suspension.synthesis`.
    *args, **kwargs
        Its arguments.
    """
    if FOLDER is None:
        return function(*args, **kwargs)
    path = FOLDER / key(function, args, kwargs)
    if path.exists():
        try:
            design = Design.load(path)
        except SuspensionError:
            pass  # a file that does not verify is solved again
        else:
            if poses(design, function, args, kwargs):
                COUNTS["repeated" if path in _WRITTEN else "reused"] += 1
                return design
    design = function(*args, **kwargs)
    FOLDER.mkdir(parents=True, exist_ok=True)
    design.save(path)
    _WRITTEN.add(path)
    COUNTS["solved"] += 1
    return design


THEOREMS = {
    "state_feedback": ("Corollary 4.2",),
    "analyze_state_feedback": ("Corollary 4.1",),
    "delay_partitioned_state_feedback": ("Theorem 3.2",),
    "analyze_delay_partitioned_state_feedback": ("Theorem 3.1",),
    "output_feedback": ("Corollary 3.2", "Theorem 3.4"),
    "analyze_output_feedback": ("Corollary 3.1", "Theorem 3.3"),
    "fault_tolerant_state_feedback": ("Theorem 4.2",),
    "analyze_fault_tolerant_state_feedback": ("Theorem 4.1",),
    "fuzzy_state_feedback": ("Corollary 5.2", "Theorem 5.2"),
    "analyze_fuzzy_state_feedback": ("Corollary 5.1", "Theorem 5.1"),
    "sliding_mode_design": ("Theorem 6.1",),
    "analyze_sliding_mode_design": ("Theorem 6.1",),
}
"""The theorems each synthesis or analysis function of the reproduction answers with."""


def poses(design: Design, function, args: tuple, kwargs: dict) -> bool:
    """Whether ``design`` answers the call ``function(*args, **kwargs)``: a theorem the
    function answers with, the call's plant, an analysis's law as its ``K``, a surface ``G`` as
    its certificate's, and every keyword the call gives recorded in its settings with that value
    (a keyword it does not record given only as None). A valid design of another problem, put
    under this call's name, is solved again. Arguments left at their defaults are taken as the
    design records them.

    Parameters
    ----------
    design : Design
        A design read from the folder.
    function : callable
        The synthesis or analysis function called.
    args, kwargs
        The call's arguments.
    """
    if design.theorem not in THEOREMS.get(function.__name__, ()):
        return False
    try:
        bound = inspect.signature(function).bind(*args, **kwargs)
    except TypeError:
        return False
    given = dict(bound.arguments)
    names = list(inspect.signature(function).parameters)
    recorded = {names[0]: design.plant, **design.settings, "G": design.certificate.get("G")}
    if names[1] in ("K", "gains", "controller"):
        recorded[names[1]] = design.K
    for name, value in given.items():
        if name not in recorded:
            if value is not None:
                return False
        elif _canonical(recorded[name]) != _canonical(value):
            return False
    return True


def _canonical(value):
    """``value`` as the design file encodes it, with what a synthesis function normalises
    taken out: tuples as lists, integers as floats."""

    def plain(v):
        if isinstance(v, dict) and set(v) == {"__tuple__"}:
            return plain(v["__tuple__"])
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, list):
            return [plain(x) for x in v]
        if isinstance(v, int) and not isinstance(v, bool):
            return float(v)
        return v

    return plain(encode(value))


def designed_all(calls: list) -> list:
    """``[designed(function, *args, **kwargs) for function, args, kwargs in calls]``, solved
    side by side in forked worker processes, one per core (at most one per call), when this
    process may fork children (:func:`suspension.synthesis.lmi.can_fork`), one by one
    otherwise. Each design is the one :func:`designed` gives alone: the solves are
    independent of each other and deterministic. A worker's solve runs in the worker itself
    (a pool's workers are daemonic), and Ctrl-C here ends the workers with the call.

    Parameters
    ----------
    calls : list of (callable, tuple, dict)
        Each design's synthesis or analysis function, positional and keyword arguments.

    Returns
    -------
    list of Design
        In the order of ``calls``; the first call that fails (in that order) raises its error.
    """
    workers = min(len(calls), _cores())
    if workers < 2 or not can_fork():
        return [designed(function, *args, **kwargs) for function, args, kwargs in calls]
    designs = []
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        for design, counts, written in pool.imap(_designed_in_worker, calls):
            for k, v in counts.items():
                COUNTS[k] += v
            _WRITTEN.update(written)
            designs.append(design)
    return designs


def _cores() -> int:
    """The cores this process may run on (all of the machine's where the platform cannot
    say)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def _designed_in_worker(call: tuple) -> tuple:
    """(the design of ``call``, the counts it adds to :data:`COUNTS`, the files it wrote), in
    a worker of :func:`designed_all`."""
    before, written_before = dict(COUNTS), set(_WRITTEN)
    function, args, kwargs = call
    design = designed(function, *args, **kwargs)
    return design, {k: COUNTS[k] - before[k] for k in COUNTS}, _WRITTEN - written_before
