"""Quarter-, half- and full-car models of Chapter 2 (Tables 2.1-2.3), thin over the native core.

Parameters are in SI units (kg, N/m, N s/m, m, kg m^2) with the thesis symbols as keyword names.
A mass may be a number or a schedule (:class:`Sinusoid`, :class:`Samples`) to make it vary in
time, as Chapter 5 does with ``m_s(t) = 973 + 100 sin t``; the simulator re-evaluates the
matrices as it steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _native
from .errors import ModelError

GRAVITY = _native.GRAVITY


@dataclass(frozen=True)
class Sinusoid:
    """m(t) = offset + amplitude sin(omega t + phase), kg, omega in rad/s.

    ``Sinusoid(973, 100)`` is the thesis's m_s(t) = 973 + 100 sin t; ``114 + 10 cos t`` is
    ``Sinusoid(114, 10, phase=math.pi / 2)``.
    """

    offset: float
    amplitude: float
    omega: float = 1.0
    phase: float = 0.0

    def _spec(self) -> dict:
        return {
            "kind": "sinusoid",
            "offset": float(self.offset),
            "amplitude": float(self.amplitude),
            "omega": float(self.omega),
            "phase": float(self.phase),
        }

    def __call__(self, t):
        return self.offset + self.amplitude * np.sin(self.omega * np.asarray(t) + self.phase)

    @staticmethod
    def cosine(offset: float, amplitude: float, omega: float = 1.0) -> Sinusoid:
        """m(t) = offset + amplitude cos(omega t)."""
        return Sinusoid(offset, amplitude, omega, math.pi / 2)


@dataclass(frozen=True)
class Samples:
    """m(t) by linear interpolation of samples (t in s, strictly increasing; masses in kg).

    The samples must span the simulated run [0, duration].
    """

    t: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "t", _float_array(self.t, "schedule t", ModelError))
        object.__setattr__(self, "values", _float_array(self.values, "schedule values", ModelError))

    def _spec(self) -> dict:
        return {"kind": "samples", "t": self.t, "values": self.values}

    def __call__(self, t):
        return np.interp(t, self.t, self.values)


def _float_array(value, name, error, ndim=1):
    try:
        a = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise error(f"{name}: expected an array of numbers, got {value!r}") from e
    if a.ndim != ndim:
        raise error(f"{name}: expected a {ndim}-D array, got shape {a.shape}")
    return a


def _number(value, name, error):
    if isinstance(value, bool):
        raise error(f"{name}: expected a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as e:
        raise error(f"{name}: expected a number, got {value!r}") from e


@dataclass(frozen=True)
class StateSpace:
    """x' = A x + B u + B1 w,  z1 = C1 x + D1 u,  z2 = C2 x + D2 w (numpy float64 arrays).

    z1 is the performance output (body accelerations), z2 the constraint outputs normalised so
    that |z2| <= 1 is the hard limit. D2 is zero except for the full car, whose disturbance w
    is the road displacement and enters the tyre loads directly.
    """

    A: np.ndarray
    B: np.ndarray
    B1: np.ndarray
    C1: np.ndarray
    D1: np.ndarray
    C2: np.ndarray
    D2: np.ndarray
    state_names: tuple[str, ...] = field(default=())
    input_names: tuple[str, ...] = field(default=())
    performance_names: tuple[str, ...] = field(default=())
    constraint_names: tuple[str, ...] = field(default=())

    def to_control(self):
        """A :class:`control.StateSpace` with inputs [u, w] and outputs [z1, z2]."""
        import control

        n_u, n_w = self.B.shape[1], self.B1.shape[1]
        n_z1, n_z2 = self.C1.shape[0], self.C2.shape[0]
        b = np.hstack([self.B, self.B1])
        c = np.vstack([self.C1, self.C2])
        d = np.block(
            [
                [self.D1, np.zeros((n_z1, n_w))],
                [np.zeros((n_z2, n_u)), self.D2],
            ]
        )
        return control.ss(
            self.A,
            b,
            c,
            d,
            inputs=[*self.input_names, *(f"w{i}" for i in range(n_w))],
            outputs=[*self.performance_names, *self.constraint_names],
            states=list(self.state_names),
        )


class _Vehicle:
    """Shared machinery of the three models; subclasses declare the parameters."""

    kind: str = ""
    _mass_names: tuple[str, ...] = ()

    def __init__(self, **params):
        self._params: dict[str, float] = {}
        self._schedules: dict[str, object] = {}
        for name, value in params.items():
            if name in self._mass_names and isinstance(value, Sinusoid | Samples):
                self._schedules[name] = value
                value = value(0.0)
            self._params[name] = _number(value, name, ModelError)
        info = _native.model_info(self._model_spec())
        self._info = info
        if self._schedules:
            # checks the schedules (a positive mass throughout) in the core
            _native.state_space(self._spec(), _limits_spec(0.08, "physical"), 0.0)

    def _model_spec(self) -> dict:
        return {"kind": self.kind, "params": dict(self._params), "masses": None}

    def _spec(self) -> dict:
        spec = self._model_spec()
        if self._schedules:
            spec["masses"] = [
                self._schedules[m]._spec()
                if m in self._schedules
                else {"kind": "constant", "value": self._params[m]}
                for m in self._mass_names
            ]
        return spec

    @property
    def params(self) -> dict[str, float]:
        """The physical parameters (masses at t = 0 where they follow a schedule)."""
        return dict(self._params)

    @property
    def time_varying(self) -> bool:
        return bool(self._schedules)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(self._info["states"])

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(self._info["inputs"])

    @property
    def performance_names(self) -> tuple[str, ...]:
        return tuple(self._info["performance"])

    @property
    def constraint_names(self) -> tuple[str, ...]:
        return tuple(self._info["constraints"])

    @property
    def wheels(self) -> tuple[tuple[str, float], ...]:
        """(name, distance behind the front axle in m) of each wheel."""
        return tuple((n, o) for n, o in self._info["wheels"])

    @property
    def disturbance(self) -> str:
        """'road_velocity' (quarter, half car) or 'road_displacement' (full car)."""
        return self._info["disturbance"]

    def state_space(
        self, stroke_limit=0.08, *, tyre_rows: str = "physical", t: float = 0.0
    ) -> StateSpace:
        """The model's matrices; z2 normalised by ``stroke_limit`` (m; a number, or a
        (front, rear) pair) and the static tyre loads.

        ``tyre_rows="printed"`` builds the half car's tyre rows of C2 with k_sf, k_sr as (2.17)
        prints them (the thesis's Theorem 3.2 and 6.1 numbers use them); the default
        ``"physical"`` uses the tyre stiffnesses k_tf, k_tr. ``t`` evaluates mass schedules.
        """
        t = _number(t, "t", ModelError)
        m = _native.state_space(self._spec(), _limits_spec(stroke_limit, tyre_rows), t)
        return StateSpace(
            **m,
            state_names=self.state_names,
            input_names=self.input_names,
            performance_names=self.performance_names,
            constraint_names=self.constraint_names,
        )

    def _static_loads(self) -> list[float]:
        return list(self._info["static_tyre_loads"])

    def __repr__(self) -> str:
        args = ", ".join(
            f"{k}={self._schedules.get(k, v)!r}" if k in self._schedules else f"{k}={v:g}"
            for k, v in self._params.items()
        )
        return f"{type(self).__name__}({args})"


def _limits_spec(stroke_limit, tyre_rows) -> dict:
    if isinstance(stroke_limit, tuple | list | np.ndarray):
        if len(stroke_limit) != 2:
            raise ModelError(
                f"stroke_limit: expected a number or a (front, rear) pair, got {stroke_limit!r}"
            )
        front, rear = (_number(v, "stroke_limit", ModelError) for v in stroke_limit)
    else:
        front = rear = _number(stroke_limit, "stroke_limit", ModelError)
    if tyre_rows not in ("physical", "printed"):
        raise ModelError(f"tyre_rows: expected 'physical' or 'printed', got {tyre_rows!r}")
    spec = {"stroke": (front, rear), "tyre_rows": tyre_rows}
    _native.check_limits(spec)
    return spec


class QuarterCar(_Vehicle):
    """Quarter car (2.1)-(2.5), Table 2.1. x = [z_s - z_u, z_u - z_r, z_s', z_u'], w = z_r'."""

    kind = "quarter"
    _mass_names = ("m_s", "m_u")

    def __init__(
        self,
        m_s=973.0,
        m_u=114.0,
        k_s=42720.0,
        k_t=101115.0,
        c_s=1095.0,
        c_t=14.6,
        g=GRAVITY,
    ):
        super().__init__(m_s=m_s, m_u=m_u, k_s=k_s, k_t=k_t, c_s=c_s, c_t=c_t, g=g)

    def static_tyre_load(self) -> float:
        """(m_s + m_u) g of (2.4), N."""
        return self._static_loads()[0]


class HalfCar(_Vehicle):
    """Half car (2.6)-(2.17), Table 2.2.

    x = [z_sf - z_uf, z_sr - z_ur, z_uf - z_rf, z_ur - z_rr, z_sf', z_sr', z_uf', z_ur'],
    w = [z_rf', z_rr'], u = [u_f, u_r].
    """

    kind = "half"
    _mass_names = ("m_s", "m_uf", "m_ur")

    def __init__(
        self,
        m_s=690.0,
        I_phi=1222.0,
        m_uf=40.0,
        m_ur=45.0,
        k_sf=18000.0,
        k_sr=22000.0,
        k_tf=200000.0,
        k_tr=200000.0,
        c_sf=1000.0,
        c_sr=1000.0,
        l1=1.3,
        l2=1.5,
        g=GRAVITY,
    ):
        super().__init__(
            m_s=m_s,
            I_phi=I_phi,
            m_uf=m_uf,
            m_ur=m_ur,
            k_sf=k_sf,
            k_sr=k_sr,
            k_tf=k_tf,
            k_tr=k_tr,
            c_sf=c_sf,
            c_sr=c_sr,
            l1=l1,
            l2=l2,
            g=g,
        )

    def static_tyre_loads(self) -> tuple[float, float]:
        """(F_f, F_r) of (2.14)-(2.15), N: 4014.5 N and 3580.5 N for Table 2.2."""
        front, rear = self._static_loads()
        return front, rear


class FullCar(_Vehicle):
    """Full car (2.18)-(2.21), Table 2.3: 7 degrees of freedom, 14 states.

    x = [z_s, theta, phi, z_2fl, z_2fr, z_2rl, z_2rr, and their velocities],
    w = road displacement under the wheels [fl, fr, rl, rr], u = actuator forces (positive
    lifts the body). z1 = [heave, pitch, roll accelerations]; z2 = four strokes / z_max and four
    dynamic tyre loads / static wheel loads.
    """

    kind = "full"
    _mass_names = ("m_s", "m_uf", "m_ur")

    def __init__(
        self,
        m_s=1400.0,
        I_theta=2100.0,
        I_phi=460.0,
        m_uf=40.0,
        m_ur=40.0,
        k_sf=23500.0,
        k_sr=25500.0,
        k_tf=190000.0,
        k_tr=190000.0,
        c_sf=1000.0,
        c_sr=1100.0,
        l_f=0.96,
        l_r=1.44,
        t_f=0.71,
        t_r=1.44,
        g=GRAVITY,
    ):
        super().__init__(
            m_s=m_s,
            I_theta=I_theta,
            I_phi=I_phi,
            m_uf=m_uf,
            m_ur=m_ur,
            k_sf=k_sf,
            k_sr=k_sr,
            k_tf=k_tf,
            k_tr=k_tr,
            c_sf=c_sf,
            c_sr=c_sr,
            l_f=l_f,
            l_r=l_r,
            t_f=t_f,
            t_r=t_r,
            g=g,
        )

    def static_tyre_loads(self) -> tuple[float, float, float, float]:
        """Static load of each tyre (fl, fr, rl, rr), N."""
        return tuple(self._static_loads())
