"""Mass uncertainty as polytopes of vertex systems and as T-S fuzzy sector models.

A polytope takes every combination of the ends of the mass ranges (Section 3.2.3: m_uf in
40 +- 4 kg, m_ur in 45 +- 4.5 kg gives four vertices). A T-S sector model (Chapters 5, 6) has
one local model per fuzzy rule, at the rule's vertex of the premise ranges (membership 0: the
smallest mass, 1: the largest), in the order of Table 5.1 or 6.1. Both take ``mass_ranges``, a
dict of each uncertain mass and its (min, max) in kg.
"""

from __future__ import annotations

import itertools

import numpy as np

from ._validate import integer
from ._validate import seed as checked_seed
from .controllers import rule_base
from .errors import ModelError
from .models import Car, StateSpace


def _vertex_model(plant: Car, masses: dict) -> Car:
    """``plant`` with the vertex ``masses``; ModelError naming ``mass_ranges`` when the core
    refuses the vertex car (its derived quantities out of any physical scale)."""
    params = plant.params
    params.update(masses)
    try:
        return type(plant)(**params)
    except ModelError as e:
        shown = ", ".join(f"{name} = {m:g} kg" for name, m in masses.items())
        raise ModelError(f"mass_ranges: the vertex {shown} gives no usable car: {e}") from None


def _mass_ranges(plant, mass_ranges: dict) -> list[tuple[str, float, float]]:
    if not isinstance(plant, Car):
        raise ModelError(
            "plant: mass ranges need a car with masses (QuarterCar, HalfCar, FullCar), got "
            f"{type(plant).__name__}"
        )
    if not isinstance(mass_ranges, dict) or not mass_ranges:
        raise ModelError(
            "mass_ranges: expected a dict of mass ranges in kg, e.g. {'m_uf': (36, 44)}"
        )
    out = []
    for name, rng in mass_ranges.items():
        if name not in plant.mass_names:
            raise ModelError(
                f"mass_ranges: {name!r} is not a mass of {type(plant).__name__} "
                f"({', '.join(plant.mass_names)})"
            )
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError) as e:
            raise ModelError(f"mass_ranges[{name!r}]: expected (min, max), got {rng!r}") from e
        if not (0 < lo <= hi):
            raise ModelError(f"mass_ranges[{name!r}]: expected 0 < min <= max, got ({lo}, {hi})")
        out.append((name, lo, hi))
    return out


def polytope_vertices(plant: Car, mass_ranges: dict) -> list[Car]:
    """The 2^k vertex cars of the k mass ranges (each combination of range ends).

    Parameters
    ----------
    plant : QuarterCar, HalfCar or FullCar
        The nominal car; the masses not in ``mass_ranges`` keep its values.
    mass_ranges : dict
        Each uncertain mass and its (min, max), kg.

    Returns
    -------
    list of Car
        The vertex cars, in the order of the ranges' product.
    """
    ranges = _mass_ranges(plant, mass_ranges)
    return [
        _vertex_model(plant, {name: (lo, hi)[which] for (name, lo, hi), which in zip(ranges, ends)})
        for ends in itertools.product((0, 1), repeat=len(ranges))
    ]


def polytope(
    plant: Car, mass_ranges: dict, stroke_limit=None, tyre_rows: str | None = None
) -> list[StateSpace]:
    """The vertex StateSpaces of the polytope of mass ranges.

    Parameters
    ----------
    plant, mass_ranges
        As in :func:`polytope_vertices`.
    stroke_limit, tyre_rows
        Normalise each vertex's z2, as in ``QuarterCar.state_space``.

    Returns
    -------
    list of StateSpace
        The vertex plants.
    """
    return [
        v.state_space(stroke_limit, tyre_rows=tyre_rows)
        for v in polytope_vertices(plant, mass_ranges)
    ]


def fuzzy_vertices(plant: Car, mass_ranges: dict, rules=None) -> list[Car]:
    """One local car per T-S rule, at the rule's vertex of the premise mass ranges.

    Parameters
    ----------
    plant : QuarterCar, HalfCar or FullCar
        The nominal car.
    mass_ranges : dict
        Each premise mass and its (min, max), kg.
    rules : sequence of sequence of int, optional
        The rule table (Table 5.1 for two premises, Table 6.1 for three by default), as in
        :class:`suspension.FuzzyStateFeedback`.

    Returns
    -------
    list of Car
        One car per rule.
    """
    spec = rule_base(mass_ranges, rules, False, plant)
    names = plant.mass_names
    return [
        _vertex_model(
            plant,
            {
                names[index]: (lo, hi)[which]
                for (index, lo, hi), which in zip(spec["premises"], rule)
            },
        )
        for rule in spec["rules"]
    ]


def fuzzy_model(
    plant: Car,
    mass_ranges: dict,
    rules=None,
    stroke_limit=None,
    tyre_rows: str | None = None,
) -> list[StateSpace]:
    """The local StateSpaces of the T-S sector model (Tables 5.1 and 6.1 by default).

    Parameters
    ----------
    plant, mass_ranges, rules
        As in :func:`fuzzy_vertices`.
    stroke_limit, tyre_rows
        Normalise each local model's z2, as in ``QuarterCar.state_space``.

    Returns
    -------
    list of StateSpace
        One plant per rule.
    """
    return [
        v.state_space(stroke_limit, tyre_rows=tyre_rows)
        for v in fuzzy_vertices(plant, mass_ranges, rules)
    ]


SAMPLED_PLANTS_MAX = 10**6
"""The most plants :func:`sampled_plants` draws in one call (each a StateSpace of a few KiB)."""


def sampled_plants(
    plant: Car,
    mass_ranges: dict,
    count: int,
    seed: int = 0,
    stroke_limit=None,
    tyre_rows: str | None = None,
) -> list[StateSpace]:
    """StateSpaces with each mass of ``mass_ranges`` drawn uniformly in its range, for Monte
    Carlo over the polytope's interior (``synthesis.certified_bound_samples``).

    Parameters
    ----------
    plant, mass_ranges
        As in :func:`polytope_vertices`.
    count : int
        How many plants, 1 to :data:`SAMPLED_PLANTS_MAX`.
    seed : int
        The seed of numpy's default generator (0 to 2^64 - 1): the same seed gives the same
        plants.
    stroke_limit, tyre_rows
        Normalise each plant's z2, as in ``QuarterCar.state_space``.

    Returns
    -------
    list of StateSpace
        The sampled plants.
    """
    ranges = _mass_ranges(plant, mass_ranges)
    count = integer(count, "count", ModelError, low=1, high=SAMPLED_PLANTS_MAX)
    rng = np.random.default_rng(checked_seed(seed, "seed", ModelError))
    draws = rng.uniform(
        [lo for _, lo, _ in ranges], [hi for _, _, hi in ranges], (count, len(ranges))
    )
    return [
        _vertex_model(plant, {name: float(v) for (name, _, _), v in zip(ranges, row)}).state_space(
            stroke_limit, tyre_rows=tyre_rows
        )
        for row in draws
    ]
