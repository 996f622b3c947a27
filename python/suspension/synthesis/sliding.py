"""The sliding-surface gains of Theorem 6.1 over the T-S rule vertices, and the surface G.

For the sliding motion (6.6), x' = sum_i sum_j h_i h_j (A_i + B_i K_j) x + B_1i w, with
Pb = P^-1 and Kb_j = K_j Pb::

  (6.8)  Psi_ii < 0,   (6.9)  Psi_ij + Psi_ji < 0 (i < j),
  (6.10) [-Pb, sqrt(rho) Pb {C2i}_q^T; *, -1] < 0   (every vertex i and constraint q),
  Psi_ij = [sym(A_i Pb + B_i Kb_j), B1_i, Pb C1_i^T + Kb_j^T D1_i^T; *, -gamma^2 I, 0; *, *, -I].

G must make G B_i nonsingular and G B1_i = 0 at every vertex (6.18).

The problem has no force constraint and its infimum is approached with unbounded gains; the
strictness margin keeps the optimum finite (gains of order 1e6-1e7 on the thesis's case).
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from ..analysis import state_feedback_hinf_norm
from ..errors import SettingsError
from ._common import positive, rule_plants, solve_settings
from .design import Design, analysis_of, verified_design, verifier
from .lmi import (
    MARGIN,
    RHO,
    Verification,
    as_matrix,
    output_constraint,
    solve,
    strictly_negative,
)


def _psi(v, Pb, Kb_j, g, xp):
    """Psi_ij of vertex i's plant ``v`` with rule j's gain variable."""
    A, B, B1, C1, D1, _ = v
    nw, nz = B1.shape[1], C1.shape[0]
    bmat = cp.bmat if xp is cp else np.block
    return bmat(
        [
            [A @ Pb + Pb @ A.T + B @ Kb_j + Kb_j.T @ B.T, B1, Pb @ C1.T + Kb_j.T @ D1.T],
            [B1.T, -g * np.eye(nw), np.zeros((nw, nz))],
            [C1 @ Pb + D1 @ Kb_j, np.zeros((nz, nw)), -np.eye(nz)],
        ]
    )


def _blocks(vertices, Pb, Kb, g, rho, xp):
    bmat = cp.bmat if xp is cp else np.block
    r = len(vertices)
    out = {}
    for i in range(r):
        out[f"(6.8) Psi_{i + 1}{i + 1}"] = _psi(vertices[i], Pb, Kb[i], g, xp)
        for j in range(i + 1, r):
            out[f"(6.9) Psi_{i + 1}{j + 1} + Psi_{j + 1}{i + 1}"] = _psi(
                vertices[i], Pb, Kb[j], g, xp
            ) + _psi(vertices[j], Pb, Kb[i], g, xp)
        C2 = vertices[i][5]
        for q in range(C2.shape[0]):
            cq = C2[q : q + 1, :]
            out[f"(6.10) vertex {i + 1} constraint {q + 1}"] = output_constraint(bmat, Pb, cq, rho)
    return out


def check_surface(G, vertex_plants, tol=1e-9) -> None:
    """(6.18): G B_i nonsingular and G B1_i = 0 at every vertex, or a SettingsError.

    Parameters
    ----------
    G : array_like
        The surface matrix, shape (inputs, states).
    vertex_plants : sequence of StateSpace
        The rule vertices.
    tol : float
        ``|G B1_i| <= tol`` max(1, ``|G|``) counts as zero.
    """
    for i, ss in enumerate(vertex_plants):
        gb, gb1 = G @ ss.B, G @ ss.B1
        if np.max(np.abs(gb1)) > tol * max(1.0, np.max(np.abs(G))):
            raise SettingsError(f"G: G B1_{i + 1} = {gb1.tolist()} is not zero, as (6.18) needs")
        if abs(np.linalg.det(gb)) <= 1e-12 * np.max(np.abs(gb)) ** gb.shape[0]:
            raise SettingsError(f"G: G B_{i + 1} is singular; (6.18) needs it nonsingular")


def default_surface(model, vertex_plants) -> np.ndarray:
    """The sliding surface used when none is given, computed from the car's own vertices:
    G = B^T (I - W W^+) with B the vertices' mean input matrix and W every vertex's B1 side by
    side, scaled to a largest entry of one: G B1_i = 0 at every vertex as (6.18) needs, and
    G B_i near B^T (I - W W^+) B, positive definite (nonsingular, of the sign that satisfies
    the reaching condition) wherever the force reaches states the road does not. The thesis's
    printed surface (6.18) belongs to its own half car; its reproduction passes it, sign
    reversed, as ``G`` (docs/reproduction.md).

    Parameters
    ----------
    model : QuarterCar, HalfCar or FullCar
        The nominal car.
    vertex_plants : sequence of StateSpace
        The rule vertices.
    """
    B = np.mean([ss.B for ss in vertex_plants], axis=0)
    W = np.hstack([ss.B1 for ss in vertex_plants])
    G = B.T @ (np.eye(B.shape[0]) - W @ np.linalg.pinv(W))
    return G / np.max(np.abs(G))


_PARAMETERS = """
    plant : QuarterCar or HalfCar
        The nominal car.
    mass_ranges : dict
        Each premise mass and its (min, max), kg: the T-S vertices (Table 6.1 for three).
    G : array_like, optional
        The surface matrix, checked against (6.18). By default :func:`default_surface`,
        computed from the car's vertices, of the sign that satisfies the reaching condition so
        that the designed law (``controller()``) reaches the surface (the LMIs, and so the
        gains and gamma, do not depend on G).
    rho : float
        The level of the ellipsoid on which ``|z2_q| <= 1`` is certified.
    stroke_limit, tyre_rows
        Normalise the car's z2, as in ``HalfCar.state_space`` (default 0.08 m and 'physical';
        Section 6.4 uses 0.1 m).
    rules : sequence of sequence of int, optional
        The rule table, as in :class:`~suspension.FuzzyStateFeedback`.
    force_scale : float
        Rescales the force for the solver only, N.
    margin : float
        The strictness margin of every LMI in scaled units."""


def sliding_mode_design(
    plant,
    mass_ranges: dict,
    *,
    G=None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    rules=None,
    force_scale: float = 1e3,
    margin: float = MARGIN,
) -> Design:
    return _theorem_6_1(
        plant, None, mass_ranges, G, rho, stroke_limit, tyre_rows, rules, force_scale, margin
    )


sliding_mode_design.__doc__ = (
    """Theorem 6.1: the rule gains K_j of the sliding motion (6.6) minimising gamma with
    ``|z2_q| <= 1`` over the T-S vertices of the mass ranges, and the surface G checked against
    (6.18).

    Parameters
    ----------"""
    + _PARAMETERS
    + """

    Returns
    -------
    Design
        ``K`` one gain per rule; ``certificate["G"]`` the surface. ``controller()`` is the
        sliding-mode law (6.17) over them.

    Notes
    -----
    Section 6.4: the half car with m_s in [621, 759], m_uf in [39.6, 40.4], m_ur in
    [44.55, 45.45] kg, z_max = 0.1 m (thesis gamma 5.8483, computed with the printed tyre
    rows: ``tyre_rows="printed"``).
    """
)


def analyze_sliding_mode_design(
    plant,
    gains,
    mass_ranges: dict,
    *,
    G=None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    rules=None,
    force_scale: float = 1e3,
    margin: float = MARGIN,
) -> Design:
    return _theorem_6_1(
        plant, gains, mass_ranges, G, rho, stroke_limit, tyre_rows, rules, force_scale, margin
    )


analyze_sliding_mode_design.__doc__ = (
    """Theorem 6.1 as an analysis: the smallest gamma that (6.8)-(6.10) certify for given rule
    gains K_j of the sliding motion (6.6), linear in P-bar once K-bar_j = K_j P-bar.

    Parameters
    ----------
    gains : sequence of array_like
        One gain per rule, each of shape (inputs, states)."""
    + _PARAMETERS
    + """

    Returns
    -------
    Design

    Examples
    --------
    Section 6.4's printed gains::

        analyze_sliding_mode_design(HalfCar(), thesis.K_6_4, thesis.RANGES_6_4,
                                    stroke_limit=0.1, tyre_rows="printed")
    """
)


def _theorem_6_1(
    model, gains, mass_ranges, G, rho, stroke_limit, tyre_rows, rules, force_scale, margin
) -> Design:
    plants, scaling, scaled = rule_plants(
        model, mass_ranges, rules, stroke_limit, tyre_rows, force_scale
    )
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    G = default_surface(model, plants) if G is None else as_matrix(G, "G")
    if G.shape != plants[0].B.T.shape:
        raise SettingsError(f"G: expected shape {plants[0].B.T.shape}, got {G.shape}")
    check_surface(G, plants)
    n, m = plants[0].B.shape
    Pb = cp.Variable((n, n), symmetric=True)
    if gains is None:
        Kb = [cp.Variable((m, n)) for _ in plants]
    else:
        if not isinstance(gains, list | tuple) or len(gains) != len(plants):
            raise SettingsError(f"gains: expected {len(plants)} gain matrices, one per rule")
        gains = [as_matrix(k, f"gains[{i}]", (m, n)) for i, k in enumerate(gains)]
        Kb = [scaling.gain_in(k) @ Pb for k in gains]
    g = cp.Variable(nonneg=True)
    what = "Theorem 6.1 sliding surface" if gains is None else "Theorem 6.1 analysis"
    constraints = [Pb >> margin * np.eye(n)]
    constraints += strictly_negative(_blocks(scaled, Pb, Kb, g, rho, cp).values(), margin)
    solved = solve(cp.Problem(cp.Minimize(g), constraints), what)
    T = scaling.T
    pb = T @ Pb.value @ T
    if gains is None:
        pb_inv_s = np.linalg.inv(Pb.value)
        gains = [scaling.gain_back(k.value @ pb_inv_s) for k in Kb]
    return verified_design(
        "Theorem 6.1",
        solved,
        what,
        K=gains,
        gamma=math.sqrt(g.value),
        plant=model,
        settings={
            "mass_ranges": dict(mass_ranges),
            "rules": None if rules is None else [list(r) for r in rules],
            "G": G,
            "u_max": None,
            **solve_settings(model, stroke_limit, tyre_rows, rho, margin, force_scale=force_scale),
        },
        certificate={"P": np.linalg.inv(pb), "Pbar": pb, "G": G, "g": float(g.value)},
        hinf_norm=[state_feedback_hinf_norm(p, k) for p, k in zip(plants, gains)],
    )


@verifier("Theorem 6.1")
def _verify(design: Design) -> Verification:
    """(6.8)-(6.10) rebuilt in numpy from the design's P-bar and gains at every rule vertex."""
    s, c = design.settings, design.certificate
    plants, _, _ = rule_plants(
        design.plant, s["mass_ranges"], s["rules"], s["stroke_limit"], s["tyre_rows"], 1.0
    )
    originals = [(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in plants]
    pb = c["Pbar"]
    verification = Verification()
    verification.add("Pb > 0", pb, sense="pos")
    blocks = _blocks(originals, pb, [k @ pb for k in design.K], c["g"], s["rho"], np)
    for name, M in blocks.items():
        verification.add(name, M)
    return verification


analysis_of(analyze_sliding_mode_design, "Theorem 6.1")
