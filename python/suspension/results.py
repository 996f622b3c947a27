"""What a simulation returns: one run's traces and statistics (:class:`SimulationResult`) and
a batch's runs, with a table of their statistics and a summary of their spread
(:class:`BatchResult`).

The statistics are those the core streams over every output step (whatever was recorded): the
RMS sqrt((1/T) int y^2 dt), the mean, the peak max ``|y|`` and its time.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .controllers import SlidingMode
from .errors import SettingsError, SuspensionError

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
        The commanded forces, N.
    u_applied : numpy.ndarray
        The forces the actuator applies, m_a(t) u(t - d(t)) (+ g(x)), N.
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
            "u": model.input_names,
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

    def rms(self, groups=("z1", "z2", "u")) -> dict[str, float]:
        """sqrt((1/T) int_0^T y^2 dt) of every channel of ``groups`` (the trapezoidal rule
        over every output step), keyed by channel name.

        Parameters
        ----------
        groups : str or sequence of str
            Among 'x', 'z1', 'z2', 'u', 'u_applied', 'w'.

        Returns
        -------
        dict of str to float
            The RMS of each channel, in its unit.
        """
        return self._statistic("rms", groups)

    def mean(self, groups=("z1", "z2", "u")) -> dict[str, float]:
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

    def peak(self, groups=("z1", "z2", "u")) -> dict[str, float]:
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

    def peak_time(self, groups=("z1", "z2", "u")) -> dict[str, float]:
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

    def constraints_ok(self, u_max: float | None = None) -> bool:
        """True when every constraint output stayed within ``|z2| <= 1`` and, given ``u_max``,
        every commanded force within ``|u| <= u_max``.

        Parameters
        ----------
        u_max : float, optional
            The force limit, N.

        Returns
        -------
        bool
            Whether the run kept its limits.
        """
        ok = all(v <= 1.0 for v in self.peak("z2").values())
        if u_max is not None:
            ok = ok and all(v <= u_max for v in self.peak("u").values())
        return ok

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
        archive, atomically: a file at ``path`` is always a whole run.

        Parameters
        ----------
        path : str or os.PathLike
            The file; ``.npz`` is appended when it has no suffix.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        path = Path(path)
        path = path if path.suffix else path.with_suffix(".npz")
        arrays = {f: getattr(self, f) for f in (*TRACE_FIELDS, *SLIDING_FIELDS)}
        arrays = {f: v for f, v in arrays.items() if v is not None}
        arrays.update({f"stats_{k}": v for k, v in self._stats.items()})
        header = json.dumps({"duration": self.duration, "names": self.names})
        partial = path.with_name(f".{path.name}.partial")
        with open(partial, "wb") as f:
            np.savez(f, header=np.array(header), **arrays)
        os.replace(partial, path)
        return path

    @classmethod
    def load(cls, path) -> SimulationResult:
        """A run written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
            The ``.npz`` file.

        Returns
        -------
        SimulationResult
            The run as it was saved.

        Raises
        ------
        SettingsError
            ``path`` is not a run written by :meth:`save`.
        """
        try:
            with np.load(path, allow_pickle=False) as archive:
                header = json.loads(str(archive["header"]))
                arrays = {k: archive[k] for k in archive.files if k != "header"}
        except (OSError, ValueError, KeyError) as e:
            raise SettingsError(f"path: expected a run saved by SimulationResult.save: {e}") from e
        stats = {k.removeprefix("stats_"): v for k, v in arrays.items() if k.startswith("stats_")}
        names = {g: tuple(v) for g, v in header["names"].items()}
        fields = {f: arrays.get(f) for f in (*TRACE_FIELDS, *SLIDING_FIELDS)}
        return cls(**fields, duration=header["duration"], names=names, _stats=stats)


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

    def to_frame(self, groups=("z1", "z2", "u")):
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

    def summary(self, groups=("z1", "z2", "u")):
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
