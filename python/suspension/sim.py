"""The simulation front end: one run (:func:`simulate`) or many (:func:`simulate_batch`).

Time is in s, forces in N. The native core integrates the closed loop with fixed-step RK4
(``dt`` the output step, ``substeps`` RK4 steps per output step), with the GIL released.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _native
from .controllers import Passive, SlidingMode
from .delays import as_delay
from .errors import ControllerError, SettingsError, SuspensionError
from .models import _float_array, _limits_spec, _number, _Vehicle
from .roads import Flat

GROUPS = ("x", "z1", "z2", "u", "u_applied", "w")


@dataclass(frozen=True)
class SimulationResult:
    """Traces (rows = stored times) and streaming statistics of one run.

    ``x`` states, ``z1`` performance outputs (body accelerations), ``z2`` constraint outputs
    (|z2| <= 1 is the limit), ``u`` the commanded force, ``u_applied`` the force the actuator
    applies u(t - d(t)), ``w`` the disturbance as the model takes it (road velocity; road
    displacement for the full car). The statistics cover every output step, whatever
    ``record_every`` stored.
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
    def _from_native(cls, out: dict, model: _Vehicle, controller=None) -> SimulationResult:
        wheels = [name.replace(" ", "_") for name, _ in model.wheels]
        names = {
            "x": model.state_names,
            "z1": model.performance_names,
            "z2": model.constraint_names,
            "u": model.input_names,
            "u_applied": tuple(f"applied_{n}" for n in model.input_names),
            "w": tuple(f"road_{w}" for w in wheels),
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
        if isinstance(groups, str):
            groups = (groups,)
        out, i = {}, 0
        for g in GROUPS:
            n = len(self.names[g])
            if g in groups:
                out.update(zip(self.names[g], (float(v) for v in values[i : i + n]), strict=True))
            i += n
        return out

    def rms(self, groups=("z1", "z2", "u")) -> dict[str, float]:
        """sqrt((1/T) int_0^T y^2 dt) of every channel of ``groups`` (trapezoidal rule over
        every output step), keyed by channel name."""
        return self._by_name(np.sqrt(self._stats["integral_sq"] / self.duration), groups)

    def mean(self, groups=("z1", "z2", "u")) -> dict[str, float]:
        return self._by_name(self._stats["integral"] / self.duration, groups)

    def peak(self, groups=("z1", "z2", "u")) -> dict[str, float]:
        """max |y(t)| over every output step, keyed by channel name."""
        return self._by_name(self._stats["peak"], groups)

    def peak_time(self, groups=("z1", "z2", "u")) -> dict[str, float]:
        return self._by_name(self._stats["peak_time"], groups)

    def constraints_ok(self, u_max: float | None = None) -> bool:
        """True when every constraint output stayed within |z2| <= 1 (and, given ``u_max``,
        every commanded force within |u| <= u_max)."""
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


METHODS = ("rk4", "exact")


def _settings(duration, dt, substeps, record_every, x0, divergence_limit, method="rk4") -> dict:
    if method not in METHODS:
        raise SettingsError(f"method: expected one of {METHODS}, got {method!r}")
    duration = _number(duration, "duration", SettingsError)
    dt = _number(dt, "dt", SettingsError)
    for name, v in (("substeps", substeps), ("record_every", record_every)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
            raise SettingsError(f"{name}: expected a non-negative integer, got {v!r}")
    return {
        "duration": duration,
        "dt": dt,
        "substeps": int(substeps),
        "record_every": int(record_every),
        "x0": None if x0 is None else _float_array(x0, "x0", SettingsError),
        "divergence_limit": _number(divergence_limit, "divergence_limit", SettingsError),
        "method": method,
    }


def _run_spec(model, controller, road, duration, dt, delay, options) -> dict:
    if not isinstance(model, _Vehicle):
        raise SettingsError(f"model: expected a QuarterCar, HalfCar or FullCar, got {model!r}")
    controller = Passive() if controller is None else controller
    road = Flat() if road is None else road
    settings = _settings(
        duration,
        dt,
        options["substeps"],
        options["record_every"],
        options["x0"],
        options["divergence_limit"],
        options.get("method", "rk4"),
    )
    faults = options.get("faults")
    if faults is not None and not hasattr(faults, "_spec"):
        raise SettingsError(f"faults: expected a MarkovFaults, got {faults!r}")
    gamma = options.get("actuator_nonlinearity")
    return {
        "model": model._spec(),
        "limits": _limits_spec(options["stroke_limit"], options["tyre_rows"]),
        "controller": controller._spec(model),
        "road": road._spec(),
        "delay": as_delay(delay)._spec(settings["duration"], settings["dt"]),
        "faults": None if faults is None else faults._spec(),
        "actuator_nonlinearity": None
        if gamma is None
        else _float_array(gamma, "actuator_nonlinearity", ControllerError, ndim=2),
        "settings": settings,
    }


def _expected_steps(settings: dict) -> int | None:
    """duration / dt for a progress bar's total (None when the settings are invalid: the
    core rejects them with a typed error)."""
    dt = settings["dt"]
    steps = settings["duration"] / dt if dt > 0 else math.nan
    return round(steps) if math.isfinite(steps) and steps > 0 else None


def _progress_callback(progress, label: str, unit: str, total: int | None):
    """None, or (callback, close) for progress=True (a tqdm bar) or a callable."""
    if not progress:
        return None, lambda: None
    if callable(progress):
        return progress, lambda: None
    from tqdm.auto import tqdm

    bar = tqdm(desc=label, unit=unit, total=total)

    def update(done, total):
        bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


def simulate(
    model,
    controller=None,
    road=None,
    duration: float = 10.0,
    dt: float = 1e-3,
    delay=None,
    *,
    substeps: int = 1,
    record_every: int = 1,
    x0=None,
    stroke_limit=0.08,
    tyre_rows: str = "physical",
    divergence_limit: float = 1e6,
    faults=None,
    actuator_nonlinearity=None,
    progress: bool | Callable[[int, int], None] = False,
    method: str = "rk4",
) -> SimulationResult:
    """Simulates ``model`` under ``controller`` (passive when None) on ``road`` for ``duration``
    s with output step ``dt`` s and actuator ``delay`` (None, a number of ms, or a profile from
    :mod:`suspension.delays`).

    ``record_every=k`` stores every k-th output sample (0: statistics only, constant memory);
    ``stroke_limit`` (m) and ``tyre_rows`` normalise z2 as in :meth:`state_space`. A diverging
    closed loop raises :class:`SimulationError` naming the time and the state.
    ``faults`` (a :class:`MarkovFaults`) scales the applied force by m_a(t);
    ``actuator_nonlinearity`` (a matrix Gamma, inputs x states) adds g(x) = Gamma x to it
    (Chapter 6's g(x) = [0.5 x1, 0.5 x2]).

    ``method="rk4"`` (default) integrates the continuous closed loop with classical
    Runge-Kutta; ``method="exact"`` advances a time-invariant plant under a linear law
    (passive, state or mode feedback; constant masses, no actuator nonlinearity) by its exact
    discretisation (matrix exponential computed once), with the applied force and the road held
    linearly over each step: exact for a piecewise-constant white-noise road, second order in
    the step for the force of a continuous law.
    """
    options = dict(
        method=method,
        substeps=substeps,
        record_every=record_every,
        x0=x0,
        stroke_limit=stroke_limit,
        tyre_rows=tyre_rows,
        divergence_limit=divergence_limit,
        faults=faults,
        actuator_nonlinearity=actuator_nonlinearity,
    )
    spec = _run_spec(model, controller, road, duration, dt, delay, options)
    callback, close = _progress_callback(
        progress, "simulate", "step", _expected_steps(spec["settings"])
    )
    try:
        out = _native.simulate(spec, callback)
    finally:
        close()
    return SimulationResult._from_native(out, model, controller)


def batch_seed(seed: int, index: int) -> int:
    """The road seed of run ``index`` of a batch whose road has seed ``seed``."""
    return _native.derive_seed(seed, index)


def _per_run(value, n: int, name: str):
    if isinstance(value, list | tuple):
        if len(value) != n:
            raise SettingsError(f"{name}: expected {n} entries (one per run), got {len(value)}")
        return list(value)
    return [value] * n


def simulate_batch(
    model,
    controller=None,
    road=None,
    duration: float = 10.0,
    dt: float = 1e-3,
    delay=None,
    *,
    n_runs: int | None = None,
    threads: int | None = None,
    seed_runs: bool = True,
    errors: str = "raise",
    progress: bool | Callable[[int, int], None] = False,
    substeps: int = 1,
    record_every: int = 0,
    x0=None,
    stroke_limit=0.08,
    tyre_rows: str = "physical",
    divergence_limit: float = 1e6,
    faults=None,
    actuator_nonlinearity=None,
    method: str = "rk4",
    lanes: bool = True,
) -> list[SimulationResult]:
    """Runs independent simulations in parallel (rayon, GIL released).

    ``model``, ``controller``, ``road`` and ``delay`` are each one object shared by every run or
    a list with one per run; ``n_runs`` is their common length (or given). With ``seed_runs``,
    run i's random road (and fault path) uses the seed :func:`batch_seed` (seed, i), so the
    runs differ and
    results do not depend on ``threads`` (all cores when None). Statistics only by default
    (``record_every=0``). ``errors="return"`` puts the exception of a failed run in its place
    instead of raising the first one. ``method`` as in :func:`simulate`.

    With ``lanes`` (the default), runs under a passive or state-feedback law, or under RK4 a
    full-order output feedback, without faults or actuator nonlinearity (RK4 also needs constant
    masses) that differ only in their road (and ``x0``) advance eight at a time in structure of
    arrays (SIMD across runs): each result is bitwise what the run gives alone, so
    ``lanes=False`` changes the speed only (2.4-4.9 x faster in lanes, docs/performance.md).
    """
    lists = {
        k: v
        for k, v in (
            ("model", model),
            ("controller", controller),
            ("road", road),
            ("delay", delay),
            ("faults", faults),
        )
        if isinstance(v, list | tuple)
    }
    lengths = {len(v) for v in lists.values()}
    if n_runs is None:
        if len(lengths) > 1:
            raise SettingsError(
                f"per-run lists have different lengths: { {k: len(v) for k, v in lists.items()} }"
            )
        n_runs = lengths.pop() if lengths else 1
    if isinstance(n_runs, bool) or not isinstance(n_runs, int) or n_runs < 0:
        raise SettingsError(f"n_runs: expected a non-negative integer, got {n_runs!r}")
    if threads is None:
        threads = 0
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
        raise SettingsError(f"threads: expected a positive integer or None, got {threads!r}")
    if not isinstance(lanes, bool):
        raise SettingsError(f"lanes: expected True or False, got {lanes!r}")
    if errors not in ("raise", "return"):
        raise SettingsError(f"errors: expected 'raise' or 'return', got {errors!r}")
    models = _per_run(model, n_runs, "model")
    controllers = _per_run(controller, n_runs, "controller")
    roads = _per_run(road, n_runs, "road")
    delays = _per_run(delay, n_runs, "delay")
    fault_list = _per_run(faults, n_runs, "faults")
    options = dict(
        method=method,
        substeps=substeps,
        record_every=record_every,
        x0=x0,
        stroke_limit=stroke_limit,
        tyre_rows=tyre_rows,
        divergence_limit=divergence_limit,
        actuator_nonlinearity=actuator_nonlinearity,
    )
    specs = []
    for i in range(n_runs):
        r, f = roads[i], fault_list[i]
        if seed_runs and hasattr(r, "with_seed"):
            r = r.with_seed(batch_seed(r.seed, i))
        if seed_runs and f is not None:
            f = f.with_seed(batch_seed(f.seed, i))
        run_options = {**options, "faults": f}
        specs.append(_run_spec(models[i], controllers[i], r, duration, dt, delays[i], run_options))
    callback, close = _progress_callback(progress, "simulate_batch", "run", n_runs)
    try:
        outs = _native.simulate_batch(specs, threads, callback, lanes)
    finally:
        close()
    results = []
    for i, out in enumerate(outs):
        if isinstance(out, SuspensionError):
            if errors == "raise":
                raise type(out)(f"run {i}: {out}") from out
            results.append(out)
        else:
            results.append(SimulationResult._from_native(out, models[i], controllers[i]))
    return results


__all__ = ["SimulationResult", "simulate", "simulate_batch", "batch_seed"]
