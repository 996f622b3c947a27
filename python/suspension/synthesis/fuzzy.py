"""Fuzzy PDC state feedback with an actuator delay: Corollary 5.2 (synthesis).

Closed loop (5.22): x' = sum_i sum_j h_i h_j^d [A_i x + B_i K_j x(t - d) + B1_i w], with
0 <= d(t) <= d_bar, d'(t) <= mu. With xi = [x; x(t - d); x(t - d_bar); w] and, per (i, j)::

  Phi11 = [Th11, Th12; *, -gamma^2 I] + sym([Mb, Nb - Mb, -Nb, 0]),
  Th11  = [sym(A_i Pb) + Qb + Sb, B_i Y_j, 0; *, -(1 - mu) Sb, 0; *, *, -Qb], Th12 = [B1_i; 0; 0],
  (5.26) [Phi11, sqrt(d_bar) Mb, Phi13, Phi14; *, Rb - 2 Pb, 0, 0; *, *, -I, 0; *, *, *, -Rb] < 0
  (5.27) the same with Nb,
  (5.28) [-Pb, sqrt(rho) Pb {C2i}_q^T; *, -1] < 0,
  Phi13 = [C1_i Pb, D1_i Y_j, 0, 0]^T,  Phi14 = [sqrt(d_bar) A_i Pb, sqrt(d_bar) B_i Y_j, 0,
  sqrt(d_bar) B1_i]^T,  K_j = Y_j Pb^-1.

Printed typos settled here (docs/reproduction.md): the blocks shown as zeros below the diagonal
are symmetric; the 4th diagonal block is -Rb, not -R; Phi14's first entry carries Pb (the
congruence of (5.23) by Pb gives sqrt(d_bar) Pb A_i^T). Because the delayed premise
h_j(xi(t - d)) multiplies h_i(xi(t)), all (i, j) pairs must hold, not only i <= j.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from ..analysis import delayed_hinf_norms, state_feedback_hinf_norm
from ..controllers import StateFeedback
from ..errors import SettingsError
from ._common import delay_rate, effectiveness_midpoint, positive, rule_plants, solve_settings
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
    with_margin_retry,
    with_solver_fallback,
    xi_congruence,
)


def _blocks(vertices, v, d_bar, mu, rho, xp, fault=None):
    """Every inequality of (5.26)-(5.28), or with ``fault`` = J_a of (5.16)-(5.18); numpy or
    cvxpy."""
    bmat = cp.bmat if xp is cp else np.block
    Pb, Qb, Sb, Rb, Mb, Nb, Y, g = (v[k] for k in ("Pb", "Qb", "Sb", "Rb", "Mb", "Nb", "Y", "g"))
    A0, B0, B10, C10 = vertices[0][:4]
    n, m = B0.shape
    nw, nz = B10.shape[1], C10.shape[0]
    Z = np.zeros
    sd = math.sqrt(d_bar)
    # sym([Mb, Nb - Mb, -Nb, 0]) over xi = [x, x(t-d), x(t-d_bar), w]
    cols = bmat([[Mb, Nb - Mb, -Nb, Z((3 * n + nw, nw))]])
    free = cols + cols.T
    out = {}
    for i, (A, B, B1, C1, D1, C2) in enumerate(vertices):
        for j in range(len(vertices)):
            BY = B @ Y[j]
            th = bmat(
                [
                    [A @ Pb + Pb @ A.T + Qb + Sb, BY, Z((n, n)), B1],
                    [BY.T, -(1 - mu) * Sb, Z((n, n)), Z((n, nw))],
                    [Z((n, n)), Z((n, n)), -Qb, Z((n, nw))],
                    [B1.T, Z((nw, n)), Z((nw, n)), -g * np.eye(nw)],
                ]
            )
            phi11 = th + free
            phi13 = bmat([[Pb @ C1.T], [Y[j].T @ D1.T], [Z((n, nz))], [Z((nw, nz))]])
            phi14 = bmat([[sd * Pb @ A.T], [sd * BY.T], [Z((n, n))], [sd * B1.T]])
            for k, (name, W) in enumerate((("(5.26)", Mb), ("(5.27)", Nb))):
                if fault is None:
                    out[f"{name} i={i + 1} j={j + 1}"] = bmat(
                        [
                            [phi11, sd * W, phi13, phi14],
                            [sd * W.T, Rb - 2 * Pb, Z((n, nz)), Z((n, n))],
                            [phi13.T, Z((nz, n)), -np.eye(nz), Z((nz, n))],
                            [phi14.T, Z((n, n)), Z((n, nz)), -Rb],
                        ]
                    )
                    continue
                # (5.16)/(5.17): the fault columns eps [B; 0; 0; 0 | 0 | D1 | sqrt(d) B] and
                # [0; Y^T; 0; 0 | 0 | 0 | 0], each against -eps J_a^-1
                e = v["e1" if k == 0 else "e2"][i][j]
                ja_inv = (1.0 / fault) * np.eye(m)
                phi15 = bmat([[e * B], [Z((n, m))], [Z((n, m))], [Z((nw, m))]])
                phi16 = bmat([[Z((n, m))], [Y[j].T], [Z((n, m))], [Z((nw, m))]])
                name = name.replace("(5.26)", "(5.16)").replace("(5.27)", "(5.17)")
                out[f"{name} i={i + 1} j={j + 1}"] = bmat(
                    [
                        [phi11, sd * W, phi13, phi14, phi15, phi16],
                        [sd * W.T, Rb - 2 * Pb, Z((n, nz)), Z((n, n)), Z((n, m)), Z((n, m))],
                        [phi13.T, Z((nz, n)), -np.eye(nz), Z((nz, n)), e * D1, Z((nz, m))],
                        [phi14.T, Z((n, n)), Z((n, nz)), -Rb, e * sd * B, Z((n, m))],
                        [phi15.T, Z((m, n)), e * D1.T, e * sd * B.T, -e * ja_inv, Z((m, m))],
                        [phi16.T, Z((m, n)), Z((m, nz)), Z((m, n)), Z((m, m)), -e * ja_inv],
                    ]
                )
        for q in range(C2.shape[0]):
            cq = C2[q : q + 1, :]
            label = "(5.28)" if fault is None else "(5.18)"
            out[f"{label} vertex {i + 1} constraint {q + 1}"] = output_constraint(bmat, Pb, cq, rho)
    return out


def _force_blocks(P, gains, u_max, rho, xp) -> dict:
    """|u| <= u_max for the PDC law u = sum_j h_j K_j x, {} without ``u_max``: the form of
    (4.31) for every rule, [-u_max^2 Pb, sqrt(rho) (K_j Pb)^T; *, -I] < 0 (``gains`` the K_j Pb)
    or, in P-form, [-u_max^2 P, sqrt(rho) K_j^T; *, -I] < 0 (``gains`` the K_j); the command
    is a convex combination of the rules' and the applied force m_a u, m_a <= 1, smaller."""
    if u_max is None:
        return {}
    bmat = cp.bmat if xp is cp else np.block
    return {
        f"force rule {j + 1}": force_constraint(bmat, P, k, u_max, rho) for j, k in enumerate(gains)
    }


def _fault(fault, fault_ratio) -> tuple[float, float | None]:
    """(M_a0, J_a) of an actuator effectiveness interval m_a in [lo, hi]: M_a0 = (lo + hi)/2,
    J_a = (hi - lo)/(hi + lo) (or ``fault_ratio``); J_a None without a fault or when zero."""
    if fault is None:
        return 1.0, None
    try:
        lo, hi = (float(x) for x in fault)
    except (TypeError, ValueError) as e:
        raise SettingsError(f"fault: expected (lo, hi), got {fault!r}") from e
    if not (0 < lo <= hi <= 1):
        raise SettingsError(f"fault: expected 0 < lo <= hi <= 1, got ({lo}, {hi})")
    m_a0 = effectiveness_midpoint((lo, hi))
    spread = (hi - lo) / (hi + lo)
    j_a = spread if fault_ratio is None else positive(fault_ratio, "fault_ratio")
    if not j_a < 1:
        raise SettingsError(f"fault_ratio: expected J_a < 1, got {j_a}")
    if j_a < spread * (1 - 1e-12):
        raise SettingsError(
            f"fault_ratio: expected J_a >= (hi - lo)/(hi + lo) = {spread:.6g} (M_a0 (1 +- J_a) "
            f"must cover the fault interval ({lo}, {hi})), got {j_a}"
        )
    if j_a == 0:
        j_a = None  # no uncertainty left: the nominal condition with m_a = M_a0
    return m_a0, j_a


_PARAMETERS = """
    plant : QuarterCar or HalfCar
        The nominal car (its z2 normalised by ``stroke_limit`` and ``tyre_rows``).
    mass_ranges : dict
        Each premise mass and its (min, max), kg: the T-S sector model's vertices.
    delay_max : float
        The bound 0 <= d(t) <= delay_max of the actuator delay, s (the thesis's d-bar).
    mu : float
        The bound d'(t) <= mu, in [0, 1).
    u_max : float, optional
        The actuator force limit, N: ``|u| <= u_max`` for the command (and so for the applied
        force m_a u) certified with the other limits, by an inequality of the form of (4.31)
        for every rule, which the thesis's Chapter 5 does not have; none when omitted.
    rho : float
        The level of the ellipsoid on which the limits are certified.
    stroke_limit, tyre_rows
        Normalise the car's z2, as in ``QuarterCar.state_space`` (default 0.08 m and
        'physical'; Section 5.5 uses 0.1 m).
    rules : sequence of sequence of int, optional
        The rule table, as in :class:`~suspension.FuzzyStateFeedback` (Table 5.1 for two
        premises by default).
    fault : (float, float), optional
        An actuator effectiveness interval m_a in [lo, hi]: the reliable design (Theorem 5.2)
        or analysis (Theorem 5.1).
    fault_ratio : float, optional
        J_a, by default (hi - lo)/(hi + lo) as the thesis defines it.
    force_scale : float
        Rescales the force for the solver only, N.
    margin : float
        The strictness margin of every LMI in scaled units.
    solver : {'auto', 'clarabel', 'sdpa'}
        'sdpa' needs the optional extra ``suspension[sdpa]``; 'auto' takes SDPA when installed
        and Clarabel if SDPA fails in any way (these problems have few variables and many
        inequalities, which SDPA's Schur complement solves about ten times faster:
        docs/performance.md)."""


def fuzzy_state_feedback(
    plant,
    mass_ranges: dict,
    *,
    delay_max: float,
    mu: float,
    u_max: float | None = None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    rules=None,
    fault=None,
    fault_ratio: float | None = None,
    force_scale: float = 1e4,
    margin: float = MARGIN,
    solver: str = "auto",
) -> Design:
    problem = _FuzzyProblem.build(
        plant,
        mass_ranges,
        delay_max,
        mu,
        rho,
        stroke_limit,
        tyre_rows,
        rules,
        fault,
        fault_ratio,
        force_scale,
        u_max,
    )
    margin = positive(margin, "margin")
    return with_solver_fallback(
        lambda name: with_margin_retry(lambda m: _solve(problem, m, name), margin), solver
    )


@dataclass
class _FuzzyProblem:
    """What Corollaries 5.1-5.2 and Theorems 5.1-5.2 are posed on: the T-S vertex plants (and
    their scaled form), the delay and fault settings, and how the plant was normalised."""

    model: object
    mass_ranges: dict
    plants: list
    scaling: Scaling
    scaled: list
    d_bar: float
    mu: float
    rho: float
    m_a0: float
    j_a: float | None
    stroke_limit: object
    tyre_rows: str | None
    rules: object
    fault: object
    force_scale: float
    u_max: float | None

    @classmethod
    def build(
        cls,
        model,
        mass_ranges,
        delay_max,
        mu,
        rho,
        stroke_limit,
        tyre_rows,
        rules,
        fault,
        fault_ratio,
        force_scale,
        u_max,
    ) -> _FuzzyProblem:
        """The problem of the arguments of :func:`fuzzy_state_feedback`, each checked."""
        plants, scaling, scaled = rule_plants(
            model, mass_ranges, rules, stroke_limit, tyre_rows, force_scale
        )
        d_bar, mu = delay_rate(delay_max, mu)
        rho = positive(rho, "rho")
        m_a0, j_a = _fault(fault, fault_ratio)
        return cls(
            model,
            mass_ranges,
            plants,
            scaling,
            scaled,
            d_bar,
            mu,
            rho,
            m_a0,
            j_a,
            stroke_limit,
            tyre_rows,
            rules,
            fault,
            force_scale,
            None if u_max is None else positive(u_max, "u_max"),
        )

    def settings(self, margin: float) -> dict:
        """The design's record of its settings."""
        return {
            "mass_ranges": dict(self.mass_ranges),
            "rules": None if self.rules is None else [list(r) for r in self.rules],
            "delay_max": self.d_bar,
            "mu": self.mu,
            "fault": None if self.fault is None else tuple(float(v) for v in self.fault),
            "fault_ratio": self.j_a,
            "u_max": self.u_max,
            **solve_settings(
                self.model,
                self.stroke_limit,
                self.tyre_rows,
                self.rho,
                margin,
                force_scale=self.force_scale,
            ),
        }

    @property
    def scaled_limit(self) -> float | None:
        """The force limit in the solver's force unit, None without one."""
        return None if self.u_max is None else self.u_max / self.scaling.force

    def fault_multipliers(self, v: dict, margin: float) -> list:
        """The multipliers e1, e2 of the fault terms into ``v`` (with a fault), and their
        constraints e >= margin."""
        if self.j_a is None:
            return []
        r = len(self.plants)
        for k in ("e1", "e2"):
            v[k] = [[cp.Variable(pos=True) for _ in range(r)] for _ in range(r)]
        return [e >= margin for k in ("e1", "e2") for row in v[k] for e in row]


def _solve(p: _FuzzyProblem, margin: float, solver: str) -> Design:
    """Corollary 5.2 or Theorem 5.2 at one strictness margin, solved with ``solver`` and
    verified."""
    n, m = p.plants[0].B.shape
    nw = p.plants[0].B1.shape[1]
    v = {k: cp.Variable((n, n), symmetric=True) for k in ("Pb", "Qb", "Sb", "Rb")}
    v["Mb"] = cp.Variable((3 * n + nw, n))
    v["Nb"] = cp.Variable((3 * n + nw, n))
    v["Y"] = [cp.Variable((m, n)) for _ in p.plants]
    v["g"] = cp.Variable(nonneg=True)
    what = "Corollary 5.2 fuzzy" if p.fault is None else "Theorem 5.2 reliable fuzzy"
    constraints = [v[k] >> margin * np.eye(n) for k in ("Pb", "Qb", "Sb", "Rb")]
    constraints += p.fault_multipliers(v, margin)
    blocks = _blocks(p.scaled, v, p.d_bar, p.mu, p.rho, cp, p.j_a)
    commands = [y / p.m_a0 for y in v["Y"]]  # K_j Pb
    blocks.update(_force_blocks(v["Pb"], commands, p.scaled_limit, p.rho, cp))
    constraints += strictly_negative(blocks.values(), margin)
    solved = solve(cp.Problem(cp.Minimize(v["g"]), constraints), what, solver)
    # back to original units: Pb, Qb, Sb, Rb = T X_s T; Mb = diag(T, T, T, I) Mb_s T;
    # Y_j = u_scale Y_s T (so K_j = Y_j Pb^-1 = u_scale K_s T^-1)
    T, force = p.scaling.T, p.scaling.force
    D = xi_congruence(T, 3, nw)
    orig = {k: T @ v[k].value @ T for k in ("Pb", "Qb", "Sb", "Rb")}
    orig["Mb"] = D @ v["Mb"].value @ T
    orig["Nb"] = D @ v["Nb"].value @ T
    orig["Y"] = [force * y.value @ T for y in v["Y"]]
    orig["g"] = v["g"].value
    if p.j_a is not None:
        # the congruence undoing the scaling multiplies the fault columns by u_scale
        for k in ("e1", "e2"):
            orig[k] = [[force**2 * e.value for e in row] for row in v[k]]
    gains = [y @ np.linalg.inv(orig["Pb"]) / p.m_a0 for y in orig["Y"]]
    orig["g"] = float(orig["g"])
    return verified_design(
        "Corollary 5.2" if p.fault is None else "Theorem 5.2",
        solved,
        what,
        K=gains,
        gamma=math.sqrt(orig["g"]),
        plant=p.model,
        settings={**p.settings(margin), "solver": solver},
        certificate={k: value for k, value in orig.items() if k != "Y"},
        hinf_norm=[state_feedback_hinf_norm(q, p.m_a0 * k) for q, k in zip(p.plants, gains)],
        delayed_hinf_norm=delayed_hinf_norms(
            p.plants, [StateFeedback(p.m_a0 * k) for k in gains], (p.d_bar,)
        ),
    )


fuzzy_state_feedback.__doc__ = (
    """Corollary 5.2: PDC gains K_j minimising gamma under an actuator delay 0 <= d(t) <=
    delay_max with d'(t) <= mu, with ``|z2_q| <= 1``, over the T-S vertices of the mass ranges;
    with ``fault``, Theorem 5.2's reliable gains for an actuator delivering m_a u, m_a in
    [lo, hi] (M_a0 = (lo + hi)/2, K_j = M_a0^-1 Y_j Pb^-1).

    Parameters
    ----------"""
    + _PARAMETERS
    + """

    Returns
    -------
    Design
        ``K`` one gain per rule.

    Raises
    ------
    SynthesisError
        No gains meet the conditions.

    Notes
    -----
    Section 5.5: the quarter car with m_s in [873, 1073], m_u in [104, 124] kg,
    delay_max = 10 ms, mu = 0.1, z_max = 0.1 m (thesis gamma 5.3011). It states the fault
    [0.1, 0.5] and J_a = 0.2, which contradicts the definition (0.667); the printed gamma
    28.6991 is what J_a = 0.8 gives (docs/reproduction.md).
    """
)


def _analysis_blocks(vertices, gains, v, d_bar, mu, rho, xp, fault=None):
    """Corollary 5.1's (5.23)-(5.25) for fixed rule gains, in P-form (linear in P, Q, S, R,
    M, N); with ``fault`` = J_a, Theorem 5.1's (5.8)-(5.10) for the gains M_a0 K_aj (the
    caller scales them); numpy or cvxpy."""
    bmat = cp.bmat if xp is cp else np.block
    P, Q, S, R, M, N, g = (v[k] for k in ("P", "Q", "S", "R", "M", "N", "g"))
    n = vertices[0][0].shape[0]
    nw, nz = vertices[0][2].shape[1], vertices[0][3].shape[0]
    Z = np.zeros
    sd = math.sqrt(d_bar)
    cols = bmat([[M, N - M, -N, Z((3 * n + nw, nw))]])
    free = cols + cols.T
    out = {}
    for i, (A, B, B1, C1, D1, C2) in enumerate(vertices):
        for j, K in enumerate(gains):
            PBK = P @ B @ K
            th = bmat(
                [
                    [P @ A + A.T @ P + Q + S, PBK, Z((n, n)), P @ B1],
                    [PBK.T, -(1 - mu) * S, Z((n, n)), Z((n, nw))],
                    [Z((n, n)), Z((n, n)), -Q, Z((n, nw))],
                    [B1.T @ P, Z((nw, n)), Z((nw, n)), -g * np.eye(nw)],
                ]
            )
            phi11 = th + free
            phi13 = bmat([[C1.T], [K.T @ D1.T], [Z((n, nz))], [Z((nw, nz))]])
            phi14 = bmat([[sd * A.T @ R], [sd * K.T @ B.T @ R], [Z((n, n))], [sd * B1.T @ R]])
            for k, (name, W) in enumerate((("(5.23)", M), ("(5.24)", N))):
                if fault is None:
                    out[f"{name} i={i + 1} j={j + 1}"] = bmat(
                        [
                            [phi11, sd * W, phi13, phi14],
                            [sd * W.T, -R, Z((n, nz)), Z((n, n))],
                            [phi13.T, Z((nz, n)), -np.eye(nz), Z((nz, n))],
                            [phi14.T, Z((n, n)), Z((n, nz)), -R],
                        ]
                    )
                    continue
                # (5.8)/(5.9): the fault columns [P B; 0; 0; 0 | 0 | D1 | sqrt(d) R B] and
                # [0; eps M_a0 K^T; 0; 0 | 0 | 0 | 0], each against -eps J_a^-1
                m = B.shape[1]
                e = v["e1" if k == 0 else "e2"][i][j]
                ja_inv = (1.0 / fault) * np.eye(m)
                phi15 = bmat([[P @ B], [Z((n, m))], [Z((n, m))], [Z((nw, m))]])
                phi16 = bmat([[Z((n, m))], [e * K.T], [Z((n, m))], [Z((nw, m))]])
                name = name.replace("(5.23)", "(5.8)").replace("(5.24)", "(5.9)")
                out[f"{name} i={i + 1} j={j + 1}"] = bmat(
                    [
                        [phi11, sd * W, phi13, phi14, phi15, phi16],
                        [sd * W.T, -R, Z((n, nz)), Z((n, n)), Z((n, m)), Z((n, m))],
                        [phi13.T, Z((nz, n)), -np.eye(nz), Z((nz, n)), D1, Z((nz, m))],
                        [phi14.T, Z((n, n)), Z((n, nz)), -R, sd * R @ B, Z((n, m))],
                        [phi15.T, Z((m, n)), D1.T, sd * B.T @ R, -e * ja_inv, Z((m, m))],
                        [phi16.T, Z((m, n)), Z((m, nz)), Z((m, n)), Z((m, m)), -e * ja_inv],
                    ]
                )
        label = "(5.25)" if fault is None else "(5.10)"
        out.update(_constraint_blocks(f"{label} vertex {i + 1}", P, C2, rho, bmat))
    return out


def _constraint_blocks(label: str, P, C2, rho: float, bmat) -> dict:
    """(5.25)/(5.10) of one vertex: [-P, sqrt(rho) c_q^T; *, -1] < 0 for each row c_q of C2."""
    out = {}
    for q in range(C2.shape[0]):
        cq = C2[q : q + 1, :]
        out[f"{label} constraint {q + 1}"] = bmat(
            [
                [-P, math.sqrt(rho) * cq.T],
                [math.sqrt(rho) * cq, -np.eye(1)],
            ]
        )
    return out


def analyze_fuzzy_state_feedback(
    plant,
    gains,
    mass_ranges: dict,
    *,
    delay_max: float,
    mu: float,
    u_max: float | None = None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    rules=None,
    fault=None,
    fault_ratio: float | None = None,
    force_scale: float = 1e4,
    margin: float = MARGIN,
    solver: str = "auto",
) -> Design:
    p = _FuzzyProblem.build(
        plant,
        mass_ranges,
        delay_max,
        mu,
        rho,
        stroke_limit,
        tyre_rows,
        rules,
        fault,
        fault_ratio,
        force_scale,
        u_max,
    )
    margin = positive(margin, "margin")
    n, m = p.plants[0].B.shape
    if not isinstance(gains, list | tuple) or len(gains) != len(p.plants):
        raise SettingsError(f"gains: expected {len(p.plants)} gain matrices, one per rule")
    gains = [as_matrix(k, f"gains[{i}]", (m, n)) for i, k in enumerate(gains)]
    return with_solver_fallback(
        lambda name: with_margin_retry(lambda mg: _analyze(p, gains, mg, name), margin), solver
    )


def _analyze(p: _FuzzyProblem, gains: list, margin: float, solver: str) -> Design:
    """Corollary 5.1 or Theorem 5.1 for the rule gains at one strictness margin, solved with
    ``solver`` and verified."""
    n = p.plants[0].B.shape[0]
    applied = [p.m_a0 * k for k in gains]  # the nominal force M_a0 K_aj of (5.8)
    nw = p.plants[0].B1.shape[1]
    v = {k: cp.Variable((n, n), symmetric=True) for k in ("P", "Q", "S", "R")}
    v["M"] = cp.Variable((3 * n + nw, n))
    v["N"] = cp.Variable((3 * n + nw, n))
    v["g"] = cp.Variable(nonneg=True)
    constraints = [v[k] >> margin * np.eye(n) for k in ("P", "Q", "S", "R")]
    constraints += p.fault_multipliers(v, margin)
    scaled_gains = [p.scaling.gain_in(k) for k in applied]
    blocks = _analysis_blocks(p.scaled, scaled_gains, v, p.d_bar, p.mu, p.rho, cp, p.j_a)
    commands = [p.scaling.gain_in(k) for k in gains]
    blocks.update(_force_blocks(v["P"], commands, p.scaled_limit, p.rho, cp))
    constraints += strictly_negative(blocks.values(), margin)
    what = "Corollary 5.1 analysis" if p.fault is None else "Theorem 5.1 analysis"
    solved = solve(cp.Problem(cp.Minimize(v["g"]), constraints), what, solver)
    orig = _analysis_certificate(p, v, nw)
    return verified_design(
        "Corollary 5.1" if p.fault is None else "Theorem 5.1",
        solved,
        what,
        K=gains,
        gamma=math.sqrt(orig["g"]),
        plant=p.model,
        settings={**p.settings(margin), "solver": solver},
        certificate=orig,
        hinf_norm=[state_feedback_hinf_norm(q, k) for q, k in zip(p.plants, applied)],
    )


def _analysis_certificate(p: _FuzzyProblem, v: dict, nw: int) -> dict:
    """The solved analysis variables ``v`` back in original units: X = T^-1 X_s T^-1 (P, Q,
    S, R), M = diag(T, T, T, I)^-1 M_s T^-1 (and N); with a fault, the multipliers."""
    Ti = np.diag(1.0 / p.scaling.states)
    Di = xi_congruence(Ti, 3, nw)
    orig = {k: Ti @ v[k].value @ Ti for k in ("P", "Q", "S", "R")}
    orig["M"] = Di @ v["M"].value @ Ti
    orig["N"] = Di @ v["N"].value @ Ti
    orig["g"] = float(v["g"].value)
    if p.j_a is not None:
        # the congruence undoing the force scaling divides the fault columns by u_scale
        for k in ("e1", "e2"):
            orig[k] = [[e.value / p.scaling.force**2 for e in row] for row in v[k]]
    return orig


analyze_fuzzy_state_feedback.__doc__ = (
    """Corollary 5.1: the smallest gamma that (5.23)-(5.25) certify for given rule gains K_j
    under the delay 0 <= d(t) <= delay_max, d'(t) <= mu; with ``fault``, Theorem 5.1's
    (5.8)-(5.10) for reliable gains under an effectiveness m_a in [lo, hi].

    Parameters
    ----------
    gains : sequence of array_like
        One gain per rule, each of shape (inputs, states)."""
    + _PARAMETERS
    + """

    Returns
    -------
    Design
    """
)


def _vertices(design: Design) -> list:
    """The design's T-S vertex plants, in original units."""
    s = design.settings
    plants, _, _ = rule_plants(
        design.plant, s["mass_ranges"], s["rules"], s["stroke_limit"], s["tyre_rows"], 1.0
    )
    return [(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in plants]


def _positive_part(orig, keys) -> Verification:
    verification = Verification()
    for k in keys:
        verification.add(f"{k} > 0", orig[k], sense="pos")
    return verification


def _effectiveness(design: Design) -> tuple[float, float | None]:
    """(M_a0, J_a) of the design's fault interval, from its settings as the synthesis takes
    them (:func:`_fault`); a reliable theorem (5.1/5.2) must have a fault, the others none."""
    s = design.settings
    reliable = design.theorem in ("Theorem 5.1", "Theorem 5.2")
    if reliable != (s["fault"] is not None):
        raise SettingsError(
            f"fault: {design.theorem} is certified {'with' if reliable else 'without'} an "
            f"actuator fault, got fault = {s['fault']!r}"
        )
    return _fault(s["fault"], s["fault_ratio"])


def _gains(design: Design, vertices) -> list:
    """The design's gains, one per rule, each with a row per input of its plant."""
    _, B, *_ = vertices[0]
    gains = design.K if isinstance(design.K, list | tuple) else [design.K]
    if len(gains) != len(vertices):
        raise SettingsError(f"K: expected {len(vertices)} gains (one per rule), got {len(gains)}")
    return [as_matrix(k, f"K[{j}]", shape=(B.shape[1], B.shape[0])) for j, k in enumerate(gains)]


@verifier("Corollary 5.2", "Theorem 5.2")
def _verify_synthesis(design: Design) -> Verification:
    """(5.26)-(5.28), or (5.16)-(5.18) with a fault, rebuilt for the design's gains
    (Y_j = M_a0 K_j Pb, M_a0 from the settings' fault interval), the certificate's Pb, Qb, Sb,
    Rb, Mb, Nb (and multipliers) as the witness."""
    s, c = design.settings, design.certificate
    vertices = _vertices(design)
    m_a0, j_a = _effectiveness(design)
    gains = _gains(design, vertices)
    witness = {**c, "Y": [m_a0 * k @ c["Pb"] for k in gains]}
    verification = _positive_part(c, ("Pb", "Qb", "Sb", "Rb"))
    blocks = _blocks(vertices, witness, s["delay_max"], s["mu"], s["rho"], np, j_a)
    commands = [k @ c["Pb"] for k in gains]
    blocks.update(_force_blocks(c["Pb"], commands, s["u_max"], s["rho"], np))
    for name, M in blocks.items():
        verification.add(name, M)
    return verification


@verifier("Corollary 5.1", "Theorem 5.1")
def _verify_analysis(design: Design) -> Verification:
    """(5.23)-(5.25), or (5.8)-(5.10) with a fault, rebuilt for the applied gains M_a0 K_j."""
    s, c = design.settings, design.certificate
    vertices = _vertices(design)
    m_a0, j_a = _effectiveness(design)
    gains = _gains(design, vertices)
    applied = [m_a0 * k for k in gains]
    verification = _positive_part(c, ("P", "Q", "S", "R"))
    blocks = _analysis_blocks(vertices, applied, c, s["delay_max"], s["mu"], s["rho"], np, j_a)
    blocks.update(_force_blocks(c["P"], gains, s["u_max"], s["rho"], np))
    for name, M in blocks.items():
        verification.add(name, M)
    return verification


analysis_of(
    analyze_fuzzy_state_feedback, "Corollary 5.1", "Corollary 5.2", "Theorem 5.1", "Theorem 5.2"
)
