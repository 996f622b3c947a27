"""The report seen in a real headless browser (Debian's chromium)."""

from __future__ import annotations

from pathlib import Path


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
