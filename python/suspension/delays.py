"""Actuator delay profiles d(t), given in milliseconds and converted to seconds once, here.

The simulator keeps a ring buffer of past commanded forces sized for the delay's bound and
reads u(t - d(t)) by linear interpolation. ``bound_ms`` (the thesis's eta_M or d-bar) defaults to
the profile's own maximum; a profile that exceeds its bound is rejected with a DelayError.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import DelayError
from .models import _float_array, _number

MS = 1e-3
"""One millisecond in s."""


def _bound(bound_ms):
    return None if bound_ms is None else _number(bound_ms, "bound_ms", DelayError) * MS


@dataclass(frozen=True)
class NoDelay:
    def _spec(self, duration: float, dt: float) -> dict:
        return {"kind": "none", "bound": None}


@dataclass(frozen=True)
class Constant:
    """d(t) = delay_ms."""

    delay_ms: float
    bound_ms: float | None = None

    def _spec(self, duration: float, dt: float) -> dict:
        return {
            "kind": "constant",
            "value": _number(self.delay_ms, "delay_ms", DelayError) * MS,
            "bound": _bound(self.bound_ms),
        }


@dataclass(frozen=True)
class Sinusoidal:
    """d(t) = offset_ms + amplitude_ms sin(omega t), or |sin(omega t)| when ``absolute``.

    omega in rad/s with t in s. Section 3.2.3's 1 + 4|sin t| ms is
    ``Sinusoidal(1, 4, 1, absolute=True)``; Section 5.5's 5 + 5 sin(t/50) (t in ms) is
    ``Sinusoidal(5, 5, 20)``.
    """

    offset_ms: float
    amplitude_ms: float
    omega: float = 1.0
    absolute: bool = False
    bound_ms: float | None = None

    def _spec(self, duration: float, dt: float) -> dict:
        return {
            "kind": "sinusoidal",
            "offset": _number(self.offset_ms, "offset_ms", DelayError) * MS,
            "amplitude": _number(self.amplitude_ms, "amplitude_ms", DelayError) * MS,
            "omega": _number(self.omega, "omega", DelayError),
            "absolute": bool(self.absolute),
            "bound": _bound(self.bound_ms),
        }


@dataclass(frozen=True)
class Samples:
    """d(t) by linear interpolation of samples spanning the whole run.

    ``t`` in s from 0 to the duration; when ``t`` is None, ``delay_ms`` holds one value per
    output step, t = 0, dt, ..., duration (so its length must be duration/dt + 1).
    """

    t: np.ndarray | None
    delay_ms: np.ndarray
    bound_ms: float | None = None

    def _spec(self, duration: float, dt: float) -> dict:
        d = _float_array(self.delay_ms, "delay_ms", DelayError) * MS
        if self.t is None:
            expected = int(round(duration / dt)) + 1
            if len(d) != expected:
                raise DelayError(
                    f"delay_ms: expected one sample per output step ({expected} for "
                    f"duration {duration} s at dt {dt} s), got {len(d)}"
                )
            t = np.arange(expected) * dt
        else:
            t = _float_array(self.t, "t", DelayError)
        return {"kind": "samples", "t": t, "values": d, "bound": _bound(self.bound_ms)}


def as_delay(delay):
    """None -> no delay; a number -> a constant delay in ms; a profile -> itself."""
    if delay is None:
        return NoDelay()
    if isinstance(delay, int | float) and not isinstance(delay, bool):
        return Constant(delay)
    if hasattr(delay, "_spec"):
        return delay
    raise DelayError(f"delay: expected None, a delay in ms or a delay profile, got {delay!r}")
