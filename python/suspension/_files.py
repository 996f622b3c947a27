"""Safe reading and writing of the library's files, shared by every file format.

Reading takes regular files only, opened without blocking (a FIFO or a device such as
``/dev/zero`` is refused, never waited on or read without end), no larger than a size limit
checked before reading, decoded as UTF-8. JSON is read strictly: no duplicate keys, no NaN or
Infinity, no number that overflows a float64 or has more digits than an int64 can hold, and a
nesting depth limit checked before parsing (so that a deeply nested document is a typed error,
not a RecursionError).

Writing goes through a uniquely named temporary file in the target's folder (created with
``O_EXCL``, never through a symlink), moved into place with :func:`os.replace`: a reader sees
the old file or the new one, never a half-written one, and concurrent writers of one path do
not collide. A missing folder, a symlink or anything but a regular file at the target is
refused before anything is written.

Every function takes ``error``: a callable building the exception to raise from a message
(for example a format's own subclass of :class:`~suspension.errors.FileFormatError`).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import stat
from pathlib import Path

import numpy as np

from .errors import FileFormatError

MAX_BYTES = 64 * 2**20
"""The largest file read by default, bytes (64 MiB)."""

MAX_DEPTH = 64
"""The deepest nesting of JSON arrays and objects read by default."""

MAX_INT_DIGITS = 18
"""The most digits of a JSON integer (any int64 of up to 18 digits; a float64 holds every
integer up to 2**53, 16 digits)."""

# a string, or an unterminated one up to the end: every match attempt succeeds at its first
# quote, so that removing the strings takes time linear in the text
_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*(?:"|\\?\Z)', re.DOTALL)
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")


def as_path(path, error=FileFormatError) -> Path:
    """``path`` as a Path, or ``error`` unless it is a str or an os.PathLike.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    error : callable
        Builds the exception from a message.
    """
    if not isinstance(path, str | os.PathLike):
        raise error(f"path: expected a str or os.PathLike, got {type(path).__name__}")
    try:
        name = os.fsdecode(os.fspath(path))
    except (TypeError, ValueError) as e:
        raise error(f"path: not a file name ({e})") from e
    if "\x00" in name:
        raise error(f"path: not a file name (a NUL character in {name!r})")
    return Path(name)


def read_bytes(path, error=FileFormatError, limit: int = MAX_BYTES) -> bytes:
    """The content of the regular file ``path``, at most ``limit`` bytes.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    error : callable
        Builds the exception from a message.
    limit : int
        The largest size read, bytes.

    Raises
    ------
    error
        It cannot be opened, is not a regular file (a folder, a FIFO, a device) or is larger
        than ``limit``.
    """
    path = as_path(path, error)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except (OSError, ValueError) as e:
        raise error(f"path: cannot read {path}: {getattr(e, 'strerror', None) or e}") from e
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error(f"path: {path} is not a regular file")
        if info.st_size > limit:
            raise error(f"path: {path} has {info.st_size} bytes, more than the limit {limit}")
        os.set_blocking(fd, True)
        data = _read_at_most(fd, limit + 1)
    except OSError as e:
        raise error(f"path: cannot read {path}: {e.strerror or e}") from e
    finally:
        os.close(fd)
    if len(data) > limit:
        raise error(f"path: {path} has more than the limit of {limit} bytes")
    return data


def _read_at_most(fd: int, size: int) -> bytes:
    """At most ``size`` bytes of the open file ``fd``, up to its end."""
    chunks, left = [], size
    while left > 0:
        chunk = os.read(fd, min(left, 2**20))
        if not chunk:
            break
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def read_text(path, error=FileFormatError, limit: int = MAX_BYTES) -> str:
    """The UTF-8 text of the regular file ``path`` (:func:`read_bytes`).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    error : callable
        Builds the exception from a message.
    limit : int
        The largest size read, bytes.

    Raises
    ------
    error
        As :func:`read_bytes`, or the content is not UTF-8.
    """
    data = read_bytes(path, error, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"path: {path} is not UTF-8 text (byte {e.start}: {e.reason})") from e


def json_depth(text: str) -> int:
    """The deepest nesting of arrays and objects in the JSON ``text``, counted without
    parsing (brackets inside strings do not count).

    Parameters
    ----------
    text : str
        The document.

    Returns
    -------
    int
        0 for a bare value, 1 for a flat array or object, and so on.
    """
    skeleton = _NOT_BRACKET.sub("", _STRING.sub("", text))
    if not skeleton:
        return 0
    codes = np.frombuffer(skeleton.encode("ascii"), dtype=np.uint8)
    steps = np.where((codes == ord("[")) | (codes == ord("{")), 1, -1)
    return int(np.max(np.cumsum(steps)))


class _Refused(ValueError):
    """A JSON value strict reading refuses."""


def _unique_keys(pairs: list) -> dict:
    keys = [k for k, _ in pairs]
    if len(set(keys)) != len(keys):
        twice = sorted({k for k in keys if keys.count(k) > 1})
        raise _Refused(f"the key {twice[0]!r} is given more than once")
    return dict(pairs)


def _constant(name: str):
    raise _Refused(f"{name} is not a JSON number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not np.isfinite(value):
        raise _Refused(f"the number {text[:40]} overflows a float64")
    return value


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise _Refused(f"the integer {text[:40]}... has more than {MAX_INT_DIGITS} digits")
    return int(text)


def loads_json(text: str, error=FileFormatError, max_depth: int = MAX_DEPTH):
    """The value of the JSON document ``text``, read strictly (see the module's notes).

    Parameters
    ----------
    text : str
        The document.
    error : callable
        Builds the exception from a message.
    max_depth : int
        The deepest nesting of arrays and objects accepted.

    Raises
    ------
    error
        Not a str, not JSON, nested deeper than ``max_depth``, a duplicate key, NaN,
        Infinity, a number overflowing a float64 or an integer of too many digits.
    """
    if not isinstance(text, str):
        raise error(f"expected the document as a str, got {type(text).__name__}")
    depth = json_depth(text)
    if depth > max_depth:
        raise error(f"not strict JSON: nested {depth} deep, more than the limit {max_depth}")
    try:
        return json.loads(
            text,
            object_pairs_hook=_unique_keys,
            parse_constant=_constant,
            parse_float=_finite_float,
            parse_int=_bounded_int,
        )
    except _Refused as e:
        raise error(f"not strict JSON: {e}") from e
    except (json.JSONDecodeError, RecursionError) as e:
        raise error(f"not JSON ({e})") from e


def write_text(text: str, path, error=FileFormatError) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` through a uniquely named temporary file in its
    folder, moved into place (:func:`write_with`).

    Parameters
    ----------
    text : str
        The content.
    path : str or os.PathLike
        The file; replaced if it is a regular file.
    error : callable
        Builds the exception from a message.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    error
        As :func:`write_with`.
    """
    data = text.encode("utf-8")
    return write_with(lambda f: f.write(data), path, error)


def write_with(dump, path, error=FileFormatError) -> Path:
    """Writes to ``path`` what ``dump`` writes to a binary file, through a uniquely named
    temporary file in its folder, moved into place.

    Parameters
    ----------
    dump : callable
        Called with the open binary file; writes the content to it.
    path : str or os.PathLike
        The file; replaced if it is a regular file.
    error : callable
        Builds the exception from a message.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    error
        The folder does not exist, the target is a symlink or not a regular file, or the
        file cannot be written (then nothing is left behind).
    """
    path = as_path(path, error)
    check_target(path, error)
    fd, partial = _create_partial(path, error)
    try:
        with open(fd, "wb") as f:
            dump(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(partial, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(partial)
        if isinstance(e, OSError):
            raise error(f"path: cannot write {path}: {e.strerror or e}") from e
        raise
    return path


def check_target(path: Path, error=FileFormatError) -> None:
    """Refuses a missing folder and anything but a regular file at ``path``, the target of a
    writer (a symbolic link is never written through).

    Parameters
    ----------
    path : Path
        The file to be written.
    error : callable
        Builds the exception from a message.
    """
    folder = path.parent
    if not folder.is_dir():
        raise error(f"path: cannot write {path}: the folder {folder} does not exist")
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as e:
        raise error(f"path: cannot write {path}: {e.strerror or e}") from e
    if stat.S_ISLNK(info.st_mode):
        raise error(f"path: {path} is a symbolic link; refusing to write through it")
    if not stat.S_ISREG(info.st_mode):
        raise error(f"path: {path} is not a regular file")


def _create_partial(path: Path, error) -> tuple[int, Path]:
    """(descriptor, name) of a new, uniquely named file beside ``path``, created with the
    process's umask (as a plain ``open`` would) and never through a symlink."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL
    flags |= getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    while True:
        partial = path.with_name(f".{path.name[:180]}.{secrets.token_hex(8)}.partial")
        try:
            return os.open(partial, flags, 0o666), partial
        except FileExistsError:
            continue
        except OSError as e:
            raise error(f"path: cannot write {path}: {e.strerror or e}") from e
