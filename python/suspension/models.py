"""Quarter-, half- and full-car models of Chapter 2 (Tables 2.1-2.3), thin over the native core.

Parameters are in SI units (kg, N/m, N s/m, m, kg m^2) with the thesis symbols as keyword names.
A mass may be a number or a schedule (:class:`SinusoidalMass`, :class:`SampledMass`) to make it
vary in time, as Chapter 5 does with ``m_s(t) = 973 + 100 sin t``; the simulator re-evaluates
the matrices as it steps. Each car's :meth:`~Car.state_space` is a
:class:`~suspension.linear.StateSpace`, the form any other plant is written in.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

import numpy as np

from . import _native
from ._validate import choice, kept_array, number
from .errors import ModelError, SettingsError
from .linear import StateSpace

GRAVITY = _native.GRAVITY
"""The thesis's gravitational acceleration, m/s^2 (it reproduces F_f = 4014.5 N)."""

STROKE_LIMIT = 0.08
"""The suspension stroke limit z_max (m) that normalises a car's z2 when none is given: Sections
3.2.3 and 4.4. A design records the limit it was solved with, and ``design.simulate`` uses it."""

TYRE_ROWS = ("physical", "printed")


@dataclass(frozen=True)
class SinusoidalMass:
    """A mass schedule m(t) = offset + amplitude sin(omega t + phase).

    Parameters
    ----------
    offset, amplitude : float
        kg.
    omega : float
        Angular frequency, rad/s (t in s).
    phase : float
        rad.

    Examples
    --------
    ``SinusoidalMass(973, 100)`` is Chapter 5's m_s(t) = 973 + 100 sin t; 114 + 10 cos t is
    ``SinusoidalMass(114, 10, phase=math.pi / 2)`` or ``SinusoidalMass.cosine(114, 10)``.
    """

    offset: float
    amplitude: float
    omega: float = 1.0
    phase: float = 0.0

    def __post_init__(self):
        for name in ("offset", "amplitude", "omega", "phase"):
            object.__setattr__(self, name, number(getattr(self, name), name, ModelError))
        _native.check_schedule(self._spec(), "SinusoidalMass")

    def _spec(self) -> dict:
        return {
            "kind": "sinusoid",
            "offset": self.offset,
            "amplitude": self.amplitude,
            "omega": self.omega,
            "phase": self.phase,
        }

    def __call__(self, t):
        return self.offset + self.amplitude * np.sin(self.omega * np.asarray(t) + self.phase)

    @staticmethod
    def cosine(offset: float, amplitude: float, omega: float = 1.0) -> SinusoidalMass:
        """m(t) = offset + amplitude cos(omega t).

        Parameters
        ----------
        offset, amplitude : float
            kg.
        omega : float
            Angular frequency, rad/s.

        Returns
        -------
        SinusoidalMass
            The schedule, a sine with phase pi/2.
        """
        return SinusoidalMass(offset, amplitude, omega, math.pi / 2)


@dataclass(frozen=True, eq=False)
class SampledMass:
    """A mass schedule m(t) by linear interpolation of samples.

    Parameters
    ----------
    t : array_like
        Times, s, strictly increasing; they must span the simulated run [0, duration].
    values : array_like
        The mass at each time, kg.
    """

    t: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        budget = _native.MEMORY_BUDGET
        object.__setattr__(self, "t", kept_array(self.t, "t", ModelError, budget))
        object.__setattr__(self, "values", kept_array(self.values, "values", ModelError, budget))
        _native.check_schedule(self._spec(), "SampledMass")

    def _spec(self) -> dict:
        return {"kind": "samples", "t": self.t, "values": self.values}

    def __call__(self, t):
        return np.interp(t, self.t, self.values)

    def __eq__(self, other) -> bool:
        if not isinstance(other, SampledMass):
            return NotImplemented
        return np.array_equal(self.t, other.t) and np.array_equal(self.values, other.values)

    __hash__ = None


@dataclass(frozen=True)
class CarParameter:
    """One physical parameter of a built-in car, as the core declares it.

    Attributes
    ----------
    name : str
        The thesis's symbol, the keyword argument ('m_s', 'I_phi').
    default : float
        The value of the thesis's table.
    unit : str
        Its SI unit ('kg', 'N/m').
    description : str
        What it is ('Sprung mass').
    range : {'positive', 'non-negative'}
        The values it may take.
    schedulable : bool
        Whether it is a mass that may follow a schedule (and be a fuzzy premise).
    """

    name: str
    default: float
    unit: str
    description: str
    range: str
    schedulable: bool

    def numpydoc(self, table: str) -> str:
        """This parameter's entry in a numpydoc Parameters section.

        Parameters
        ----------
        table : str
            The thesis table whose value is the default ('2.1').

        Returns
        -------
        str
            Two lines: ``name : type`` and its indented description.
        """
        kind = "float or mass schedule" if self.schedulable else "float"
        return (
            f"{self.name} : {kind}\n    {self.description}, {self.unit} "
            f"(Table {table}: {self.default:g})."
        )


def _parameters_section(table: tuple[CarParameter, ...], number: str) -> str:
    """The Parameters and Raises sections of a car's docstring, from its parameter table."""
    entries = "\n".join(p.numpydoc(number) for p in table)
    zero_ok = ", ".join(p.name for p in table if p.range == "non-negative")
    raises = (
        "Raises\n------\nModelError\n    A parameter that is not a positive finite number"
        f" ({zero_ok} may be zero).\nTypeError\n    A parameter the car does not have."
    )
    text = f"Parameters\n----------\n{entries}\n\n{raises}"
    return text.replace("\n", "\n    ").replace("\n    \n", "\n\n")


class Car:
    """A built-in car model (the base of :class:`QuarterCar`, :class:`HalfCar`,
    :class:`FullCar`): its parameters, declared once in the core with their thesis values,
    units and ranges, give each subclass its signature and Parameters section.

    Parameters
    ----------
    *args, **kwargs : float or mass schedule
        The subclass's parameters, by position or by name (the thesis's values by default).

    Attributes
    ----------
    kind : str
        'quarter', 'half' or 'full'.
    PARAMETERS : tuple of CarParameter
        The car's parameters in the thesis's order.
    """

    kind: str = ""
    PARAMETERS: tuple[CarParameter, ...] = ()

    def __init_subclass__(cls, *, kind: str, table: str, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.kind = kind
        cls.PARAMETERS = tuple(CarParameter(**p) for p in _native.car_parameters(kind))
        cls.__signature__ = inspect.Signature(
            [
                inspect.Parameter(
                    p.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=p.default
                )
                for p in cls.PARAMETERS
            ]
        )
        cls.__doc__ = cls.__doc__.replace(
            "{parameters}", _parameters_section(cls.PARAMETERS, table)
        )

    def __init__(self, *args, **kwargs):
        if not self.PARAMETERS:
            raise TypeError("Car is the base of QuarterCar, HalfCar and FullCar, not a model")
        try:
            bound = self.__signature__.bind(*args, **kwargs)
        except TypeError as e:
            names = ", ".join(p.name for p in self.PARAMETERS)
            raise TypeError(f"{type(self).__name__}: {e}; its parameters are {names}") from None
        bound.apply_defaults()
        self._params: dict[str, float] = {}
        self._schedules: dict[str, object] = {}
        for name, value in bound.arguments.items():
            if name in self.mass_names and isinstance(value, SinusoidalMass | SampledMass):
                self._schedules[name] = value
                value = value(0.0)
            self._params[name] = number(value, name, ModelError)
        info = _native.model_info(self._model_spec())
        self._info = info
        if self._schedules:
            # checks the schedules (a positive mass throughout) in the core
            _native.state_space(self._spec(), _limits_spec(STROKE_LIMIT, "physical"), 0.0)

    def _model_spec(self) -> dict:
        return {"kind": self.kind, "params": dict(self._params), "masses": None}

    def _spec(self) -> dict:
        spec = self._model_spec()
        if self._schedules:
            spec["masses"] = [
                self._schedules[m]._spec()
                if m in self._schedules
                else {"kind": "constant", "value": self._params[m]}
                for m in self.mass_names
            ]
        return spec

    def __eq__(self, other) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._params == other._params and self._schedules == other._schedules

    __hash__ = None

    @property
    def params(self) -> dict[str, float]:
        """The physical parameters (masses at t = 0 where they follow a schedule)."""
        return dict(self._params)

    @property
    def schedules(self) -> dict:
        """The masses that follow a schedule: name -> SinusoidalMass or SampledMass."""
        return dict(self._schedules)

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
    def mass_names(self) -> tuple[str, ...]:
        """The masses that may follow a schedule (and be premises of fuzzy rules)."""
        return tuple(p.name for p in self.PARAMETERS if p.schedulable)

    @property
    def wheels(self) -> tuple[tuple[str, float], ...]:
        """(name, distance behind the front axle in m) of each wheel."""
        return tuple((n, o) for n, o, _ in self._info["wheels"])

    @property
    def disturbance_names(self) -> tuple[str, ...]:
        """The channels of w: the road under each wheel ('road_front', ...)."""
        return tuple(f"road_{n.replace(' ', '_')}" for n, _, _ in self._info["wheels"])

    @property
    def disturbance(self) -> str:
        """'road_velocity' (quarter, half car) or 'road_displacement' (full car)."""
        return self._info["disturbance"]

    def state_space(
        self, stroke_limit=None, *, tyre_rows: str | None = None, t: float = 0.0
    ) -> StateSpace:
        """The model's matrices, names and wheels as a :class:`StateSpace`.

        Parameters
        ----------
        stroke_limit : float or (float, float), optional
            The stroke limit z_max (m) that normalises the stroke rows of z2: one number, or a
            (front, rear) pair; :data:`STROKE_LIMIT` when omitted. The tyre-load rows are
            normalised by the static tyre loads.
        tyre_rows : {'physical', 'printed'}, optional
            'physical' (default) builds the half car's tyre rows of C2 (2.17) with the tyre
            stiffnesses k_tf, k_tr; 'printed' with k_sf, k_sr as (2.17) prints them (the
            thesis's Theorem 3.2 and 6.1 numbers use them).
        t : float
            Time (s) at which mass schedules are evaluated.

        Returns
        -------
        StateSpace
            The matrices at time ``t``, z2 normalised as asked.

        Raises
        ------
        ModelError
            A non-positive stroke limit, a (front, rear) pair for the quarter car (one axle),
            an unknown ``tyre_rows``, or a sampled mass schedule read at a ``t`` outside its
            samples.
        """
        t = number(t, "t", ModelError)
        m = _native.state_space(self._spec(), _limits_spec(stroke_limit, tyre_rows, self), t)
        return StateSpace(
            **m,
            state_names=self.state_names,
            input_names=self.input_names,
            performance_names=self.performance_names,
            constraint_names=self.constraint_names,
            disturbance_names=self.disturbance_names,
            disturbance=self.disturbance,
            wheel_offsets=tuple(o for _, o, _ in self._info["wheels"]),
            wheel_tracks=tuple(k for _, _, k in self._info["wheels"]),
        )

    def _static_loads(self) -> list[float]:
        return list(self._info["static_tyre_loads"])

    def __repr__(self) -> str:
        args = ", ".join(
            f"{k}={self._schedules.get(k, v)!r}" if k in self._schedules else f"{k}={v:g}"
            for k, v in self._params.items()
        )
        return f"{type(self).__name__}({args})"


def _limits_spec(stroke_limit, tyre_rows, car: Car | None = None) -> dict:
    """The native limits of ``car``'s z2: ``stroke_limit`` (None: :data:`STROKE_LIMIT`) and
    ``tyre_rows`` (None: 'physical'); a (front, rear) pair is refused for a car of one axle
    (the quarter car), which would read only its first value."""
    stroke_limit = STROKE_LIMIT if stroke_limit is None else stroke_limit
    tyre_rows = TYRE_ROWS[0] if tyre_rows is None else tyre_rows
    if isinstance(stroke_limit, tuple | list | np.ndarray):
        if np.ndim(stroke_limit) != 1 or len(stroke_limit) != 2:
            raise ModelError(
                f"stroke_limit: expected a number or a (front, rear) pair, got {stroke_limit!r}"
            )
        if car is not None and len(car.wheels) == 1:
            raise ModelError(
                f"stroke_limit: the {type(car).__name__} has one axle; expected one stroke "
                f"limit (m), got the (front, rear) pair {tuple(stroke_limit)!r}"
            )
        front, rear = (number(v, "stroke_limit", ModelError, positive=True) for v in stroke_limit)
    else:
        front = rear = number(stroke_limit, "stroke_limit", ModelError, positive=True)
    choice(tyre_rows, "tyre_rows", ModelError, TYRE_ROWS)
    spec = {"stroke": (front, rear), "tyre_rows": tyre_rows}
    _native.check_limits(spec)
    return spec


class QuarterCar(Car, kind="quarter", table="2.1"):
    """Quarter car (2.1)-(2.5) with the parameters of Table 2.1 by default.

    x = [z_s - z_u, z_u - z_r, z_s', z_u'], w = z_r' (the road's vertical velocity), u the
    actuator force; z1 the body acceleration, z2 the stroke over its limit and the dynamic
    tyre load over the static one.

    {parameters}
    """

    def static_tyre_load(self) -> float:
        """(m_s + m_u) g of (2.4), N.

        Returns
        -------
        float
            The load, N.
        """
        return self._static_loads()[0]


class HalfCar(Car, kind="half", table="2.2"):
    """Half car (2.6)-(2.17) with the parameters of Table 2.2 by default.

    x = [z_sf - z_uf, z_sr - z_ur, z_uf - z_rf, z_ur - z_rr, z_sf', z_sr', z_uf', z_ur'],
    w = [z_rf', z_rr'] (the road velocity under each axle; the rear sees the front profile
    (l1 + l2)/V later), u = [u_f, u_r].

    {parameters}
    """

    def static_tyre_loads(self) -> tuple[float, float]:
        """(F_f, F_r) of (2.14)-(2.15), N: 4014.5 N and 3580.5 N for Table 2.2.

        Returns
        -------
        tuple of float
            (F_f, F_r), N.
        """
        front, rear = self._static_loads()
        return front, rear


class FullCar(Car, kind="full", table="2.3"):
    """Full car (2.18)-(2.21) with the parameters of Table 2.3 by default: 7 degrees of
    freedom, 14 states.

    x = [z_s, theta, phi, z_2fl, z_2fr, z_2rl, z_2rr, and their velocities],
    w = road displacement under the wheels [fl, fr, rl, rr], u = actuator forces (positive
    lifts the body). z1 = [heave, pitch, roll accelerations]; z2 = four strokes / z_max and four
    dynamic tyre loads / static wheel loads.

    {parameters}
    """

    def static_tyre_loads(self) -> tuple[float, float, float, float]:
        """Static load of each tyre (fl, fr, rl, rr), N.

        Returns
        -------
        tuple of float
            The four loads, N.
        """
        return tuple(self._static_loads())


def limits_of(plant, stroke_limit=None, tyre_rows: str | None = None) -> dict | None:
    """The native limits that normalise ``plant``'s z2: a car's from ``stroke_limit`` and
    ``tyre_rows`` (defaults :data:`STROKE_LIMIT` and 'physical'), None for a StateSpace,
    whose z2 its author normalised (then neither may be given).

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant.
    stroke_limit, tyre_rows
        As in ``QuarterCar.state_space``.

    Returns
    -------
    dict or None
        The limits, or None for a StateSpace.

    Raises
    ------
    SettingsError
        ``plant`` is neither, or a StateSpace came with a ``stroke_limit`` or ``tyre_rows``.
    ModelError
        A car's limits are invalid.
    """
    if isinstance(plant, Car):
        return _limits_spec(stroke_limit, tyre_rows, plant)
    if not isinstance(plant, StateSpace):
        raise SettingsError(
            "plant: expected a QuarterCar, HalfCar, FullCar or StateSpace, got "
            f"{type(plant).__name__}"
        )
    for name, value in (("stroke_limit", stroke_limit), ("tyre_rows", tyre_rows)):
        if value is not None:
            raise SettingsError(
                f"{name}: a StateSpace's z2 is normalised already; {name} applies to the "
                f"built-in cars only, got {value!r}"
            )
    return None


def as_state_space(plant, stroke_limit=None, tyre_rows: str | None = None) -> StateSpace:
    """The :class:`StateSpace` of ``plant``: a car's matrices or a StateSpace itself.

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant.
    stroke_limit, tyre_rows
        Normalise a car's z2, as in ``QuarterCar.state_space``; a StateSpace's z2 is
        normalised already (then neither may be given).

    Returns
    -------
    StateSpace
        The plant's matrices.

    Raises
    ------
    SettingsError, ModelError
        As in :func:`limits_of`.
    """
    if limits_of(plant, stroke_limit, tyre_rows) is None:
        return plant
    return plant.state_space(stroke_limit, tyre_rows=tyre_rows)
