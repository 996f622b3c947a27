"""Actuator delay profiles d(t), in seconds (Sections 3.2.3, 3.3.3 and 5.5).

The simulator keeps a ring buffer of past commanded forces sized for the delay's bound and
applies u(t - d(t)), read by linear interpolation. ``delay_max`` (the thesis's eta_M or d-bar)
defaults to the profile's own maximum; a profile that exceeds it is a DelayError.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _native
from ._validate import boolean, kept_array, number, optional_number, real_array
from .errors import DelayError


def _bound(delay_max):
    return optional_number(delay_max, "delay_max", DelayError, non_negative=True)


@dataclass(frozen=True)
class NoDelay:
    """d(t) = 0: the actuator applies the command at once."""

    def _spec(self, duration: float, dt: float) -> dict:
        return {"kind": "none", "bound": None}


@dataclass(frozen=True)
class Constant:
    """d(t) = delay.

    Parameters
    ----------
    delay : float
        The delay, s: ``Constant(0.02)`` is 20 ms.
    delay_max : float, optional
        The largest delay the buffer holds, s (default: ``delay``).
    """

    delay: float
    delay_max: float | None = None

    def __post_init__(self):
        _native.check_delay(self._spec(0.0, 0.0))

    def _spec(self, duration: float, dt: float) -> dict:
        return {
            "kind": "constant",
            "value": number(self.delay, "delay", DelayError),
            "bound": _bound(self.delay_max),
        }


@dataclass(frozen=True)
class Sinusoidal:
    """d(t) = offset + amplitude sin(omega t), or offset + amplitude ``|sin(omega t)|`` when
    ``absolute``.

    Parameters
    ----------
    offset, amplitude : float
        s.
    omega : float
        Angular frequency, rad/s (t in s).
    absolute : bool
        Take ``|sin(omega t)|``.
    delay_max : float, optional
        The largest delay the buffer holds, s (default: the profile's maximum).

    Examples
    --------
    Section 3.2.3's 1 + 4|sin t| ms is ``Sinusoidal(1e-3, 4e-3, 1, absolute=True)``; Section
    5.5's 5 + 5 sin(t/50) ms with t in ms is ``Sinusoidal(5e-3, 5e-3, 20)``.
    """

    offset: float
    amplitude: float
    omega: float = 1.0
    absolute: bool = False
    delay_max: float | None = None

    def __post_init__(self):
        _native.check_delay(self._spec(0.0, 0.0))

    def _spec(self, duration: float, dt: float) -> dict:
        return {
            "kind": "sinusoidal",
            "offset": number(self.offset, "offset", DelayError),
            "amplitude": number(self.amplitude, "amplitude", DelayError),
            "omega": number(self.omega, "omega", DelayError),
            "absolute": boolean(self.absolute, "absolute", DelayError),
            "bound": _bound(self.delay_max),
        }


@dataclass(frozen=True, eq=False)
class Sampled:
    """d(t) by linear interpolation of samples spanning the whole run.

    Parameters
    ----------
    t : array_like or None
        Times, s, from 0 to the run's duration; None gives one value per output step, t = 0,
        dt, ..., duration (so ``values`` has duration/dt + 1 entries).
    values : array_like
        The delay at each time, s.
    delay_max : float, optional
        The largest delay the buffer holds, s (default: the largest sample).
    """

    t: np.ndarray | None
    values: np.ndarray
    delay_max: float | None = None

    def __post_init__(self):
        budget = _native.MEMORY_BUDGET
        values = kept_array(self.values, "values", DelayError, budget)
        object.__setattr__(self, "values", values)
        if self.t is not None:
            object.__setattr__(self, "t", kept_array(self.t, "t", DelayError, budget))
        t = np.arange(len(values), dtype=float) if self.t is None else self.t
        _native.check_delay(
            {"kind": "samples", "t": t, "values": values, "bound": _bound(self.delay_max)}
        )

    def _spec(self, duration: float, dt: float) -> dict:
        d = real_array(self.values, "values", DelayError)
        if self.t is None:
            expected = int(round(duration / dt)) + 1
            if len(d) != expected:
                raise DelayError(
                    f"values: expected one sample per output step ({expected} for "
                    f"duration {duration} s at dt {dt} s), got {len(d)}"
                )
            t = np.arange(expected) * dt
        else:
            t = real_array(self.t, "t", DelayError)
        return {"kind": "samples", "t": t, "values": d, "bound": _bound(self.delay_max)}


def as_delay(delay):
    """The delay profile ``delay`` stands for.

    Parameters
    ----------
    delay : None, float or delay profile
        None is no delay, a number a constant delay in s, a profile itself.

    Returns
    -------
    Delay
        ``delay`` itself, or a ``Constant`` of a number, or ``NoDelay`` of None.
    """
    if delay is None:
        return NoDelay()
    if isinstance(delay, NoDelay | Constant | Sinusoidal | Sampled):
        return delay
    if isinstance(delay, int | float | np.integer | np.floating) and not isinstance(delay, bool):
        return Constant(float(delay))
    raise DelayError(
        f"delay: expected None, a delay in s or a profile of suspension.delays, got {delay!r}"
    )
