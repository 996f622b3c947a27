"""Road inputs: the bump of (3.41), the sine sum of (5.30), random roads (3.80)-(3.82) and a
disturbance given as samples (a measured signal).

Speeds are given in km/h (``speed_kmh``, the unit road standards use) and converted to m/s once,
here. Every wheel of a model reads the same profile shifted by its distance behind the front
axle, so the rear wheels see the front profile (l1 + l2)/V later; left and right tracks are one
profile unless a random road asks for ``independent_tracks``. Each road's :meth:`~Road.signal`
gives the disturbance w it applies to a model, as the model takes it (road velocity or
displacement under each wheel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from . import _native
from ._validate import boolean, choice, integer, kept_array, number, real_array
from ._validate import seed as checked_seed
from .errors import RoadError
from .linear import StateSpace
from .models import Car

KMH = 1.0 / 3.6
"""One km/h in m/s."""

N0 = _native.N0
"""Reference spatial frequency n0 of (3.80), cycles/m."""

GRADES = "ABCDEFGH"


def iso8608(grade: str) -> float:
    """Road roughness G_q(n0) of an ISO 8608 class, m^3: 16e-6 * 4^k for 'A'..'H' (k = 0..7).

    The thesis attaches 16e-6, 64e-6, 256e-6, 1024e-6 m^3 to its grades B, C, D, E
    (Section 3.3.3.2), one class lower than this ISO numbering: see :func:`thesis_grade`.

    Parameters
    ----------
    grade : str
        The class letter, 'A' to 'H'.

    Returns
    -------
    float
        G_q(n0), m^3.
    """
    if not isinstance(grade, str) or grade.upper() not in GRADES or len(grade) != 1:
        raise RoadError(f"grade: expected one of {', '.join(GRADES)}, got {grade!r}")
    return _native.iso8608_roughness(GRADES.index(grade.upper()))


THESIS_GRADES = {"B": 16e-6, "C": 64e-6, "D": 256e-6, "E": 1024e-6}
"""G_q(n0) the thesis uses for its grades B-E (Sections 3.3.3.2 and 5.5), m^3."""


def thesis_grade(grade: str) -> float:
    """G_q(n0) the thesis attaches to its grade, m^3 (one ISO 8608 class smoother than the
    same letter of :func:`iso8608`: the thesis's C is ISO's B, 64e-6 m^3).

    Parameters
    ----------
    grade : str
        The thesis's grade letter, 'B' to 'E'.

    Returns
    -------
    float
        G_q(n0), m^3.
    """
    try:
        return THESIS_GRADES[grade.upper()]
    except (KeyError, AttributeError):
        raise RoadError(f"grade: expected one of B, C, D, E, got {grade!r}") from None


class Road:
    """What every road does: apply its disturbance to a model; checked when built."""

    def __post_init__(self):
        _native.check_road(self._spec())

    def _spec(self) -> dict:
        raise NotImplementedError

    def signal(self, t, plant) -> np.ndarray:
        """The disturbance w this road applies to ``plant`` at the times ``t``.

        Parameters
        ----------
        t : array_like
            Times, s, non-decreasing.
        plant : QuarterCar, HalfCar, FullCar or StateSpace
            The plant: its wheels (their offsets behind the front axle and tracks) and what
            its w is (road velocity or displacement) decide the signal.

        Returns
        -------
        numpy.ndarray
            Shape (len(t), disturbances): w(t) as the plant takes it, the continuous-time
            signal the simulator's steps integrate (a white-noise velocity is constant over
            each of its samples).

        Raises
        ------
        RoadError
            Times that are not finite or decrease, or a road the plant cannot take.
        """
        times = real_array(t, "t", RoadError)
        if not isinstance(plant, StateSpace | Car):
            raise RoadError(
                "plant: expected a QuarterCar, HalfCar, FullCar or StateSpace, got "
                f"{type(plant).__name__}"
            )
        return _native.road_signal(self._spec(), plant._spec(), times)


@dataclass(frozen=True)
class Flat(Road):
    """No road input."""

    def _spec(self) -> dict:
        return {"kind": "flat"}


@dataclass(frozen=True)
class Bump(Road):
    """A bump z_r(t) = height/2 (1 - cos(2 pi V t / length)) for 0 <= t <= length/V, eq. (3.41).

    Parameters
    ----------
    height, length : float
        m.
    speed_kmh : float
        The vehicle speed V, km/h.

    Examples
    --------
    Section 3.2.3: ``Bump(0.1, 2, 10)``; Section 3.3.3: ``Bump(0.06, 5, 25)``; Section 4.4:
    ``Bump(0.06, 5, 30)``; Section 5.5: ``Bump(0.05, 6, 35)``; Section 6.4:
    ``Bump(0.1, 2.5, 20)``.
    """

    height: float = 0.1
    length: float = 2.0
    speed_kmh: float = 10.0

    def _spec(self) -> dict:
        return {
            "kind": "bump",
            "height": number(self.height, "height", RoadError),
            "length": number(self.length, "length", RoadError),
            "speed": number(self.speed_kmh, "speed_kmh", RoadError, positive=True) * KMH,
        }

    @property
    def passage_time(self) -> float:
        """Time a wheel takes to cross the bump, s."""
        return self.length / (self.speed_kmh * KMH)


THESIS_SINE_SUM = ((0.0254, 2 * math.pi), (0.005, 10.5 * math.pi), (0.001, 21.5 * math.pi))
"""(amplitude m, angular frequency rad/s) of the road (5.30)."""


@dataclass(frozen=True)
class SineSum(Road):
    """A sum of sines z_r(t) = sum a_i sin(omega_i t), eq. (5.30) by default.

    Parameters
    ----------
    components : sequence of (float, float)
        (amplitude a_i in m, angular frequency omega_i in rad/s) of each sine.
    speed_kmh : float, optional
        The vehicle speed, km/h: needed only to delay the rear axle of a half or full car.
    """

    components: tuple[tuple[float, float], ...] = THESIS_SINE_SUM
    speed_kmh: float | None = None

    def _spec(self) -> dict:
        try:
            pairs = [tuple(c) for c in self.components]
        except TypeError as e:
            raise RoadError(
                f"components: expected (amplitude, omega) pairs, got {self.components!r}"
            ) from e
        if not all(len(p) == 2 for p in pairs):
            raise RoadError(f"components: expected (amplitude, omega) pairs, got {pairs!r}")
        comps = [
            (number(a, "components amplitude", RoadError), number(w, "components omega", RoadError))
            for a, w in pairs
        ]
        speed = None
        if self.speed_kmh is not None:
            speed = number(self.speed_kmh, "speed_kmh", RoadError, positive=True) * KMH
        return {"kind": "sine_sum", "components": comps, "speed": speed}


@dataclass(frozen=True)
class RandomRoad(Road):
    """White-noise ground velocity for the displacement PSD (3.80) at a constant speed.

    Parameters
    ----------
    g_q : float
        The roughness G_q(n0), m^3 (see :func:`iso8608`, :func:`thesis_grade`).
    speed_kmh : float
        The vehicle speed V, km/h.
    seed : int
        The seed of the noise (a batch derives one per run, :func:`suspension.batch_seed`).
    convention : {'psd', 'thesis'}
        'psd' scales the samples so that their one-sided PSD is G_q'(f) = 4 pi^2 G_q(n0) n0^2 V
        (eq. (3.82) with the square of 2 pi; the thesis prints 4 pi); 'thesis' uses the
        per-sample standard deviation 2 pi n0 sqrt(G_q(n0) V), which reproduces the thesis's
        RMS tables (see docs/reproduction.md).
    sample_dt : float
        One normal sample per sample_dt (s), held over it.
    independent_tracks : bool
        Left and right wheels on independent tracks (a full car); one track otherwise.
    """

    g_q: float
    speed_kmh: float
    seed: int = 0
    convention: str = "psd"
    sample_dt: float = 1e-3
    independent_tracks: bool = False

    @classmethod
    def iso(cls, grade: str, speed_kmh: float, seed: int = 0, **kw) -> RandomRoad:
        """A road of an ISO 8608 class.

        Parameters
        ----------
        grade : str
            The class, 'A' to 'H' (:func:`iso8608`).
        speed_kmh, seed, **kw
            As in :class:`RandomRoad`.

        Returns
        -------
        RandomRoad
            The road.
        """
        return cls(iso8608(grade), speed_kmh, seed, **kw)

    def with_seed(self, seed: int) -> RandomRoad:
        """The same road with another seed.

        Parameters
        ----------
        seed : int
            The new seed.

        Returns
        -------
        RandomRoad
            A copy with ``seed``.
        """
        return replace(self, seed=seed)

    def _spec(self) -> dict:
        choice(self.convention, "convention", RoadError, ("psd", "thesis"))
        return {
            "kind": "white_noise",
            "g_q": number(self.g_q, "g_q", RoadError),
            "speed": number(self.speed_kmh, "speed_kmh", RoadError, positive=True) * KMH,
            "sample_dt": number(self.sample_dt, "sample_dt", RoadError),
            "scaling": self.convention,
            "seed": checked_seed(self.seed, "seed", RoadError),
            "independent_tracks": boolean(self.independent_tracks, "independent_tracks", RoadError),
        }

    def velocity_psd(self) -> float:
        """One-sided PSD of the ground velocity G_q'(f) = 4 pi^2 G_q(n0) n0^2 V, m^2/s^2/Hz.

        Returns
        -------
        float
            The PSD, m^2/s^2/Hz.
        """
        return 4 * math.pi**2 * self.g_q * N0**2 * self.speed_kmh * KMH


@dataclass(frozen=True)
class SpatialRandomRoad(Road):
    """A spatial sum of sinusoids with the displacement PSD G_q(n) = G_q(n0) (n/n0)^-waviness.

    Parameters
    ----------
    g_q : float
        The roughness G_q(n0), m^3.
    speed_kmh : float
        The vehicle speed, km/h.
    seed : int
        The seed of the random phases.
    n_min, n_max : float
        The band of spatial frequencies, cycles/m (by default ISO 8608's).
    count : int
        The number of log-spaced spatial frequencies, each with its band's variance.
    waviness : float
        The exponent of the PSD (2 in (3.80)).
    independent_tracks : bool
        Left and right wheels on independent tracks.
    """

    g_q: float
    speed_kmh: float
    seed: int = 0
    n_min: float = 0.011
    n_max: float = 2.83
    count: int = 200
    waviness: float = 2.0
    independent_tracks: bool = False

    @classmethod
    def iso(cls, grade: str, speed_kmh: float, seed: int = 0, **kw) -> SpatialRandomRoad:
        """A road of an ISO 8608 class.

        Parameters
        ----------
        grade : str
            The class, 'A' to 'H' (:func:`iso8608`).
        speed_kmh, seed, **kw
            As in :class:`SpatialRandomRoad`.

        Returns
        -------
        SpatialRandomRoad
            The road.
        """
        return cls(iso8608(grade), speed_kmh, seed, **kw)

    def with_seed(self, seed: int) -> SpatialRandomRoad:
        """The same road with another seed.

        Parameters
        ----------
        seed : int
            The new seed.

        Returns
        -------
        SpatialRandomRoad
            A copy with ``seed``.
        """
        return replace(self, seed=seed)

    def _spec(self) -> dict:
        return {
            "kind": "spatial_sines",
            "g_q": number(self.g_q, "g_q", RoadError),
            "speed": number(self.speed_kmh, "speed_kmh", RoadError, positive=True) * KMH,
            "n_min": number(self.n_min, "n_min", RoadError),
            "n_max": number(self.n_max, "n_max", RoadError),
            "count": integer(self.count, "count", RoadError, low=1),
            "waviness": number(self.waviness, "waviness", RoadError),
            "seed": checked_seed(self.seed, "seed", RoadError),
            "independent_tracks": boolean(self.independent_tracks, "independent_tracks", RoadError),
        }


@dataclass(frozen=True, eq=False)
class SampledRoad(Road):
    """The disturbance w itself, given as samples (a measured signal), read by linear
    interpolation.

    Parameters
    ----------
    t : array_like
        Times, s, strictly increasing; the samples must span the simulated run [0, duration].
    w : array_like
        w at each time, shape (len(t), disturbances) (one column per column of B1) or 1-D
        for a plant with one disturbance. It is w as the plant takes it, whatever the plant's
        ``disturbance`` says, and no wheel offset shifts it.

    Raises
    ------
    RoadError
        At simulation: times not strictly increasing, lengths that differ, samples that do
        not span the run, or a number of columns other than the plant's disturbances.
    """

    t: np.ndarray
    w: np.ndarray

    def __post_init__(self):
        budget = _native.MEMORY_BUDGET
        object.__setattr__(self, "t", kept_array(self.t, "t", RoadError, budget))
        shape = np.shape(self.w)
        w = kept_array(self.w, "w", RoadError, budget, ndim=2 if len(shape) == 2 else 1)
        if w.ndim == 1:
            w = w[:, np.newaxis]  # a view of the read-only copy, read-only too
        if w.shape[0] != len(self.t):
            raise RoadError(
                f"w: expected shape ({len(self.t)}, disturbances), one row per time, got "
                f"{np.shape(self.w)}"
            )
        object.__setattr__(self, "w", w)
        super().__post_init__()

    def _spec(self) -> dict:
        return {"kind": "samples", "t": self.t, "values": self.w}
