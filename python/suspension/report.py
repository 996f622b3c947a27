"""The reproduction report: figures as PNG, tables as CSV, gammas.csv and index.html.

Output names (kept stable for the docs and outside checks): ``index.html``,
``figures/fig_<chapter>_<number>.png``, ``tables/table_<chapter>_<number>.csv`` (and tables
beyond the thesis, such as ``table_4_mc.csv``), ``gammas.csv`` with the columns
``case, thesis, ours, rel_diff, verified, hinf_norm``.
"""

from __future__ import annotations

import csv
import html
import math
import platform
from pathlib import Path

GAMMA_COLUMNS = ["case", "thesis", "ours", "rel_diff", "verified", "hinf_norm"]


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.6g}"
    return str(v)


def draw_figure(fig, path: Path) -> None:
    """One PNG per figure, one axis per panel (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(fig.panels)
    cols = 1 if n == 1 else 2
    rows = math.ceil(n / cols)
    f, axes = plt.subplots(rows, cols, figsize=(6.4 * cols, 2.6 * rows + 0.6), squeeze=False)
    for ax, panel in zip(axes.flat, fig.panels):
        for s in panel.series:
            if s.style == "step":
                ax.step(s.x, s.y, where="post", label=s.label)
            else:
                ax.plot(s.x, s.y, label=s.label, linewidth=1.0)
        for limit in panel.limits or ():
            ax.axhline(limit, color="0.4", linestyle=":", linewidth=0.8)
            ax.axhline(-limit, color="0.4", linestyle=":", linewidth=0.8)
        if panel.logx:
            ax.set_xscale("log")
        if panel.logy:
            ax.set_yscale("log")
        ax.set_xlabel(panel.xlabel)
        ax.set_ylabel(panel.ylabel)
        ax.grid(True, linewidth=0.3)
        if len(panel.series) > 1:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    f.suptitle(fig.title, fontsize=10)
    f.tight_layout()
    f.savefig(path, dpi=90)
    plt.close(f)


def write_table(table, path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=table.columns, extrasaction="ignore")
        w.writeheader()
        for row in table.rows:
            w.writerow({k: _fmt(row.get(k)) for k in table.columns})


def write_gammas(results, path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(GAMMA_COLUMNS)
        for res in results:
            for g in res.gammas:
                w.writerow(
                    [
                        g.case,
                        _fmt(g.thesis),
                        _fmt(g.ours),
                        _fmt(g.rel_diff),
                        g.verified,
                        _fmt(g.hinf_norm),
                    ]
                )


def _html_table(columns, rows) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(r.get(c)))}</td>" for c in columns) + "</tr>"
        for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def write(results, out: Path, wall_seconds: float, quick: bool) -> Path:
    """Writes the whole report into ``out``; returns the index.html path."""
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        "<title>suspension: reproduction of the thesis</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}"
        "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;"
        "padding:2px 6px;font-size:13px}th{background:#eee}img{max-width:100%}"
        ".bad{color:#a00}</style></head><body>",
        "<h1>Robust control of vehicle active suspensions: the thesis reproduced</h1>",
        f"<p>Mode: {'quick (shorter random roads, fewer Monte Carlo seeds)' if quick else 'full'}."
        " Every number below is computed by the library from the thesis's inputs; the thesis's"
        " value stands beside it. Interpretations and misprints: docs/reproduction.md.</p>",
    ]
    write_gammas(results, out / "gammas.csv")
    gamma_rows = [
        {
            "case": g.case,
            "thesis": g.thesis,
            "ours": g.ours,
            "rel_diff": g.rel_diff,
            "verified": g.verified,
            "hinf_norm": g.hinf_norm,
        }
        for res in results
        for g in res.gammas
    ]
    parts.append("<h2>Gamma values</h2>")
    parts.append(_html_table(GAMMA_COLUMNS, gamma_rows))
    for res in results:
        parts.append(f"<h2>Chapter {html.escape(res.chapter)}: {html.escape(res.title)}</h2>")
        parts.append(f"<p>Computed in {res.seconds:.1f} s.</p>")
        for note in res.notes:
            parts.append(f"<p>{html.escape(note)}</p>")
        for table in res.tables:
            write_table(table, out / "tables" / f"{table.id}.csv")
            parts.append(f"<h3 id='{table.id}'>{html.escape(table.title)}</h3>")
            parts.append(_html_table(table.columns, table.rows))
            if table.note:
                parts.append(f"<p><small>{html.escape(table.note)}</small></p>")
        for fig in res.figures:
            draw_figure(fig, out / "figures" / f"{fig.id}.png")
            parts.append(f"<h3 id='{fig.id}'>{html.escape(fig.title)}</h3>")
            parts.append(f"<img src='figures/{fig.id}.png' alt='{html.escape(fig.title)}'>")
            if fig.note:
                parts.append(f"<p><small>{html.escape(fig.note)}</small></p>")
    parts.append(
        f"<h2>Run</h2><p>Wall time of the whole reproduction: <b>{wall_seconds:.1f} s</b> on "
        f"{html.escape(platform.machine())} ({html.escape(platform.python_implementation())} "
        f"{html.escape(platform.python_version())}).</p></body></html>"
    )
    index = out / "index.html"
    index.write_text("\n".join(parts))
    return index


def browser() -> str | None:
    """The headless browser used to look at the report (Debian's chromium), if installed."""
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(index: Path, png: Path, width: int = 1200, height: int = 4000) -> Path:
    """Renders ``index`` in headless chromium into ``png`` (so that a broken page is seen)."""
    import subprocess

    exe = browser()
    if exe is None:
        raise FileNotFoundError("screenshot: no chromium on PATH (apt-get install chromium)")
    subprocess.run(
        [
            exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            f"--window-size={width},{height}",
            f"--screenshot={Path(png).resolve()}",
            Path(index).resolve().as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    return Path(png)
