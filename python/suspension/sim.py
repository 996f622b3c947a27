"""The simulation front end: one run (:func:`simulate`) or many (:func:`simulate_batch`).

Times and delays are in s, forces in N. The native core integrates the closed loop with
fixed-step RK4 or the exact discretisation (``dt`` the output step, ``substeps`` steps per
output step), with the GIL released. The plant is one of the built-in cars or any
:class:`~suspension.linear.StateSpace`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from . import _native, interrupts
from ._validate import U64_MAX, boolean, choice, instance, integer, number, real_array
from ._validate import seed as checked_seed
from .comfort import discrete_wk
from .controllers import ControlLaw, Passive, SlidingMode
from .delays import as_delay
from .errors import ControllerError, SettingsError, SuspensionError
from .faults import MarkovFaults
from .models import limits_of
from .results import BatchResult, SimulationResult
from .roads import Flat, Road

DT = 1e-3
"""The output step (s) where none is given."""

DURATION = 10.0
"""The simulated time (s) where none is given."""

DIVERGENCE_LIMIT = 1e6
"""A state beyond this magnitude ends a run with a SimulationError, where no limit is given."""

MEMORY_BUDGET = int(_native.MEMORY_BUDGET)
"""The bytes one call of :func:`simulate` or :func:`simulate_batch` may allocate where no
``memory_budget`` is given (4 GiB); assign another value here to change it for the process.
A run or batch that would need more is refused, naming the setting that needs the most."""

MAX_THREADS = 4096
"""The most worker threads a batch may ask for."""

RESULT_OVERHEAD = 8192
"""About the bytes of a SimulationResult beyond its traces (its Python objects and
statistics), for a batch's budget."""


METHODS = ("rk4", "exact")


def _settings(options: dict, duration, dt) -> dict:
    """The native settings of a run, every value checked."""
    x0 = options["x0"]
    dt = number(dt, "dt", SettingsError, positive=True)
    return {
        "duration": number(duration, "duration", SettingsError, positive=True),
        "dt": dt,
        "substeps": integer(options["substeps"], "substeps", SettingsError, low=1),
        "record_every": integer(options["record_every"], "record_every", SettingsError),
        "x0": None if x0 is None else real_array(x0, "x0", SettingsError),
        "divergence_limit": number(
            options["divergence_limit"], "divergence_limit", SettingsError, positive=True
        ),
        "method": choice(options.get("method", "rk4"), "method", SettingsError, METHODS),
        "memory_budget": _memory_budget(options.get("memory_budget")),
        "weighting": _weighting(options.get("wk_output"), dt),
    }


def _weighting(wk_output, dt: float) -> dict | None:
    """The native weighting of the z1 output ``wk_output`` by ISO 2631-1 W_k discretised at
    ``dt`` (the sections :func:`comfort.weighted_rms` filters with), or None."""
    if wk_output is None:
        return None
    # the core checks the index against the plant's performance outputs
    return {"output": integer(wk_output, "wk_output", SettingsError), "sections": discrete_wk(dt)}


def _memory_budget(value) -> int:
    """The memory budget of a call, bytes: ``value``, or :data:`MEMORY_BUDGET` when None."""
    budget = MEMORY_BUDGET if value is None else value
    return integer(budget, "memory_budget", SettingsError, low=1, high=U64_MAX)


def _force_limit(value, plant) -> np.ndarray | None:
    """The actuator's force limit (N) as one positive finite value per input of ``plant``, or
    None."""
    if value is None:
        return None
    if np.ndim(value) == 0:
        limit = np.array([number(value, "force_limit", SettingsError, positive=True)])
    else:
        limit = real_array(value, "force_limit", SettingsError)
        if not np.all(limit > 0):
            raise SettingsError(f"force_limit: expected positive forces (N), got {limit.tolist()}")
    inputs = len(plant.input_names)
    if limit.size not in (1, inputs):
        raise SettingsError(
            f"force_limit: expected one force limit (N) or one per input ({inputs}: "
            f"{', '.join(plant.input_names)}), got {limit.size}"
        )
    return np.full(inputs, limit[0]) if limit.size == 1 else limit


def _plant_spec(plant, stroke_limit, tyre_rows) -> tuple[dict, dict | None]:
    """The native plant spec and the limits that normalise a car's z2 (None for a
    StateSpace)."""
    limits = limits_of(plant, stroke_limit, tyre_rows)  # names a wrong plant first
    return plant._spec(), limits


def _run_spec(plant, controller, road, duration, dt, delay, options, memo=None) -> dict:
    """The native spec of one run, every input checked. ``memo`` (a dict the caller keeps
    for the runs of one batch, whose options, duration and dt they share) converts each object
    the runs share once: its entries hold the objects they were made of, so that no id is
    reused while it lives."""
    memo = {} if memo is None else memo

    def once(make, *objects):
        key = tuple(id(o) for o in objects)
        if key not in memo:
            memo[key] = (objects, make())
        return memo[key][1]

    plant_spec, limits = once(
        lambda: _plant_spec(plant, options["stroke_limit"], options["tyre_rows"]), plant
    )
    law = Passive() if controller is None else controller
    given_road, road = road, Flat() if road is None else road
    instance(law, "controller", SettingsError, ControlLaw, "a law of suspension.controllers")
    instance(road, "road", SettingsError, Road, "a road of suspension.roads")
    settings = once(lambda: _settings(options, duration, dt), _settings)
    faults = options.get("faults")
    if faults is not None:
        instance(faults, "faults", SettingsError, MarkovFaults, "a MarkovFaults")
    gamma = options.get("actuator_nonlinearity")
    force_limit = options.get("force_limit")
    return {
        "model": plant_spec,
        "limits": limits,
        "controller": once(lambda: law._spec(plant), controller, plant),  # None: one Passive
        "road": once(road._spec, Road, given_road),
        "delay": once(
            lambda: as_delay(delay)._spec(settings["duration"], settings["dt"]), as_delay, delay
        ),
        "faults": None if faults is None else once(faults._spec, MarkovFaults, faults),
        "actuator_nonlinearity": None
        if gamma is None
        else once(
            lambda: real_array(gamma, "actuator_nonlinearity", ControllerError, ndim=2), gamma
        ),
        "force_limit": None
        if force_limit is None
        else once(lambda: _force_limit(force_limit, plant), force_limit, plant),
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
    if progress is None or progress is False:
        return None, lambda: None
    if callable(progress):
        return progress, lambda: None
    if progress is not True:
        raise SettingsError(
            f"progress: expected True, False or a callable(done, total), got {progress!r}"
        )
    from tqdm.auto import tqdm

    bar = tqdm(desc=label, unit=unit, total=total)

    def update(done, total):
        bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


_SHARED_PARAMETERS = """
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant: a built-in car (its masses may follow schedules) or any linear plant.
    controller : law of :mod:`suspension.controllers`, optional
        Passive when None. Laws whose premises are masses (FuzzyStateFeedback, SlidingMode)
        need a car.
    road : road of :mod:`suspension.roads`, optional
        Flat when None.
    duration : float
        Simulated time, s: a whole number of output steps.
    dt : float
        Output step, s: traces and statistics are taken on this grid.
    delay : float or delay profile, optional
        The actuator delay: None, a constant delay in s (``0.02`` is 20 ms) or a profile of
        :mod:`suspension.delays`.
    substeps : int
        Integration steps per output step (internal step dt / substeps).
    x0 : array_like, optional
        Initial state (zero by default).
    stroke_limit : float or (float, float), optional
        A car's stroke limit z_max (m) that normalises z2, as in ``QuarterCar.state_space``
        (:data:`suspension.models.STROKE_LIMIT` when omitted); not for a StateSpace.
    tyre_rows : {'physical', 'printed'}, optional
        A car's tyre-load rows of C2 (default 'physical'); not for a StateSpace.
    divergence_limit : float
        A state whose magnitude exceeds this ends the run with a SimulationError.
    faults : MarkovFaults, optional
        Actuator faults: the applied force is scaled by m_a(t).
    actuator_nonlinearity : array_like, optional
        Gamma (inputs x states) of g(x) = Gamma x added to the applied force (Chapter 6's
        g(x) = [0.5 x1, 0.5 x2]).
    force_limit : float or array_like, optional
        The actuator's force limit, N (one for every input, or one per input): the force
        that acts on the plant, m_a(t) u(t - d(t)) + g(x) (after the fault scaling and the
        actuator nonlinearity), saturates at +-force_limit, as Theorem 4.2 certifies
        ``|m_a u| <= u_max``; the law's own ``u_max`` clips the command before the delay and
        the fault. No saturation when None (the results are then those of a run without it,
        bit for bit). Under ``method='exact'`` a step shorter than the delay is needed (the
        end force of a shorter step depends on the end state, which a saturation is not
        linear in).
    method : {'rk4', 'exact'}
        'rk4' integrates the continuous closed loop with classical Runge-Kutta; 'exact'
        advances a time-invariant plant under a linear law (passive, state or mode feedback;
        constant masses, no actuator nonlinearity) by its exact discretisation (matrix
        exponential computed once), with the applied force and the road held linearly over
        each step: exact for a piecewise-constant white-noise road, second order in the step
        for the force of a continuous law.
    memory_budget : int, optional
        The bytes the call may allocate (:data:`MEMORY_BUDGET` when None); a run or batch that
        would need more is refused before any work, naming the setting that needs the most.
    wk_output : int, optional
        The z1 output (an index; 0 is a car's body or heave acceleration) whose ISO 2631-1 W_k
        weighted RMS the run streams: the filter of :func:`suspension.comfort.weighted_rms`
        (W_k discretised at dt) applied to every output sample, without storing a trace. The
        result's group 'wk' holds it (``result.rms('wk')``); none when None."""


@interrupts.watched
def simulate(
    plant,
    controller=None,
    road=None,
    duration: float = DURATION,
    dt: float = DT,
    delay=None,
    *,
    substeps: int = 1,
    record_every: int = 1,
    x0=None,
    stroke_limit=None,
    tyre_rows: str | None = None,
    divergence_limit: float = DIVERGENCE_LIMIT,
    faults=None,
    actuator_nonlinearity=None,
    force_limit=None,
    progress: bool | Callable[[int, int], None] = False,
    method: str = "rk4",
    memory_budget: int | None = None,
    wk_output: int | None = None,
) -> SimulationResult:
    # the docstring, with the parameters shared with simulate_batch, is set below
    options = dict(
        wk_output=wk_output,
        method=method,
        substeps=substeps,
        record_every=record_every,
        x0=x0,
        stroke_limit=stroke_limit,
        tyre_rows=tyre_rows,
        divergence_limit=divergence_limit,
        faults=faults,
        actuator_nonlinearity=actuator_nonlinearity,
        force_limit=force_limit,
        memory_budget=memory_budget,
    )
    spec = _run_spec(plant, controller, road, duration, dt, delay, options)
    callback, close = _progress_callback(
        progress, "simulate", "step", _expected_steps(spec["settings"])
    )
    try:
        out = _native.simulate(spec, callback)
    finally:
        close()
    return SimulationResult.from_native(out, plant, controller, wk_output)


simulate.__doc__ = (
    """Simulates one closed loop: ``plant`` under ``controller`` on ``road``.

    Parameters
    ----------"""
    + _SHARED_PARAMETERS
    + """
    record_every : int
        Store every k-th output sample in the traces; 0 stores none (statistics only, in
        constant memory). The statistics cover every output step either way.
    progress : bool or callable
        True shows a tqdm bar; a callable is called as ``progress(done, total)`` in steps.

    Returns
    -------
    SimulationResult
        Traces and statistics, labelled by the plant's channel names.

    Raises
    ------
    SettingsError, ModelError, RoadError, DelayError, ControllerError
        A bad input, named, before any step is taken.
    SimulationError
        The closed loop diverged (the time and the state are named).

    Examples
    --------
    >>> import suspension as s
    >>> bump = s.roads.Bump(0.06, 5, 30)
    >>> res = s.simulate(s.QuarterCar(), s.Passive(), bump, duration=3.0, delay=0.02)
    >>> sorted(res.peak())
    ['applied_force', 'body_acceleration', 'commanded_force', 'stroke_ratio', 'tyre_load_ratio']
    """
)


def _check_batch_memory(plant, n_runs, duration, dt, record_every, memory_budget) -> None:
    """Refuses a batch whose results would take more than the memory budget."""
    first = plant[0] if isinstance(plant, list | tuple) and plant else plant
    names = ("state_names", "performance_names", "constraint_names", "disturbance_names")
    width = sum(len(getattr(first, n, ())) for n in names) + 2 * len(
        getattr(first, "input_names", ())
    )
    every = integer(record_every, "record_every", SettingsError)
    duration = number(duration, "duration", SettingsError, positive=True)
    steps = duration / number(dt, "dt", SettingsError, positive=True)
    rows = 0.0 if every == 0 else steps / every + 1
    need = n_runs * (RESULT_OVERHEAD + 8.0 * rows * (width + 2))
    budget = _memory_budget(memory_budget)
    if need > budget:
        raise SettingsError(
            f"n_runs: {n_runs} results would need about {need / 1e9:.1f} GB, more than the "
            f"memory budget of {budget / 1e9:.1f} GB (memory_budget); split the batch, keep "
            "statistics only (record_every=0) or raise the budget"
        )


def batch_seed(seed: int, index: int) -> int:
    """The seed of run ``index`` of a batch whose road (or fault path) has seed ``seed``.

    Parameters
    ----------
    seed : int
        The road's (or fault process's) own seed.
    index : int
        The run's index in the batch.

    Returns
    -------
    int
        The run's seed, in [0, 2**64).
    """
    return _native.derive_seed(
        checked_seed(seed, "seed", SettingsError), checked_seed(index, "index", SettingsError)
    )


def _per_run(value, n: int, name: str):
    if isinstance(value, list | tuple):
        if len(value) != n:
            raise SettingsError(f"{name}: expected {n} entries (one per run), got {len(value)}")
        return list(value)
    return [value] * n


@interrupts.watched
def simulate_batch(
    plant,
    controller=None,
    road=None,
    duration: float = DURATION,
    dt: float = DT,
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
    stroke_limit=None,
    tyre_rows: str | None = None,
    divergence_limit: float = DIVERGENCE_LIMIT,
    faults=None,
    actuator_nonlinearity=None,
    force_limit=None,
    method: str = "rk4",
    lanes: bool = True,
    memory_budget: int | None = None,
    first_run: int = 0,
    wk_output: int | None = None,
) -> BatchResult:
    # the docstring, with the parameters shared with simulate, is set below
    per_run = dict(plant=plant, controller=controller, road=road, delay=delay, faults=faults)
    n_runs = run_count(per_run, n_runs)
    threads = 0 if threads is None else integer(threads, "threads", SettingsError, high=MAX_THREADS)
    lanes = boolean(lanes, "lanes", SettingsError)
    seed_runs = boolean(seed_runs, "seed_runs", SettingsError)
    first_run = integer(first_run, "first_run", SettingsError, high=U64_MAX)
    choice(errors, "errors", SettingsError, ("raise", "return"))
    _check_batch_memory(plant, n_runs, duration, dt, record_every, memory_budget)
    runs = {name: _per_run(value, n_runs, name) for name, value in per_run.items()}
    options = dict(
        wk_output=wk_output,
        method=method,
        substeps=substeps,
        record_every=record_every,
        x0=x0,
        stroke_limit=stroke_limit,
        tyre_rows=tyre_rows,
        divergence_limit=divergence_limit,
        actuator_nonlinearity=actuator_nonlinearity,
        force_limit=force_limit,
        memory_budget=memory_budget,
    )
    batch = _batch_specs(runs, first_run, seed_runs, duration, dt, options)
    return _run_batch(batch, runs, threads, lanes, progress, errors, wk_output)


def _run_batch(batch: dict, runs: dict, threads, lanes, progress, errors, wk_output):
    """Runs the batch of :func:`_batch_specs` natively and returns its BatchResult: columns
    of statistics where the core gives them, else one SimulationResult per run."""
    n_runs = len(runs["plant"])
    if n_runs == 0:
        return BatchResult([], [], [])
    callback, close = _progress_callback(progress, "simulate_batch", "run", n_runs)
    try:
        outs = _native.simulate_batch(
            batch["shared"],
            n_runs,
            batch["varying"],
            batch["road_seeds"],
            batch["fault_seeds"],
            threads,
            callback,
            lanes,
            columns=batch["columns"],
        )
    finally:
        close()
    seeds, fault_seeds = batch["seeds"], batch["fault_seeds_of_runs"]
    if isinstance(outs, dict):
        if errors == "raise" and outs["errors"]:
            i, error = outs["errors"][0]
            raise type(error)(f"run {i}: {error}") from error
        return BatchResult.from_native(
            outs, runs["plant"][0], runs["controller"][0], seeds, fault_seeds, wk_output
        )
    results = [_batch_result(i, out, runs, errors, wk_output) for i, out in enumerate(outs)]
    return BatchResult(results, seeds, fault_seeds)


_PARTS = {
    "plant": ("model", "limits", "controller", "force_limit"),
    "controller": ("controller",),
    "road": ("road",),
    "delay": ("delay",),
    "faults": ("faults",),
}
"""The keys of a run's native spec that each per-run argument of a batch decides."""


def _batch_specs(runs: dict, first_run: int, seed_runs: bool, duration, dt, options) -> dict:
    """A batch's native specs: the spec its runs share (``shared``), the spec keys that differ
    between runs as one value per run (``varying``, None when none does: the per-run
    arguments given as lists of different objects), each run's road and fault seed for the
    core (``road_seeds``, ``fault_seeds``, None where the spec's stays), the seeds each run
    draws (``seeds``, ``fault_seeds_of_runs``) and whether the results may come back as
    columns (``columns``). Run i is seeded as run ``first_run + i`` when ``seed_runs``.
    Each distinct object is checked and converted once."""
    n_runs = len(runs["plant"])
    if n_runs and first_run + n_runs - 1 > U64_MAX:
        raise SettingsError(f"first_run: expected run indices below 2**64, got {first_run}")
    memo = {}

    def spec_of(i: int) -> dict:
        faults = runs["faults"][i]
        return _run_spec(
            runs["plant"][i],
            runs["controller"][i],
            runs["road"][i],
            duration,
            dt,
            runs["delay"][i],
            {**options, "faults": faults},
            memo,
        )

    shared = spec_of(0) if n_runs else None
    differ = [name for name, values in runs.items() if _differ(values)]
    keys = sorted({key for name in differ for key in _PARTS[name]})
    varying = None
    if keys:
        specs = [spec_of(i) for i in range(n_runs)]
        varying = {key: [spec[key] for spec in specs] for key in keys}
    seeds, road_seeds = _run_seeds(runs["road"], first_run, seed_runs)
    fault_seeds, fault_overrides = _run_seeds(runs["faults"], first_run, seed_runs)
    every = 0 if shared is None else shared["settings"]["record_every"]
    return {
        "shared": shared,
        "varying": varying,
        "road_seeds": road_seeds,
        "fault_seeds": fault_overrides,
        "seeds": seeds,
        "fault_seeds_of_runs": fault_seeds,
        "columns": every == 0 and _one_layout(runs["plant"], runs["controller"]),
    }


def _differ(values: list) -> bool:
    """Whether a per-run list holds another object than its first."""
    return len(set(map(id, values))) > 1


def _distinct(values: list) -> list:
    """The distinct objects of ``values`` (by identity), in order of appearance."""
    return list(dict(zip(map(id, values), values)).values())


def _run_seeds(objects: list, first_run: int, seed_runs: bool) -> tuple:
    """(the seed each run draws, None for an object without one; the seeds the core sets,
    None when it keeps the specs') of a batch's roads or fault processes: with ``seed_runs``,
    run i of a seeded object draws :func:`batch_seed` (its seed, ``first_run + i``)."""
    seeded = [o for o in _distinct(objects) if _has_seed(o)]
    if not seeded:
        return [None] * len(objects), None
    if not seed_runs:
        return [getattr(o, "seed", None) for o in objects], None
    if len(seeded) == 1 and not _differ(objects):
        derived = _native.derive_seeds([seeded[0].seed] * len(objects), first_run)
        return derived, derived
    derived = [
        batch_seed(o.seed, first_run + i) if _has_seed(o) else None for i, o in enumerate(objects)
    ]
    return derived, derived


def _has_seed(obj) -> bool:
    """Whether a road or fault process draws from a seed a batch derives per run."""
    return isinstance(obj, MarkovFaults) or hasattr(obj, "with_seed")


def _one_layout(plants: list, controllers: list) -> bool:
    """Whether every run of a batch labels its statistics alike: the same channel names and
    the same law family for the sliding-mode traces (so that the results can be columns)."""
    names = (
        "state_names",
        "performance_names",
        "constraint_names",
        "input_names",
        "disturbance_names",
    )
    layouts = {tuple(getattr(p, n, ()) for n in names) for p in _distinct(plants)}
    sliding = {isinstance(c, SlidingMode) for c in _distinct(controllers)}
    return len(layouts) == 1 and len(sliding) == 1


def run_count(per_run: dict, n_runs) -> int:
    """The number of runs of a batch: ``n_runs``, or the common length of the per-run
    arguments given as lists (1 when none is).

    Parameters
    ----------
    per_run : dict
        ``plant``, ``controller``, ``road``, ``delay``, ``faults``: each one object or a list.
    n_runs : int or None
        The number asked for, if any.

    Returns
    -------
    int
        The number of runs.

    Raises
    ------
    SettingsError
        Lists of different lengths, or a bad ``n_runs``.
    """
    lists = {k: v for k, v in per_run.items() if isinstance(v, list | tuple)}
    lengths = {len(v) for v in lists.values()}
    if n_runs is None:
        if len(lengths) > 1:
            raise SettingsError(
                f"per-run lists have different lengths: { {k: len(v) for k, v in lists.items()} }"
            )
        n_runs = lengths.pop() if lengths else 1
    return integer(n_runs, "n_runs", SettingsError)


def _batch_result(i: int, out, runs: dict, errors: str, wk_output=None):
    """Run ``i``'s SimulationResult, or its exception (raised when ``errors`` is 'raise')."""
    if not isinstance(out, SuspensionError):
        plant, controller = runs["plant"][i], runs["controller"][i]
        return SimulationResult.from_native(out, plant, controller, wk_output)
    if errors == "raise":
        raise type(out)(f"run {i}: {out}") from out
    return out


simulate_batch.__doc__ = (
    """Runs independent simulations in parallel (rayon, GIL released).

    ``plant``, ``controller``, ``road``, ``delay`` and ``faults`` are each one object shared
    by every run or a list with one per run. With ``seed_runs``, run i's random road (and fault
    path) uses the seed :func:`batch_seed` (seed, i), so the runs differ and the results do
    not depend on ``threads``.

    Runs on a plant of a built-in car's dimensions that differ only in their road, ``x0``
    and fault path advance eight at a time in structure of arrays (SIMD across runs): under
    the exact method with a passive, state- or mode-feedback law (with or without faults;
    no actuator nonlinearity), or under RK4 with any law but a reduced-order output feedback
    (a full-order one without faults), on constant masses or masses that follow schedules.
    Each result is bitwise what the run gives alone, so ``lanes=False`` changes the speed
    only (docs/performance.md). Other runs (a plant of other dimensions among them) run one
    by one on the threads.

    Parameters
    ----------"""
    + _SHARED_PARAMETERS
    + """
    n_runs : int, optional
        The number of runs: the common length of the per-run lists, or 1.
    threads : int, optional
        Worker threads (all cores when None).
    seed_runs : bool
        Seed run i's random road and fault path with ``batch_seed(seed, first_run + i)``.
    errors : {'raise', 'return'}
        'raise' raises the first failed run's error; 'return' puts each failed run's
        exception in its place.
    progress : bool or callable
        True shows a tqdm bar; a callable is called as ``progress(done, total)`` in runs.
    record_every : int
        As in :func:`simulate`; 0 (statistics only) by default.
    lanes : bool
        Advance compatible runs together in SIMD lanes.
    first_run : int
        The index of the first of these runs in a larger batch split into parts (as
        :func:`suspension.distributed.simulate_batch` splits one into tasks): run i here is
        seeded as run ``first_run + i`` of the whole, so the parts give the whole's results.

    Returns
    -------
    BatchResult
        The runs in order (a failed run's exception in its place with ``errors="return"``),
        their seeds, ``to_frame()`` (one row of statistics per run) and ``summary()`` (the
        batch's mean, spread and quantiles).
    """
)


__all__ = [
    "BatchResult",
    "SimulationResult",
    "batch_seed",
    "run_count",
    "simulate",
    "simulate_batch",
]
