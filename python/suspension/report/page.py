"""The report's page, ``index.html``: the summary first, a table of contents, then each
chapter's gammas, tables (each scrolling in its own box) and captioned figures; rows beyond the
tolerance highlighted with their reason, unverified results marked."""

from __future__ import annotations

import os
from html import escape
from pathlib import Path

from .cells import beyond, cell, check_id, gamma, header, percent, reason, reason_header, slug
from .markdown import chapter_heading
from .summary import Summary, gamma_anchor

CONTROLS = {c: "\ufffd" for c in [*range(0x09), 0x0B, 0x0C, *range(0x0E, 0x20), 0x7F]}
"""The control characters a page may not hold (NUL and the C0 controls but tab and line
breaks), each shown as U+FFFD."""


def _text(v) -> str:
    """``v`` as page text or an attribute value: ``html.escape`` (quotes too), the control
    characters :data:`CONTROLS` replaced. Every name or value the page prints passes here."""
    return escape(str(v)).translate(CONTROLS)


STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em;color:#222}"
    "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;"
    "padding:2px 6px;font-size:13px;white-space:nowrap}th{background:#eee}"
    "td.note{white-space:normal;min-width:18em}img{max-width:100%}"
    ".scroll{overflow-x:auto;max-width:100%}"
    "#summary{background:#eef4fb;border:1px solid #9bb8d9;padding:0.5em 1em}"
    "tr.outside td{background:#fde8c8}tr.unverified td{background:#f6b0b0;font-weight:bold}"
    "td.beyond{font-weight:bold;color:#8a3b00}.status{font-weight:bold}"
    "figure{margin:1em 0}figcaption{font-size:14px;margin-top:0.3em}"
    "nav ol{columns:2}"
)
"""The page's CSS: a wide table scrolls inside its box (``.scroll``), a row beyond the
tolerance is orange (``tr.outside``), an unverified one red and bold (``tr.unverified``)."""


def _docs_link(out: Path, heading: str) -> str:
    """A link to ``heading`` of docs/reproduction.md when the report lies inside a checkout
    that has it (the README's command writes it there), else the heading's name."""
    text = f"docs/reproduction.md § {_text(heading)}"
    for folder in [out.resolve(), *out.resolve().parents]:
        doc = folder / "docs" / "reproduction.md"
        if doc.is_file():
            href = f"{os.path.relpath(doc, out.resolve())}#{slug(heading)}"
            return f"<a href='{_text(href)}'>{text}</a>"
    return text


def summary_html(s: Summary, out: Path) -> str:
    """The summary box: counts, one line per gamma not reproduced, the run's facts."""
    tol = f"{100 * s.tolerance:g} %"
    parts = [
        "<section id='summary'><h2>Summary</h2>",
        f"<p><b>{s.reproduced} of {s.gammas}</b> thesis gammas reproduced: within {tol} "
        f"and verified. <b>{s.count('outside')}</b> outside {tol}, "
        f"<b>{s.count('unverified')}</b> not verified"
        + (
            f", {s.count('no thesis value')} without a thesis value"
            if s.count("no thesis value")
            else ""
        )
        + f". {s.table_rows_beyond} table rows hold a value beyond {tol} of the thesis's"
        " (highlighted, the reason beside them).</p>",
    ]
    if s.misses:
        parts.append("<ul class='misses'>")
        for m in s.misses:
            status = "NOT VERIFIED" if m.status == "unverified" else percent(m.rel_diff) or m.status
            doc = f" ({_docs_link(out, m.doc)})" if m.doc else ""
            parts.append(
                f"<li class='{_text(m.status)}'><a href='#{_text(m.anchor)}'>"
                f"Chapter {_text(m.chapter)}, {_text(m.case)}</a>: "
                f"<span class='status'>{_text(status)}</span> "
                f"{_text(m.reason or 'no reason recorded')}{doc}</li>"
            )
        parts.append("</ul>")
    solvers = ", ".join(f"{_text(k)} ({n} designs)" for k, n in s.solvers.items())
    mode = "quick (shorter random roads, fewer Monte Carlo seeds)" if s.quick else "full"
    parts.append(
        f"<p>Wall time <b>{s.wall_seconds:.1f} s</b>; suspension {_text(s.version)}; "
        f"solvers {solvers or 'none'}; {_text(s.date)}; {_text(s.machine)}; mode {mode}.</p>"
        "</section>"
    )
    return "".join(parts)


def contents_html(results) -> str:
    """The table of contents: the gammas, then each chapter with its tables and figures."""
    items = ["<li><a href='#gammas'>Gamma values</a></li>"]
    for res in results:
        inner = [f"<li><a href='#{_text(t.id)}'>{_text(t.title)}</a></li>" for t in res.tables]
        inner += [f"<li><a href='#{_text(f.id)}'>{_text(f.title)}</a></li>" for f in res.figures]
        items.append(
            f"<li><a href='#chapter-{_text(res.chapter)}'>Chapter {_text(res.chapter)}: "
            f"{_text(res.title)}</a><ul>{''.join(inner)}</ul></li>"
        )
    return f"<nav id='contents'><h2>Contents</h2><ol>{''.join(items)}</ol></nav>"


def _row(cells: list[str], css: str = "", anchor: str = "", note: str | None = None) -> str:
    attrs = (f" class='{_text(css)}'" if css else "") + (f" id='{_text(anchor)}'" if anchor else "")
    tail = "" if note is None else f"<td class='note'>{_text(note)}</td>"
    return f"<tr{attrs}>{''.join(cells)}{tail}</tr>"


def _boxed(headers: list[str], rows: list[str]) -> str:
    head = "".join(f"<th>{_text(h)}</th>" for h in headers)
    return (
        f"<div class='scroll'><table><thead><tr>{head}</tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table></div>"
    )


def gammas_html(results) -> str:
    """Every chapter's gammas in one table; a row outside the tolerance or unverified is
    highlighted, with its status and reason in the last column."""
    rows, index = [], 0
    for res in results:
        for g in res.gammas:
            index += 1
            values = [g.case, gamma(g.thesis), gamma(g.ours), percent(g.rel_diff)]
            values += [cell("", g.verified), gamma(g.hinf_norm)]
            cells = [f"<td>{_text(v)}</td>" for v in values]
            status = {"outside": "outside the tolerance: ", "unverified": "NOT VERIFIED: "}
            note = status.get(g.status, "") + g.note
            css = g.status if g.status in status else ""
            rows.append(_row(cells, css, gamma_anchor(index), note))
    headers = ["case", "thesis", "ours", "difference", "verified", "delay-free norm", "note"]
    return f"<section id='gammas'><h2>Gamma values</h2>{_boxed(headers, rows)}</section>"


def table_html(table) -> str:
    """One table in its own scrolling box; a row beyond the tolerance highlighted, its values
    in bold and the reason in a last column."""
    marked = [beyond(table, r) for r in table.rows]
    extra = any(marked)
    rows = []
    for r, bad in zip(table.rows, marked):
        cells = [
            f"<td class='beyond'>{_text(cell(c, r.get(c)))}</td>"
            if c in bad
            else f"<td>{_text(cell(c, r.get(c)))}</td>"
            for c in table.columns
        ]
        css = ("unverified" if "verified" in bad else "outside") if bad else ""
        note = reason(table, r, bad) if extra else None
        rows.append(_row(cells, css, note=note))
    headers = [header(c, table.units) for c in table.columns]
    if extra:
        headers.append(reason_header(table))
    parts = [f"<h3 id='{_text(table.id)}'>{_text(table.title)}</h3>", _boxed(headers, rows)]
    if table.note:
        parts.append(f"<p><small>{_text(table.note)}</small></p>")
    return "".join(parts)


def figure_html(fig) -> str:
    """One figure with its caption (the thesis's figure number and title, and its note)."""
    note = f" {_text(fig.note)}" if fig.note else ""
    name = check_id("figure.id", fig.id)
    return (
        f"<figure id='{name}'><img src='figures/{name}.png' alt='{_text(fig.title)}'>"
        f"<figcaption><b>{_text(fig.title)}</b>{note}</figcaption></figure>"
    )


def chapter_html(res) -> str:
    """A chapter: its heading, notes, tables and figures."""
    parts = [f"<section id='chapter-{_text(res.chapter)}'><h2>{_text(chapter_heading(res))}</h2>"]
    parts += [f"<p>{_text(note)}</p>" for note in res.notes]
    parts += [table_html(t) for t in res.tables]
    parts += [figure_html(f) for f in res.figures]
    return "".join(parts) + "</section>"


def page(results, s: Summary, out: Path) -> str:
    """The whole of index.html.

    Returns
    -------
    str
        The HTML text.
    """
    return "\n".join(
        [
            "<!doctype html><html><head><meta charset='utf-8'>",
            "<meta name='viewport' content='width=device-width, initial-scale=1'>",
            "<title>suspension: reproduction of the thesis</title>",
            f"<style>{STYLE}</style></head><body>",
            "<h1>Robust control of vehicle active suspensions: the thesis reproduced</h1>",
            summary_html(s, out),
            "<p>Every number below is computed by the library from the thesis's inputs; the "
            "thesis's value stands beside it (values to 5 significant digits; the CSV files "
            "keep every digit). Interpretations and misprints: docs/reproduction.md.</p>",
            contents_html(results),
            gammas_html(results),
            *(chapter_html(res) for res in results),
            "</body></html>",
        ]
    )
