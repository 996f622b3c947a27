"""The report's CSV files: every table and ``gammas.csv``, with every digit of each value
(the page and numbers.md print them for reading)."""

from __future__ import annotations

import csv
from pathlib import Path

GAMMA_COLUMNS = ["case", "thesis", "ours", "rel_diff", "verified", "hinf_norm"]


def _full(v) -> str:
    """A CSV cell: a float with the digits that read it back exactly, None empty."""
    if v is None:
        return ""
    return repr(v) if isinstance(v, float) else str(v)


def write_table(table, path: Path) -> None:
    """One table as CSV, its columns in order."""
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=table.columns, extrasaction="ignore")
        w.writeheader()
        for row in table.rows:
            w.writerow({k: _full(row.get(k)) for k in table.columns})


def write_gammas(results, path: Path) -> None:
    """Every chapter's gammas as ``gammas.csv`` (:data:`GAMMA_COLUMNS`)."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(GAMMA_COLUMNS)
        for res in results:
            for g in res.gammas:
                row = [g.case, g.thesis, g.ours, g.rel_diff, g.verified, g.hinf_norm]
                w.writerow([_full(v) for v in row])
