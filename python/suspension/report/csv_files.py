"""The report's CSV files: every table and ``gammas.csv``, with every digit of each value
(the page and numbers.md print them for reading)."""

from __future__ import annotations

import csv
import numbers
from pathlib import Path

GAMMA_COLUMNS = ["case", "thesis", "ours", "rel_diff", "verified", "hinf_norm"]

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
"""The first characters that make a spreadsheet read a cell as a formula: a text cell (a name,
a note, a header) starting with one is written with a leading ``'`` (numbers are not text and
keep their sign)."""


def text_cell(text: str) -> str:
    """A text cell that no spreadsheet runs as a formula: a leading ``'`` when it starts with
    one of :data:`FORMULA_STARTS` (quoting, delimiters and line breaks are the csv module's)."""
    return f"'{text}" if text.startswith(FORMULA_STARTS) else text


def _full(v) -> str:
    """A CSV cell: a float with the digits that read it back exactly (non-finite as 'nan',
    'inf', '-inf'), None empty, text by :func:`text_cell`."""
    if v is None:
        return ""
    if isinstance(v, numbers.Real):
        return repr(float(v)) if isinstance(v, float) else str(v)
    return text_cell(str(v))


def write_table(table, path: Path) -> None:
    """One table as CSV, its columns in order (headers by :func:`text_cell`)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([text_cell(str(c)) for c in table.columns])
        for row in table.rows:
            w.writerow([_full(row.get(k)) for k in table.columns])


def write_gammas(results, path: Path) -> None:
    """Every chapter's gammas as ``gammas.csv`` (:data:`GAMMA_COLUMNS`)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(GAMMA_COLUMNS)
        for res in results:
            for g in res.gammas:
                row = [g.case, g.thesis, g.ours, g.rel_diff, g.verified, g.hinf_norm]
                w.writerow([_full(v) for v in row])
