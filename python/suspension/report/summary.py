"""The facts the report opens with: how many of the thesis's gammas were reproduced, which
were not and why, and the run (wall time, version, solvers, date, machine)."""

from __future__ import annotations

import datetime
import os
import platform
from collections import Counter
from dataclasses import dataclass, field
from importlib import metadata

from .._version import __version__
from ..experiments.base import TOLERANCE
from .cells import beyond

SOLVER_PACKAGES = {"clarabel": "clarabel", "sdpa": "sdpa-python", "scs": "scs"}
"""The Python package behind each conic solver name a design records."""


@dataclass
class Miss:
    """A gamma not reproduced: its chapter, case, difference, status, reason and the docs'
    heading that explains it."""

    chapter: str
    case: str
    rel_diff: float | None
    status: str
    reason: str
    doc: str
    anchor: str


@dataclass
class Summary:
    """What the report's first screen says."""

    gammas: int
    reproduced: int
    misses: list[Miss]
    table_rows_beyond: int
    wall_seconds: float
    quick: bool
    solvers: dict = field(default_factory=dict)
    date: str = ""
    machine: str = ""
    version: str = __version__
    tolerance: float = TOLERANCE

    def count(self, status: str) -> int:
        """How many gammas have ``status`` ('outside', 'unverified', 'no thesis value')."""
        return sum(m.status == status for m in self.misses)


def gamma_anchor(index: int) -> str:
    """The page anchor of the gamma row ``index`` (counted over all chapters)."""
    return f"gamma-{index}"


def summarise(results, wall_seconds: float, quick: bool) -> Summary:
    """The :class:`Summary` of the chapters' ``results``.

    Returns
    -------
    Summary
        Counts, the gammas not reproduced in report order, the run's facts.
    """
    misses, index = [], 0
    for res in results:
        for g in res.gammas:
            index += 1
            if g.status != "reproduced":
                doc = g.doc or res.doc
                misses.append(
                    Miss(
                        res.chapter, g.case, g.rel_diff, g.status, g.note, doc, gamma_anchor(index)
                    )
                )
    rows = sum(bool(beyond(t, r)) for res in results for t in res.tables for r in t.rows)
    solvers = Counter(g.solver for res in results for g in res.gammas if g.solver)
    return Summary(
        gammas=index,
        reproduced=index - len(misses),
        misses=misses,
        table_rows_beyond=rows,
        wall_seconds=wall_seconds,
        quick=quick,
        solvers={_solver_name(name): n for name, n in sorted(solvers.items())},
        date=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        machine=machine(),
    )


def _solver_name(name: str) -> str:
    package = SOLVER_PACKAGES.get(name.lower())
    try:
        return f"{name} {metadata.version(package)}" if package else name
    except metadata.PackageNotFoundError:
        return name


def machine() -> str:
    """This machine in one line: architecture, processor, cores, system and Python.

    Returns
    -------
    str
        For example 'x86_64, Intel(R) Xeon(R) Processor @ 2.00GHz, 2 cores, Linux 6.1,
        CPython 3.11.7'.
    """
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (
        f"{platform.machine()}, {cpu}, {os.cpu_count()} cores, {platform.system()} "
        f"{platform.release()}, {platform.python_implementation()} {platform.python_version()}"
    )
