"""Inputs checked before any work and before the native boundary: numbers, integers, arrays,
matrices and objects, each refused with a typed error that names the argument and the expected
form. Every layer of the package uses these, so one rule holds everywhere.

A number is a real scalar: Python's int and float, numpy's integer and floating scalars (and
0-d arrays of them). Strings, booleans, complex numbers and None are refused where a number
belongs; arrays of complex, object or string dtype where an array of numbers does.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

U64_MAX = 2**64 - 1
"""The largest seed or count the native core takes (u64)."""

INDEX_MAX = 2**63 - 1
"""The largest size or index the native core takes (usize, on 64-bit machines)."""

MATRIX_ENTRIES_MAX = 2**24
"""The most entries a matrix argument (a plant's or a law's) may have: 128 MiB of float64, a
plant of 4096 states; a larger one is refused before it is copied."""


def _describe(value) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def _is_real_scalar(value) -> bool:
    if type(value) in (float, int):  # the common case, without the ABC checks below
        return True
    if isinstance(value, bool | np.bool_):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real) and not isinstance(value, str)


def number(
    value,
    name: str,
    error,
    *,
    positive: bool = False,
    non_negative: bool = False,
    finite: bool = True,
) -> float:
    """``value`` as a float, or ``error`` naming ``name``.

    Parameters
    ----------
    value : object
        The input.
    name : str
        The argument's name, for the message.
    error : type
        The exception class to raise (a SuspensionError subclass).
    positive, non_negative : bool
        Require value > 0, or value >= 0.
    finite : bool
        Require a finite value.

    Returns
    -------
    float
        The value.
    """
    kind = "a positive" if positive else "a non-negative" if non_negative else "a"
    if not _is_real_scalar(value):
        raise error(f"{name}: expected {kind} number, got {_describe(value)}")
    v = float(value)
    if finite and not math.isfinite(v):
        raise error(f"{name}: expected {kind} finite number, got {v}")
    if (positive and not v > 0) or (non_negative and not v >= 0):
        raise error(f"{name}: expected {kind} number, got {v}")
    return v


def optional_number(value, name: str, error, **checks) -> float | None:
    """None, or ``value`` checked as by :func:`number`.

    Parameters
    ----------
    value, name, error, **checks
        As in :func:`number`.

    Returns
    -------
    float or None
        The value.
    """
    return None if value is None else number(value, name, error, **checks)


def integer(value, name: str, error, *, low: int = 0, high: int = INDEX_MAX) -> int:
    """``value`` as an int in [low, high], or ``error`` naming ``name``.

    Parameters
    ----------
    value : object
        The input: an int or a numpy integer (not a bool, not a float).
    name : str
        The argument's name.
    error : type
        The exception class to raise.
    low, high : int
        The range, both ends included (by default what the native core takes as a size).

    Returns
    -------
    int
        The value.
    """
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
        raise error(f"{name}: expected an integer in [{low}, {high}], got {_describe(value)}")
    v = int(value)
    if not low <= v <= high:
        raise error(f"{name}: expected an integer in [{low}, {high}], got {v}")
    return v


def seed(value, name: str, error) -> int:
    """A seed of the native generators: an integer in [0, 2**64).

    Parameters
    ----------
    value, name, error
        As in :func:`integer`.

    Returns
    -------
    int
        The seed.
    """
    return integer(value, name, error, low=0, high=U64_MAX)


def boolean(value, name: str, error) -> bool:
    """``value`` as a bool (True, False or a numpy bool), or ``error`` naming ``name``.

    Parameters
    ----------
    value, name, error
        As in :func:`number`.

    Returns
    -------
    bool
        The value.
    """
    if not isinstance(value, bool | np.bool_):
        raise error(f"{name}: expected True or False, got {_describe(value)}")
    return bool(value)


def choice(value, name: str, error, options) -> str:
    """``value`` if it is one of ``options``, or ``error`` listing them.

    Parameters
    ----------
    value, name, error
        As in :func:`number`.
    options : sequence of str
        The accepted values.

    Returns
    -------
    str
        The value.
    """
    if not isinstance(value, str) or value not in options:
        raise error(f"{name}: expected one of {tuple(options)}, got {_describe(value)}")
    return value


def real_array(value, name: str, error, *, ndim: int = 1, finite: bool = True) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``ndim`` dimensions, or ``error``.

    Parameters
    ----------
    value : array_like
        The input: numbers only (no strings, booleans, complex numbers or None).
    name, error
        As in :func:`number`.
    ndim : int
        The number of dimensions it must have.
    finite : bool
        Require finite entries.

    Returns
    -------
    numpy.ndarray
        The array (a copy when the input was not already of this form).
    """
    if isinstance(value, str | bytes) or value is None:
        raise error(f"{name}: expected an array of numbers, got {_describe(value)}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise error(f"{name}: expected an array of numbers, got {_describe(value)}") from e
    if raw.dtype.kind not in "iuf":
        raise error(
            f"{name}: expected an array of real numbers, got an array of {raw.dtype} "
            f"({_describe(value)})"
        )
    if raw.ndim != ndim:
        raise error(f"{name}: expected a {ndim}-D array, got shape {raw.shape}")
    a = np.ascontiguousarray(raw, dtype=np.float64)
    if finite and not np.all(np.isfinite(a)):
        raise error(f"{name}: expected finite entries, got {a.size - np.isfinite(a).sum()} not")
    return a


def _ndim(value) -> int | None:
    """The number of dimensions of ``value``, None for a ragged or unreadable one (left to
    :func:`real_array` to refuse with a typed error)."""
    try:
        return np.ndim(value)
    except (TypeError, ValueError):
        return None


def kept_array(value, name: str, error, budget: int, *, ndim: int = 1) -> np.ndarray:
    """``value`` as a read-only float64 copy that an object keeps, its size checked against
    ``budget`` before anything is copied, or ``error``.

    Parameters
    ----------
    value : array_like
        The input, as :func:`real_array` takes it (finite real numbers).
    name, error
        As in :func:`number`.
    budget : int
        The bytes the copy may take (the core's memory budget).
    ndim : int
        The number of dimensions it must have.

    Returns
    -------
    numpy.ndarray
        A C-contiguous, read-only copy: changing the caller's array afterwards does not
        change the object that keeps it.
    """
    if isinstance(value, np.ndarray) and value.size * 8.0 > budget:
        raise error(
            f"{name}: {value.size} samples would need {value.size * 8} bytes, more than the "
            f"memory budget of {budget} bytes"
        )
    kept = real_array(value, name, error, ndim=ndim).copy()
    kept.setflags(write=False)
    return kept


def matrix(value, name: str, error, shape=None, *, row: bool = True) -> np.ndarray:
    """``value`` as a read-only, finite, real 2-D float64 matrix, or ``error``.

    Parameters
    ----------
    value : array_like
        The input (a 1-D array is one row when ``row``).
    name, error
        As in :func:`number`.
    shape : tuple of int, optional
        The shape it must have.
    row : bool
        Take a 1-D array as a single row.

    Returns
    -------
    numpy.ndarray
        A read-only copy.
    """
    size = getattr(value, "size", None)
    if isinstance(size, int) and size > MATRIX_ENTRIES_MAX:
        raise error(
            f"{name}: {size} entries, more than the {MATRIX_ENTRIES_MAX} a matrix argument may have"
        )
    if row and _ndim(value) == 1:
        value = np.asarray(value)[np.newaxis, :]
    m = real_array(value, name, error, ndim=2).copy()
    if shape is not None and m.shape != tuple(shape):
        raise error(f"{name}: expected shape {tuple(shape)}, got {m.shape}")
    m.setflags(write=False)
    return m


def instance(value, name: str, error, kinds, expected: str):
    """``value`` if it is an instance of ``kinds``, or ``error`` saying what was expected.

    Parameters
    ----------
    value, name, error
        As in :func:`number`.
    kinds : type or tuple of type
        The accepted classes.
    expected : str
        What the message says was expected ('a road of suspension.roads').
    """
    if not isinstance(value, kinds):
        raise error(f"{name}: expected {expected}, got {_describe(value)}")
    return value
