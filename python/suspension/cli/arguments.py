"""Reading the command line's values: negative numbers as option values, TOML values for
settings of any form, gain matrices."""

from __future__ import annotations

import re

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
