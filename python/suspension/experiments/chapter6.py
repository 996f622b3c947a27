"""Chapter 6: adaptive sliding-mode control of the half car over a T-S model of its masses
(Section 6.4): the surface gains of Theorem 6.1, and the bump responses, the sliding variable
s(t) and the adaptive estimate delta_hat(t) for the two mass settings (Figs 6.4-6.15)."""

from __future__ import annotations

import time

import numpy as np

from .. import thesis as T
from ..analysis import lqr_baseline
from ..controllers import Passive, SlidingMode, StateFeedback
from ..models import HalfCar
from ..roads import Bump
from ..sim import simulate
from ..synthesis import analyze_sliding_mode_design, sliding_mode_design
from .base import (
    LQR_LABEL,
    ChapterResult,
    Figure,
    Panel,
    Series,
    add_run,
    gamma_of,
    response_summary,
)
from .store import designed_all

Z_MAX = 0.1
BUMP = Bump(0.1, 2.5, 20.0)
"""(6.19): A = 0.1 m, L = 2.5 m, V = 20 km/h; the rear wheel a wheelbase later."""
SETTINGS = {
    "first": (dict(m_s=700.0, m_uf=40.4, m_ur=45.0), 4),
    "second": (dict(m_s=650.0, m_uf=40.0, m_ur=45.2), 10),
}
"""The two mass settings of Section 6.4 and the number of their first figure."""
PRINTED_ROWS = dict(stroke_limit=Z_MAX, tyre_rows="printed")
SURFACE = dict(G=-T.SURFACE_6_18)
"""The thesis's surface (6.18), sign reversed to satisfy the reaching condition
(docs/reproduction.md): the thesis's half car's, given to its designs."""
"""Theorem 6.1's settings as the thesis computed it: |z2| <= 1 at z_max, the printed tyre rows."""
X0 = np.array([0.0, 0.0, 0.0, 0.0, 1e-3, -5e-4, 0.0, 0.0])
"""A small initial body velocity, so that s(0) != 0 and the reaching phase shows."""


def _panels(runs: dict, group: str, names, ylabel_suffix: str = "", limits=None) -> list[Panel]:
    first = next(iter(runs.values()))
    out = []
    for k, name in enumerate(first.names[group] if names is None else names):
        out.append(
            Panel(
                name.replace("_", " ") + ylabel_suffix,
                [Series(label, r.t, getattr(r, group)[:, k]) for label, r in runs.items()],
                limits=limits,
            )
        )
    return out


def run(quick: bool = False, seed: int = 2026) -> ChapterResult:
    """Section 6.4: the Theorem 6.1 designs and gammas and the bump responses of the
    adaptive sliding-mode law at both mass settings (Figs 6.4-6.15).

    Parameters
    ----------
    quick : bool
        Unused: the chapter has no Monte Carlo (the runner's common signature).
    seed : int
        Unused, as ``quick``.

    Returns
    -------
    ChapterResult
    """
    start = time.perf_counter()
    res = ChapterResult(
        "6",
        "Adaptive sliding-mode control over a T-S model of the masses",
        doc="Chapter 6: notes (values in the generated section)",
    )
    res.gammas += _gammas()
    res.notes.append(
        "The simulations use the thesis's printed gains K_1..K_8 (our synthesis reaches its "
        "unattained infimum with gains of order 1e9-1e10), the law (6.17) with sgn(s) "
        "(lambda = 0.5, eta = 0.1), the actuator nonlinearity g(x) = [0.5 x1, 0.5 x2], and the "
        "surface -G: the printed G of (6.18) makes G B_i negative definite, so the law drives "
        "s away from zero (docs/reproduction.md). A small initial body velocity makes s(0) "
        "nonzero, so that the reaching phase of Figs 6.8/6.14 shows."
    )
    ctrl = SlidingMode(T.K_6_4, T.RANGES_6_4, -T.SURFACE_6_18, 0.5, 0.1)
    summary = {}
    for masses, first in SETTINGS.values():
        summary.update(_setting(res, ctrl, masses, first))
    res.tables.append(
        response_summary(
            "table_6_bump",
            "Bump responses (Figs 6.4-6.15): peaks, RMS and W_k",
            summary,
            note="no force limit in Theorem 6.1: constraints_met checks |z2| <= 1 only",
        )
    )
    res.seconds = time.perf_counter() - start
    return res


def _gammas() -> list:
    """Theorem 6.1 with the printed and the physical tyre rows, and its analysis of the
    printed gains, each beside the thesis's gamma."""
    design, printed, physical = designed_all(
        [
            (sliding_mode_design, (HalfCar(), T.RANGES_6_4), {**PRINTED_ROWS, **SURFACE}),
            (
                analyze_sliding_mode_design,
                (HalfCar(), T.K_6_4, T.RANGES_6_4),
                {**PRINTED_ROWS, **SURFACE},
            ),
            (sliding_mode_design, (HalfCar(), T.RANGES_6_4), dict(stroke_limit=Z_MAX, **SURFACE)),
        ]
    )
    return [
        gamma_of(
            "Theorem 6.1 (printed tyre rows k_s/F)",
            T.GAMMA_6_4,
            design,
            "no force constraint: the infimum is approached with unbounded gains",
        ),
        gamma_of("Theorem 6.1 analysis of the printed K_1..K_8", T.GAMMA_6_4, printed),
        gamma_of(
            "Theorem 6.1 (physical tyre rows k_t/F)",
            T.GAMMA_6_4,
            physical,
            "a different problem: the thesis computed with the printed rows k_s/F of (2.17)",
            doc="Models (Chapter 2)",
        ),
    ]


DURATION = 3.0
"""The length of Section 6.4's bump runs, s."""


def _setting(res: ChapterResult, ctrl, masses: dict, first: int) -> dict:
    """The bump runs at one mass setting and their six figures, numbered from ``first``, into
    ``res``; returns the runs by label, for the summary table."""
    car = HalfCar(**masses)
    common = dict(stroke_limit=Z_MAX, actuator_nonlinearity=T.NONLINEARITY_6_4)
    runs = {
        "passive": simulate(car, Passive(), BUMP, DURATION, x0=X0, stroke_limit=Z_MAX),
        "sliding mode": simulate(car, ctrl, BUMP, DURATION, x0=X0, **common),
    }
    # the LQR baseline on these masses, |u| weighted against 2000 N, with the same g(x)
    lqr = StateFeedback(lqr_baseline(car.state_space(Z_MAX), 2000.0))
    add_run(
        runs,
        LQR_LABEL,
        lambda c=car, k=lqr, o=common: simulate(c, k, BUMP, DURATION, x0=X0, **o),
        res.notes,
    )
    where = ", ".join(f"{k} = {v:g} kg" for k, v in masses.items())
    for k, (title, panels) in enumerate(_figures(runs)):
        n = first + k
        res.figures.append(Figure(f"fig_6_{n}", f"Fig. 6.{n}: {title} ({where})", panels))
    return {f"{where}, {label}": run for label, run in runs.items()}


def _figures(runs: dict) -> list[tuple[str, list[Panel]]]:
    """(title, panels) of the six figures of one mass setting."""
    sm = runs["sliding mode"]
    z2 = _panels(runs, "z2", None, limits=(1.0,))
    return [
        ("heave and pitch accelerations", _panels(runs, "z1", None, " (m/s^2)")),
        ("front and rear suspension stroke ratios", z2[:2]),
        ("front and rear tyre load ratios", z2[2:]),
        (
            "front and rear actuator forces",
            _panels({"sliding mode": sm}, "u_applied", None, " (N)"),
        ),
        (
            "sliding variable s(t)",
            [Panel("s(t)", [Series(f"s_{k + 1}", sm.t, sm.s[:, k]) for k in range(2)])],
        ),
        (
            "adaptive parameter delta_hat(t)",
            [Panel("delta_hat", [Series("delta_hat", sm.t, sm.delta_hat)])],
        ),
    ]
