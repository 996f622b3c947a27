"""Constrained H-infinity state feedback: Corollary 4.2 (synthesis) and Corollary 4.1 (analysis).

For x' = (A + B K) x + B1 w, z1 = (C1 + D1 K) x, z2 = C2 x, with x^T P x < rho under
||w||_2^2 <= (rho - V(0)) / gamma^2:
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
from ..errors import SettingsError
from ..models import StateSpace, _Vehicle
from .design import Design
from .lmi import (
    MARGIN,
    Scaling,
    Verification,
    as_matrix,
    check_verified,
    output_constraint,
    solve,
    strictly_negative,
)


def plant_of(plant, stroke_limit=None, tyre_rows="physical") -> StateSpace:
    """A StateSpace from a model (with its stroke limit) or a StateSpace itself."""
    if isinstance(plant, StateSpace):
        return plant
    if isinstance(plant, _Vehicle):
        return plant.state_space(
            0.08 if stroke_limit is None else stroke_limit, tyre_rows=tyre_rows
        )
    raise SettingsError(f"plant: expected a vehicle model or a StateSpace, got {plant!r}")


def rule_plants(model, ranges, rules, stroke_limit, tyre_rows, force_scale):
    """The T-S vertex plants of ``ranges`` and their common scaling (the nominal model's
    constraint ranges, the force by ``force_scale``): (plants, scaling, scaled plants)."""
    from ..uncertainty import fuzzy_vertices

    if not isinstance(model, _Vehicle):
        raise SettingsError(f"model: expected a vehicle model, got {model!r}")
    plants = [
        v.state_space(stroke_limit, tyre_rows=tyre_rows)
        for v in fuzzy_vertices(model, ranges, rules)
    ]
    nominal = model.state_space(stroke_limit, tyre_rows=tyre_rows)
    scaling = Scaling.for_constraints(nominal.C2, force_scale)
    scaled = [scaling.plant(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in plants]
    return plants, scaling, scaled


def _positive(value, name) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as e:
        raise SettingsError(f"{name}: expected a positive number, got {value!r}") from e
    if not (math.isfinite(v) and v > 0):
        raise SettingsError(f"{name}: expected a positive number, got {value!r}")
    return v


def _lmis(A, B, B1, C1, D1, C2, Pb, Kb, g, u_max, rho, xp):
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
        blocks["(4.31) force"] = bmat(
            [
                [-(u_max**2) * Pb, math.sqrt(rho) * Kb.T],
                [math.sqrt(rho) * Kb, -eye(m)],
            ]
        )
    for q in range(C2.shape[0]):
        cq = C2[q : q + 1, :]
        blocks[f"(4.32) constraint {q + 1}"] = output_constraint(bmat, Pb, cq, rho)
    return blocks


def _corollary_4(ss, K, u_max, rho, margin, what, theorem) -> Design:
    """Solves (4.30)-(4.32) in scaled units for the gain (K None) or, for a fixed K, for the
    certificate only; transforms back, verifies and returns the Design."""
    scaling = Scaling.for_constraints(ss.C2, u_max or 1.0)
    A, B, B1, C1, D1, C2 = scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    n, m = B.shape
    Pb = cp.Variable((n, n), symmetric=True)
    Kb = cp.Variable((m, n)) if K is None else scaling.gain_in(K) @ Pb
    g = cp.Variable(nonneg=True)
    u_scaled = None if u_max is None else 1.0
    blocks = _lmis(A, B, B1, C1, D1, C2, Pb, Kb, g, u_scaled, rho, cp)
    constraints = [Pb >> margin * np.eye(n), *strictly_negative(blocks.values(), margin)]
    solved = solve(cp.Problem(cp.Minimize(g), constraints), what)
    # back to original units: Pb = T Pb_s T, K = u_scale K_s T^-1 with K_s = Kb_s Pb_s^-1
    T = scaling.T
    pb = T @ Pb.value @ T
    if K is None:
        K = scaling.gain_back(Kb.value @ np.linalg.inv(Pb.value))
    verification = Verification()
    verification.add("Pb > 0", pb, sense="pos")
    for name, M in _lmis(
        ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, pb, K @ pb, g.value, u_max, rho, np
    ).items():
        verification.add(name, M)
    check_verified(verification, what, solved.status)
    return Design(
        theorem=theorem,
        K=K,
        gamma=math.sqrt(g.value),
        certificate={"P": np.linalg.inv(pb), "Pbar": pb},
        status=solved.status,
        compile_time=solved.compile_time,
        solve_time=solved.solve_time,
        verification=verification,
        hinf_norm=state_feedback_hinf_norm(ss, K),
        settings={"u_max": u_max, "rho": rho, "scaling": scaling.states.tolist()},
    )


def state_feedback(
    plant,
    *,
    u_max: float,
    rho: float = 1.0,
    stroke_limit=None,
    tyre_rows: str = "physical",
    margin: float = MARGIN,
) -> Design:
    """Corollary 4.2: the state feedback u = K x minimising gamma with |z2_q| <= 1 and
    |u| <= u_max (N) for disturbances of energy up to rho / gamma^2.

    ``plant`` is a model (``stroke_limit`` normalises its C2) or a StateSpace. Section 4.4:
    ``state_feedback(QuarterCar(), u_max=1500, stroke_limit=0.08)`` (thesis gamma 8.1706).
    Raises SynthesisError when no gain meets the limits.
    """
    ss = plant_of(plant, stroke_limit, tyre_rows)
    u_max = _positive(u_max, "u_max")
    rho = _positive(rho, "rho")
    return _corollary_4(
        ss, None, u_max, rho, margin, "Corollary 4.2 state feedback", "Corollary 4.2"
    )


def analyze_state_feedback(
    plant,
    K,
    *,
    u_max: float | None = None,
    rho: float = 1.0,
    stroke_limit=None,
    tyre_rows: str = "physical",
    margin: float = MARGIN,
) -> Design:
    """Corollary 4.1: the smallest gamma that (4.24)-(4.26) certify for a given gain K (the
    force LMI (4.25) only when ``u_max`` is given), solved and verified in the congruent form
    (4.30)-(4.32) with Pb = P^-1 and Kb = K Pb, which is linear in Pb for a fixed K. Raises
    SynthesisError when K cannot be certified (for example an unstable closed loop)."""
    ss = plant_of(plant, stroke_limit, tyre_rows)
    n, m = ss.B.shape
    K = as_matrix(K, "K", (m, n))
    rho = _positive(rho, "rho")
    u = None if u_max is None else _positive(u_max, "u_max")
    return _corollary_4(ss, K, u, rho, margin, "Corollary 4.1 analysis", "Corollary 4.1")
