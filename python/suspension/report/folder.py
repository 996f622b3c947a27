"""The report's folder, written atomically: opened beside its place, moved in when complete,
with the designs an interrupted run solved kept for the next.

A folder is the library's only when it carries the marker file :data:`MARKER` (written by
:func:`begin`, kept in the published report): only such a folder is ever emptied, replaced or
removed. Any other existing, non-empty ``out`` is refused before anything is computed, and no
symbolic link is ever followed.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from pathlib import Path

from ..errors import SettingsError

INCOMPLETE = "INCOMPLETE"
"""The marker file of a report folder still being written."""

DESIGNS = "designs"
"""The report's folder of solved designs (JSON), kept when a run is interrupted."""

MARKER = ".suspension-report"
"""The marker file of a folder written by ``suspension reproduce`` (a report, or one being
written): its first line is :data:`MARKER_FORMAT`."""

MARKER_FORMAT = "suspension-report 1"
"""The first line of :data:`MARKER`: the format's name and version."""

EXPECTED = "expected a new or empty folder, or a previous report, in an existing writable folder"
"""The form of ``out`` said by every error about it."""


def check_out(out) -> Path:
    """Checks, before anything is computed or written, that ``out`` may receive the report.

    Parameters
    ----------
    out : str or os.PathLike
        The report folder: a new name, an existing empty folder, or a previous report (a folder
        carrying :data:`MARKER`), in an existing writable folder.

    Returns
    -------
    Path
        ``out`` made absolute.

    Raises
    ------
    SettingsError
        ``out`` is not a path, is empty, names the root, the current folder or one of its
        parents, is a symbolic link, a file or a folder that is not a report, or its parent
        folder does not exist or cannot be written.
    """
    text = os.fspath(out) if isinstance(out, str | os.PathLike) else None
    if not isinstance(text, str):
        raise SettingsError(f"out: got {type(out).__name__}, {EXPECTED} (a str or a Path)")
    if text == "" or "\0" in text:
        raise SettingsError(f"out: {text!r} is empty or holds a NUL character, {EXPECTED}")
    path = Path(os.path.abspath(out))
    if Path(out).name in ("", ".", "..") or path in (Path.cwd(), *Path.cwd().parents):
        raise SettingsError(f"out: {out} is the root, the current folder or a parent of it")
    _check_parent(path)
    try:
        mode = path.lstat().st_mode
    except FileNotFoundError:
        return path
    if stat.S_ISLNK(mode):
        raise SettingsError(f"out: {out} is a symbolic link, {EXPECTED}")
    if not stat.S_ISDIR(mode):
        raise SettingsError(f"out: {out} exists and is not a folder")
    try:
        replaceable = is_report(path) or _is_empty(path)
    except OSError as e:
        raise SettingsError(f"out: cannot read the folder {out}: {e.strerror}") from e
    if not replaceable:
        raise SettingsError(
            f"out: {out} is a folder that is not a report of suspension (no {MARKER} in it): "
            "it is left as it is; choose a new or empty folder"
        )
    return path


def _check_parent(path: Path) -> None:
    """Raises SettingsError if the folder that holds ``path`` is missing or not writable."""
    parent = path.parent
    if not parent.is_dir():
        raise SettingsError(f"out: cannot write beside {path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise SettingsError(f"out: cannot write beside {path}: {parent} is not writable")


def _is_empty(folder: Path) -> bool:
    """Whether the folder ``folder`` holds nothing."""
    with os.scandir(folder) as entries:
        return next(entries, None) is None


def is_report(folder: Path) -> bool:
    """Whether ``folder`` is a real folder (not a symbolic link) of this user carrying the
    library's marker :data:`MARKER` as a regular file that opens with :data:`MARKER_FORMAT`."""
    try:
        info = folder.lstat()
        marker = (folder / MARKER).lstat()
    except OSError:
        return False
    if not stat.S_ISDIR(info.st_mode) or not stat.S_ISREG(marker.st_mode):
        return False
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        return False
    try:
        with open(folder / MARKER, "rb") as fh:
            return fh.read(len(MARKER_FORMAT)) == MARKER_FORMAT.encode()
    except OSError:
        return False


def begin(out) -> Path:
    """Checks that the report ``out`` can be written, before anything is computed, and opens
    the folder beside it that the run writes into (``<out>.partial-<random>``, marked as the
    library's and incomplete): the report moves into place only when complete, so an
    interrupted run leaves the previous report as it was. The designs an interrupted run
    solved stay there, and the next run resumes from that folder (only from a real folder
    carrying the marker, never through a symbolic link).

    Parameters
    ----------
    out : str or os.PathLike
        The report folder (see :func:`check_out`).

    Returns
    -------
    Path
        The partial folder to write the report into.

    Raises
    ------
    SettingsError
        ``out`` is refused by :func:`check_out`, or the partial folder cannot be written.
    """
    out = check_out(out)
    try:
        partial = _interrupted(out) or _created(out)
        for entry in os.scandir(partial):
            if not _kept(entry):
                _remove(Path(entry.path))
        (partial / INCOMPLETE).write_text(
            "suspension reproduce has not finished this report; run it again with the same "
            "--out to finish it (the designs in designs/ are reused)\n"
        )
    except OSError as e:
        raise SettingsError(f"out: cannot write beside {out}: {e.strerror}") from e
    return partial


def _interrupted(out: Path) -> Path | None:
    """The newest partial folder of ``out`` an interrupted run left (a report folder carrying
    :data:`INCOMPLETE`), or None."""
    found = [
        p
        for p in out.parent.glob(f"{glob_escape(out.name)}.partial-*")
        if is_report(p) and (p / INCOMPLETE).is_file()
    ]
    return max(found, key=lambda p: p.lstat().st_mtime, default=None)


def _kept(entry: os.DirEntry) -> bool:
    """Whether a partial folder's entry stays for the next run: the marker (a regular file)
    and the solved designs (a real folder)."""
    if entry.name == MARKER:
        return entry.is_file(follow_symlinks=False)
    return entry.name == DESIGNS and entry.is_dir(follow_symlinks=False)


def glob_escape(name: str) -> str:
    """``name`` with the glob pattern characters ``*?[`` matching only themselves."""
    return "".join(f"[{c}]" if c in "*?[" else c for c in name)


def _created(out: Path) -> Path:
    """A new partial folder beside ``out``, made exclusively (no planted path is reused), with
    the permissions of a folder made by ``mkdir`` and the library's marker."""
    partial = Path(tempfile.mkdtemp(dir=out.parent, prefix=f"{out.name}.partial-"))
    partial.chmod(0o777 & ~_umask())
    (partial / MARKER).write_text(f"{MARKER_FORMAT}\nwritten by suspension reproduce\n")
    return partial


def _umask() -> int:
    """The process's file mode creation mask."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _remove(path: Path) -> None:
    """Removes ``path``, an entry of a folder carrying the marker: a link or a file is
    unlinked (never followed), a folder removed with its contents."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


def finish(partial: Path, out) -> Path:
    """Moves the complete report from ``partial`` into ``out``, replacing the previous one:
    the previous report is renamed aside, the new one renamed in (the previous one put back if
    that fails), and the previous one removed only if it carries the marker (or is empty).
    The user is never left without either.

    Parameters
    ----------
    partial : Path
        The folder :func:`begin` opened, written completely.
    out : str or os.PathLike
        The report folder.

    Returns
    -------
    Path
        The report folder.

    Raises
    ------
    SettingsError
        ``out`` changed during the run into something :func:`check_out` refuses (the
        complete report then stays in ``partial``).
    """
    try:
        out = check_out(out)
    except SettingsError as e:
        raise SettingsError(f"{e}; the complete report is left in {partial}") from e
    (partial / INCOMPLETE).unlink()
    if not out.exists():
        partial.rename(out)
        return out
    aside = Path(tempfile.mkdtemp(dir=out.parent, prefix=f"{out.name}.previous-"))
    out.rename(aside)  # onto the new empty folder: atomic, and no planted path is reused
    try:
        partial.rename(out)
    except OSError:
        aside.rename(out)
        raise
    if is_report(aside):
        shutil.rmtree(aside)
    elif _is_empty(aside):
        aside.rmdir()
    return out
