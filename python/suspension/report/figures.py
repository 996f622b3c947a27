"""The report's figures drawn as PNG files (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path


def plain(text) -> str:
    """``text`` as matplotlib draws it literally: each ``$`` escaped, so that a name never
    starts mathtext (which may fail to parse); a label starting with ``_`` (which the legend
    would hide) preceded by a space."""
    text = str(text).replace("$", "\\$")
    return f" {text}" if text.startswith("_") else text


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
                ax.step(s.x, s.y, where="post", label=plain(s.label))
            else:
                ax.plot(s.x, s.y, label=plain(s.label), linewidth=1.0)
        for limit in panel.limits or ():
            ax.axhline(limit, color="0.4", linestyle=":", linewidth=0.8)
            ax.axhline(-limit, color="0.4", linestyle=":", linewidth=0.8)
        if panel.logx:
            ax.set_xscale("log")
        if panel.logy:
            ax.set_yscale("log")
        ax.set_xlabel(plain(panel.xlabel))
        ax.set_ylabel(plain(panel.ylabel))
        ax.grid(True, linewidth=0.3)
        if len(panel.series) > 1:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    f.suptitle(plain(fig.title), fontsize=10)
    f.tight_layout()
    f.savefig(path, dpi=90)
    plt.close(f)
