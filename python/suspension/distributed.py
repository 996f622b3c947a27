"""Monte Carlo batches and design sweeps on a Dask cluster (the optional extra
``suspension[distributed]``).

The same code runs on a laptop's ``LocalCluster`` and on any cluster Dask reaches (SSH,
Kubernetes, a job queue through ``dask-jobqueue``): the runs of a batch are split into tasks
of ``task_size`` runs, each task runs the native batch on a worker (lanes, all its threads) and
sends back statistics only, and the client gathers the tasks as they complete. Run i is seeded
``batch_seed(seed, i)`` whichever task and worker run it, so the result is bitwise that of
:func:`suspension.simulate_batch` with the same arguments, for any task size and worker count.
A worker lost in the middle of a task (killed, out of memory) has its task run again elsewhere
by Dask's scheduler; a run that fails by itself (a diverging loop) is reported in its place
with ``errors="return"`` and does not stop the others. :func:`sweep` solves every point of a
grid of design settings on the workers, each design verified there, into a table.
"""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path

from ._validate import U64_MAX, choice, instance, integer
from .errors import SettingsError, SynthesisError
from .results import BatchResult, SimulationResult
from .sim import DT, DURATION, run_count
from .sim import simulate_batch as local_batch

TASK_SIZE = 256
"""Runs per task by default: about 2 s of a core for quarter-car runs of 100 s, where the
cluster's overhead measured within noise of nothing (``python -m suspension.bench_cluster``,
docs/performance.md; about 11 ms of a core per task). Shorter runs want larger tasks (a task
should hold some 25 x 100 s of simulated time for 5 %), and a batch wants several tasks per
worker."""


def task_bounds(n_runs: int, task_size: int) -> list[tuple[int, int]]:
    """The half-open run ranges [start, stop) of the tasks of a batch, in order.

    Parameters
    ----------
    n_runs : int
        The runs of the batch.
    task_size : int
        Runs per task (the last task takes what is left).

    Returns
    -------
    list of (int, int)
        One (start, stop) per task.
    """
    return [(start, min(start + task_size, n_runs)) for start in range(0, n_runs, task_size)]


def task_inputs(per_run: dict, start: int, stop: int) -> dict:
    """The per-run arguments of runs [start, stop): each list sliced, shared objects as they are.

    Parameters
    ----------
    per_run : dict
        ``plant``, ``controller``, ``road``, ``delay``, ``faults`` of the whole batch.
    start, stop : int
        The task's runs.

    Returns
    -------
    dict
        The task's arguments.
    """
    return {k: v[start:stop] if isinstance(v, list | tuple) else v for k, v in per_run.items()}


TRACE_DIGITS = 9
"""The zero-padded width of a trace file's run index (files sort in run order up to 10^9
runs)."""


def trace_path(traces, index: int) -> Path:
    """The file in which the worker that ran run ``index`` of a batch wrote its traces
    (:meth:`SimulationResult.load` reads it back).

    Parameters
    ----------
    traces : str or os.PathLike
        The directory given as ``traces``.
    index : int
        The run's index in the whole batch (``first_run`` included).

    Returns
    -------
    pathlib.Path
        ``traces/run_<index>.npz``, the index zero-padded to :data:`TRACE_DIGITS` digits.
    """
    return Path(traces) / f"run_{index:0{TRACE_DIGITS}d}.npz"


def run_task(start: int, stop: int, per_run: dict, options: dict, traces=None):
    """Runs ``start`` to ``stop`` of a batch, on whichever worker Dask picked.

    Parameters
    ----------
    start, stop : int
        The task's runs, [start, stop) of the whole batch.
    per_run : dict
        The task's per-run arguments (:func:`task_inputs`).
    options : dict
        The other arguments of :func:`suspension.simulate_batch`.
    traces : str or os.PathLike, optional
        A directory the worker reaches: each completed run's traces are written there
        (:func:`trace_path`) and only its statistics are returned.

    Returns
    -------
    BatchResult
        The task's runs, seeded as runs ``start`` to ``stop`` of the whole batch.
    """
    batch = local_batch(**per_run, **options, n_runs=stop - start, first_run=start)
    if traces is None:
        return batch
    Path(traces).mkdir(parents=True, exist_ok=True)
    runs = [
        r if isinstance(r, Exception) else _written(r, trace_path(traces, start + i))
        for i, r in enumerate(batch)
    ]
    return BatchResult(runs, batch.seeds, batch.fault_seeds)


def _written(run: SimulationResult, path: Path) -> SimulationResult:
    """``run`` saved to ``path``, returned without its traces."""
    run.save(path)
    return run.without_traces()


CLIENT_FORM = "a distributed.Client (Client(LocalCluster()) or Client('tcp://host:8786'))"
"""The form of the ``client`` argument, as the errors say it."""


def checked_client(client, *, optional: bool = False):
    """``client`` if it is a Dask ``distributed.Client`` (or None when ``optional``).

    Parameters
    ----------
    client : distributed.Client or None
        The cluster's client.
    optional : bool
        Whether None (no cluster: work here) is accepted.

    Returns
    -------
    distributed.Client or None

    Raises
    ------
    SettingsError
        ``client`` is not a Client (an address string, None where a cluster is needed, any
        other object), or the extra ``suspension[distributed]`` is not installed.
    """
    if client is None and optional:
        return None
    try:
        from distributed import Client
    except ImportError:
        raise SettingsError(
            f"client: expected {CLIENT_FORM}, which needs suspension[distributed] installed"
        ) from None
    if isinstance(client, str):
        raise SettingsError(
            f"client: expected {CLIENT_FORM}, got the string {client[:80]!r}; connect first: "
            "Client(address)"
        )
    if not isinstance(client, Client):
        raise SettingsError(f"client: expected {CLIENT_FORM}, got {type(client).__name__}")
    return client


def _checked_traces(traces, options: dict):
    """``traces`` as a path (or None), refused when it and ``record_every`` disagree: the
    cluster returns statistics only, so stored rows need a directory to go to."""
    every = integer(options.get("record_every", 0), "record_every", SettingsError)
    if traces is None and every:
        raise SettingsError(
            f"record_every: {every} stores traces, which the cluster does not send back; give "
            "traces=DIRECTORY (a path every worker reaches) for the workers to write them"
        )
    if traces is None:
        return None
    instance(traces, "traces", SettingsError, str | os.PathLike, "a directory path")
    if not every:
        raise SettingsError("traces: record_every is 0, so no trace is stored; give record_every")
    return os.fspath(traces)


def simulate_batch(
    client,
    plant,
    controller=None,
    road=None,
    duration: float = DURATION,
    dt: float = DT,
    delay=None,
    *,
    n_runs: int | None = None,
    task_size: int = TASK_SIZE,
    errors: str = "raise",
    progress=False,
    retries: int = 2,
    traces=None,
    first_run: int = 0,
    **options,
) -> BatchResult:
    """:func:`suspension.simulate_batch` split into tasks on a Dask cluster.

    Parameters
    ----------
    client : distributed.Client
        The cluster's client (``Client(LocalCluster(...))``, or one connected to a scheduler).
    plant, controller, road, duration, dt, delay
        As in :func:`suspension.simulate_batch`; a list gives one entry per run.
    n_runs : int, optional
        The runs: the common length of the per-run lists, or 1.
    task_size : int
        Runs per task.
    errors : {'raise', 'return'}
        As in :func:`suspension.simulate_batch`: 'raise' raises the first failed run's error
        once every task has ended, 'return' puts each failed run's exception in its place.
    progress : bool or callable
        True shows a tqdm bar over the completed tasks (and prints the dashboard's address); a
        callable is called as ``progress(done, total)`` in tasks as they complete.
    retries : int
        How often Dask runs a task again after an exception raised by the task itself; a task
        whose worker died is run again by the scheduler whatever this says.
    traces : str or os.PathLike, optional
        A directory every worker reaches (a shared file system; any local one for a
        ``LocalCluster``): with ``record_every`` >= 1, the worker that ran run i writes its
        traces to :func:`trace_path` (traces, i) (atomically: a rerun task overwrites a
        file with the same run) and the client receives statistics only.
    first_run : int
        As in :func:`suspension.simulate_batch`: these runs are runs ``first_run`` on of a
        larger study, seeded (and their trace files named) as such, so that a study too
        large for the client's memory runs as parts whose results are the whole's.
    **options
        The other keyword arguments of :func:`suspension.simulate_batch` (``seed_runs``,
        ``record_every`` (with ``traces``), ``method``, ``threads`` of each worker, ...).

    Returns
    -------
    BatchResult
        Bitwise the statistics of :func:`suspension.simulate_batch` with the same arguments,
        kept as columns: the client holds about ``32 * channels`` bytes per run (0.4 kB for
        a quarter car), and twice that while the tasks' parts are joined.

    Raises
    ------
    SettingsError
        A ``client`` that is not a ``distributed.Client``, a bad ``task_size``, ``errors``,
        ``retries`` or ``traces``, ``record_every`` without ``traces``, or per-run lists of
        different lengths, before any task is sent.
    SuspensionError
        With ``errors="raise"``, the first failed run's error.
    """
    client = checked_client(client)
    faults = options.pop("faults", None)
    per_run = dict(plant=plant, controller=controller, road=road, delay=delay, faults=faults)
    n_runs = run_count(per_run, n_runs)
    task_size = integer(task_size, "task_size", SettingsError, low=1)
    retries = integer(retries, "retries", SettingsError)
    choice(errors, "errors", SettingsError, ("raise", "return"))
    traces = _checked_traces(traces, options)
    first_run = integer(first_run, "first_run", SettingsError, high=U64_MAX)
    options = dict(options, duration=duration, dt=dt, errors="return")
    bounds = task_bounds(n_runs, task_size)
    if not bounds:
        return BatchResult([], [], [])
    submitted = client.map(
        run_task,
        *zip(*((first_run + a, first_run + b) for a, b in bounds), strict=True),
        [task_inputs(per_run, a, b) for a, b in bounds],
        options=options,
        traces=traces,
        retries=retries,
        pure=False,
    )
    report, close = _reporter(client, progress, len(submitted))
    try:
        parts = gathered_in_order(submitted, lambda done, _: report(done))
    finally:
        close()
    return _joined(parts, errors)


def gathered_in_order(futures: list, on_result=None) -> list:
    """The results of Dask ``futures``, in the futures' order, fetched as they complete
    (several at a time, with ``as_completed(..., with_results=True)``).

    Parameters
    ----------
    futures : list of distributed.Future
        The submitted tasks.
    on_result : callable, optional
        Called as ``on_result(done, result)`` as each completes, ``done`` counting them.

    Returns
    -------
    list
        One result per future, in order.
    """
    from distributed import as_completed

    index = {future: k for k, future in enumerate(futures)}
    results = [None] * len(futures)
    completed = as_completed(futures, with_results=True)
    for done, (future, result) in enumerate(completed, start=1):
        results[index[future]] = result
        if on_result is not None:
            on_result(done, result)
    return results


def _joined(parts: list, errors: str) -> BatchResult:
    """The tasks' results as one batch; with ``errors="raise"``, the first failed run's
    error, numbered as in the whole batch."""
    whole = BatchResult.concatenate(parts)
    if errors == "raise":
        for i, run in whole.failed.items():
            raise type(run)(f"run {i}: {run}") from run
    return whole


def _reporter(client, progress, total: int):
    """(report(done), close()) for ``progress``: a tqdm bar over ``total`` tasks (after
    printing the dashboard's address), the caller's callable, or nothing."""
    if callable(progress):
        return (lambda done: progress(done, total)), (lambda: None)
    if not progress:
        return (lambda done: None), (lambda: None)
    from tqdm.auto import tqdm

    print(f"dashboard: {client.dashboard_link}")
    bar = tqdm(total=total, desc="simulate_batch", unit="task")
    return (lambda done: bar.update(done - bar.n)), bar.close


def grid_points(grid: dict) -> list[dict]:
    """Every point of ``grid``, the product of its argument lists, the last varying fastest.

    Parameters
    ----------
    grid : dict
        Argument name -> list of values.

    Returns
    -------
    list of dict
        One dict of arguments per point.

    Raises
    ------
    SettingsError
        ``grid`` is not a dict of non-empty lists.
    """
    if not isinstance(grid, dict) or not grid:
        raise SettingsError(f"grid: expected a dict of argument name -> values, got {grid!r}")
    for name, values in grid.items():
        if not isinstance(values, list | tuple) or not values:
            raise SettingsError(f"grid[{name!r}]: expected a non-empty list, got {values!r}")
    names = list(grid)
    return [dict(zip(names, combo)) for combo in itertools.product(*grid.values())]


def design_point(design_function, point: dict, fixed: dict) -> dict:
    """One row of a sweep: ``design_function(**fixed, **point)`` solved and verified here.

    Parameters
    ----------
    design_function : callable
        A synthesis function of :mod:`suspension.synthesis`.
    point : dict
        The point's arguments.
    fixed : dict
        The arguments every point shares.

    Returns
    -------
    dict
        The point's arguments, gamma, verified, hinf_norm, solve_time, error (None, or the
        SynthesisError's message of an infeasible point) and the design as JSON.
    """
    try:
        d = design_function(**fixed, **point)
    except SynthesisError as e:
        failed = dict(gamma=math.nan, verified=False, hinf_norm=math.nan, solve_time=math.nan)
        return {**point, **failed, "error": str(e), "design": None}
    return {
        **point,
        "gamma": d.gamma,
        "verified": d.verified,
        "hinf_norm": d.hinf_norm,
        "solve_time": d.solve_time,
        "error": None,
        "design": d.to_json(),
    }


def sweep(client, design_function, grid: dict, *, retries: int = 0, **fixed):
    """Every point of a grid of settings designed, on a Dask cluster or in this process.

    Parameters
    ----------
    client : distributed.Client or None
        The cluster; None solves the points here, one after the other.
    design_function : callable
        A synthesis function (``synthesis.state_feedback``, ``fuzzy_state_feedback``, ...).
    grid : dict
        Argument name -> list of values: the points are their product.
    retries : int
        How often Dask runs a point again after an exception of its own (a lost worker's
        points are run again whatever this says).
    **fixed
        The arguments every point shares (the plant among them, by name: ``plant=car``).

    Returns
    -------
    pandas.DataFrame
        One row per point, in the grid's order (:func:`grid_points`), with the columns of
        :func:`design_point`. An infeasible point has gamma NaN and its error, the others go on.

    Raises
    ------
    SettingsError
        ``client`` is neither None nor a ``distributed.Client``, ``design_function`` is not
        callable, or a bad ``grid`` or ``retries``, before any point is solved.
    """
    import pandas as pd

    client = checked_client(client, optional=True)
    if not callable(design_function):
        raise SettingsError(
            "design_function: expected a synthesis function (synthesis.state_feedback, ...), "
            f"got {type(design_function).__name__}"
        )
    points = grid_points(grid)
    retries = integer(retries, "retries", SettingsError)
    if client is None:
        return pd.DataFrame([design_point(design_function, p, fixed) for p in points])
    futures = [
        client.submit(design_point, design_function, p, fixed, retries=retries, pure=False)
        for p in points
    ]
    return pd.DataFrame(gathered_in_order(futures))


__all__ = [
    "CLIENT_FORM",
    "TASK_SIZE",
    "checked_client",
    "design_point",
    "gathered_in_order",
    "grid_points",
    "run_task",
    "simulate_batch",
    "sweep",
    "task_bounds",
    "task_inputs",
    "trace_path",
    "TRACE_DIGITS",
]
