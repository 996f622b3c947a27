"""Any linear plant, written as its matrices: the form every model of the library takes.

    x' = A x + B u + B1 w,   z1 = C1 x + D1 u,   z2 = C2 x + D2 w

z1 is the performance output (accelerations), z2 the constraint outputs normalised so that
``|z2_q| <= 1`` is the hard limit, u the actuator forces and w the road disturbance under the
wheels: the road's vertical velocity (``disturbance="road_velocity"``, the quarter and half
cars' convention) or its displacement (``"road_displacement"``, the full car's). A
:class:`StateSpace` is designed on (``suspension.synthesis``), simulated
(:func:`suspension.simulate`) and analysed (:mod:`suspension.analysis`) like the built-in cars.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ._validate import matrix
from .errors import ModelError

DISTURBANCES = ("road_velocity", "road_displacement")
"""What w is under each wheel: the road's vertical velocity or its displacement."""

TRACKS = ("left", "right")

MATRICES = ("A", "B", "B1", "C1", "D1", "C2", "D2")

NAME_LENGTH_MAX = 200
"""The longest channel name, in characters; names are printable (no newline or control
character), so that a plant saved in a design file reads back."""


def _matrix(value, name: str) -> np.ndarray:
    """A read-only, finite, real 2-D float64 copy of ``value``, or a ModelError."""
    return matrix(value, name, ModelError, row=False)


def _names(value, count: int, name: str, default: str) -> tuple[str, ...]:
    if value is None or len(value) == 0:
        return tuple(f"{default}{i + 1}" for i in range(count))
    names = tuple(value)
    if len(names) != count or not all(
        isinstance(n, str) and n and n.isprintable() and len(n) <= NAME_LENGTH_MAX for n in names
    ):
        raise ModelError(
            f"{name}: expected {count} non-empty printable strings of at most "
            f"{NAME_LENGTH_MAX} characters, got {value!r:.200}"
        )
    return names


@dataclass(frozen=True, eq=False)
class StateSpace:
    """A linear plant x' = A x + B u + B1 w, z1 = C1 x + D1 u, z2 = C2 x + D2 w.

    Parameters
    ----------
    A, B, B1, C1, D1, C2 : array_like
        The matrices, of shapes (n, n), (n, n_u), (n, n_w), (n_z1, n), (n_z1, n_u), (n_z2, n).
    D2 : array_like, optional
        Feedthrough of w into z2, shape (n_z2, n_w); zero when omitted (it is nonzero only
        where w is a road displacement that enters the tyre loads, as in the full car).
    state_names, input_names, performance_names, constraint_names, disturbance_names : \
sequence of str, optional
        Channel names, which label simulation results (``rms()``, ``peak()``); by default
        ``x1.., u1.., z1_1.., z2_1.., w1..``. All names must differ.
    disturbance : {'road_velocity', 'road_displacement'}
        What a road applies to each column of B1: its vertical velocity (the quarter and half
        cars of Chapter 2) or its displacement (the full car (2.21)). A road given as samples
        of w (:class:`suspension.roads.SampledRoad`) is w itself, whatever this says.
    wheel_offsets : sequence of float, optional
        Distance (m) of each disturbance channel's wheel behind the front axle: a road reaches
        it offset / speed later. Zero for every channel by default.
    wheel_tracks : sequence of {'left', 'right'}, optional
        The track of each channel's wheel, for roads with independent left and right tracks;
        'left' by default.

    Raises
    ------
    ModelError
        A matrix that is not a finite real 2-D array, shapes that do not fit together, a
        name list of the wrong length or with repeated names, an unknown disturbance or
        track, a negative wheel offset.

    Examples
    --------
    >>> import suspension as s
    >>> ss = s.QuarterCar().state_space()       # a car's matrices
    >>> ss.A.shape, ss.performance_names
    ((4, 4), ('body_acceleration',))
    >>> seat = s.StateSpace(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    >>> seat.state_names
    ('x1', 'x2', 'x3', 'x4')
    """

    A: np.ndarray
    B: np.ndarray
    B1: np.ndarray
    C1: np.ndarray
    D1: np.ndarray
    C2: np.ndarray
    D2: np.ndarray | None = None
    state_names: tuple[str, ...] = field(default=())
    input_names: tuple[str, ...] = field(default=())
    performance_names: tuple[str, ...] = field(default=())
    constraint_names: tuple[str, ...] = field(default=())
    disturbance_names: tuple[str, ...] = field(default=())
    disturbance: str = "road_velocity"
    wheel_offsets: tuple[float, ...] = field(default=())
    wheel_tracks: tuple[str, ...] = field(default=())

    def __post_init__(self):
        put = object.__setattr__
        for name in MATRICES[:-1]:
            put(self, name, _matrix(getattr(self, name), name))
        n, n_u, n_w = self.A.shape[0], self.B.shape[1], self.B1.shape[1]
        n_z1, n_z2 = self.C1.shape[0], self.C2.shape[0]
        d2 = np.zeros((n_z2, n_w)) if self.D2 is None else self.D2
        put(self, "D2", _matrix(d2, "D2"))
        self._check_shapes(n, n_u, n_w, n_z1, n_z2)
        for name, count, default in (
            ("state_names", n, "x"),
            ("input_names", n_u, "u"),
            ("performance_names", n_z1, "z1_"),
            ("constraint_names", n_z2, "z2_"),
            ("disturbance_names", n_w, "w"),
        ):
            put(self, name, _names(getattr(self, name), count, name, default))
        channels = [
            *self.performance_names,
            *self.constraint_names,
            *self.input_names,
            *self.state_names,
            *self.disturbance_names,
        ]
        repeated = sorted({c for c in channels if channels.count(c) > 1})
        if repeated:
            raise ModelError(f"names: every channel needs its own name, repeated: {repeated}")
        if self.disturbance not in DISTURBANCES:
            raise ModelError(
                f"disturbance: expected one of {DISTURBANCES}, got {self.disturbance!r}"
            )
        put(self, "wheel_offsets", self._offsets(n_w))
        tracks = tuple(self.wheel_tracks) or ("left",) * n_w
        if len(tracks) != n_w or any(t not in TRACKS for t in tracks):
            raise ModelError(
                f"wheel_tracks: expected {n_w} of 'left', 'right', got {self.wheel_tracks!r}"
            )
        put(self, "wheel_tracks", tracks)

    def _check_shapes(self, n, n_u, n_w, n_z1, n_z2) -> None:
        if n == 0 or n_u == 0 or n_w == 0:
            raise ModelError(
                "A, B, B1: expected at least one state, one input and one disturbance, got "
                f"A {self.A.shape}, B {self.B.shape}, B1 {self.B1.shape}"
            )
        expected = {
            "A": (n, n),
            "B": (n, n_u),
            "B1": (n, n_w),
            "C1": (n_z1, n),
            "D1": (n_z1, n_u),
            "C2": (n_z2, n),
            "D2": (n_z2, n_w),
        }
        for name, shape in expected.items():
            got = getattr(self, name).shape
            if got != shape:
                raise ModelError(
                    f"{name}: expected shape {shape} for {n} states, {n_u} inputs, {n_w} "
                    f"disturbances, {n_z1} performance and {n_z2} constraint outputs, got {got}"
                )

    def _offsets(self, n_w: int) -> tuple[float, ...]:
        if len(self.wheel_offsets) == 0:
            return (0.0,) * n_w
        try:
            offsets = tuple(float(v) for v in self.wheel_offsets)
        except (TypeError, ValueError) as e:
            raise ModelError(
                f"wheel_offsets: expected {n_w} distances in m, got {self.wheel_offsets!r}"
            ) from e
        if len(offsets) != n_w or not all(np.isfinite(v) and v >= 0 for v in offsets):
            raise ModelError(
                f"wheel_offsets: expected {n_w} non-negative distances in m (one per column "
                f"of B1), got {self.wheel_offsets!r}"
            )
        return offsets

    def __eq__(self, other) -> bool:
        if not isinstance(other, StateSpace):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name))
            if f.name in MATRICES
            else getattr(self, f.name) == getattr(other, f.name)
            for f in fields(self)
        )

    __hash__ = None

    def __repr__(self) -> str:
        n, n_u = self.B.shape
        return (
            f"StateSpace({n} states, {n_u} inputs, {self.B1.shape[1]} disturbances "
            f"({self.disturbance}), z1 {list(self.performance_names)}, "
            f"z2 {list(self.constraint_names)})"
        )

    @property
    def mass_names(self) -> tuple[str, ...]:
        """A linear plant has no masses (laws whose premises are masses need a car)."""
        return ()

    @property
    def wheels(self) -> tuple[tuple[str, float], ...]:
        """(name, distance behind the front axle in m) of each disturbance channel's wheel."""
        return tuple(zip(self.disturbance_names, self.wheel_offsets))

    def _spec(self) -> dict:
        """The plant as the native simulator takes it."""
        return {
            "kind": "linear",
            **{name: np.ascontiguousarray(getattr(self, name)) for name in MATRICES},
            "names": {
                "states": list(self.state_names),
                "inputs": list(self.input_names),
                "performance": list(self.performance_names),
                "constraints": list(self.constraint_names),
            },
            "disturbance": self.disturbance,
            "wheels": [
                (name, offset, track)
                for name, offset, track in zip(
                    self.disturbance_names, self.wheel_offsets, self.wheel_tracks
                )
            ],
        }

    def to_control(self):
        """A :class:`control.StateSpace` with inputs [u, w] and outputs [z1, z2].

        Returns
        -------
        control.StateSpace
            The plant as python-control's system.
        """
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
            inputs=[*self.input_names, *self.disturbance_names],
            outputs=[*self.performance_names, *self.constraint_names],
            states=list(self.state_names),
        )
