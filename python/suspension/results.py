"""What a simulation returns: one run's traces and statistics (:class:`SimulationResult`) and
a batch's runs, with a table of their statistics and a summary of their spread
(:class:`BatchResult`).

The statistics are those the core streams over every output step (whatever was recorded): the
RMS sqrt((1/T) int y^2 dt), the mean, the peak max ``|y|`` and its time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .controllers import SlidingMode
from .errors import SettingsError, SuspensionError

GROUPS = ("x", "z1", "z2", "u", "u_applied", "w")
"""The signal groups of a result: states, performance and constraint outputs, commanded and
applied forces, the disturbance."""

STATISTICS = ("rms", "mean", "peak", "peak_time")
"""The per-channel statistics of a run, by the name of their method."""

SUMMARY_STATISTICS = ("rms", "peak")
"""The statistics a batch's summary spreads."""

QUANTILES = (0.05, 0.5, 0.95)
"""The quantiles of a batch's summary (numpy's default linear interpolation)."""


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
    def from_native(cls, out: dict, model, controller=None) -> SimulationResult:
        """The result of the native core's output (the simulator's constructor).

        Parameters
        ----------
        out : dict
            The core's traces and statistics of one run.
        model : plant
            The plant simulated (its channel names label the result).
        controller : law, optional
            The law (a sliding-mode law adds its surface and adaptive gain).
        """
        names = {
            "x": model.state_names,
            "z1": model.performance_names,
            "z2": model.constraint_names,
            "u": model.input_names,
            "u_applied": tuple(f"applied_{n}" for n in model.input_names),
            "w": model.disturbance_names,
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

    def _by_name(self, values: np.ndarray, groups) -> dict[str, float]:
        groups = _checked_groups(groups)
        out, i = {}, 0
        for g in GROUPS:
            n = len(self.names[g])
            if g in groups:
                out.update(zip(self.names[g], (float(v) for v in values[i : i + n]), strict=True))
            i += n
        return out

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
        return self._by_name(np.sqrt(self._stats["integral_sq"] / self.duration), groups)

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
        return self._by_name(self._stats["integral"] / self.duration, groups)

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
        return self._by_name(self._stats["peak"], groups)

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
        return self._by_name(self._stats["peak_time"], groups)

    def to_frame(self, groups=GROUPS):
        """The stored traces as a table: one row per stored time (index ``t``, s), one column
        per channel of ``groups``, named as the plant names it.

        Parameters
        ----------
        groups : str or sequence of str
            As in :meth:`rms`; all by default.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd  # imported when asked for: pandas costs the import of suspension

        groups = _checked_groups(groups)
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


def _sliding_traces(out: dict, controller) -> dict:
    if not isinstance(controller, SlidingMode):
        return {}
    n_u = controller.G.shape[0]
    xc = out["xc"]
    return {"s": out["x"] @ controller.G.T - xc[:, :n_u], "delta_hat": xc[:, n_u].copy()}


class BatchResult(Sequence):
    """The runs of :func:`~suspension.simulate_batch`, in order: a sequence of
    :class:`SimulationResult` (a failed run's exception in its place with
    ``errors="return"``), with the seeds each run drew, a table of every run's statistics
    (:meth:`to_frame`) and the spread of the batch (:meth:`summary`).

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
        self._runs = tuple(results)
        self.seeds = tuple(seeds)
        self.fault_seeds = tuple(fault_seeds)
        if not len(self._runs) == len(self.seeds) == len(self.fault_seeds):
            raise SettingsError("seeds, fault_seeds: expected one per run")

    def __getitem__(self, index):
        return self._runs[index]

    def __len__(self) -> int:
        return len(self._runs)

    def __repr__(self) -> str:
        return f"BatchResult({len(self)} runs, {len(self.failed)} failed)"

    @property
    def failed(self) -> dict[int, SuspensionError]:
        """The failed runs' errors, by run index (empty unless ``errors="return"``)."""
        return {i: r for i, r in enumerate(self._runs) if isinstance(r, SuspensionError)}

    def _completed(self) -> list[SimulationResult]:
        return [r for r in self._runs if not isinstance(r, SuspensionError)]

    def _channels(self, groups) -> list[str]:
        runs = self._completed()
        return list(runs[0].rms(groups)) if runs else []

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
        channels = self._channels(groups)
        rows = []
        for run in self._runs:
            failed = isinstance(run, SuspensionError)
            row = {"error": str(run) if failed else ""}
            for statistic in STATISTICS:
                values = {} if failed else getattr(run, statistic)(groups)
                row.update({f"{statistic}_{c}": values.get(c, np.nan) for c in channels})
            rows.append(row)
        frame = pd.DataFrame(rows, index=pd.RangeIndex(len(self), name="run"))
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
        runs = self._completed()
        rows, index = [], []
        for statistic in SUMMARY_STATISTICS:
            for channel in self._channels(groups):
                values = np.array([getattr(r, statistic)(groups)[channel] for r in runs])
                rows.append(_spread(values))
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
