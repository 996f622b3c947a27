"""The reproduction report: figures as PNG, tables as CSV, gammas.csv, index.html and
numbers.md.

Output names (kept stable for the docs and outside checks): ``index.html``,
``figures/fig_<chapter>_<number>.png``, ``tables/table_<chapter>_<number>.csv`` (and tables
beyond the thesis, such as ``table_4_mc.csv``), ``gammas.csv`` with the columns
``case, thesis, ours, rel_diff, verified, hinf_norm``; ``numbers.md``, the same numbers as a
Markdown section that ``suspension reproduce --update-docs docs/reproduction.md`` splices into
the docs between the markers ``DOCS_BEGIN`` and ``DOCS_END``. The page and numbers.md open
with a summary (what was reproduced, what was not and why, the run) and print values for
reading; the CSV files keep every digit.
"""

from __future__ import annotations

from pathlib import Path

from .._files import write_text
from .browser import browser, screenshot
from .cells import check_id
from .csv_files import GAMMA_COLUMNS, write_gammas, write_table
from .figures import draw_figure
from .folder import DESIGNS, INCOMPLETE, MARKER, begin, check_out, finish
from .markdown import DOCS_BEGIN, DOCS_END, generated_section, numbers_markdown, update_docs
from .page import page
from .summary import summarise

__all__ = [
    "DESIGNS",
    "DOCS_BEGIN",
    "DOCS_END",
    "GAMMA_COLUMNS",
    "INCOMPLETE",
    "MARKER",
    "begin",
    "browser",
    "check_ids",
    "check_out",
    "draw_figure",
    "finish",
    "generated_section",
    "numbers_markdown",
    "screenshot",
    "update_docs",
    "write",
    "write_gammas",
    "write_table",
]


def write(results, out: Path, wall_seconds: float, quick: bool) -> Path:
    """Writes the whole report into ``out``.

    Parameters
    ----------
    results : list of ChapterResult
        The chapters, in the order the report shows them.
    out : Path
        The folder to write into.
    wall_seconds : float
        The whole reproduction's wall time, s.
    quick : bool
        Whether the run was ``--quick``.

    Returns
    -------
    Path
        The index.html written.
    """
    check_ids(results)
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    write_gammas(results, out / "gammas.csv")
    for res in results:
        for table in res.tables:
            write_table(table, out / "tables" / f"{table.id}.csv")
        for fig in res.figures:
            draw_figure(fig, out / "figures" / f"{fig.id}.png")
    summary = summarise(results, wall_seconds, quick)
    index = out / "index.html"
    write_text(page(results, summary, out), index)
    write_text(numbers_markdown(results, wall_seconds, quick, summary), out / "numbers.md")
    return index


def check_ids(results) -> None:
    """Checks, before any file is written, that every table's and figure's id has the form
    :data:`~suspension.report.cells.ID` (it names a file of the report and an anchor of its
    page); raises FileFormatError naming the first that has not."""
    for res in results:
        for table in res.tables:
            check_id("table.id", table.id)
        for fig in res.figures:
            check_id("figure.id", fig.id)
