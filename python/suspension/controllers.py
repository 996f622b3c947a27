"""Controller laws, handed to the native simulator as plain numbers.

Every law takes ``u_max`` (N): each commanded force is clipped to [-u_max, u_max]. A design's
own law, its force limit included, is ``design.controller()``.
"""

from __future__ import annotations

import numpy as np

from ._compare import same
from ._validate import boolean, integer, matrix, number, optional_number
from .errors import ControllerError

TABLE_5_1 = ((0, 0), (0, 1), (1, 0), (1, 1))
"""Rules of Table 5.1 over (1/m_s, 1/m_u): membership 0 is M1/N1 (the vertex at the smallest
mass, the largest 1/m), 1 is M2/N2."""

TABLE_6_1 = (
    (0, 0, 0),
    (0, 1, 0),
    (1, 0, 0),
    (1, 1, 0),
    (1, 1, 1),
    (1, 0, 1),
    (0, 1, 1),
    (0, 0, 1),
)
"""Rules of Table 6.1 over (1/m_s, 1/m_uf, 1/m_ur), in the thesis's order h_1..h_8."""


def _u_max(u_max):
    return optional_number(u_max, "u_max", ControllerError, positive=True)


def _matrix(value, name) -> np.ndarray:
    return matrix(value, name, ControllerError)


def _gains(gains, name="gains") -> tuple[np.ndarray, ...]:
    if isinstance(gains, np.ndarray) and gains.ndim == 3:
        gains = list(gains)
    if not isinstance(gains, list | tuple) or not gains:
        raise ControllerError(f"{name}: expected a non-empty list of gain matrices")
    return tuple(_matrix(k, f"{name}[{i}]") for i, k in enumerate(gains))


def _fuzzy_parts(gains, mass_ranges, rules):
    """The gains, ranges and rule table of a fuzzy law, checked against each other."""
    gains = _gains(gains)
    ranges = premise_ranges(mass_ranges)
    table = rule_table(rules, len(ranges))
    if len(gains) != len(table):
        raise ControllerError(
            f"gains: expected one gain per rule ({len(table)} for {len(ranges)} premises), "
            f"got {len(gains)}"
        )
    return gains, ranges, rules


class ControlLaw:
    """What every law shares: the force limit, and equality by value (arrays included)."""

    u_max: float | None

    def __eq__(self, other) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return same(vars(self), vars(other))

    __hash__ = None


class Passive(ControlLaw):
    """u = 0: the passive suspension."""

    u_max = None

    def _spec(self, model=None) -> dict:
        return {"kind": "passive", "u_max": None}

    def __repr__(self) -> str:
        return "Passive()"


class StateFeedback(ControlLaw):
    """u = K x, eq. (3.3).

    Parameters
    ----------
    K : array_like
        The gain, shape (inputs, states); a 1-D K is the single row of a one-input plant.
    u_max : float, optional
        Actuator force limit, N: each commanded force is clipped to [-u_max, u_max].
    """

    def __init__(self, K, u_max: float | None = None):
        self.K = _matrix(K, "K")
        self.u_max = _u_max(u_max)

    def _spec(self, model=None) -> dict:
        return {"kind": "state_feedback", "K": np.ascontiguousarray(self.K), "u_max": self.u_max}

    def __repr__(self) -> str:
        return f"StateFeedback(K={self.K.tolist()!r}, u_max={self.u_max!r})"


class ModeFeedback(ControlLaw):
    """u = K_{r_t} x (Theorem 4.2): one gain per fault mode of the run's
    :class:`~suspension.MarkovFaults`, switched with the mode.

    Parameters
    ----------
    gains : sequence of array_like
        One gain per fault mode, each of shape (inputs, states).
    u_max : float, optional
        Actuator force limit, N.
    """

    def __init__(self, gains, u_max: float | None = None):
        self.gains = _gains(gains)
        self.u_max = _u_max(u_max)

    def _spec(self, model=None) -> dict:
        return {"kind": "mode_feedback", "gains": list(self.gains), "u_max": self.u_max}

    def __repr__(self) -> str:
        return f"ModeFeedback({len(self.gains)} gains, u_max={self.u_max!r})"


def premise_ranges(mass_ranges) -> dict[str, tuple[float, float]]:
    """``mass_ranges`` checked: a non-empty dict of mass name -> (min, max), 0 < min < max (kg).

    Parameters
    ----------
    mass_ranges : dict
        Each premise mass and its (min, max), kg.

    Returns
    -------
    dict of str to (float, float)
        The ranges as floats.

    Raises
    ------
    ControllerError
        Not a dict, a name that is not a string, or a range that is not two positive numbers
        in increasing order.
    """
    if not isinstance(mass_ranges, dict) or not mass_ranges:
        raise ControllerError(
            "mass_ranges: expected a dict of premise mass ranges in kg, e.g. "
            "{'m_s': (873, 1073), 'm_u': (104, 124)}"
        )
    out = {}
    for name, rng in mass_ranges.items():
        label = f"mass_ranges[{name!r}]"
        if not isinstance(name, str):
            raise ControllerError(f"mass_ranges: expected mass names as keys, got {name!r}")
        if isinstance(rng, str) or np.ndim(rng) != 1 or len(rng) != 2:
            raise ControllerError(f"{label}: expected (min, max), got {rng!r}")
        lo, hi = (number(v, label, ControllerError, positive=True) for v in rng)
        if not lo < hi:
            raise ControllerError(f"{label}: expected min < max, got ({lo}, {hi})")
        out[name] = (lo, hi)
    return out


def rule_table(rules, premises: int) -> list[list[int]]:
    """The rule table of ``premises`` premises, checked: one membership index (0 or 1) per
    premise in each rule, and each of the 2^premises vertices exactly once (so that the rule
    weights sum to one). None gives Table 5.1 for two premises, Table 6.1 for three, and every
    vertex in binary order otherwise.

    Parameters
    ----------
    rules : sequence of sequence of int or None
        The table.
    premises : int
        The number of premises.

    Returns
    -------
    list of list of int
        The table, one row per rule.

    Raises
    ------
    ControllerError
        A row of the wrong length, an index other than 0 or 1, a vertex repeated or missing.
    """
    if rules is None:
        defaults = {2: TABLE_5_1, 3: TABLE_6_1}
        rules = defaults.get(premises) or tuple(
            tuple((r >> (premises - 1 - p)) & 1 for p in range(premises))
            for r in range(2**premises)
        )
    if isinstance(rules, str) or np.ndim(rules) != 2 or np.shape(rules)[1] != premises:
        raise ControllerError(
            f"rules: expected rows of {premises} membership indices (0 or 1), got {rules!r}"
        )
    table = [
        [integer(m, f"rules[{r}]", ControllerError, low=0, high=1) for m in row]
        for r, row in enumerate(rules)
    ]
    vertices = {tuple(row) for row in table}
    if len(table) != 2**premises or len(vertices) != len(table):
        raise ControllerError(
            f"rules: expected each of the {2**premises} vertices of {premises} premises "
            f"exactly once, got {len(table)} rules covering {len(vertices)}"
        )
    return table


def rule_base(mass_ranges, rules, clamp, plant) -> dict:
    """The premises (mass index, min, max) of ``mass_ranges`` in the plant's mass order, and
    the rule table (:func:`rule_table`).

    Parameters
    ----------
    mass_ranges : dict
        Each premise mass and its (min, max), kg.
    rules : sequence of sequence of int or None
        The rule table, as in :class:`FuzzyStateFeedback`; None for the default.
    clamp : bool
        Clamp a mass outside its range to the range.
    plant : QuarterCar, HalfCar or FullCar
        The car whose masses the premises are.

    Returns
    -------
    dict
        The native rule base: its premises, rules and ``clamp``.

    Raises
    ------
    ControllerError
        A plant without masses (a StateSpace), a range of a mass the plant does not have, or
        a range or table :func:`premise_ranges` or :func:`rule_table` refuses.
    """
    names = list(getattr(plant, "mass_names", ()))
    if not names:
        raise ControllerError(
            "mass_ranges: the rule premises are masses, and this plant "
            f"({type(plant).__name__}) has none; use a QuarterCar, HalfCar or FullCar"
        )
    premises = []
    for name, (lo, hi) in premise_ranges(mass_ranges).items():
        if name not in names:
            raise ControllerError(
                f"mass_ranges: {name!r} is not a mass of {type(plant).__name__} "
                f"({', '.join(names)})"
            )
        premises.append((names.index(name), lo, hi))
    premises.sort()
    table = rule_table(rules, len(premises))
    return {"premises": premises, "rules": table, "clamp": boolean(clamp, "clamp", ControllerError)}


class FuzzyStateFeedback(ControlLaw):
    """PDC fuzzy state feedback u = sum_j h_j(xi(t)) K_j x, eq. (5.5).

    The premise variables are xi = 1/m of the masses in ``mass_ranges``, with the sector
    memberships of Chapter 5. Under an actuator delay the applied force is the delayed
    command, so it carries h_j(xi(t - d(t))).

    Parameters
    ----------
    gains : sequence of array_like
        One gain per rule, each of shape (inputs, states).
    mass_ranges : dict
        Each premise mass and its (min, max) in kg, e.g. Section 5.5's
        ``{"m_s": (873, 1073), "m_u": (104, 124)}``.
    rules : sequence of sequence of int, optional
        Per rule, the membership index of each premise in the model's mass order (0: the vertex
        at the smallest mass, 1: at the largest); Table 5.1 for two premises and Table 6.1 for
        three by default.
    clamp : bool
        Clamp a mass that leaves its range to the range; otherwise it is an error.
    u_max : float, optional
        Actuator force limit, N.
    """

    def __init__(self, gains, mass_ranges, rules=None, clamp=False, u_max: float | None = None):
        self.gains, self.mass_ranges, self.rules = _fuzzy_parts(gains, mass_ranges, rules)
        self.clamp = boolean(clamp, "clamp", ControllerError)
        self.u_max = _u_max(u_max)

    def _spec(self, model) -> dict:
        return {
            "kind": "fuzzy_state_feedback",
            "gains": list(self.gains),
            **rule_base(self.mass_ranges, self.rules, self.clamp, model),
            "u_max": self.u_max,
        }

    def __repr__(self) -> str:
        return (
            f"FuzzyStateFeedback({len(self.gains)} gains, mass_ranges={self.mass_ranges!r}, "
            f"u_max={self.u_max!r})"
        )


class OutputFeedback(ControlLaw):
    """Dynamic output feedback (3.46): x_c' = Ac x_c + Acd x_c(t - d(t)) + Bc y, y = C x,
    u = Cc x_c. The controller state starts at zero, with zero history.

    Parameters
    ----------
    Ac, Acd, Bc, Cc : array_like
        The controller's matrices, shapes (n_c, n_c), (n_c, n_c), (n_c, n_y), (inputs, n_c);
        ``Acd=None`` (or zeros) is the delay-free controller (3.58); a 1-D Bc is a column.
    C : array_like
        The measurement y = C x, shape (n_y, states): which combinations of the plant's states
        the controller sees (Section 3.3.3 measures the sum [1 1 1 0] of the quarter car's).
    u_max : float, optional
        Actuator force limit, N.
    """

    def __init__(self, Ac, Acd, Bc, Cc, C, u_max: float | None = None):
        self.Ac = _matrix(Ac, "Ac")
        self.Acd = _matrix(np.zeros_like(self.Ac) if Acd is None else Acd, "Acd")
        self.Bc = _matrix(Bc, "Bc")
        if self.Bc.shape[0] == 1 and self.Ac.shape[0] > 1:
            self.Bc = self.Bc.T.copy()  # a 1-D Bc is a column
            self.Bc.setflags(write=False)
        self.Cc = _matrix(Cc, "Cc")
        self.C = _matrix(C, "C")
        if 0 in self.C.shape:
            raise ControllerError(
                "C: expected a measurement of at least one row and one column (n_y, states), "
                f"got shape {self.C.shape}"
            )
        self.u_max = _u_max(u_max)

    def _spec(self, model=None) -> dict:
        c = np.ascontiguousarray
        return {
            "kind": "output_feedback",
            "Ac": c(self.Ac),
            "Acd": c(self.Acd),
            "Bc": c(self.Bc),
            "Cc": c(self.Cc),
            "C": c(self.C),
            "u_max": self.u_max,
        }

    def __repr__(self) -> str:
        return f"OutputFeedback({self.Ac.shape[0]} controller states, u_max={self.u_max!r})"


class SlidingMode(ControlLaw):
    """Adaptive sliding-mode control of Chapter 6.

    Switching surface (6.4): s = G x - int_0^t G sum_i sum_j h_i h_j (A_i + B_i K_j) x dt, with
    the rule vertices A_i, B_i of the model at the ends of the premise mass ranges. Law (6.17):
    u = sum_j h_j K_j x - rho sgn(s), rho = ``lambda_`` + delta_hat ||x||, with the adaptation
    delta_hat' = eta ||s|| ||x|| from ``delta0``. The thesis prints sgn(x(t)); its proofs need
    sgn(s) (see docs/reproduction.md). Section 6.4: ``lambda_`` = 0.5, eta = 0.1, and G of
    (6.18), whose sign fails the reaching condition on the half car (:meth:`reaching_margin`);
    -G satisfies it.

    Parameters
    ----------
    gains : sequence of array_like
        One gain K_j per rule, each of shape (inputs, states).
    mass_ranges : dict
        Each premise mass and its (min, max) in kg, as in :class:`FuzzyStateFeedback`.
    G : array_like
        The surface matrix, shape (inputs, states).
    lambda_ : float
        The constant part of the switching gain rho.
    eta : float or None
        The adaptation gain; None keeps delta_hat = delta0, the non-adaptive law (6.16) for a
        known bound delta.
    delta0 : float
        The initial estimate delta_hat(0).
    boundary_layer : float, optional
        phi: sat(s / phi) replaces sgn(s).
    compensation : array_like, optional
        Gamma of a known actuator nonlinearity g(x) = Gamma x, subtracted from the command as
        the equivalent control (6.5) does.
    rules : sequence of sequence of int, optional
        As in :class:`FuzzyStateFeedback` (Table 6.1 for three premises).
    clamp : bool
        As in :class:`FuzzyStateFeedback`.
    u_max : float, optional
        Actuator force limit, N.
    """

    def __init__(
        self,
        gains,
        mass_ranges,
        G,
        lambda_: float = 0.5,
        eta: float | None = 0.1,
        delta0: float = 0.0,
        boundary_layer: float | None = None,
        compensation=None,
        rules=None,
        clamp=False,
        u_max: float | None = None,
    ):
        self.gains, self.mass_ranges, self.rules = _fuzzy_parts(gains, mass_ranges, rules)
        self.G = _matrix(G, "G")
        self.lambda_ = number(lambda_, "lambda_", ControllerError, positive=True)
        self.eta = optional_number(eta, "eta", ControllerError, positive=True)
        self.compensation = None if compensation is None else _matrix(compensation, "compensation")
        self.delta0 = number(delta0, "delta0", ControllerError, non_negative=True)
        self.boundary_layer = optional_number(
            boundary_layer, "boundary_layer", ControllerError, positive=True
        )
        self.clamp = boolean(clamp, "clamp", ControllerError)
        self.u_max = _u_max(u_max)

    def reaching_margin(self, plant) -> float:
        """Smallest eigenvalue of the symmetric part of G B_i over the rule vertices.

        The reaching proofs of Theorems 6.2-6.3 take V = s^T (sum_i h_i G B_i)^-1 s / 2 as a
        Lyapunov function, which needs this margin to be positive. With (6.18)'s G on the half
        car it is negative (the wheel rows -1/m_u of B dominate), and the law drives s away
        from 0; -G restores the condition (docs/reproduction.md).

        Parameters
        ----------
        plant : QuarterCar, HalfCar or FullCar
            The car whose rule vertices give B_i.

        Returns
        -------
        float
            Positive when the law (6.17) drives s toward zero at every vertex.
        """
        spec = rule_base(self.mass_ranges, self.rules, self.clamp, plant)
        names = plant.mass_names
        margin = np.inf
        for rule in spec["rules"]:
            masses = dict(plant.params)
            for (index, lo, hi), which in zip(spec["premises"], rule):
                masses[names[index]] = lo if which == 0 else hi
            b = type(plant)(**masses).state_space().B
            gb = self.G @ b
            margin = min(margin, float(np.min(np.linalg.eigvalsh(0.5 * (gb + gb.T)))))
        return margin

    def _spec(self, model) -> dict:
        return {
            "kind": "sliding_mode",
            "gains": list(self.gains),
            **rule_base(self.mass_ranges, self.rules, self.clamp, model),
            "G": np.ascontiguousarray(self.G),
            "lambda": self.lambda_,
            "eta": self.eta,
            "delta0": self.delta0,
            "boundary_layer": self.boundary_layer,
            "compensation": None
            if self.compensation is None
            else np.ascontiguousarray(self.compensation),
            "u_max": self.u_max,
        }

    def __repr__(self) -> str:
        return (
            f"SlidingMode({len(self.gains)} gains, mass_ranges={self.mass_ranges!r}, "
            f"lambda_={self.lambda_!r}, eta={self.eta!r}, u_max={self.u_max!r})"
        )
