"""Controller specifications handed to the native simulator as plain numbers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ControllerError
from .models import _number


def _u_max(u_max):
    return None if u_max is None else _number(u_max, "u_max", ControllerError)


@dataclass(frozen=True)
class Passive:
    """u = 0: the passive suspension."""

    def _spec(self) -> dict:
        return {"kind": "passive", "u_max": None}


class StateFeedback:
    """u = K x (eq. (3.3)), each force clipped to [-u_max, u_max] N when ``u_max`` is given.

    K has shape (inputs, states); a 1-D K is taken as the single row of a one-input model.
    """

    def __init__(self, K, u_max: float | None = None):
        try:
            k = np.array(K, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ControllerError(f"K: expected a matrix of numbers, got {K!r}") from e
        if k.ndim == 1:
            k = k[np.newaxis, :]
        if k.ndim != 2:
            raise ControllerError(f"K: expected a 2-D gain (inputs x states), got shape {k.shape}")
        k.setflags(write=False)
        self.K = k
        self.u_max = _u_max(u_max)

    def _spec(self) -> dict:
        return {"kind": "state_feedback", "K": np.ascontiguousarray(self.K), "u_max": self.u_max}

    def __repr__(self) -> str:
        return f"StateFeedback(K={self.K.tolist()!r}, u_max={self.u_max!r})"
