"""The chapters run on a Dask cluster (``suspension reproduce --scheduler ADDRESS``): each
chapter a task on a worker (its designs solved and verified there, kept in the report's
design folder), each of its Monte Carlo chunks a task of its own; the results are the ones
the chapters give in this process, gathered here in chapter order.

The design folder is written by the workers: it must be a path they reach (a shared file
system, or any local path for a ``LocalCluster``).
"""

from __future__ import annotations

from pathlib import Path

from ..distributed import gathered_in_order
from . import base, run_chapter, store


def chapter_task(chapter: str, quick: bool, seed: int, designs: str | None) -> tuple:
    """One chapter run on a worker, with its designs kept in ``designs``.

    Parameters
    ----------
    chapter : str
        A key of :data:`suspension.experiments.CHAPTERS`.
    quick : bool
        As in :func:`suspension.experiments.run_chapter`.
    seed : int
        The seed of every random road and path.
    designs : str or None
        The design folder (:data:`suspension.experiments.store.FOLDER`), or None.

    Returns
    -------
    (ChapterResult, dict)
        The chapter's results and the worker's design counts for it.
    """
    before = dict(store.COUNTS)
    # the process's design folder: a worker running two chapters at once (two threads) keeps
    # the one folder both were given
    store.FOLDER = None if designs is None else Path(designs)
    base.ON_CLUSTER.value = True
    try:
        result = run_chapter(chapter, quick=quick, seed=seed)
    finally:
        base.ON_CLUSTER.value = False
    return result, {k: store.COUNTS[k] - before[k] for k in store.COUNTS}


def run_chapters(client, chapters: list, quick: bool, seed: int, report=print) -> list:
    """Every chapter of ``chapters`` as a task on ``client``'s cluster, at once.

    Parameters
    ----------
    client : distributed.Client
        The cluster.
    chapters : list of str
        The chapters, in report order.
    quick, seed
        As in :func:`suspension.experiments.run_chapter`.
    report : callable
        Called with a line of text as each chapter completes.

    Returns
    -------
    list of ChapterResult
        In the order of ``chapters``; the design counts are added to ``store.COUNTS``.
    """
    designs = None if store.FOLDER is None else str(store.FOLDER.resolve())
    futures = [client.submit(chapter_task, ch, quick, seed, designs, pure=False) for ch in chapters]

    def done(_, outcome):
        result, counts = outcome
        for k, v in counts.items():
            store.COUNTS[k] += v
        report(f"chapter {result.chapter}: done on the cluster in {result.seconds:.1f} s")

    return [result for result, _ in gathered_in_order(futures, done)]
