"""Constrained H-infinity state feedback: Corollary 4.2 (synthesis) and Corollary 4.1 (analysis).

For x' = (A + B K) x + B1 w, z1 = (C1 + D1 K) x, z2 = C2 x, with x^T P x < rho under
||w||_2^2 <= (rho - V(0)) / gamma^2::

  (4.30)  [sym(A Pb + B Kb), B1, Pb C1^T + Kb^T D1^T; *, -gamma^2 I, 0; *, *, -I] < 0
  (4.31)  [-u_max^2 Pb, sqrt(rho) Kb^T; *, -I] < 0        (force |u| <= u_max)
  (4.32)  [-Pb, sqrt(rho) Pb {C2}_q^T; *, -1] < 0           (each |z2_q| <= 1)

with Pb = P^-1, Kb = K Pb; the analysis LMIs (4.24)-(4.26) are the same in P for a given K.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from ..analysis import state_feedback_hinf_norm
from ._common import plant_of, positive, solve_settings
from .design import Design, analysis_of, verified_design, verifier
from .lmi import (
    MARGIN,
    RHO,
    Scaling,
    Verification,
    as_matrix,
    force_constraint,
    output_constraint,
    solve,
    strictly_negative,
)


def corollary_4_1_blocks(A, B, B1, C1, D1, C2, Pb, Kb, g, u_max, rho, xp):
    """The blocks of (4.30)-(4.32); ``xp`` is numpy or cvxpy (bmat)."""
    n, m = B.shape
    nw, nz = B1.shape[1], C1.shape[0]
    bmat = xp.bmat if xp is cp else np.block
    eye = np.eye
    zeros = np.zeros
    perf = bmat(
        [
            [A @ Pb + Pb @ A.T + B @ Kb + Kb.T @ B.T, B1, Pb @ C1.T + Kb.T @ D1.T],
            [B1.T, -g * eye(nw), zeros((nw, nz))],
            [C1 @ Pb + D1 @ Kb, zeros((nz, nw)), -eye(nz)],
        ]
    )
    blocks = {"(4.30) performance": perf}
    if u_max is not None:
        blocks["(4.31) force"] = force_constraint(bmat, Pb, Kb, u_max, rho)
    for q in range(C2.shape[0]):
        cq = C2[q : q + 1, :]
        blocks[f"(4.32) constraint {q + 1}"] = output_constraint(bmat, Pb, cq, rho)
    return blocks


def _corollary_4(ss, K, u_max, rho, margin, what, theorem, plant, settings) -> Design:
    """Solves (4.30)-(4.32) in scaled units for the gain (K None) or, for a fixed K, for the
    certificate only; transforms back, verifies and returns the Design of ``plant`` with its
    ``settings``."""
    scaling = Scaling.for_constraints(ss.C2, u_max or 1.0)
    A, B, B1, C1, D1, C2 = scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    n, m = B.shape
    Pb = cp.Variable((n, n), symmetric=True)
    Kb = cp.Variable((m, n)) if K is None else scaling.gain_in(K) @ Pb
    g = cp.Variable(nonneg=True)
    u_scaled = None if u_max is None else 1.0
    blocks = corollary_4_1_blocks(A, B, B1, C1, D1, C2, Pb, Kb, g, u_scaled, rho, cp)
    constraints = [Pb >> margin * np.eye(n), *strictly_negative(blocks.values(), margin)]
    solved = solve(cp.Problem(cp.Minimize(g), constraints), what)
    # back to original units: Pb = T Pb_s T, K = u_scale K_s T^-1 with K_s = Kb_s Pb_s^-1
    T = scaling.T
    pb = T @ Pb.value @ T
    if K is None:
        K = scaling.gain_back(Kb.value @ np.linalg.inv(Pb.value))
    return verified_design(
        theorem,
        solved,
        what,
        K=K,
        gamma=math.sqrt(g.value),
        plant=plant,
        settings=settings,
        certificate={
            "P": np.linalg.inv(pb),
            "Pbar": pb,
            "g": float(g.value),
            "scaling": scaling.states,
        },
        hinf_norm=state_feedback_hinf_norm(ss, K),
    )


@verifier("Corollary 4.1", "Corollary 4.2")
def _verify(design: Design) -> Verification:
    """(4.30)-(4.32) rebuilt from the design: Pb > 0 and each inequality in original units."""
    s, c = design.settings, design.certificate
    ss = plant_of(design.plant, s["stroke_limit"], s["tyre_rows"])
    pb = c["Pbar"]
    verification = Verification()
    verification.add("Pb > 0", pb, sense="pos")
    blocks = corollary_4_1_blocks(
        ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, pb, design.K @ pb, c["g"], s["u_max"], s["rho"], np
    )
    for name, M in blocks.items():
        verification.add(name, M)
    return verification


_PLANT_PARAMETERS = """
    plant : QuarterCar, HalfCar or StateSpace
        The plant; a car's z2 is normalised by ``stroke_limit`` and ``tyre_rows``.
    rho : float
        The level of the invariant ellipsoid x^T P x < rho: disturbances of energy up to
        (rho - V(0)) / gamma^2 keep the constraints.
    stroke_limit : float or (float, float), optional
        A car's stroke limit z_max, m (:data:`suspension.models.STROKE_LIMIT` when omitted).
    tyre_rows : {'physical', 'printed'}, optional
        A car's tyre-load rows of C2 (default 'physical').
    margin : float
        Strictness margin of every LMI in the solver's scaled units: M <= -margin I."""


def state_feedback(
    plant,
    *,
    u_max: float,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    margin: float = MARGIN,
) -> Design:
    ss = plant_of(plant, stroke_limit, tyre_rows)
    u_max = positive(u_max, "u_max")
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    settings = {"u_max": u_max, **solve_settings(plant, stroke_limit, tyre_rows, rho, margin)}
    return _corollary_4(
        ss,
        None,
        u_max,
        rho,
        margin,
        "Corollary 4.2 state feedback",
        "Corollary 4.2",
        plant,
        settings,
    )


state_feedback.__doc__ = (
    """Corollary 4.2: the state feedback u = K x minimising gamma with ``|z2_q| <= 1`` and
    ``|u| <= u_max`` for disturbances of energy up to rho / gamma^2.

    Parameters
    ----------
    u_max : float
        The actuator force limit, N."""
    + _PLANT_PARAMETERS
    + """

    Returns
    -------
    Design
        ``K`` the gain, ``gamma``, the certificate P, verified in numpy.

    Raises
    ------
    SynthesisError
        No gain meets the limits (the solver's status), or the solution fails the rebuilt
        check.

    Examples
    --------
    Section 4.4 (thesis gamma 8.1706):

    >>> from suspension import QuarterCar, synthesis
    >>> d = synthesis.state_feedback(QuarterCar(), u_max=1500, stroke_limit=0.08)
    >>> round(d.gamma, 2), d.verified
    (8.16, True)
    """
)


def analyze_state_feedback(
    plant,
    K,
    *,
    u_max: float | None = None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    margin: float = MARGIN,
) -> Design:
    ss = plant_of(plant, stroke_limit, tyre_rows)
    n, m = ss.B.shape
    K = as_matrix(K, "K", (m, n))
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    u = None if u_max is None else positive(u_max, "u_max")
    settings = {"u_max": u, **solve_settings(plant, stroke_limit, tyre_rows, rho, margin)}
    return _corollary_4(
        ss, K, u, rho, margin, "Corollary 4.1 analysis", "Corollary 4.1", plant, settings
    )


analyze_state_feedback.__doc__ = (
    """Corollary 4.1: the smallest gamma that (4.24)-(4.26) certify for a given gain K, solved
    and verified in the congruent form (4.30)-(4.32) with Pb = P^-1 and Kb = K Pb, which is
    linear in Pb for a fixed K.

    Parameters
    ----------
    K : array_like
        The gain, shape (inputs, states).
    u_max : float, optional
        The force limit, N: the force LMI (4.25) only when given."""
    + _PLANT_PARAMETERS
    + """

    Returns
    -------
    Design

    Raises
    ------
    SynthesisError
        K cannot be certified (for example an unstable closed loop).
    """
)


analysis_of(analyze_state_feedback, "Corollary 4.1", "Corollary 4.2")
