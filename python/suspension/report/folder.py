"""The report's folder, written atomically: opened beside its place, moved in when complete,
with the designs an interrupted run solved kept for the next."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..errors import SettingsError

INCOMPLETE = "INCOMPLETE"
"""The marker file of a report folder still being written."""

DESIGNS = "designs"
"""The report's folder of solved designs (JSON), kept when a run is interrupted."""


def begin(out) -> Path:
    """Checks that the report ``out`` can be written, before anything is computed, and opens
    the folder beside it that the run writes into (``<out>.partial``, marked incomplete): the
    report moves into place only when complete, so an interrupted run leaves the previous
    report as it was. The designs an interrupted run solved stay there for the next run.

    Parameters
    ----------
    out : str or Path
        The report folder.

    Raises
    ------
    SettingsError
        ``out`` is a file, or its parent folder cannot be written.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SettingsError(f"out: {out} exists and is not a folder")
    partial = out.with_name(out.name + ".partial")
    try:
        partial.mkdir(parents=True, exist_ok=True)
        for entry in partial.iterdir():
            if entry.name != DESIGNS:
                shutil.rmtree(entry) if entry.is_dir() else entry.unlink()
        (partial / INCOMPLETE).write_text(
            "suspension reproduce has not finished this report; run it again with the same "
            "--out to finish it (the designs in designs/ are reused)\n"
        )
    except OSError as e:
        raise SettingsError(f"out: cannot write beside {out}: {e.strerror}") from e
    return partial


def finish(partial: Path, out) -> Path:
    """Moves the complete report from ``partial`` into ``out``, replacing the previous one.

    Parameters
    ----------
    partial : Path
        The folder :func:`begin` opened, written completely.
    out : str or Path
        The report folder.
    """
    out = Path(out)
    (partial / INCOMPLETE).unlink()
    previous = out.with_name(f"{out.name}.previous-{os.getpid()}")
    if out.exists():
        out.rename(previous)
    partial.rename(out)
    if previous.exists():
        shutil.rmtree(previous)
    return out
