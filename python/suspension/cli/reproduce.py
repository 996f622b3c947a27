"""``suspension reproduce``: every controller designed, every experiment run, the report
written (atomically, resumable after an interrupt)."""

from __future__ import annotations

import sys
import time
from pathlib import Path


def add(sub) -> None:
    """Adds the ``reproduce`` command to the subparsers ``sub``."""
    rep = sub.add_parser(
        "reproduce", help="design every controller, run every experiment, write the report"
    )
    rep.add_argument("--chapter", default="all", help="a chapter number or 'all'")
    rep.add_argument(
        "--out",
        default="reproduction",
        help="report folder: a new or empty one, or a previous report (replaced when the new "
        "one is complete); any other folder is refused",
    )
    rep.add_argument("--quick", action="store_true", help="shorter roads, fewer Monte Carlo runs")
    rep.add_argument("--seed", type=int, default=2026, help="seed of every random road and path")
    rep.add_argument(
        "--screenshot", action="store_true", help="render the report in headless chromium"
    )
    rep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the chapters and their Monte Carlo on this Dask scheduler (tcp://host:8786; "
        "needs suspension[distributed], and an --out the workers reach)",
    )
    rep.add_argument(
        "--update-docs",
        metavar="MARKDOWN",
        help="replace the generated numbers section of this file (docs/reproduction.md)",
    )
    rep.set_defaults(func=run)


def run(args) -> int:
    """Runs ``suspension reproduce``."""
    from .. import report
    from ..experiments import base, selected, store

    base.VERBOSE = True
    if args.update_docs:
        try:
            report.generated_section(Path(args.update_docs))
        except (OSError, ValueError) as e:
            print(f"suspension: error: --update-docs: {e}", file=sys.stderr)
            return 2
    chapters = selected(args.chapter)
    report.check_out(args.out)  # before the scheduler is reached or anything written
    client = _client(args.scheduler)
    if client is False:
        return 2
    partial = report.begin(args.out)
    store.FOLDER = partial / report.DESIGNS
    start = time.perf_counter()
    try:
        results = _chapters(chapters, client, args)
    finally:
        store.FOLDER = None  # this run's folder only: a later call in this process keeps none
    wall = time.perf_counter() - start
    report.write(results, partial, wall, args.quick)
    out = report.finish(partial, args.out)
    index = out / "index.html"
    for res in results:
        for g in res.gammas:
            diff = "" if g.rel_diff is None else f"{100 * g.rel_diff:+.2f} %"
            thesis = "" if g.thesis is None else f"{g.thesis:.4f}"
            print(f"  {g.case:<52} thesis {thesis:>9}  ours {g.ours:9.4f}  {diff}")
    counts = store.COUNTS
    print(
        f"designs: {counts['solved']} solved, {counts['reused']} reused from an interrupted run"
        + (f", {counts['repeated']} posed twice and solved once" if counts["repeated"] else "")
    )
    print(f"report: {index} (wall time {wall:.1f} s)")
    if args.update_docs:
        report.update_docs(Path(args.update_docs), (out / "numbers.md").read_text())
        print(f"numbers section of {args.update_docs} regenerated")
    if args.screenshot:
        png = report.screenshot(index, out / "screenshot.png")
        print(f"screenshot: {png}")
    return 0


def _chapters(chapters: list, client, args) -> list:
    """Each chapter's result, run here or, given a Dask client, on its cluster."""
    if client is None:
        return [_chapter_here(ch, args.quick, args.seed) for ch in chapters]
    from ..experiments.cluster import run_chapters

    print(f"chapters {', '.join(chapters)}: on {args.scheduler} ...", flush=True)
    with client:
        return run_chapters(client, chapters, args.quick, args.seed)


def _chapter_here(chapter: str, quick: bool, seed: int):
    """One chapter run in this process, with a line before and after."""
    from ..experiments import run_chapter

    print(f"chapter {chapter}: designing and simulating ...", flush=True)
    res = run_chapter(chapter, quick=quick, seed=seed)
    print(
        f"chapter {chapter}: {len(res.gammas)} gammas, {len(res.tables)} tables, "
        f"{len(res.figures)} figures in {res.seconds:.1f} s",
        flush=True,
    )
    return res


def _client(address: str | None):
    """A Dask client of the scheduler at ``address``; None without one; False (after saying
    why) when it cannot be reached or the extra is missing."""
    if address is None:
        return None
    try:
        from distributed import Client
    except ImportError:
        print("suspension: error: --scheduler needs suspension[distributed]", file=sys.stderr)
        return False
    try:
        return Client(address, timeout=30)
    except (OSError, TimeoutError, ValueError) as e:
        print(f"suspension: error: --scheduler {address}: {e}", file=sys.stderr)
        return False
