"""Road inputs: the bump of (3.41), the sine sum of (5.30) and random roads (3.80)-(3.82).

Speeds are given in km/h (``speed_kmh``) and converted to m/s once, here. Every wheel of a model
reads the same profile shifted by its distance behind the front axle, so the rear wheels see
the front profile (l1 + l2)/V later; left and right tracks are one profile unless a random road
asks for ``independent_tracks``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from . import _native
from .errors import RoadError
from .models import _number

KMH = 1.0 / 3.6
"""One km/h in m/s."""

N0 = _native.N0
"""Reference spatial frequency n0 of (3.80), cycles/m."""

GRADES = "ABCDEFGH"


def iso8608(grade: str) -> float:
    """Road roughness G_q(n0) of ISO 8608 class 'A'..'H' in m^3: 16e-6 * 4^k (k = 0..7).

    The thesis attaches 16e-6, 64e-6, 256e-6, 1024e-6 m^3 to its grades B, C, D, E
    (Section 3.3.3.2), one class lower than this ISO numbering: see :func:`thesis_grade`.
    """
    if not isinstance(grade, str) or grade.upper() not in GRADES or len(grade) != 1:
        raise RoadError(f"grade: expected one of {', '.join(GRADES)}, got {grade!r}")
    return _native.iso8608_roughness(GRADES.index(grade.upper()))


THESIS_GRADES = {"B": 16e-6, "C": 64e-6, "D": 256e-6, "E": 1024e-6}
"""G_q(n0) the thesis uses for its grades B-E (Sections 3.3.3.2 and 5.5), m^3."""


def thesis_grade(grade: str) -> float:
    """G_q(n0) the thesis attaches to grade 'B'..'E', m^3."""
    try:
        return THESIS_GRADES[grade.upper()]
    except (KeyError, AttributeError):
        raise RoadError(f"grade: expected one of B, C, D, E, got {grade!r}") from None


@dataclass(frozen=True)
class Flat:
    """No road input."""

    def _spec(self) -> dict:
        return {"kind": "flat"}


@dataclass(frozen=True)
class Bump:
    """z_r(t) = height/2 (1 - cos(2 pi V t / length)) for 0 <= t <= length/V, eq. (3.41).

    height and length in m, speed in km/h. Section 3.2.3: ``Bump(0.1, 2, 10)``; Section 3.3.3:
    ``Bump(0.06, 5, 25)``; Section 4.4: ``Bump(0.06, 5, 30)``; Section 5.5: ``Bump(0.05, 6, 35)``;
    Section 6.4: ``Bump(0.1, 2.5, 20)``.
    """

    height: float = 0.1
    length: float = 2.0
    speed_kmh: float = 10.0

    def _spec(self) -> dict:
        return {
            "kind": "bump",
            "height": _number(self.height, "height", RoadError),
            "length": _number(self.length, "length", RoadError),
            "speed": _number(self.speed_kmh, "speed_kmh", RoadError) * KMH,
        }

    @property
    def passage_time(self) -> float:
        """Time a wheel takes to cross the bump, s."""
        return self.length / (self.speed_kmh * KMH)


THESIS_SINE_SUM = ((0.0254, 2 * math.pi), (0.005, 10.5 * math.pi), (0.001, 21.5 * math.pi))
"""(amplitude m, angular frequency rad/s) of the road (5.30)."""


@dataclass(frozen=True)
class SineSum:
    """z_r(t) = sum a_i sin(omega_i t), eq. (5.30) by default.

    ``components`` are (amplitude in m, angular frequency in rad/s); ``speed_kmh`` is needed only
    to delay the rear axle of a half or full car.
    """

    components: tuple[tuple[float, float], ...] = THESIS_SINE_SUM
    speed_kmh: float | None = None

    def _spec(self) -> dict:
        try:
            comps = [(float(a), float(w)) for a, w in self.components]
        except (TypeError, ValueError) as e:
            raise RoadError(
                f"components: expected (amplitude, omega) pairs, got {self.components!r}"
            ) from e
        speed = None
        if self.speed_kmh is not None:
            speed = _number(self.speed_kmh, "speed_kmh", RoadError) * KMH
        return {"kind": "sine_sum", "components": comps, "speed": speed}


def _seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise RoadError(f"seed: expected an integer in [0, 2**64), got {seed!r}")
    return seed


@dataclass(frozen=True)
class RandomRoad:
    """White-noise ground velocity for the displacement PSD (3.80) at a constant speed.

    One normal sample per ``sample_dt`` (s), held over it. ``convention="psd"`` scales the
    samples so that their one-sided PSD is G_q'(f) = 4 pi^2 G_q(n0) n0^2 V (eq. (3.82) with the
    square of 2 pi; the thesis prints 4 pi); ``convention="thesis"`` uses the per-sample standard
    deviation 2 pi n0 sqrt(G_q(n0) V), which reproduces the thesis's RMS tables (see
    docs/reproduction.md). ``g_q`` in m^3 (see :func:`iso8608`, :func:`thesis_grade`).
    """

    g_q: float
    speed_kmh: float
    seed: int = 0
    convention: str = "psd"
    sample_dt: float = 1e-3
    independent_tracks: bool = False

    @classmethod
    def iso(cls, grade: str, speed_kmh: float, seed: int = 0, **kw) -> RandomRoad:
        """A road of ISO 8608 class ``grade``."""
        return cls(iso8608(grade), speed_kmh, seed, **kw)

    def with_seed(self, seed: int) -> RandomRoad:
        return replace(self, seed=seed)

    def _spec(self) -> dict:
        if self.convention not in ("psd", "thesis"):
            raise RoadError(f"convention: expected 'psd' or 'thesis', got {self.convention!r}")
        return {
            "kind": "white_noise",
            "g_q": _number(self.g_q, "g_q", RoadError),
            "speed": _number(self.speed_kmh, "speed_kmh", RoadError) * KMH,
            "sample_dt": _number(self.sample_dt, "sample_dt", RoadError),
            "scaling": self.convention,
            "seed": _seed(self.seed),
            "independent_tracks": bool(self.independent_tracks),
        }

    def velocity_psd(self) -> float:
        """One-sided PSD of the ground velocity G_q'(f) = 4 pi^2 G_q(n0) n0^2 V, m^2/s^2/Hz."""
        return 4 * math.pi**2 * self.g_q * N0**2 * self.speed_kmh * KMH


@dataclass(frozen=True)
class SpatialRandomRoad:
    """A spatial sum of sinusoids with the displacement PSD G_q(n) = G_q(n0) (n/n0)^-waviness.

    ``count`` log-spaced spatial frequencies in [n_min, n_max] cycles/m (default: the ISO 8608
    range), each with the variance of its band and a random phase.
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
        return cls(iso8608(grade), speed_kmh, seed, **kw)

    def with_seed(self, seed: int) -> SpatialRandomRoad:
        return replace(self, seed=seed)

    def _spec(self) -> dict:
        if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count < 1:
            raise RoadError(f"count: expected a positive integer, got {self.count!r}")
        return {
            "kind": "spatial_sines",
            "g_q": _number(self.g_q, "g_q", RoadError),
            "speed": _number(self.speed_kmh, "speed_kmh", RoadError) * KMH,
            "n_min": _number(self.n_min, "n_min", RoadError),
            "n_max": _number(self.n_max, "n_max", RoadError),
            "count": self.count,
            "waviness": _number(self.waviness, "waviness", RoadError),
            "seed": _seed(self.seed),
            "independent_tracks": bool(self.independent_tracks),
        }
