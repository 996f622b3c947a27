"""What the synthesis modules share: checked settings, the plant's matrices and the record of
how its z2 was normalised, the T-S vertex plants."""

from __future__ import annotations

import math

from .._validate import number
from ..errors import SettingsError
from ..linear import StateSpace
from ..models import STROKE_LIMIT, TYRE_ROWS, Car, as_state_space
from ..uncertainty import fuzzy_vertices
from .lmi import Scaling


def effectiveness_midpoint(interval) -> float:
    """M_a0 = (lo + hi) / 2 of an actuator effectiveness interval m_a in [lo, hi]: the nominal
    factor on the force in Chapter 4's modes (4.5) and Chapter 5's fault (5.8)."""
    lo, hi = interval
    return 0.5 * (lo + hi)


def effectiveness_half_width(interval) -> float:
    """(hi - lo) / 2 of an actuator effectiveness interval m_a in [lo, hi]."""
    lo, hi = interval
    return 0.5 * (hi - lo)


def around_the_car(plant, mass_ranges) -> None:
    """A SettingsError unless each range of ``mass_ranges`` contains the car's own mass (its
    value at t = 0 for a schedule): the design runs on that car, so the certified set of
    masses must hold it. Ranges of masses the car lacks are left to the vertex builders."""
    params = getattr(plant, "params", None)
    if not isinstance(params, dict) or not isinstance(mass_ranges, dict):
        return
    for name, bounds in mass_ranges.items():
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            continue  # not a (min, max) pair: the vertex builders say so
        if lo > hi or not (math.isfinite(lo) and math.isfinite(hi)):
            continue  # not a range: the vertex builders say so
        if name in params and not lo <= params[name] <= hi:
            raise SettingsError(
                f"mass_ranges: {name}'s range [{lo:g}, {hi:g}] kg does not contain the car's "
                f"{name} = {params[name]:g} kg, the car the design runs on"
            )


def positive(value, name: str) -> float:
    """``value`` as a finite positive float, or a SettingsError naming ``name``."""
    return number(value, name, SettingsError, positive=True)


def plant_of(plant, stroke_limit=None, tyre_rows=None) -> StateSpace:
    """The StateSpace of a car (z2 normalised by ``stroke_limit``, ``tyre_rows``) or a
    StateSpace itself, whose z2 the LMIs can bound (:func:`constrained_states`)."""
    ss = as_state_space(plant, stroke_limit, tyre_rows)
    constrained_states([ss])
    return ss


def constrained_states(plants, name: str = "plant") -> None:
    """A SettingsError unless every plant's constrained outputs are z2 = C2 x (D2 = 0).

    The LMIs bound each |z2_q| <= 1 through the ellipsoid x^T P x <= rho that an
    energy-bounded w cannot leave (Section 3.2.3); a term D2 w has no such bound (w is bounded
    in energy, not in value), so no design certifies it. The full car's tyre rows read the
    road displacement directly: it is simulated, but not designed for.
    """
    for k, ss in enumerate(plants):
        if ss.D2 is not None and ss.D2.size and (ss.D2 != 0).any():
            where = name if len(plants) == 1 else f"{name}[{k}]"
            raise SettingsError(
                f"{where}: its constrained outputs read the disturbance directly (D2 != 0, as "
                "the full car's tyre rows read the road displacement); the LMIs bound "
                "|z2_q| <= 1 for z2 = C2 x only, and an energy-bounded w has no peak bound: "
                "write the plant with the tyre deflections as states and the road velocity "
                "as w, as QuarterCar and HalfCar are"
            )


def designable(plant) -> None:
    """A SettingsError unless a design may carry ``plant`` (:func:`constrained_states`).

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar, StateSpace, list of StateSpace or None
        A design's plant: its constrained outputs must be z2 = C2 x. A plant of any other
        form (None included) is left to the design's verification.
    """
    if isinstance(plant, list | tuple):
        if all(isinstance(p, StateSpace) for p in plant):
            constrained_states(list(plant))
    elif isinstance(plant, StateSpace):
        constrained_states([plant])
    elif isinstance(plant, Car):
        constrained_states([plant.state_space()])


def normalisation(plant, stroke_limit=None, tyre_rows=None) -> dict:
    """How ``plant``'s z2 was normalised, for a design's settings: the stroke limit and tyre
    rows a car was built with (defaults resolved), None for a StateSpace (normalised by its
    author)."""
    if isinstance(plant, StateSpace) or isinstance(plant, list | tuple):
        return {"stroke_limit": None, "tyre_rows": None}
    limit = STROKE_LIMIT if stroke_limit is None else stroke_limit
    if isinstance(limit, list):
        limit = tuple(limit)
    return {"stroke_limit": limit, "tyre_rows": TYRE_ROWS[0] if tyre_rows is None else tyre_rows}


def solve_settings(plant, stroke_limit, tyre_rows, rho, margin, solver="clarabel", **more) -> dict:
    """The settings every design records: how the plant's z2 was normalised
    (:func:`normalisation`), rho, the strictness margin, the solver, and ``more`` by argument
    name."""
    return {
        **normalisation(plant, stroke_limit, tyre_rows),
        "rho": rho,
        **more,
        "margin": margin,
        "solver": solver,
    }


def rule_plants(model, mass_ranges, rules, stroke_limit, tyre_rows, force_scale):
    """The T-S vertex plants of ``mass_ranges`` and their common scaling (the nominal model's
    constraint ranges, the force by ``force_scale``): (plants, scaling, scaled plants)."""
    force_scale = positive(force_scale, "force_scale")
    around_the_car(model, mass_ranges)
    plants = [
        v.state_space(stroke_limit, tyre_rows=tyre_rows)
        for v in fuzzy_vertices(model, mass_ranges, rules)
    ]
    nominal = model.state_space(stroke_limit, tyre_rows=tyre_rows)
    constrained_states([nominal], "model")
    scaling = Scaling.for_constraints(nominal.C2, force_scale)
    scaled = [scaling.plant(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in plants]
    return plants, scaling, scaled


ZERO_DELAY_ADVICE = (
    "Theorems 3.1/3.2 split [0, delay_min] into partitions of positive length, so they need "
    "0 < delay_min; a delay from 0 (0 <= d(t) <= delay_max) is certified by "
    "fuzzy_state_feedback (Corollary 5.2) or, with a measurement, output_feedback(delay_max=...) "
    "(Theorem 3.4)"
)
"""What a zero delay_min of a delay-partitioned design is told."""


def delay_interval(delay_min, delay_max) -> tuple[float, float]:
    """(delay_min, delay_max): 0 < delay_min <= delay_max, s."""
    low = number(delay_min, "delay_min", SettingsError, non_negative=True)
    if low == 0:
        raise SettingsError(f"delay_min: expected a positive delay (s), got 0: {ZERO_DELAY_ADVICE}")
    low = positive(low, "delay_min")
    high = positive(delay_max, "delay_max")
    if high < low:
        raise SettingsError(
            f"delay_min, delay_max: expected 0 < delay_min <= delay_max (s), got {low} > {high}"
        )
    return low, high


def delay_rate(delay_max, mu) -> tuple[float, float]:
    """(delay_max, mu): a positive delay bound (s) and a bound 0 <= mu < 1 on d'(t)."""
    d_bar = positive(delay_max, "delay_max")
    mu = number(mu, "mu", SettingsError, non_negative=True)
    if not mu < 1:
        raise SettingsError(f"mu: expected a number in [0, 1) (the bound on d'(t)), got {mu}")
    return d_bar, mu
