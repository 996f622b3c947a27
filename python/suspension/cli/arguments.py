"""Reading the command line's values: negative numbers as option values, numbers checked
as argparse reads them (so that a bad one is an argparse error, exit code 2, before any work),
output files, TOML values for settings of any form, gain matrices."""

from __future__ import annotations

import argparse
import math
import os
import re
from pathlib import Path

import numpy as np

from ..errors import ControllerError
from ..vehicle_file import tomllib

NEGATIVE = re.compile(r"^-[\d.]")
"""A value that starts like a negative number ('-26.1,3888.6', '-1e-3'): argparse would read
it as an option."""


def joined(argv: list[str]) -> list[str]:
    """``argv`` with every ``--option VALUE`` whose value starts like a negative number
    written ``--option=VALUE``, so that argparse takes it as the value.

    Parameters
    ----------
    argv : list of str
        The arguments after the program's name.
    """
    out, i = [], 0
    while i < len(argv):
        option = argv[i]
        following = argv[i + 1] if i + 1 < len(argv) else None
        takes_value = option.startswith("--") and "=" not in option
        if takes_value and following is not None and NEGATIVE.match(following):
            out.append(f"{option}={following}")
            i += 2
        else:
            out.append(option)
            i += 1
    return out


def value(text: str):
    """A setting's value: ``text`` read as a TOML value (``1500``, ``-1e-3``, ``[[-3, 3], [2,
    -2]]``, ``{m_s = [900, 1050]}``, ``true``, ``"clarabel"``), or the text itself when it is
    not one (``clarabel``).

    Parameters
    ----------
    text : str
        The option's value as given.
    """
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def gain(text: str) -> np.ndarray:
    """A gain matrix from ``'k11,k12,...;k21,...'`` (rows separated by ';').

    Parameters
    ----------
    text : str
        The option's value.
    """
    try:
        rows = [[float(v) for v in row.split(",")] for row in text.split(";")]
    except ValueError as e:
        raise ControllerError(
            f"gain: expected comma-separated numbers, rows split by ';', got {text!r}"
        ) from e
    if len({len(r) for r in rows}) != 1:
        raise ControllerError(f"gain: expected rows of equal length, got {text!r}")
    return np.array(rows)


def _float(text: str, kind: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {kind} number, got {text!r}") from None


def finite_number(text: str) -> float:
    """An option's value as a finite float, or an argparse error.

    Parameters
    ----------
    text : str
        The option's value.
    """
    v = _float(text, "a finite")
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return v


def positive_number(text: str) -> float:
    """An option's value as a positive finite float, or an argparse error.

    Parameters
    ----------
    text : str
        The option's value.
    """
    v = _float(text, "a positive")
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text}")
    if not v > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return v


def non_negative_number(text: str) -> float:
    """An option's value as a finite float >= 0, or an argparse error.

    Parameters
    ----------
    text : str
        The option's value.
    """
    v = _float(text, "a non-negative")
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"expected a non-negative finite number, got {text}")
    return v


def positive_integer(text: str) -> int:
    """An option's value as an integer >= 1, or an argparse error.

    Parameters
    ----------
    text : str
        The option's value.
    """
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return v


def output_file(text: str) -> Path:
    """An output file's path, checked before any work: a file name (not empty, not ending
    with a separator) in a folder that exists, with no folder, symbolic link or other
    non-regular file at its place (an existing regular file is replaced, as asked).

    Parameters
    ----------
    text : str
        The option's value.
    """
    if not text or text.endswith(("/", os.sep)):
        raise argparse.ArgumentTypeError(f"expected a file name, got {text!r}")
    path = Path(text)
    if path.is_symlink():
        raise argparse.ArgumentTypeError(f"{text!r} is a symbolic link; choose another file")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; expected a file name")
    if path.exists() and not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} is not a regular file")
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(f"the folder {str(path.parent)!r} does not exist")
    return path
