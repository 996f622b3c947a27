"""What a simulation returns: one run's traces and statistics (:class:`SimulationResult`) and
a batch's runs, with a table of their statistics and a summary of their spread
(:class:`BatchResult`).

The statistics are those the core streams over every output step (whatever was recorded): the
RMS sqrt((1/T) int y^2 dt), the mean, the peak max ``|y|`` and its time; and the count of output
samples at which a force limit was reached (the law's clip ``u_max`` or the actuator's
``force_limit``), from which :meth:`SimulationResult.constraints_ok` tells whether the run stayed
in the certified, unclipped linear loop.

The forces are two groups with names that say which is which: ``'u'``, the commanded force (the
law's output after its own clip), channels ``commanded_<input>`` (``commanded_force`` for the
quarter car), and ``'u_applied'``, the force the actuator applies to the plant (after the delay,
the fault scaling m_a, the actuator nonlinearity and the force limit), channels
``applied_<input>``. Under a delay or a fault they differ: before the first command arrives
nothing is applied, whatever is commanded.
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.lib import format as npy_format

from . import _files
from ._validate import optional_number
from .controllers import SlidingMode
from .errors import ResultFileError, SettingsError, SuspensionError

GROUPS = ("x", "z1", "z2", "u", "u_applied", "w", "wk")
"""The signal groups of a result: states, performance and constraint outputs, commanded and
applied forces, the disturbance, and the ISO 2631-1 W_k weighted output when the run streamed
one (``wk_output``; the group is empty otherwise and has no trace)."""

TRACED_GROUPS = GROUPS[:-1]
"""The groups with traces (the W_k weighted output is streamed as statistics only)."""

TRACE_FIELDS = ("t", "x", "z1", "z2", "u", "u_applied", "w", "xc", "mode", "effectiveness")
"""The traces of a :class:`SimulationResult`, one row per stored time."""

SLIDING_FIELDS = ("s", "delta_hat")
"""The traces a sliding-mode law adds (None under other laws)."""

STATISTICS = ("rms", "mean", "peak", "peak_time")
"""The per-channel statistics of a run, by the name of their method."""

DEFAULT_GROUPS = ("z1", "z2", "u", "u_applied")
"""The groups whose statistics a result reports where none are named: the performance and
constraint outputs, and the commanded and the applied forces."""

LIMIT_FIELDS = ("limited_samples", "samples", "u_max", "force_limit")
"""The entries of a result's streamed statistics beyond the channels': the output samples at
which a limit was reached and the output samples of the run, the law's clip ``u_max`` (N) and
the actuator's force limit per input (N), infinite where the run had none."""

SUMMARY_STATISTICS = ("rms", "peak")
"""The statistics a batch's summary spreads."""

QUANTILES = (0.05, 0.5, 0.95)
"""The quantiles of a batch's summary (numpy's default linear interpolation)."""


STATISTIC_OF = {
    "rms": lambda stats, duration: np.sqrt(stats["integral_sq"] / duration),
    "mean": lambda stats, duration: stats["integral"] / duration,
    "peak": lambda stats, duration: stats["peak"],
    "peak_time": lambda stats, duration: stats["peak_time"],
}
"""Each statistic of :data:`STATISTICS` from the core's streamed sums (the integrals of y and
y^2, the peak and its time) and the simulated time, for one run (vectors) or a batch's
columns (one row per run, the durations as a column)."""


def _checked_groups(groups) -> tuple[str, ...]:
    if isinstance(groups, str):
        groups = (groups,)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        raise SettingsError(f"groups: expected names among {GROUPS}, got {unknown}")
    return tuple(groups)


@dataclass(frozen=True)
class SimulationResult:
    """Traces (rows = stored times) and streaming statistics of one run, labelled by the
    plant's channel names. The statistics cover every output step, whatever ``record_every``
    stored.

    Attributes
    ----------
    t : numpy.ndarray
        The stored times, s.
    x : numpy.ndarray
        The states, one row per stored time.
    z1 : numpy.ndarray
        The performance outputs (accelerations).
    z2 : numpy.ndarray
        The constraint outputs (``|z2| <= 1`` is the limit).
    u : numpy.ndarray
        The commanded forces (the law's output after its own clip ``u_max``), N; channels
        ``commanded_<input>``.
    u_applied : numpy.ndarray
        The forces the actuator applies to the plant, m_a(t) u(t - d(t)) + g(x) saturated at
        the force limit, N; channels ``applied_<input>``.
    w : numpy.ndarray
        The disturbance as the plant takes it (road velocity, or displacement for the full
        car).
    xc : numpy.ndarray
        The controller's states (output feedback: x_c; sliding mode: [sigma, delta_hat]).
    mode : numpy.ndarray
        The fault mode (0 without faults).
    effectiveness : numpy.ndarray
        The actuator effectiveness m_a (1 without faults).
    duration : float
        The simulated time, s.
    names : dict
        The channel names of each group ('x', 'z1', 'z2', 'u', 'u_applied', 'w').
    s, delta_hat : numpy.ndarray or None
        Under a sliding-mode law, the sliding variable and the adaptive gain.
    """

    t: np.ndarray
    x: np.ndarray
    z1: np.ndarray
    z2: np.ndarray
    u: np.ndarray
    u_applied: np.ndarray
    w: np.ndarray
    xc: np.ndarray
    mode: np.ndarray
    effectiveness: np.ndarray
    duration: float
    names: dict
    _stats: dict
    s: np.ndarray | None = None
    delta_hat: np.ndarray | None = None

    @classmethod
    def from_native(cls, out: dict, model, controller=None, wk_output=None) -> SimulationResult:
        """The result of the native core's output (the simulator's constructor).

        Parameters
        ----------
        out : dict
            The core's traces and statistics of one run.
        model : plant
            The plant simulated (its channel names label the result).
        controller : law, optional
            The law (a sliding-mode law adds its surface and adaptive gain).
        wk_output : int, optional
            The z1 output the run weighted by W_k (its statistic is named 'wk_<output>').
        """
        z1 = model.performance_names
        names = {
            "x": model.state_names,
            "z1": z1,
            "z2": model.constraint_names,
            "u": tuple(f"commanded_{n}" for n in model.input_names),
            "u_applied": tuple(f"applied_{n}" for n in model.input_names),
            "w": model.disturbance_names,
            "wk": () if wk_output is None else (f"wk_{z1[wk_output]}",),
        }
        return cls(
            t=out["t"],
            x=out["x"],
            z1=out["z1"],
            z2=out["z2"],
            u=out["u"],
            u_applied=out["u_applied"],
            w=out["w"],
            xc=out["xc"],
            mode=out["mode"].astype(np.int64),
            effectiveness=out["effectiveness"],
            duration=out["duration"],
            names=names,
            _stats=out["stats"],
            **_sliding_traces(out, controller),
        )

    def _positions(self, groups) -> dict[str, int]:
        """Where each channel of ``groups`` sits in the statistics' vectors (the groups of
        :data:`GROUPS` one after the other).

        Parameters
        ----------
        groups : str or sequence of str
            Among 'x', 'z1', 'z2', 'u', 'u_applied', 'w'.

        Returns
        -------
        dict of str to int
            Channel name -> index.
        """
        groups = _checked_groups(groups)
        out, i = {}, 0
        for g in GROUPS:
            n = len(self.names.get(g, ()))  # a result saved before 0.4.0 has no 'wk' group
            if g in groups:
                out.update(zip(self.names[g], range(i, i + n), strict=True))
            i += n
        return out

    def _statistic(self, statistic: str, groups) -> dict[str, float]:
        values = STATISTIC_OF[statistic](self._stats, self.duration)
        return {name: float(values[k]) for name, k in self._positions(groups).items()}

    def rms(self, groups=DEFAULT_GROUPS) -> dict[str, float]:
        """sqrt((1/T) int_0^T y^2 dt) of every channel of ``groups`` (the trapezoidal rule
        over every output step), keyed by channel name.

        Parameters
        ----------
        groups : str or sequence of str
            Among 'x', 'z1', 'z2', 'u' (commanded forces), 'u_applied' (applied forces), 'w'
            and 'wk'; :data:`DEFAULT_GROUPS` (outputs and both forces) by default.

        Returns
        -------
        dict of str to float
            The RMS of each channel, in its unit.
        """
        return self._statistic("rms", groups)

    def mean(self, groups=DEFAULT_GROUPS) -> dict[str, float]:
        """(1/T) int_0^T y dt of every channel of ``groups``, keyed by channel name.

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`rms`.

        Returns
        -------
        dict of str to float
            The mean of each channel, in its unit.
        """
        return self._statistic("mean", groups)

    def peak(self, groups=DEFAULT_GROUPS) -> dict[str, float]:
        """max ``|y(t)|`` over every output step of every channel of ``groups``, keyed by channel
        name.

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`rms`.

        Returns
        -------
        dict of str to float
            The largest magnitude of each channel, in its unit.
        """
        return self._statistic("peak", groups)

    def peak_time(self, groups=DEFAULT_GROUPS) -> dict[str, float]:
        """The time (s) of each channel's peak, for the channels of ``groups``.

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`rms`.

        Returns
        -------
        dict of str to float
            When each channel peaked, s.
        """
        return self._statistic("peak_time", groups)

    def to_frame(self, groups=TRACED_GROUPS):
        """The stored traces as a table: one row per stored time (index ``t``, s), one column
        per channel of ``groups``, named as the plant names it.

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`rms` ('wk' has no trace); all traced groups by default.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd  # imported when asked for: pandas costs the import of suspension

        groups = _checked_groups(groups)
        if "wk" in groups:
            raise SettingsError("groups: 'wk' is streamed as statistics only, it has no trace")
        columns = {
            name: getattr(self, g)[:, k] for g in groups for k, name in enumerate(self.names[g])
        }
        return pd.DataFrame(columns, index=pd.Index(self.t, name="t"))

    def constraints_ok(self, u_max: float | None = None) -> ConstraintReport:
        """Whether the run stayed where its design is certified: every constraint output within
        ``|z2| <= 1``, every applied force within the force limit, and no limit reached by
        clipping (the certificate covers the unclipped linear loop, not a saturated one).

        The force limit is ``u_max`` when given (Theorem 4.2's bound ``|m_a u| <= u_max`` on
        the applied force), otherwise the run's ``force_limit``, otherwise the law's own
        ``u_max``; with none of them the forces are not checked.

        Parameters
        ----------
        u_max : float, optional
            The bound on the applied force, N.

        Returns
        -------
        ConstraintReport
            Truthy only when the run met every limit without reaching one by clipping; its
            fields say which part held.

        Raises
        ------
        SettingsError
            ``u_max`` is not a positive number.
        """
        return ConstraintReport.of(self, u_max)

    def without_traces(self) -> SimulationResult:
        """This run's statistics with no stored rows (as ``record_every=0`` returns it).

        Returns
        -------
        SimulationResult
            A copy whose traces are empty and whose statistics are these.
        """
        empty = {f: getattr(self, f)[:0] for f in TRACE_FIELDS}
        sliding = {} if self.s is None else {"s": self.s[:0], "delta_hat": self.delta_hat[:0]}
        return replace(self, **empty, **sliding)

    def save(self, path) -> Path:
        """Writes this run (traces, statistics, channel names) to ``path``, a NumPy ``.npz``
        archive, through a uniquely named temporary file in its folder moved into place: a
        file at ``path`` is always a whole run, and concurrent writers do not collide.

        Parameters
        ----------
        path : str or os.PathLike
            The file; ``.npz`` is appended when it has no suffix. A regular file there is
            replaced.

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        ResultFileError
            The folder does not exist, ``path`` is a symbolic link or not a regular file, or
            the file cannot be written (field 'path'); nothing is left behind.
        """
        error = _path_error(path)
        path = _files.as_path(path, error)
        if path.name in ("", ".", ".."):
            raise error(f"path: expected a file name, got the folder {str(path)!r}")
        path = path if path.suffix else path.with_suffix(".npz")
        arrays = {f: getattr(self, f) for f in (*TRACE_FIELDS, *SLIDING_FIELDS)}
        arrays = {f: v for f, v in arrays.items() if v is not None}
        arrays.update({f"{STATS_PREFIX}{k}": v for k, v in self._stats.items()})
        header = json.dumps({"duration": self.duration, "names": self.names})
        return _files.write_with(
            lambda f: np.savez(f, header=np.array(header), **arrays), path, error
        )

    @classmethod
    def load(cls, path) -> SimulationResult:
        """A run written by :meth:`save`, every member checked before it is inflated (its
        declared size against :data:`RESULT_MEMORY_BUDGET`, its dtype and shape from its
        ``.npy`` header; never a pickled object) and every value after (see
        :data:`RESULT_FILE_MAX_BYTES` for the file's own size).

        Parameters
        ----------
        path : str or os.PathLike
            The ``.npz`` file, a regular file.

        Returns
        -------
        SimulationResult
            The run as it was saved.

        Raises
        ------
        ResultFileError
            ``path`` is not a readable regular file within the size limit (field 'path'), or
            does not hold a run written by :meth:`save`: a member missing, unknown, too large,
            of another dtype or shape; times not finite and strictly increasing; a trace with
            other rows than times or other columns than its channel names; statistics not
            those of the channels; a duration not positive (field: the member, e.g. 't',
            'stats_peak', 'header.duration').
        """
        source = _source(path)
        data = _files.read_bytes(path, _path_error(path), RESULT_FILE_MAX_BYTES)
        reader = _ResultReader(source)
        arrays = reader.members(data)
        header = reader.header(arrays.pop("header"))
        return reader.run(cls, header, arrays)


@dataclass(frozen=True)
class ConstraintReport:
    """What :meth:`SimulationResult.constraints_ok` found: truthy only when every part held
    (``z2_ok`` and ``force_ok``, and no limit reached: ``not clipped``), so it reads as a bool
    in ``if``.

    Attributes
    ----------
    z2_ok : bool
        Every constraint output stayed within ``|z2_q| <= 1``.
    force_ok : bool
        Every applied force stayed within ``force_bound`` (True when there is none).
    force_bound : tuple of float or None
        The bound on each applied force that was checked (N), None when none was known.
    clipped : bool or None
        A limit was reached at some output sample: a commanded force at the law's clip
        (``|u| >= u_max``) or an applied force at the actuator's ``force_limit``. None for a
        result saved before these counts were streamed (then the report is falsy: the run
        cannot be told to have stayed unclipped).
    saturated_fraction : float
        The fraction of the run's output samples (t = 0, dt, ..., duration) at which a limit
        was reached (NaN when unknown).
    """

    z2_ok: bool
    force_ok: bool
    force_bound: tuple | None
    clipped: bool | None
    saturated_fraction: float

    def __bool__(self) -> bool:
        return self.z2_ok and self.force_ok and self.clipped is False

    @property
    def limits_kept(self) -> bool:
        """Whether the outputs and the applied forces stayed within their limits, clipped or
        not (the check of the outputs alone, without the certificate's unclipped loop)."""
        return self.z2_ok and self.force_ok

    @classmethod
    def of(cls, run: SimulationResult, u_max: float | None = None) -> ConstraintReport:
        """The report of ``run`` against the applied-force bound ``u_max`` (N) when given,
        else the run's own limits (see :meth:`SimulationResult.constraints_ok`)."""
        u_max = optional_number(u_max, "u_max", SettingsError, positive=True)
        z2_ok = all(v <= 1.0 for v in run.peak("z2").values())
        applied = np.array(list(run.peak("u_applied").values()), dtype=float)
        bound = _force_bound(run._stats, u_max, applied.size)
        force_ok = bound is None or bool(np.all(applied <= np.array(bound)))
        counts = [run._stats.get(k) for k in ("limited_samples", "samples")]
        if None in counts:
            clipped, fraction = None, float("nan")
        else:
            limited, samples = (float(c[0]) for c in counts)
            clipped, fraction = limited > 0, limited / samples
        return cls(z2_ok, force_ok, bound, clipped, fraction)


def _force_bound(stats: dict, u_max: float | None, inputs: int) -> tuple | None:
    """The bound on each applied force (N): ``u_max`` when given, else the run's force limit,
    else the law's clip, else None (a run's limits are infinite where it had none)."""
    if u_max is not None:
        return (u_max,) * inputs
    force_limit = stats.get("force_limit")
    if force_limit is not None and np.all(np.isfinite(force_limit)):
        return tuple(float(v) for v in force_limit)
    law = stats.get("u_max")
    if law is not None and np.isfinite(law[0]):
        return (float(law[0]),) * inputs
    return None


def _sliding_traces(out: dict, controller) -> dict:
    if not isinstance(controller, SlidingMode):
        return {}
    n_u = controller.G.shape[0]
    xc = out["xc"]
    return {"s": out["x"] @ controller.G.T - xc[:, :n_u], "delta_hat": xc[:, n_u].copy()}


def _layout(run: SimulationResult) -> tuple:
    """What statistics-only runs must share to be stored as columns: the channel names (which
    size the statistics), the traces' shapes and whether a sliding surface is traced."""
    return (run.names, tuple(getattr(run, f).shape for f in TRACE_FIELDS), run.s is None)


def _one_layout(runs: list) -> bool:
    """Whether all ``runs`` share the first one's :func:`_layout` (True when none)."""
    first = _layout(runs[0]) if runs else None
    return all(_layout(r) == first for r in runs[1:])


@dataclass(frozen=True)
class _Columns:
    """A batch of statistics-only runs stored compactly: the streamed sums of every run as
    one row of a column per sum, the channel names and empty traces once (``template``).
    About 8 bytes per channel and sum per run, where a SimulationResult object takes
    several kB."""

    template: SimulationResult | None  # None when no run completed
    durations: np.ndarray  # (runs,), NaN for a failed run
    stats: dict  # sum -> (runs, channels), NaN rows for failed runs
    errors: dict  # run index -> its exception

    @classmethod
    def of(cls, runs: tuple) -> _Columns | None:
        """The runs as columns, or None when some completed run stored traces or the
        completed runs differ in layout (they stay objects then)."""
        completed = [r for r in runs if not isinstance(r, SuspensionError)]
        template = completed[0] if completed else None
        if completed and (template.t.size or not _one_layout(completed)):
            return None
        errors = {i: r for i, r in enumerate(runs) if isinstance(r, SuspensionError)}
        durations = np.array([np.nan if i in errors else r.duration for i, r in enumerate(runs)])
        done = [i for i in range(len(runs)) if i not in errors]
        stats = {}
        for key, row in ({} if template is None else template._stats).items():
            stats[key] = np.full((len(runs), len(row)), np.nan)
            stats[key][done] = [runs[i]._stats[key] for i in done]
        return cls(template, durations, stats, errors)

    @classmethod
    def join(cls, parts: list) -> _Columns | None:
        """Parts of one batch, in order, as one (None when their layouts differ)."""
        templates = [p.template for p in parts if p.template is not None]
        if not _one_layout(templates):
            return None
        template = templates[0] if templates else None
        widths = {} if template is None else {k: len(v) for k, v in template._stats.items()}
        stats = {
            k: np.concatenate([p.stats.get(k, np.full((len(p), w), np.nan)) for p in parts])
            for k, w in widths.items()
        }
        offsets = np.cumsum([0, *(len(p) for p in parts)])
        errors = {
            int(o) + i: e for p, o in zip(parts, offsets, strict=False) for i, e in p.errors.items()
        }
        return cls(template, np.concatenate([p.durations for p in parts]), stats, errors)

    def __len__(self) -> int:
        return len(self.durations)

    def run(self, i: int):
        """Run ``i`` as a SimulationResult (empty traces), or its exception."""
        if i in self.errors:
            return self.errors[i]
        row = {k: v[i] for k, v in self.stats.items()}
        return replace(self.template, duration=float(self.durations[i]), _stats=row)

    def statistic(self, statistic: str, groups) -> dict[str, np.ndarray]:
        """Every run's ``statistic`` of each channel of ``groups`` (NaN for a failed run)."""
        if self.template is None:
            return {}
        values = STATISTIC_OF[statistic](self.stats, self.durations[:, None])
        return {c: values[:, k] for c, k in self.template._positions(groups).items()}


class BatchResult(Sequence):
    """The runs of :func:`~suspension.simulate_batch`, in order: a sequence of
    :class:`SimulationResult` (a failed run's exception in its place with
    ``errors="return"``), with the seeds each run drew, a table of every run's statistics
    (:meth:`to_frame`) and the spread of the batch (:meth:`summary`).

    Runs that stored no traces (``record_every=0``) and share one plant layout are kept as
    columns of statistics, about ``32 * channels`` bytes per run plus its seeds (a quarter
    car's run: some 0.4 kB, where a SimulationResult object takes about 4 kB); indexing
    builds the run's SimulationResult when asked for.

    Parameters
    ----------
    results : sequence of SimulationResult or SuspensionError
        The runs' results, in order.
    seeds : sequence of int or None
        Each run's road seed (None for a road without one).
    fault_seeds : sequence of int or None
        Each run's fault-path seed (None without faults).

    Attributes
    ----------
    seeds, fault_seeds : tuple
        As given.
    """

    def __init__(self, results, seeds, fault_seeds):
        runs = tuple(results)
        self._columns = _Columns.of(runs)
        self._runs = None if self._columns is not None else runs
        self._set_seeds(len(runs), seeds, fault_seeds)

    @classmethod
    def from_native(
        cls, out: dict, model, controller, seeds, fault_seeds, wk_output=None
    ) -> BatchResult:
        """The batch of the native core's columns of statistics-only runs (the simulator's
        constructor; no SimulationResult is built until a run is asked for).

        Parameters
        ----------
        out : dict
            The core's columns: the first completed run's output (``template``, None when
            none completed), each run's duration (``durations``, NaN for a failed run), each
            streamed sum as a table with one row per run (``stats``, NaN rows for failed
            runs) and the failed runs' ``(index, exception)`` pairs (``errors``).
        model : plant
            The plant of the runs (its channel names label the results).
        controller : law, optional
            Their law.
        seeds, fault_seeds : sequence of int or None
            As in :class:`BatchResult`.
        wk_output : int, optional
            As in :meth:`SimulationResult.from_native`.

        Returns
        -------
        BatchResult
            The runs, kept as columns.
        """
        template = out["template"]
        stats = {}  # no completed run: no channels to hold
        if template is not None:
            template = SimulationResult.from_native(template, model, controller, wk_output)
            stats = dict(out["stats"])
        errors = {int(i): e for i, e in out["errors"]}
        batch = cls.__new__(cls)
        batch._columns = _Columns(template, out["durations"], stats, errors)
        batch._runs = None
        batch._set_seeds(len(out["durations"]), seeds, fault_seeds)
        return batch

    def _set_seeds(self, n_runs: int, seeds, fault_seeds) -> None:
        self.seeds = tuple(seeds)
        self.fault_seeds = tuple(fault_seeds)
        if not n_runs == len(self.seeds) == len(self.fault_seeds):
            raise SettingsError("seeds, fault_seeds: expected one per run")

    @classmethod
    def concatenate(cls, parts) -> BatchResult:
        """The parts of one batch (as a batch split into tasks returns them), in order, as
        one batch: run k of part j is run ``len(parts[0]) + ... + k`` of the whole.

        Parameters
        ----------
        parts : sequence of BatchResult
            The parts, in run order.

        Returns
        -------
        BatchResult
            The whole batch, kept as columns when every part is.

        Raises
        ------
        SettingsError
            ``parts`` is not a sequence of BatchResult (its message names the first part
            that is not one).
        """
        if isinstance(parts, str | bytes | dict) or not hasattr(parts, "__iter__"):
            raise SettingsError(
                f"parts: expected a sequence of BatchResult, got {type(parts).__name__}"
            )
        parts = list(parts)
        for j, part in enumerate(parts):
            if not isinstance(part, BatchResult):
                raise SettingsError(
                    f"parts[{j}]: expected a BatchResult, got {type(part).__name__}"
                )
        seeds = [s for p in parts for s in p.seeds]
        fault_seeds = [s for p in parts for s in p.fault_seeds]
        columns = [p._columns for p in parts]
        joined = _Columns.join(columns) if parts and None not in columns else None
        if joined is None:
            return cls([r for p in parts for r in p], seeds, fault_seeds)
        whole = cls.__new__(cls)
        whole._columns, whole._runs = joined, None
        whole._set_seeds(len(joined), seeds, fault_seeds)
        return whole

    def _run(self, i: int):
        return self._runs[i] if self._runs is not None else self._columns.run(i)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return tuple(self._run(i) for i in range(len(self))[index])
        return self._run(range(len(self))[index])

    def __len__(self) -> int:
        return len(self.seeds)

    def __repr__(self) -> str:
        return f"BatchResult({len(self)} runs, {len(self.failed)} failed)"

    @property
    def failed(self) -> dict[int, SuspensionError]:
        """The failed runs' errors, by run index (empty unless ``errors="return"``)."""
        if self._columns is not None:
            return dict(sorted(self._columns.errors.items()))
        return {i: r for i, r in enumerate(self._runs) if isinstance(r, SuspensionError)}

    def _statistic(self, statistic: str, groups) -> dict[str, np.ndarray]:
        """Every run's ``statistic`` of each channel of ``groups``, NaN for a failed run (and
        for a channel a run's plant does not have)."""
        if self._columns is not None:
            return self._columns.statistic(statistic, groups)
        done = [r for r in self._runs if not isinstance(r, SuspensionError)]
        channels = list(done[0].rms(groups)) if done else []
        values = [
            {} if isinstance(r, SuspensionError) else getattr(r, statistic)(groups)
            for r in self._runs
        ]
        return {c: np.array([v.get(c, np.nan) for v in values]) for c in channels}

    def saturated_fraction(self) -> np.ndarray:
        """Every run's fraction of output samples at which a force limit was reached (the
        law's clip or the actuator's force limit; :class:`ConstraintReport`), streamed by the
        core whatever ``record_every`` stored.

        Returns
        -------
        numpy.ndarray
            One fraction per run, NaN for a failed run.
        """
        return np.array([self._report(i).saturated_fraction for i in range(len(self))])

    def constraints_ok(self, u_max: float | None = None) -> np.ndarray:
        """Every run's :meth:`SimulationResult.constraints_ok` as a bool: whether it met its
        limits without reaching one by clipping.

        Parameters
        ----------
        u_max : float, optional
            As in :meth:`SimulationResult.constraints_ok`.

        Returns
        -------
        numpy.ndarray
            One bool per run, False for a failed run.
        """
        return np.array([bool(self._report(i, u_max)) for i in range(len(self))], dtype=bool)

    def _report(self, i: int, u_max: float | None = None) -> ConstraintReport:
        run = self._run(i)
        if isinstance(run, SuspensionError):
            return ConstraintReport(False, False, None, None, float("nan"))
        return run.constraints_ok(u_max)

    def to_frame(self, groups=DEFAULT_GROUPS):
        """One row per run: its index (``run``), its seeds, its error (empty when it
        completed) and every statistic of every channel of ``groups`` (columns
        ``rms_<channel>``, ``mean_<channel>``, ``peak_<channel>``, ``peak_time_<channel>``;
        NaN for a failed run). Writing it is the DataFrame's job (``to_csv``, ``to_parquet``).

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`SimulationResult.rms`.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd  # imported when asked for: pandas costs the import of suspension

        groups = _checked_groups(groups)
        failed = self.failed
        columns = {"error": [str(failed[i]) if i in failed else "" for i in range(len(self))]}
        for statistic in STATISTICS:
            for c, values in self._statistic(statistic, groups).items():
                columns[f"{statistic}_{c}"] = values
        frame = pd.DataFrame(columns, index=pd.RangeIndex(len(self), name="run"))
        frame.insert(0, "seed", pd.array(self.seeds, dtype="UInt64"))
        frame.insert(1, "fault_seed", pd.array(self.fault_seeds, dtype="UInt64"))
        return frame

    def summary(self, groups=DEFAULT_GROUPS):
        """The spread of the completed runs: for each channel of ``groups``, the mean, the
        standard deviation (ddof = 1) and the 5, 50 and 95 % quantiles (numpy's linear
        interpolation) of the runs' RMS and of their peaks.

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`SimulationResult.rms`.

        Returns
        -------
        pandas.DataFrame
            Indexed by (statistic, channel), statistic 'rms' or 'peak'; columns ``runs``
            (completed runs), ``mean``, ``std``, ``5%``, ``50%``, ``95%``.
        """
        import pandas as pd  # imported when asked for: pandas costs the import of suspension

        groups = _checked_groups(groups)
        completed = np.ones(len(self), dtype=bool)
        completed[list(self.failed)] = False
        rows, index = [], []
        for statistic in SUMMARY_STATISTICS:
            for channel, values in self._statistic(statistic, groups).items():
                rows.append(_spread(values[completed]))
                index.append((statistic, channel))
        columns = ["runs", "mean", "std", *(f"{q:.0%}" for q in QUANTILES)]
        return pd.DataFrame(
            rows,
            index=pd.MultiIndex.from_tuples(index, names=["statistic", "channel"]),
            columns=columns,
        )


def _spread(values: np.ndarray) -> list[float]:
    """Count, mean, standard deviation (ddof = 1) and :data:`QUANTILES` of ``values``."""
    std = float(np.std(values, ddof=1)) if len(values) > 1 else np.nan
    return [len(values), float(np.mean(values)), std, *np.quantile(values, QUANTILES)]


# The result file: a NumPy .npz archive (uncompressed, as numpy.savez writes it) of the run's
# JSON header, its traces and its statistics, read back checked member by member.

RESULT_FILE_MAX_BYTES = 2**30
"""The largest result file :meth:`SimulationResult.load` reads, bytes (1 GiB), checked
before reading (an uncompressed archive is about the size of its traces: a quarter car's
100 s at dt = 1 ms recorded every step takes some 10 MB)."""

RESULT_MEMORY_BUDGET = 2**30
"""The most bytes a result file's members may inflate to, all together (1 GiB): their
declared sizes and their ``.npy`` headers' shapes are checked against it before any member
is inflated. Loading holds the file and its arrays, at most about twice this."""

STATS_PREFIX = "stats_"
"""The prefix of the statistics' members in a result file."""

CHANNEL_STATS = ("integral_sq", "integral", "peak", "peak_time")
"""The core's streamed sums, one entry per channel of :data:`GROUPS`."""

HEADER = "header"
"""The member holding the run's JSON header (``duration``, ``names``)."""

HEADER_KEYS = ("duration", "names")
"""The keys of a result file's header."""

RESULT_MEMBERS = {
    HEADER: ("U", 0),
    "t": ("f", 1),
    "x": ("f", 2),
    "z1": ("f", 2),
    "z2": ("f", 2),
    "u": ("f", 2),
    "u_applied": ("f", 2),
    "w": ("f", 2),
    "xc": ("f", 2),
    "mode": ("i", 1),
    "effectiveness": ("f", 1),
    "s": ("f", 2),
    "delta_hat": ("f", 1),
    **{f"{STATS_PREFIX}{k}": ("f", 1) for k in (*CHANNEL_STATS, *LIMIT_FIELDS)},
}
"""Every member a result file may hold: its dtype kind (float64, int64, or a unicode string
for the header) and its number of dimensions."""

ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    zipfile.LargeZipFile,
    zlib.error,
    struct.error,
    EOFError,
    OSError,
    ValueError,
    NotImplementedError,
    RuntimeError,
)
"""What zipfile and numpy.lib.format raise on a malformed archive or member."""

NPY_HEADER_READERS = {
    (1, 0): npy_format.read_array_header_1_0,
    (2, 0): npy_format.read_array_header_2_0,
}
"""The ``.npy`` header versions numpy.savez writes, and their readers."""


def _source(path) -> str:
    """The file's name as errors give it (the repr of what is not a file name)."""
    if isinstance(path, str | os.PathLike):
        try:
            return os.fsdecode(os.fspath(path))
        except (TypeError, ValueError):
            pass
    return repr(path)


def _path_error(path):
    """Builds the ResultFileError of ``path`` itself (field 'path') from a message."""
    source = _source(path)
    return lambda message: ResultFileError(message, field="path", source=source)


class _ResultReader:
    """Reads the members of the result file ``source`` and checks them against what
    :meth:`SimulationResult.save` writes; a problem is a ResultFileError naming its field."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, problem: str) -> ResultFileError:
        """The error of ``field``."""
        return ResultFileError(
            f"result file {self.source}: {field}: {problem}", field=field, source=self.source
        )

    def members(self, data: bytes) -> dict[str, np.ndarray]:
        """The archive's arrays by member name, each checked (name, dtype, shape, size)
        before it is inflated."""
        try:
            archive = zipfile.ZipFile(io.BytesIO(data))
        except ARCHIVE_ERRORS as e:
            raise self.fail("archive", f"not a NumPy .npz archive ({e})") from e
        with archive:
            infos = self._checked_infos(archive)
            return {name: self._member(archive, info) for name, info in infos.items()}

    def _checked_infos(self, archive: zipfile.ZipFile) -> dict[str, zipfile.ZipInfo]:
        infos: dict[str, zipfile.ZipInfo] = {}
        for info in archive.infolist():
            name = info.filename.removesuffix(".npy")
            if not info.filename.endswith(".npy") or name not in RESULT_MEMBERS:
                raise self.fail(info.filename, f"unknown member; expected {list(RESULT_MEMBERS)}")
            if name in infos:
                raise self.fail(name, "the member is stored more than once")
            if info.flag_bits & 0x1:
                raise self.fail(name, "the member is encrypted")
            infos[name] = info
        if HEADER not in infos:
            raise self.fail(HEADER, "missing member")
        total = sum(info.file_size for info in infos.values())
        if total > RESULT_MEMORY_BUDGET:
            raise self.fail(
                "archive",
                f"the members inflate to {total} bytes, more than the budget "
                f"{RESULT_MEMORY_BUDGET} (RESULT_MEMORY_BUDGET)",
            )
        return infos

    def _member(self, archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
        """The array of the member ``info``, its .npy header checked against the member's
        declared size and the member's expected dtype and dimensions before its data is
        read."""
        name = info.filename.removesuffix(".npy")
        try:
            with archive.open(info) as stream:
                return self._array(name, info, stream)
        except ResultFileError:
            raise
        except ARCHIVE_ERRORS as e:
            raise self.fail(name, f"not a readable .npy member ({e})") from e

    def _array(self, name: str, info: zipfile.ZipInfo, stream) -> np.ndarray:
        kind, ndim = RESULT_MEMBERS[name]
        version = npy_format.read_magic(stream)
        if version not in NPY_HEADER_READERS:
            raise self.fail(name, f"a .npy version {version}, expected 1.0 or 2.0")
        shape, fortran_order, dtype = NPY_HEADER_READERS[version](stream)
        expected = "a unicode string" if kind == "U" else f"{kind}8 numbers"
        if dtype.kind != kind or (kind != "U" and dtype.itemsize != 8):
            raise self.fail(name, f"expected {expected}, got dtype {dtype}")
        if len(shape) != ndim:
            raise self.fail(name, f"expected {ndim} dimensions, got the shape {shape}")
        nbytes = math.prod(shape) * dtype.itemsize
        held = info.file_size - stream.tell()
        if nbytes != held:
            raise self.fail(
                name, f"its header claims {nbytes} bytes of data, the member holds {held}"
            )
        raw = stream.read(nbytes)
        if len(raw) != nbytes:
            raise self.fail(name, f"truncated: {len(raw)} of {nbytes} bytes")
        if stream.read(1):  # reaching the end checks the member's CRC
            raise self.fail(name, f"more data than its declared {info.file_size} bytes")
        order = "F" if fortran_order else "C"
        array = np.frombuffer(raw, dtype=dtype).reshape(shape, order=order)
        return array.astype(dtype.newbyteorder("="))

    def header(self, member: np.ndarray) -> dict:
        """The header's duration (s, positive) and channel names (a tuple of str per group
        of :data:`GROUPS`; 'wk' absent from a file written before 0.4.0)."""
        header = _files.loads_json(str(member[()]), lambda m: self.fail(HEADER, m))
        if not isinstance(header, dict) or sorted(header) != sorted(HEADER_KEYS):
            raise self.fail(HEADER, f"expected an object with the keys {list(HEADER_KEYS)}")
        duration = header["duration"]
        if isinstance(duration, bool) or not isinstance(duration, int | float):
            raise self.fail("header.duration", f"expected a number, got {duration!r}")
        if not duration > 0:
            raise self.fail("header.duration", f"expected a positive time, got {duration!r}")
        return {"duration": float(duration), "names": self._names(header["names"])}

    def _names(self, names) -> dict[str, tuple[str, ...]]:
        groups = set(GROUPS)
        if not isinstance(names, dict) or set(names) not in (groups, groups - {"wk"}):
            raise self.fail("header.names", f"expected an object of the groups {list(GROUPS)}")
        for group, channels in names.items():
            if not isinstance(channels, list) or not all(isinstance(c, str) for c in channels):
                raise self.fail(f"header.names.{group}", "expected a list of channel names")
        if len(names.get("wk", ())) > 1:
            raise self.fail("header.names.wk", "expected at most one weighted output")
        if len(names["u"]) != len(names["u_applied"]):
            raise self.fail("header.names.u_applied", "expected one applied force per input")
        return {g: tuple(names[g]) for g in GROUPS if g in names}

    def run(self, cls, header: dict, arrays: dict) -> SimulationResult:
        """The run of the checked ``header`` and ``arrays``, their shapes and values checked
        against each other."""
        names, duration = header["names"], header["duration"]
        fields = self._traces(arrays, names)
        stats = self._stats(arrays, names)
        return cls(**fields, duration=duration, names=names, _stats=stats)

    def _traces(self, arrays: dict, names: dict) -> dict:
        for field in TRACE_FIELDS:
            if field not in arrays:
                raise self.fail(field, "missing member")
        if ("s" in arrays) != ("delta_hat" in arrays):
            raise self.fail("delta_hat" if "s" in arrays else "s", "missing member")
        t = arrays["t"]
        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
            raise self.fail("t", "expected finite, strictly increasing times")
        widths = {g: len(names[g]) for g in TRACED_GROUPS} | {"s": len(names["u"])}
        for field in (*TRACE_FIELDS, *SLIDING_FIELDS):
            value = arrays.get(field)
            if value is None:
                continue
            if value.ndim == 1:
                expected = (len(t),)
            elif field == "xc":  # the controller's states: as many as the law has
                expected = (len(t), value.shape[1])
            else:
                expected = (len(t), widths[field])
            if value.shape != expected:
                raise self.fail(field, f"expected the shape {expected}, got {value.shape}")
            if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
                raise self.fail(field, "expected finite values")
        if np.any(arrays["mode"] < 0):
            raise self.fail("mode", "expected fault modes >= 0")
        return {f: arrays.get(f) for f in (*TRACE_FIELDS, *SLIDING_FIELDS)}

    def _stats(self, arrays: dict, names: dict) -> dict:
        channels = sum(len(names[g]) for g in GROUPS if g in names)
        stats = {
            k.removeprefix(STATS_PREFIX): v for k, v in arrays.items() if k.startswith(STATS_PREFIX)
        }
        present = [k for k in LIMIT_FIELDS if k in stats]
        for key in (*CHANNEL_STATS, *(LIMIT_FIELDS if present else ())):
            if key not in stats:
                raise self.fail(f"{STATS_PREFIX}{key}", "missing member")
        widths = dict.fromkeys(CHANNEL_STATS, channels)
        widths.update(limited_samples=1, samples=1, u_max=1, force_limit=len(names["u"]))
        for key, value in stats.items():
            if value.shape != (widths[key],):
                expected = (widths[key],)
                raise self.fail(
                    f"{STATS_PREFIX}{key}", f"expected the shape {expected}, got {value.shape}"
                )
        for key in CHANNEL_STATS:
            if not np.all(np.isfinite(stats[key])):
                raise self.fail(f"{STATS_PREFIX}{key}", "expected finite values")
        for key in ("integral_sq", "peak"):
            if np.any(stats[key] < 0):
                raise self.fail(f"{STATS_PREFIX}{key}", "expected values >= 0")
        if present:
            self._limits(stats)
        return stats

    def _limits(self, stats: dict) -> None:
        limited, samples = stats["limited_samples"][0], stats["samples"][0]
        for key, count in (("limited_samples", limited), ("samples", samples)):
            if not (np.isfinite(count) and count >= 0 and count == np.floor(count)):
                raise self.fail(f"{STATS_PREFIX}{key}", f"expected a count, got {count}")
        if limited > samples:
            raise self.fail(f"{STATS_PREFIX}limited_samples", "expected at most 'samples'")
        for key in ("u_max", "force_limit"):
            if not np.all(stats[key] > 0):
                raise self.fail(f"{STATS_PREFIX}{key}", "expected positive limits (inf: none)")
