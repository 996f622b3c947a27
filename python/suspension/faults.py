"""Actuator faults (Chapters 4 and 5): the actuator delivers u_f = m_a(t) u.

The fault mode r_t is a continuous-time homogeneous Markov chain with generator Xi (eq. 4.4),
sampled exactly in the core (exponential sojourns of rate -pi_ii, jumps to j with probability
pi_ij / -pi_ii); within mode i, m_a(t) lies in that mode's bounds [lo_i, hi_i].
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import _native
from ._validate import integer, matrix, number
from ._validate import seed as checked_seed
from .errors import ControllerError, SettingsError


def _realisation(effectiveness) -> dict:
    named = {"low": 0.0, "mid": 0.5, "high": 1.0}
    if isinstance(effectiveness, str) and effectiveness in named:
        return {"realisation": "constant", "fraction": named[effectiveness]}
    if effectiveness == "uniform":
        return {"realisation": "uniform"}
    if (
        isinstance(effectiveness, tuple)
        and len(effectiveness) == 2
        and effectiveness[0] == "sinusoid"
    ):
        return {
            "realisation": "sinusoid",
            "omega": number(effectiveness[1], "omega", ControllerError),
        }
    if isinstance(effectiveness, int | float | np.integer | np.floating) and not isinstance(
        effectiveness, bool
    ):
        return {
            "realisation": "constant",
            "fraction": number(effectiveness, "effectiveness", ControllerError),
        }
    raise ControllerError(
        "effectiveness: expected 'low', 'mid', 'high', a fraction in [0, 1] of each mode's "
        f"bounds, 'uniform' or ('sinusoid', omega), got {effectiveness!r}"
    )


@dataclass(frozen=True, eq=False)
class MarkovFaults:
    """Markov-switching actuator faults, passed to ``simulate(..., faults=...)``.

    Parameters
    ----------
    generator : array_like
        The s x s rate matrix Xi of (4.4): off-diagonal rates >= 0 (1/s), rows summing to 0.
    modes : sequence of (float, float)
        One effectiveness interval (lo, hi) per mode, 0 <= lo <= hi <= 1.
    initial_mode : int
        The mode at t = 0.
    seed : int
        The seed of the mode path (and of 'uniform' effectiveness draws).
    effectiveness : str, float or ('sinusoid', float)
        How m_a moves inside the current mode's interval: 'mid' (default), 'low', 'high' or a
        fraction f (m_a = lo + f (hi - lo)), 'uniform' (a fresh uniform draw per sojourn), or
        ('sinusoid', omega) (mid + half-width sin(omega t), omega in rad/s).
    """

    generator: np.ndarray
    modes: tuple
    initial_mode: int = 0
    seed: int = 0
    effectiveness: object = "mid"

    @classmethod
    def fixed(cls, lo: float, hi: float | None = None, effectiveness="low") -> MarkovFaults:
        """One permanent fault mode m_a in [lo, hi] (Chapter 5: [0.1, 0.5]).

        Parameters
        ----------
        lo : float
            The lowest effectiveness.
        hi : float, optional
            The highest (``lo`` when omitted: m_a = lo).
        effectiveness : str, float or ('sinusoid', float)
            As in :class:`MarkovFaults`; 'low' (m_a = lo) by default.

        Returns
        -------
        MarkovFaults
            A one-mode chain that never jumps.
        """
        return cls(np.zeros((1, 1)), ((lo, lo if hi is None else hi),), 0, 0, effectiveness)

    def with_seed(self, seed: int) -> MarkovFaults:
        """The same faults with another seed.

        Parameters
        ----------
        seed : int
            The new seed.

        Returns
        -------
        MarkovFaults
            A copy with ``seed``.
        """
        return replace(self, seed=seed)

    def __eq__(self, other) -> bool:
        if not isinstance(other, MarkovFaults):
            return NotImplemented
        return np.array_equal(self.generator, other.generator) and (
            tuple(map(tuple, self.modes)),
            self.initial_mode,
            self.seed,
            self.effectiveness,
        ) == (tuple(map(tuple, other.modes)), other.initial_mode, other.seed, other.effectiveness)

    __hash__ = None

    def __post_init__(self):
        object.__setattr__(self, "generator", matrix(self.generator, "generator", ControllerError))
        _native.check_faults(self._spec())

    def _spec(self) -> dict:
        try:
            pairs = [tuple(m) for m in self.modes]
        except TypeError as e:
            raise ControllerError(f"modes: expected (lo, hi) pairs, got {self.modes!r}") from e
        if not all(len(p) == 2 for p in pairs):
            raise ControllerError(f"modes: expected (lo, hi) pairs, got {pairs!r}")
        modes = [tuple(number(v, "modes", ControllerError) for v in p) for p in pairs]
        return {
            "generator": np.ascontiguousarray(self.generator),
            "modes": modes,
            "initial_mode": integer(self.initial_mode, "initial_mode", ControllerError),
            "seed": checked_seed(self.seed, "seed", ControllerError),
            **_realisation(self.effectiveness),
        }

    def sample_path(self, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Jump times (s, starting at 0) and the mode entered at each, over [0, duration].

        Parameters
        ----------
        duration : float
            The length of the path, s: finite, and short enough that the path holds at most
            about 1e6 jumps at the fastest leaving rate.

        Returns
        -------
        times, modes : numpy.ndarray
            The jump times (s, the first 0) and the mode entered at each (0-based).
        """
        duration = number(duration, "duration", SettingsError, non_negative=True)
        return _native.sample_markov_path(self._spec(), duration)

    def stationary_distribution(self) -> np.ndarray:
        """pi with pi Xi = 0, sum pi = 1.

        Returns
        -------
        numpy.ndarray
            The long-run share of time in each mode.
        """
        gen = np.asarray(self.generator, float)
        a = np.vstack([gen.T, np.ones(len(gen))])
        b = np.zeros(len(gen) + 1)
        b[-1] = 1.0
        return np.linalg.lstsq(a, b, rcond=None)[0]
