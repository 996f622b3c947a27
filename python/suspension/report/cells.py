"""How the report prints a value for a reader: 5 significant digits, differences in percent
with two decimals, units in the headers, and which values lie beyond the tolerance (the CSV
files keep every digit)."""

from __future__ import annotations

import math
import re

from ..errors import FileFormatError

ID = re.compile(r"[a-z0-9_]{1,64}")
"""The form of a table's or a figure's id ('table_4_1', 'fig_4_mc'): it names the report's
files (``tables/<id>.csv``, ``figures/<id>.png``) and the page's anchors."""


def check_id(kind: str, ident) -> str:
    """``ident`` when it has the form :data:`ID`; raises FileFormatError naming ``kind``
    ('table.id', 'figure.id') otherwise, before any file is written."""
    if not isinstance(ident, str) or not ID.fullmatch(ident):
        raise FileFormatError(
            f"{kind}: got {ident!r}, expected 1 to 64 lowercase letters, digits or '_'",
            source=repr(ident),
        )
    return ident


def non_finite(v: float) -> str:
    """A non-finite number as the text a reader sees: 'nan', 'inf' or '-inf' (never a
    number)."""
    return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")


def value(v) -> str:
    """A cell: a float to 5 significant digits, a bool as 'yes' / 'NO', None empty, a
    non-finite float as the text 'nan' / 'inf' / '-inf'."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        return f"{v:.5g}" if math.isfinite(v) else non_finite(v)
    return str(v)


def gamma(v: float | None) -> str:
    """A gamma or a norm to 4 decimals, as the thesis prints them ('nan' / 'inf' as text)."""
    if v is None:
        return ""
    return f"{v:.4f}" if math.isfinite(v) else non_finite(v)


def percent(v: float | None) -> str:
    """A relative difference in percent with two decimals and its sign ('+2.08 %'; 'nan' /
    'inf' as text)."""
    if v is None:
        return ""
    return f"{100 * v:+.2f} %" if math.isfinite(v) else non_finite(v)


def is_difference(column: str) -> bool:
    """Whether ``column`` holds relative differences to the thesis ('rel_diff', '*_rel_diff')."""
    return column == "rel_diff" or column.endswith("_rel_diff")


def cell(column: str, v) -> str:
    """The printed cell of ``column``: a difference in percent, anything else by :func:`value`."""
    if is_difference(column) and isinstance(v, float):
        return percent(v)
    return value(v)


def header(column: str, units: dict) -> str:
    """A column's header: its name in words and its unit, 'peak_force_N' with unit N as
    'peak force (N)', a relative difference as 'rel diff (%)'."""
    unit = "%" if is_difference(column) else units.get(column, "")
    words = column
    if unit and unit != "%" and words.endswith(f"_{unit}"):
        words = words[: -len(unit) - 1]
    words = words.replace("_", " ")
    return f"{words} ({unit})" if unit and unit != "1" else words


def beyond(table, row: dict) -> list[str]:
    """The columns of ``row`` whose relative difference lies beyond the table's tolerance, or
    whose verification failed."""
    out = []
    for column in table.columns:
        v = row.get(column)
        if table.tolerance is not None and is_difference(column) and isinstance(v, float):
            if abs(v) > table.tolerance:
                out.append(column)
        elif column == "verified" and v is False:
            out.append(column)
    return out


def reason_header(table) -> str:
    """The header of the column a table gains for the reasons of its rows beyond tolerance."""
    return f"beyond {100 * (table.tolerance or 0):g} %"


def reason(table, row: dict, bad: list[str]) -> str:
    """Why ``row`` lies beyond the tolerance (its own note, else the table's), empty when its
    columns ``bad`` (from :func:`beyond`) are none."""
    return (row.get("note") or table.outside) if bad else ""


def slug(heading: str) -> str:
    """The anchor MyST (``myst_heading_anchors``) and GitHub give a Markdown heading."""
    kept = "".join(c for c in heading.strip().lower() if c.isalnum() or c in " -_")
    return kept.replace(" ", "-")
