"""Equality by value of the library's objects, arrays included (numpy's ``==`` compares
elementwise, so dataclasses and dicts holding arrays cannot use Python's own)."""

from __future__ import annotations

import numpy as np


def same(a, b) -> bool:
    """Whether ``a`` and ``b`` hold the same values: arrays by shape and every entry (NaN equal
    to NaN), lists, tuples and dicts entry by entry, anything else by ``==``.

    Parameters
    ----------
    a, b : object
        The values.

    Returns
    -------
    bool
        Whether the two hold the same values.
    """
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True  # NaN
    return bool(a == b)
