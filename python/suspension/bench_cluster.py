"""Benchmark of the cluster path (:mod:`suspension.distributed`) against the local batch on the
same cores, as ratios measured in one run: throughput for several task sizes, the overhead
of one task, the scheduler's rate of empty tasks and the bytes a task moves.

    python -m suspension.bench_cluster                  # 10^4 quarter-car runs of 100 s
    python -m suspension.bench_cluster --runs 2000 --duration 20

The run: the quarter car under the thesis's state feedback (4.33) with its force limit, the
time-varying delay 1 + 4|sin t| ms, a thesis grade C random road at 25 km/h, RK4 at 1 kHz,
statistics only; run i seeded ``batch_seed(seed, i)``. The local batch runs on all the
machine's threads; the cluster is a ``LocalCluster`` of one single-threaded worker process
per core, and its client runs on the same machine. Wall times; the cluster's results are
checked bitwise against the local ones. Every figure is the best of a few rounds that alternate
the contenders (the machine's speed drifts by some 10 % over minutes).
"""

from __future__ import annotations

import argparse
import os
import pickle
import platform
import time

from . import delays, distributed, roads
from . import thesis as T
from .controllers import StateFeedback
from .models import QuarterCar
from .sim import simulate_batch

DT = 1e-3
"""The output step of the benchmark's runs, s."""


def batch_arguments(duration: float) -> dict:
    """The benchmark's batch: plant, law, road, duration, delay (keyword arguments of
    :func:`suspension.simulate_batch`).

    Parameters
    ----------
    duration : float
        Simulated time of each run, s.

    Returns
    -------
    dict
        The arguments.
    """
    return dict(
        plant=QuarterCar(),
        controller=StateFeedback(T.K_4_33, u_max=1500.0),
        road=roads.RandomRoad(64e-6, 25.0, seed=1, convention="thesis"),
        duration=duration,
        dt=DT,
        delay=delays.Sinusoidal(1e-3, 4e-3, 1, absolute=True),
    )


def local_seconds(runs: int, duration: float):
    """(wall seconds, result) of the local batch on all threads.

    Parameters
    ----------
    runs : int
        Runs of the batch.
    duration : float
        Simulated time of each run, s.

    Returns
    -------
    (float, BatchResult)
    """
    start = time.perf_counter()
    result = simulate_batch(**batch_arguments(duration), n_runs=runs)
    return time.perf_counter() - start, result


def cluster_seconds(client, runs: int, duration: float, task_size: int):
    """(wall seconds, result) of the same batch on the cluster, tasks of ``task_size`` runs
    each on one worker thread.

    Parameters
    ----------
    client : distributed.Client
        The cluster.
    runs, duration
        As in :func:`local_seconds`.
    task_size : int
        Runs per task.

    Returns
    -------
    (float, BatchResult)
    """
    start = time.perf_counter()
    result = distributed.simulate_batch(
        client, **batch_arguments(duration), n_runs=runs, task_size=task_size, threads=1
    )
    return time.perf_counter() - start, result


def _nothing(i: int) -> int:
    return i


def empty_task_rate(client, tasks: int) -> float:
    """Tasks per second the cluster completes when the tasks do nothing: the scheduler's,
    the client's and the workers' own cost per task.

    Parameters
    ----------
    client : distributed.Client
        The cluster.
    tasks : int
        Tasks submitted at once.

    Returns
    -------
    float
        Tasks per second.
    """
    start = time.perf_counter()
    client.gather(client.map(_nothing, range(tasks), pure=False))
    return tasks / (time.perf_counter() - start)


def task_bytes(runs: int, duration: float, task_size: int) -> tuple[int, float]:
    """(bytes sent to a worker per task, bytes returned per run) of tasks of ``task_size``
    runs, as pickled.

    Parameters
    ----------
    runs, duration, task_size
        As in :func:`cluster_seconds`.

    Returns
    -------
    (int, float)
    """
    args = batch_arguments(duration)
    per_run = {k: args.pop(k) for k in ("plant", "controller", "road", "delay")}
    options = dict(args, errors="return", threads=1)
    sent = len(pickle.dumps((0, task_size, per_run, options, None)))
    part = distributed.run_task(0, task_size, per_run, options)
    return sent, len(pickle.dumps(part)) / task_size


def main(argv=None) -> int:
    """The cluster benchmark's command line: every measurement, printed.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (``sys.argv[1:]`` when None).

    Returns
    -------
    int
        The exit status (1 when the cluster's results differ from the local ones).
    """
    from distributed import Client, LocalCluster

    p = argparse.ArgumentParser(prog="python -m suspension.bench_cluster", description=__doc__)
    p.add_argument("--runs", type=int, default=10_000)
    p.add_argument("--duration", type=float, default=100.0, help="simulated time, s")
    p.add_argument("--task-sizes", type=int, nargs="+", default=[8, 64, 256, 1024])
    p.add_argument("--rounds", type=int, default=3, help="alternating rounds, best kept")
    p.add_argument("--tiny-tasks", type=int, default=2000, help="one-step tasks for the overhead")
    p.add_argument("--workers", type=int, default=os.cpu_count())
    args = p.parse_args(argv)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; {args.workers} single-threaded workers\n"
        f"batch: {args.runs} quarter-car runs of {args.duration:g} s (RK4, {1 / DT:g} Hz)"
    )
    cluster = LocalCluster(
        n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with cluster, Client(cluster) as client:
        return _measure(client, args)


def _measure(client, args) -> int:
    """Every measurement of :func:`main` on ``client``'s cluster, printed: each the best of
    ``args.rounds`` rounds that alternate the local batch and every task size, so that the
    machine's drift hits all alike."""
    cluster_seconds(client, 2 * args.workers, 1.0, 1)  # warm-up: imports on the workers
    best, same, reference = {}, True, None
    for _ in range(args.rounds):
        wall, local = local_seconds(args.runs, args.duration)
        best["local"] = min(best.get("local", wall), wall)
        reference = reference or local
        for size in args.task_sizes:
            wall, result = cluster_seconds(client, args.runs, args.duration, size)
            best[size] = min(best.get(size, wall), wall)
            same &= result.to_frame().equals(reference.to_frame())
        tiny = _tiny_task_cost(client, args)
        best["tiny"] = min(best.get("tiny", tiny), tiny)
    _report(best, args)
    sent, back = task_bytes(args.runs, args.duration, 64)
    print(f"empty tasks: {empty_task_rate(client, 10_000):.0f} tasks/s")
    print(f"bytes: {sent} sent per task, {back:.0f} returned per run (pickled)")
    print(f"\ncluster results bitwise the local ones: {same}")
    return 0 if same else 1


def _tiny_task_cost(client, args) -> float:
    """Core-seconds per task beyond its run: ``args.tiny_tasks`` one-step runs, one per task,
    on the cluster against the same runs in one local batch."""
    local, _ = local_seconds(args.tiny_tasks, DT)
    wall, _ = cluster_seconds(client, args.tiny_tasks, DT, 1)
    return (wall * args.workers - local * os.cpu_count()) / args.tiny_tasks


def _report(best: dict, args) -> None:
    """The best times as throughput ratios, the overhead per task and the task size at 5 %."""
    local = best["local"]
    per_run = local * os.cpu_count() / args.runs
    print(f"\nlocal batch: {local:.2f} s, {per_run * 1e3:.3f} core-ms per run")
    print(f"\n{'task size':>10}{'tasks':>8}{'wall s':>9}{'local/cluster':>15}{'overhead':>10}")
    for size in args.task_sizes:
        wall, tasks = best[size], -(-args.runs // size)
        print(f"{size:>10}{tasks:>8}{wall:>9.2f}{local / wall:>15.3f}{wall / local - 1:>10.1%}")
    cost = best["tiny"]
    print(
        f"\none-step runs, one per task: {cost * 1e3:.2f} core-ms per task beyond its run; "
        f"5 % of a task's runs at {args.duration:g} s a run from {cost / (0.05 * per_run):.1f} "
        "runs a task"
    )


if __name__ == "__main__":
    raise SystemExit(main())
