"""Markov-jump fault-tolerant state feedback: Theorem 4.2 (synthesis) and Theorem 4.1 (analysis).

The actuator delivers u_f = m_a u with m_a in [lo_i, hi_i] in fault mode i, the modes following a
Markov chain of generator Xi. With M_i = (lo_i + hi_i)/2 and W_i = (hi_i - lo_i)/2 (the thesis's
M-hat_a0i and M-check_a0i), per mode i, with Pb_i = P_i^-1 and Kb_i = K_i Pb_i::

  (4.27) [Th_i, B1, Ups_i, Kb_i^T, e1 B W_i, Om1_i;
          -g I ...; -I, e1 D1 W_i; -e1 I; -e1 I; -Om2_i] < 0
  (4.28) [-u_max^2 Pb_i, sqrt(rho) Kb_i^T M_i, sqrt(rho) Kb_i^T, 0;
          -I, 0, e2 W_i; -e2 I; -e2 I] < 0
  (4.29) [-Pb_i, sqrt(rho) Pb_i {C2}_q^T; -1] < 0

  Th_i = sym(A Pb_i + B M_i Kb_i) + pi_ii Pb_i, Ups_i = Pb_i C1^T + Kb_i^T M_i D1^T,
  Om1_i = [sqrt(pi_ij) Pb_i]_{j != i}, Om2_i = diag(Pb_j)_{j != i}.

A zero-width mode (W_i = 0: the normal mode m_a = 1 or an outage m_a = 0) has no uncertainty to
bound: its epsilon rows and columns drop out (with them kept, e-bar would run off to infinity).
An outage mode's gain never enters the loop; it is reported as zero.
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from ..analysis import state_feedback_hinf_norm
from ..errors import SettingsError
from ._common import (
    effectiveness_half_width,
    effectiveness_midpoint,
    plant_of,
    positive,
    solve_settings,
)
from .design import Design, analysis_of, verified_design, verifier
from .lmi import (
    MARGIN,
    RHO,
    Scaling,
    Verification,
    as_matrix,
    output_constraint,
    solve,
    strictly_negative,
)


def _generator(generator) -> np.ndarray:
    g = as_matrix(generator, "generator")
    s = g.shape[0]
    if g.shape != (s, s):
        raise SettingsError(f"generator: expected a square matrix, got shape {g.shape}")
    off = g - np.diag(np.diag(g))
    if np.any(off < 0):
        raise SettingsError("generator: off-diagonal rates must be non-negative")
    if np.any(np.abs(g.sum(axis=1)) > 1e-9 * max(1.0, np.max(np.abs(g)))):
        raise SettingsError("generator: each row must sum to zero (pi_ii = -sum of the others)")
    return g


def _modes(modes, count) -> list[tuple[float, float]]:
    try:
        out = [(float(lo), float(hi)) for lo, hi in modes]
    except (TypeError, ValueError) as e:
        raise SettingsError(f"modes: expected (lo, hi) pairs, got {modes!r}") from e
    if len(out) != count:
        raise SettingsError(
            f"modes: expected {count} (lo, hi) pairs (one per mode), got {len(out)}"
        )
    for i, (lo, hi) in enumerate(out):
        if not (0.0 <= lo <= hi <= 1.0):
            raise SettingsError(f"modes: mode {i}: expected 0 <= lo <= hi <= 1, got ({lo}, {hi})")
    return out


def _structure(gen, half):
    """Which modes carry an uncertainty (half-width > 0) and which rates pi_ij (j != i) are
    nonzero: the shape of the LMIs, fixed across a sweep of the values."""
    s = gen.shape[0]
    uncertain = tuple(h != 0 for h in half)
    links = tuple(tuple(j for j in range(s) if j != i and gen[i, j] != 0) for i in range(s))
    return uncertain, links


def _mode_lmis(plant, i, Pb, Kb, e1, e2, g, rates, mid, half, u_max, rho, xp, structure):
    """The blocks of (4.27)-(4.29) for mode i; numpy or cvxpy (``xp``). ``rates`` is
    (pi_ii per mode, sqrt(pi_ij) per pair), numbers or cvxpy parameters."""
    A, B, B1, C1, D1, C2 = plant
    n, m = B.shape
    nw, nz = B1.shape[1], C1.shape[0]
    bmat = cp.bmat if xp is cp else np.block
    Z = np.zeros
    diag_rate, sqrt_rate = rates
    others = structure[1][i]
    uncertain = structure[0][i]
    theta = A @ Pb[i] + Pb[i] @ A.T + mid[i] * (B @ Kb[i] + Kb[i].T @ B.T) + diag_rate[i] * Pb[i]
    ups = Pb[i] @ C1.T + mid[i] * Kb[i].T @ D1.T
    # block rows: x, w, z1, [eps K, eps B W], [Om1 per other mode]
    sizes = [n, nw, nz] + ([m, m] if uncertain else []) + [n] * len(others)
    rows = [[None] * len(sizes) for _ in sizes]

    def put(r, c, block):
        rows[r][c] = block
        if r != c:
            rows[c][r] = block.T

    put(0, 0, theta)
    put(0, 1, B1 + Z((n, nw)))
    put(0, 2, ups)
    put(1, 1, -g * np.eye(nw))
    put(2, 2, -np.eye(nz))
    k = 3
    if uncertain:
        put(0, k, Kb[i].T)
        put(0, k + 1, e1[i] * half[i] * B)
        put(2, k + 1, e1[i] * half[i] * D1)
        put(k, k, -e1[i] * np.eye(m))
        put(k + 1, k + 1, -e1[i] * np.eye(m))
        k += 2
    for j in others:
        put(0, k, sqrt_rate[i][j] * Pb[i])
        put(k, k, -Pb[j])
        k += 1
    for r, size_r in enumerate(sizes):
        for c, size_c in enumerate(sizes):
            if rows[r][c] is None:
                rows[r][c] = Z((size_r, size_c))
    blocks = {f"(4.27) mode {i + 1}": bmat(rows)}
    if u_max is not None:
        scale = (mid[i], half[i], e2[i] if uncertain else None)
        blocks[f"(4.28) mode {i + 1}"] = _force_lmi(Pb[i], Kb[i], scale, u_max, rho, bmat)
    for q in range(C2.shape[0]):
        cq = C2[q : q + 1, :]
        blocks[f"(4.29) mode {i + 1} constraint {q + 1}"] = output_constraint(bmat, Pb[i], cq, rho)
    return blocks


def _force_lmi(Pb, Kb, scale, u_max: float, rho: float, bmat):
    """(4.28) of one mode: the force bound ``|u| <= u_max`` on the ellipsoid of level rho, for
    the effectiveness mid +- half (with the multiplier e2 when it is uncertain, None when
    the mode's effectiveness is known)."""
    mid, half, e2 = scale
    m, n = Kb.shape
    Z = np.zeros
    sr = math.sqrt(rho)
    if e2 is None:
        return bmat(
            [
                [-(u_max**2) * Pb, sr * mid * Kb.T],
                [sr * mid * Kb, -np.eye(m)],
            ]
        )
    return bmat(
        [
            [-(u_max**2) * Pb, sr * mid * Kb.T, sr * Kb.T, Z((n, m))],
            [sr * mid * Kb, -np.eye(m), Z((m, m)), e2 * half * np.eye(m)],
            [sr * Kb, Z((m, m)), -e2 * np.eye(m), Z((m, m))],
            [Z((m, n)), e2 * half * np.eye(m), Z((m, m)), -e2 * np.eye(m)],
        ]
    )


def _numeric_rates(gen):
    s = gen.shape[0]
    return [gen[i, i] for i in range(s)], [
        [math.sqrt(max(gen[i, j], 0.0)) if j != i else 0.0 for j in range(s)] for i in range(s)
    ]


# Compiled problems by structure, so that a sweep over rates and mode bounds (Tables 4.1, 4.2)
# compiles once (cvxpy DPP) and only solves again.
_COMPILED: dict = {}


def _problem(plant_s, structure, u_scaled, rho, margin, fixed_gains_s):
    """The cvxpy problem of (4.27)-(4.29) with the rates and mode bounds as parameters."""
    key = None
    if fixed_gains_s is None:
        key = (tuple(np.asarray(m).tobytes() for m in plant_s), structure, u_scaled, rho, margin)
        if key in _COMPILED:
            return _COMPILED[key]
    n, m = plant_s[1].shape
    s = len(structure[0])
    Pb = [cp.Variable((n, n), symmetric=True) for _ in range(s)]
    if fixed_gains_s is None:
        Kb = [cp.Variable((m, n)) for _ in range(s)]
    else:
        Kb = [k @ p for k, p in zip(fixed_gains_s, Pb)]
    e1 = [cp.Variable(pos=True) for _ in range(s)]
    e2 = [cp.Variable(pos=True) for _ in range(s)]
    g = cp.Variable(nonneg=True)
    diag_rate = [cp.Parameter() for _ in range(s)]
    sqrt_rate = [[cp.Parameter(nonneg=True) for _ in range(s)] for _ in range(s)]
    mid = [cp.Parameter(nonneg=True) for _ in range(s)]
    half = [cp.Parameter(nonneg=True) for _ in range(s)]
    constraints = []
    for i in range(s):
        constraints.append(Pb[i] >> margin * np.eye(n))
        blocks = _mode_lmis(
            plant_s,
            i,
            Pb,
            Kb,
            e1,
            e2,
            g,
            (diag_rate, sqrt_rate),
            mid,
            half,
            u_scaled,
            rho,
            cp,
            structure,
        )
        constraints += strictly_negative(blocks.values(), margin)
        if structure[0][i]:
            constraints += [e1[i] >= margin, e2[i] >= margin]
    built = (
        cp.Problem(cp.Minimize(g), constraints),
        dict(diag_rate=diag_rate, sqrt_rate=sqrt_rate, mid=mid, half=half),
        dict(Pb=Pb, Kb=Kb, e1=e1, e2=e2, g=g),
    )
    if key is not None:
        _COMPILED[key] = built
    return built


def _solve_modes(ss, generator, modes, u_max, rho, fixed_gains, margin, what, theorem, normalised):
    """Shared by synthesis (fixed_gains None) and analysis (gains given); ``normalised`` is
    (plant, stroke_limit, tyre_rows): the plant as given and how its z2 was normalised."""
    gen = _generator(generator)
    s = gen.shape[0]
    modes = _modes(modes, s)
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    u = None if u_max is None else positive(u_max, "u_max")
    mid = [effectiveness_midpoint(m) for m in modes]
    half = [effectiveness_half_width(m) for m in modes]
    structure = _structure(gen, half)
    scaling = Scaling.for_constraints(ss.C2, u or 1.0)
    plant_s = scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    n, m = ss.B.shape
    gains_s = None if fixed_gains is None else [scaling.gain_in(k) for k in fixed_gains]
    problem, params, var = _problem(
        plant_s, structure, None if u is None else 1.0, rho, margin, gains_s
    )
    _set_parameters(params, gen, mid, half)
    solved = solve(problem, what)
    Pb, Kb, e1, e2, g = (var[k] for k in ("Pb", "Kb", "e1", "e2", "g"))
    T = scaling.T
    pb = [T @ p.value @ T for p in Pb]
    if fixed_gains is None:
        gains = [
            scaling.gain_back(k.value @ np.linalg.inv(p.value)) if mid[i] != 0 else np.zeros((m, n))
            for i, (k, p) in enumerate(zip(Kb, Pb))
        ]
    else:
        gains = [np.asarray(k, float) for k in fixed_gains]
    # rebuild every inequality in original units: Kb_i = K_i Pb_i; the congruence that undoes
    # the scaling multiplies (4.27)'s epsilon rows by u_scale, so e1 = u_scale^2 e1_s, e2 = e2_s
    e1v = [e.value * scaling.force**2 if half[i] != 0 else 0.0 for i, e in enumerate(e1)]
    e2v = [e.value if half[i] != 0 else 0.0 for i, e in enumerate(e2)]
    norms = [state_feedback_hinf_norm(ss, mid[i] * gains[i]) for i in range(s)]
    return verified_design(
        theorem,
        solved,
        what,
        K=gains,
        gamma=math.sqrt(g.value),
        plant=normalised[0],
        settings={
            "generator": gen,
            "modes": modes,
            "u_max": u,
            **solve_settings(*normalised, rho, margin),
        },
        certificate={
            "P": [np.linalg.inv(p) for p in pb],
            "Pbar": pb,
            "eps1": e1v,
            "eps2": e2v,
            "g": float(g.value),
        },
        hinf_norm=norms,
    )


def _set_parameters(params: dict, gen, mid: list, half: list) -> None:
    """The compiled problem's parameters: the generator's rates pi_ii and sqrt(pi_ij), each
    mode's mean effectiveness and half-width."""
    diag_rate, sqrt_rate = _numeric_rates(gen)
    for i in range(gen.shape[0]):
        params["diag_rate"][i].value = diag_rate[i]
        params["mid"][i].value = mid[i]
        params["half"][i].value = half[i]
        for j in range(gen.shape[0]):
            params["sqrt_rate"][i][j].value = sqrt_rate[i][j]


@verifier("Theorem 4.1", "Theorem 4.2")
def _verify(design: Design) -> Verification:
    """(4.27)-(4.29) of every mode rebuilt in numpy: Kb_i = K_i Pb_i in original units."""
    st, c = design.settings, design.certificate
    ss = plant_of(design.plant, st["stroke_limit"], st["tyre_rows"])
    gen, modes = st["generator"], st["modes"]
    mid = [effectiveness_midpoint(m) for m in modes]
    half = [effectiveness_half_width(m) for m in modes]
    structure = _structure(gen, half)
    pb = c["Pbar"]
    kb = [k @ p for k, p in zip(design.K, pb)]
    matrices = (ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    rates = _numeric_rates(gen)
    verification = Verification()
    for i in range(gen.shape[0]):
        verification.add(f"Pb_{i + 1} > 0", pb[i], sense="pos")
        blocks = _mode_lmis(
            matrices,
            i,
            pb,
            kb,
            c["eps1"],
            c["eps2"],
            c["g"],
            rates,
            mid,
            half,
            st["u_max"],
            st["rho"],
            np,
            structure,
        )
        for name, M in blocks.items():
            verification.add(name, M)
    return verification


def fault_tolerant_state_feedback(
    plant,
    *,
    generator,
    modes,
    u_max: float,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    margin: float = MARGIN,
) -> Design:
    """Theorem 4.2: mode-dependent gains u = K_{r_t} x minimising gamma for Markov-switching
    actuator faults, with ``|z2_q| <= 1`` and ``|m_a u| <= u_max``.

    Parameters
    ----------
    plant : QuarterCar, HalfCar or StateSpace
        The plant; a car's z2 is normalised by ``stroke_limit`` and ``tyre_rows``.
    generator : array_like
        The transition-rate matrix Xi of the fault modes (off-diagonal rates >= 0, rows
        summing to zero).
    modes : sequence of (float, float)
        One actuator-effectiveness interval (lo, hi) per mode, 0 <= lo <= hi <= 1.
    u_max : float
        The actuator force limit, N.
    rho : float
        The level of the ellipsoid on which the limits are certified.
    stroke_limit, tyre_rows
        Normalise a car's z2, as in ``QuarterCar.state_space``.
    margin : float
        The strictness margin of every LMI in scaled units.

    Returns
    -------
    Design
        ``K`` one gain per mode; ``hinf_norm`` per mode the delay-free H-infinity norm of the
        loop frozen in that mode with m_a at its midpoint (not bounded by gamma, which is the
        jump system's: the outage mode frozen is the passive car).

    Examples
    --------
    Section 4.4 (thesis gamma 20.0930)::

        fault_tolerant_state_feedback(QuarterCar(), generator=thesis.GENERATOR_4_4,
                                      modes=thesis.MODES_4_35, u_max=1500, stroke_limit=0.08)
    """
    ss = plant_of(plant, stroke_limit, tyre_rows)
    if u_max is None:
        raise SettingsError("u_max: expected the actuator force limit, N")
    return _solve_modes(
        ss,
        generator,
        modes,
        u_max,
        rho,
        None,
        margin,
        "Theorem 4.2 fault-tolerant",
        "Theorem 4.2",
        (plant, stroke_limit, tyre_rows),
    )


def analyze_fault_tolerant_state_feedback(
    plant,
    gains,
    *,
    generator,
    modes,
    u_max: float | None = None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    margin: float = MARGIN,
) -> Design:
    """Theorem 4.1: the smallest gamma certified for given mode gains K_i (the congruent form
    (4.27)-(4.29) with Kb_i = K_i Pb_i, linear in Pb_i for fixed gains).

    Parameters
    ----------
    plant, generator, modes, rho, stroke_limit, tyre_rows, margin
        As in :func:`fault_tolerant_state_feedback`.
    gains : sequence of array_like
        One gain per mode, each of shape (inputs, states).
    u_max : float, optional
        The force limit, N: the force LMI only when given.

    Returns
    -------
    Design
    """
    ss = plant_of(plant, stroke_limit, tyre_rows)
    n, m = ss.B.shape
    if not isinstance(gains, list | tuple):
        raise SettingsError("gains: expected one gain matrix per mode")
    gains = [as_matrix(k, f"gains[{i}]", (m, n)) for i, k in enumerate(gains)]
    return _solve_modes(
        ss,
        generator,
        modes,
        u_max,
        rho,
        gains,
        margin,
        "Theorem 4.1 analysis",
        "Theorem 4.1",
        (plant, stroke_limit, tyre_rows),
    )


analysis_of(analyze_fault_tolerant_state_feedback, "Theorem 4.1", "Theorem 4.2")
