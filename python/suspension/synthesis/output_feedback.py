"""Constrained H-infinity dynamic output feedback without delay: Corollary 3.2 (synthesis) and
Corollary 3.1 (analysis).

Plant (3.57) with the measurement y = C x (C = [1 1 1 0] on the quarter car) and the
controller (3.58): x_c' = Ac x_c + Bc y, u = Cc x_c. With ``P = [S, N; N^T, *]``,
``P^-1 = [R, M; M^T, *]`` and the change of variables of Scherer et al. (1997)::

  script-A = N Ac M^T + N Bc C R + S B Cc M^T + S A R,  script-B = N Bc,  script-C = Cc M^T,

the conditions of Corollary 3.2 are linear in R, S, script-A, script-B, script-C and gamma^2::

  [Lambda1, Lambda2, Lambda3; *, -gamma^2 I, 0; *, *, -I] < 0,
  Lambda1 = [A R + R A^T + B sC + sC^T B^T, A + sA^T; *, S A + A^T S + sB C + C^T sB^T],
  Lambda2 = [B1; S B1],  Lambda3 = [R C1^T + sC^T D1^T; C1^T],
  [-R, -I, sqrt(rho) R {C2}_q^T; *, -S, sqrt(rho) {C2}_q^T; *, *, -1] < 0      (|z2_q| <= 1),
  [-u_max^2 R, -u_max^2 I, sqrt(rho) sC^T; *, -u_max^2 S, 0; *, *, -I] < 0     (|u| <= u_max),
  [R, I; I, S] > 0.

The congruence with diag(Phi1, I), Phi1 = [R, I; M^T, 0], carries Corollary 3.1's (3.60)-(3.62)
into these; sqrt(rho) is printed only in the analysis (rho = 1 in the case study). The first
"A" of the printed controller formula is script-A. The measurement is noise-free, so the
optimum is not attained: gamma keeps falling as S grows without bound; ``s_bound`` (S <= beta
I in the solver's scaled units) makes the problem well posed (docs/reproduction.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import cvxpy as cp
import numpy as np
import scipy.linalg

from ..analysis import delayed_hinf_norms, hinf_norm, output_feedback_hinf_norm
from ..controllers import OutputFeedback
from ..errors import SettingsError, SynthesisError
from ._common import delay_rate, plant_of, positive, solve_settings
from .design import Design, analysis_of, solved_design, verifier
from .lmi import (
    MARGIN,
    RHO,
    WIDE_MARGIN,
    Scaling,
    Verification,
    as_matrix,
    check_verified,
    solve,
    strictly_negative,
    with_margin_retry,
    xi_congruence,
)
from .reciprocal import free_matrices, interval_congruence, interval_selectors

S_BOUND_ADVICE = (
    "another bound on S (s_bound=..., None for none: the default suits the thesis's quarter "
    "car), a larger strictness margin (margin=...) or other limits may let it solve"
)
"""What a failed output-feedback synthesis suggests."""


def _synthesis_blocks(A, B, B1, C1, D1, C2, C, v, u_max, rho, xp) -> dict:
    """Corollary 3.2's inequalities (named by the analysis LMIs they certify)."""
    bmat = cp.bmat if xp is cp else np.block
    R, S, sA, sB, sC, g = (v[k] for k in ("R", "S", "sA", "sB", "sC", "g"))
    nw, nz = B1.shape[1], C1.shape[0]
    Z = np.zeros
    out = {
        "(3.60) performance": bmat(
            [
                [A @ R + R @ A.T + B @ sC + sC.T @ B.T, A + sA.T, B1, R @ C1.T + sC.T @ D1.T],
                [A.T + sA, S @ A + A.T @ S + sB @ C + C.T @ sB.T, S @ B1, C1.T],
                [B1.T, B1.T @ S, -g * np.eye(nw), Z((nw, nz))],
                [C1 @ R + D1 @ sC, C1, Z((nz, nw)), -np.eye(nz)],
            ]
        ),
    }
    out.update(_limits(R, S, sC, C2, u_max, rho, bmat, ("(3.61)", "(3.62)", "(3.67)")))
    return out


def _limits(R, S, sC, C2, u_max, rho, bmat, names) -> dict:
    """The output, force and coupling inequalities shared by Corollary 3.2 and Theorem 3.4
    ((3.61)/(3.65), (3.62)/(3.66), (3.67)): the analysis bounds congruent by diag(Phi1, I)."""
    n, nu = R.shape[0], sC.shape[0]
    eye, Z = np.eye(n), np.zeros
    sr = math.sqrt(rho)
    constraint, force, coupling = names
    out = {}
    for q in range(C2.shape[0]):
        cq = C2[q : q + 1, :]
        out[f"{constraint} constraint {q + 1}"] = bmat(
            [
                [-R, -eye, sr * R @ cq.T],
                [-eye, -S, sr * cq.T],
                [sr * cq @ R, sr * cq, -np.eye(1)],
            ]
        )
    out[f"{force} force"] = bmat(
        [
            [-(u_max**2) * R, -(u_max**2) * eye, sr * sC.T],
            [-(u_max**2) * eye, -(u_max**2) * S, Z((n, nu))],
            [sr * sC, Z((nu, n)), -np.eye(nu)],
        ]
    )
    out[f"{coupling} [R, I; I, S] > 0"] = -bmat([[R, eye], [eye, S]])
    return out


def _split(R, S):
    """M, N with M N^T = I - R S ((3.72)), split by its singular value decomposition U s V^T
    as M = U s^1/2, N = V s^1/2: a balanced controller realisation (any split gives the same
    transfer function)."""
    U, sv, Vt = np.linalg.svd(np.eye(R.shape[0]) - R @ S)
    return U * np.sqrt(sv), Vt.T * np.sqrt(sv)


def _partner(R, S, M):
    """N of (3.72) for the witness's M: N = (M^-1 (I - R S))^T, so that M N^T = I - R S holds
    to rounding whatever the file says."""
    return np.linalg.solve(M, np.eye(R.shape[0]) - R @ S).T


def _reconstruct(A, B, C, R, S, sA, sB, sC):
    """Ac, Bc, Cc of Corollary 3.2 from the solved variables and the split of (3.72), and the
    split's M."""
    M, N = _split(R, S)
    Ni = np.linalg.inv(N)
    Cc = sC @ np.linalg.inv(M).T
    Bc = Ni @ sB
    Ac = Ni @ (sA - S @ B @ Cc @ M.T - N @ Bc @ C @ R - S @ A @ R) @ np.linalg.inv(M).T
    return Ac, Bc, Cc, M


def _law_variables(ss, controller, certificate, delay: bool) -> dict:
    """The change of variables of Corollary 3.2 and Theorem 3.4 read forwards, from the law
    that runs: script-A, script-A_d, script-B and script-C of ``controller`` (its Ac, Acd, Bc,
    Cc and measurement matrix C) in the coordinates of the witness's R, S and M, N of (3.72)::

      script-B = N Bc,  script-C = Cc M^T,
      script-A = N Ac M^T + N Bc C R + S A R,
      script-A_d = N Acd M^T + S B Cc M^T   ((3.68)-(3.71) inverted);

    without a ``delay`` (Corollary 3.2) the delayed terms act at once: script-A is the sum of
    the two. Returns the certificate's entries with these four added: the inequalities built from it
    are those of the controller, the certificate only their witness."""
    R, S, M = (np.asarray(certificate[k], dtype=float) for k in ("R", "S", "M"))
    N = _partner(R, S, M)
    A, B = ss.A, ss.B
    k = controller
    Mt = M.T
    common = N @ k.Bc @ k.C @ R + S @ A @ R
    delayed = S @ B @ k.Cc @ Mt
    v = {**certificate, "sB": N @ k.Bc, "sC": k.Cc @ Mt}
    v["sA"] = N @ k.Ac @ Mt + common
    v["sAd"] = N @ k.Acd @ Mt + delayed
    if not delay:
        v["sA"] = v["sA"] + v.pop("sAd")
    return v


def _measurement(C, n):
    C = as_matrix(C, "C")
    if C.shape[0] == 0:
        raise SettingsError(
            f"C: expected at least one measurement (a row of shape ({n},)), got shape {C.shape}"
        )
    if C.shape[1] != n:
        raise SettingsError(f"C: expected {n} columns (one per state), got shape {C.shape}")
    return C


def output_feedback(
    plant,
    *,
    C,
    u_max: float,
    delay_max: float | None = None,
    mu: float = 0.0,
    theta_r: float = 1.0,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    s_bound: float | None = 1e4,
    margin: float = MARGIN,
) -> Design:
    """Corollary 3.2: the full-order dynamic output feedback (3.58) from y = C x minimising
    gamma with ``|z2_q| <= 1`` and ``|u| <= u_max``; with ``delay_max``, Theorem 3.4's controller
    (3.46) with the delayed term A_cd x_c(t - d) for an actuator delay 0 < d(t) <= delay_max.

    Parameters
    ----------
    plant : QuarterCar, HalfCar or StateSpace
        The plant; a car's z2 is normalised by ``stroke_limit`` and ``tyre_rows``.
    C : array_like
        The measurement y = C x, shape (n_y, states): what the car's sensors give the
        controller (Section 3.3.3 measures the quarter car's [1 1 1 0] x).
    u_max : float
        The actuator force limit, N.
    delay_max : float, optional
        The bound of the actuator delay, s (the thesis's d-bar): Theorem 3.4.
    mu : float
        The bound d'(t) <= mu, in [0, 1). The thesis does not state it; 0 here (Table 3.1).
    theta_r : float
        The scalar of -P R^-1 P <= theta_R^2 R - 2 theta_R P (Remark 3.7; the case study
        uses 1).
    rho : float
        The level of the ellipsoid on which the limits are certified.
    stroke_limit, tyre_rows
        Normalise a car's z2, as in ``QuarterCar.state_space``.
    s_bound : float or None
        The measurement is noise-free, so the infimum is not attained: S <= s_bound I in the
        solver's scaled units (states by their constraint ranges, force by u_max) makes the
        problem well posed; None leaves it free, where the solver stops near the unattained
        infimum.
    margin : float
        The strictness margin of every LMI in scaled units.

    Returns
    -------
    Design
        ``K`` the :class:`~suspension.OutputFeedback` controller; ``certificate`` the solved
        variables in original units.

    Raises
    ------
    SynthesisError
        No controller meets the limits.

    Examples
    --------
    Section 3.3.3 (thesis gamma 9.6468, and 12.6120 for a 20 ms delay)::

        C = [[1, 1, 1, 0]]
        output_feedback(QuarterCar(), C=C, u_max=2000, stroke_limit=0.035)
        output_feedback(QuarterCar(), C=C, u_max=2000, stroke_limit=0.035, delay_max=0.02)
    """
    ss = plant_of(plant, stroke_limit, tyre_rows)
    n = ss.B.shape[0]
    C = _measurement(C, n)
    u_max = positive(u_max, "u_max")
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    if s_bound is not None:
        s_bound = positive(s_bound, "s_bound")
    settings = {
        "u_max": u_max,
        "C": C,
        **solve_settings(plant, stroke_limit, tyre_rows, rho, margin, s_bound=s_bound),
    }
    if delay_max is None:
        return with_margin_retry(
            lambda m: _corollary_3_2(ss, C, u_max, rho, s_bound, m, plant, settings), margin
        )
    d_bar, mu, theta_r = _delay_settings(delay_max, mu, theta_r)
    settings.update(delay_max=d_bar, mu=mu, theta_r=theta_r)
    return with_margin_retry(
        lambda m: _theorem_3_4(ss, C, u_max, d_bar, mu, theta_r, rho, s_bound, m, plant, settings),
        margin,
        attempts=4,
    )


def _corollary_3_2(ss, C, u_max, rho, s_bound, margin, plant, settings) -> Design:
    n, nu = ss.B.shape
    scaling = Scaling.for_constraints(ss.C2, u_max)
    A, B, B1, C1, D1, C2 = scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    Cs = C @ scaling.T
    ny = C.shape[0]
    v = {
        "R": cp.Variable((n, n), symmetric=True),
        "S": cp.Variable((n, n), symmetric=True),
        "sA": cp.Variable((n, n)),
        "sB": cp.Variable((n, ny)),
        "sC": cp.Variable((nu, n)),
        "g": cp.Variable(nonneg=True),
    }
    blocks = _synthesis_blocks(A, B, B1, C1, D1, C2, Cs, v, 1.0, rho, cp)
    constraints = strictly_negative(blocks.values(), margin)
    if s_bound is not None:
        constraints.append(v["S"] << s_bound * np.eye(n))
    what = "Corollary 3.2 output feedback"
    solved = solve(cp.Problem(cp.Minimize(v["g"]), constraints), what, advice=S_BOUND_ADVICE)
    # back to original units (x = T x_s, u = u_max u_s): R = T R_s T, S = T^-1 S_s T^-1,
    # script-A = T^-1 sA_s T, script-B = T^-1 sB_s, script-C = u_max sC_s T
    T, Ti = scaling.T, np.diag(1.0 / scaling.states)
    orig = {
        "R": T @ v["R"].value @ T,
        "S": Ti @ v["S"].value @ Ti,
        "sA": Ti @ v["sA"].value @ T,
        "sB": Ti @ v["sB"].value,
        "sC": u_max * v["sC"].value @ T,
        "g": v["g"].value,
    }
    Ac, Bc, Cc, M = _reconstruct(ss.A, ss.B, C, *(orig[k] for k in ("R", "S", "sA", "sB", "sC")))
    controller = OutputFeedback(Ac, None, Bc, Cc, C=C)
    certificate = {"R": orig["R"], "S": orig["S"], "M": M, "g": orig["g"]}
    verification = _rebuilt_3_2(ss, controller, certificate, u_max, rho)
    check_verified(verification, what, solved.status)
    return solved_design(
        "Corollary 3.2",
        solved,
        K=controller,
        gamma=math.sqrt(orig["g"]),
        plant=plant,
        settings=dict(settings),
        certificate=certificate,
        verification=verification,
        hinf_norm=output_feedback_hinf_norm(ss, controller),
    )


def _rebuilt_3_2(ss, controller, certificate, u_max, rho) -> Verification:
    """Corollary 3.2's inequalities rebuilt in numpy from the controller that runs, the
    certificate's R, S, M and gamma^2 as the witness (:func:`_law_variables`)."""
    v = _law_variables(ss, controller, certificate, delay=False)
    verification = Verification()
    for name, M in _synthesis_blocks(
        ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, controller.C, v, u_max, rho, np
    ).items():
        verification.add(name, M)
    return verification


def _plant(design: Design):
    """The design's plant as the StateSpace it was solved on."""
    s = design.settings
    return plant_of(design.plant, s["stroke_limit"], s["tyre_rows"])


def _solved_law(design: Design):
    """The design's plant (the StateSpace it was solved on) and its controller, whose
    measurement matrix is the one it was solved for."""
    ss, k = _plant(design), design.K
    C = _checked_controller(ss, k)
    if design.theorem == "Corollary 3.2" and np.any(k.Acd != 0):
        raise SettingsError(
            "Acd: Corollary 3.2's controller (3.58) has no delayed term, expected Acd = 0"
        )
    if not np.array_equal(C, np.asarray(design.settings["C"], dtype=float)):
        raise SettingsError(
            "C: the controller's measurement matrix differs from the one the design was "
            "solved for (settings['C'])"
        )
    return ss, k


@verifier("Corollary 3.2")
def _verify_3_2(design: Design) -> Verification:
    s = design.settings
    ss, k = _solved_law(design)
    return _rebuilt_3_2(ss, k, design.certificate, s["u_max"], s["rho"])


@verifier("Theorem 3.4")
def _verify_3_4(design: Design) -> Verification:
    s = design.settings
    ss, k = _solved_law(design)
    return _rebuilt_3_4(
        ss, k, design.certificate, s["delay_max"], s["mu"], s["theta_r"], s["u_max"], s["rho"]
    )


@verifier("Corollary 3.1", "Theorem 3.3")
def _verify_3_1(design: Design) -> Verification:
    s, ss, k = design.settings, _plant(design), design.K
    loop = _closed_loop_3_47(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, k.C, k.Ac, k.Acd, k.Bc, k.Cc)
    positive = ("P", "Q", "S", "R") if design.theorem == "Theorem 3.3" else ("P",)
    return _rebuilt_3_1(
        loop, design.certificate, positive, s.get("delay_max"), s.get("mu"), s["u_max"], s["rho"]
    )


def _rebuilt_3_1(original, orig, positive, d_bar, mu, u, rho) -> Verification:
    """Corollary 3.1's (3.60)-(3.62), or with ``d_bar`` Theorem 3.3's (3.50)-(3.53), rebuilt
    in numpy on the closed loop (3.47) ``original`` from the solved variables ``orig``."""
    verification = Verification()
    for key in positive:
        verification.add(f"{key} > 0", orig[key], sense="pos")
    if d_bar is not None:
        rebuilt = _theorem_3_3_blocks(original, orig, d_bar, mu, u, rho, np)
    else:
        Ab0, Bb0, B1b0, C1b0, D1b0, C2b0, Ccb0 = original
        rebuilt = _analysis_blocks(
            Ab0 + Bb0, B1b0, C1b0 + D1b0, C2b0, Ccb0, orig["P"], orig["g"], u, rho, np
        )
    for name, M in rebuilt.items():
        verification.add(name, M)
    return verification


def _analysis_blocks(At, B1t, C1t, C2t, Cct, P, g, u_max, rho, xp) -> dict:
    """Corollary 3.1's (3.60)-(3.62) on the closed loop (3.59), linear in P."""
    bmat = cp.bmat if xp is cp else np.block
    nw, nz, nu = B1t.shape[1], C1t.shape[0], Cct.shape[0]
    Z = np.zeros
    sr = math.sqrt(rho)
    out = {
        "(3.60) performance": bmat(
            [
                [P @ At + At.T @ P, P @ B1t, C1t.T],
                [B1t.T @ P, -g * np.eye(nw), Z((nw, nz))],
                [C1t, Z((nz, nw)), -np.eye(nz)],
            ]
        ),
    }
    if u_max is not None:
        out["(3.62) force"] = bmat([[-(u_max**2) * P, sr * Cct.T], [sr * Cct, -np.eye(nu)]])
    for q in range(C2t.shape[0]):
        cq = C2t[q : q + 1, :]
        out[f"(3.61) constraint {q + 1}"] = bmat([[-P, sr * cq.T], [sr * cq, -np.eye(1)]])
    return out


def analyze_output_feedback(
    plant,
    controller: OutputFeedback,
    *,
    u_max: float | None = None,
    delay_max: float | None = None,
    mu: float = 0.0,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    margin: float = WIDE_MARGIN,
) -> Design:
    """Corollary 3.1: the smallest gamma that (3.60)-(3.62) certify for a given delay-free
    dynamic output feedback; with ``delay_max``, Theorem 3.3's (3.50)-(3.53) for the
    controller (3.46) under an actuator delay 0 < d(t) <= delay_max, d'(t) <= mu.

    Parameters
    ----------
    plant : QuarterCar, HalfCar or StateSpace
        As in :func:`output_feedback`.
    controller : OutputFeedback
        The controller to certify.
    u_max : float, optional
        The force limit, N: the force LMI only when given.
    delay_max : float, optional
        The bound of the actuator delay, s: Theorem 3.3.
    mu : float
        The bound d'(t) <= mu, in [0, 1).
    rho : float
        The level of the ellipsoid on which the limits are certified.
    stroke_limit, tyre_rows
        Normalise a car's z2, as in ``QuarterCar.state_space``.
    margin : float
        The strictness margin, in the coordinates where the delay-free closed loop's Lyapunov
        solution is the identity (:data:`~suspension.synthesis.lmi.WIDE_MARGIN`: the designs of
        Corollary 3.2 have poles from -1 to -1e5 rad/s, on which a smaller margin leaves
        certificates that fail the rebuilt check by rounding).

    Returns
    -------
    Design

    Raises
    ------
    SynthesisError
        The controller cannot be certified (for example an unstable loop).
    """
    ss = plant_of(plant, stroke_limit, tyre_rows)
    C = _checked_controller(ss, controller)
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    u = None if u_max is None else positive(u_max, "u_max")
    settings = {"u_max": u, **solve_settings(plant, stroke_limit, tyre_rows, rho, margin)}
    d_bar = None
    if delay_max is not None:
        d_bar, mu, _ = _delay_settings(delay_max, mu, 1.0)
        settings.update(delay_max=d_bar, mu=mu)
    what = "Corollary 3.1 analysis" if d_bar is None else "Theorem 3.3 analysis"
    problem = _OutputAnalysis(
        plant,
        ss,
        controller,
        C,
        d_bar,
        mu,
        u,
        rho,
        what,
        settings,
        *_balanced(ss, C, controller, u, what),
    )
    return with_margin_retry(problem.attempt, margin)


def _checked_controller(ss, controller) -> np.ndarray:
    """The measurement matrix C of ``controller``, an OutputFeedback whose sizes fit ``ss``."""
    if not isinstance(controller, OutputFeedback):
        raise SettingsError(f"controller: expected an OutputFeedback, got {controller!r}")
    n, nu = ss.B.shape
    C = _measurement(controller.C, n)
    if controller.Cc.shape[0] != nu or controller.Bc.shape[1] != C.shape[0]:
        raise SettingsError(
            f"controller: Cc must have {nu} rows and Bc {C.shape[0]} columns for this plant"
        )
    return C


def _balanced(ss, C, controller, u, what: str) -> tuple:
    """The closed loop (3.47) in coordinates where its delay-free Lyapunov solution is the
    identity and w is in units of its H-infinity norm g0 (to 4 digits): (loop, E^-1, g0), with
    x-bar = E x-bar_w. The controller state's realisation may span many decades (poles near
    -1e5 rad/s and entries to 1e6 on the thesis's controllers), which these coordinates tame.
    """
    n = ss.A.shape[0]
    scaling = Scaling.for_constraints(ss.C2, u or 1.0)
    A, B, B1, C1, D1, C2 = scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    # the controller state keeps its units; y = C x = (C T) x_s, u = u_scale u_s
    Cc = controller.Cc / scaling.force
    loop = _closed_loop_3_47(
        A, B, B1, C1, D1, C2, C @ scaling.T, controller.Ac, controller.Acd, controller.Bc, Cc
    )
    # x~ = W^-1 x~_w where X of A~^T X + X A~ + I = 0 is the identity (X = W^T W)
    delay_free = loop[0] + loop[1]
    k = delay_free.shape[0]
    if np.max(np.linalg.eigvals(delay_free).real) >= 0:
        raise SynthesisError(
            f"{what}: the delay-free closed loop is unstable, no gamma can be certified",
            status="unstable",
        )
    X = scipy.linalg.solve_continuous_lyapunov(delay_free.T, -np.eye(k))
    W = np.linalg.cholesky(0.5 * (X + X.T)).T
    Wi = np.linalg.inv(W)
    Ab, Bb, B1b, C1b, D1b, C2b, Ccb = loop
    # w's unit to 4 digits: the solve ends inaccurate on these loops and moves with the last
    # bits of its data (a 1-ulp change of this norm moved Theorem 3.3's gamma from 11.1 to
    # 20.2), so the posed problem must not depend on how the norm rounds
    g0 = float(f"{max(hinf_norm(delay_free, B1b, C1b + D1b), 1e-12):.4g}")
    w_loop = (W @ Ab @ Wi, W @ Bb @ Wi, W @ B1b / g0, C1b @ Wi, D1b @ Wi, C2b @ Wi, Ccb @ Wi)
    # back to original units: x-bar = E x-bar_w, E = diag(T, I) W^-1
    Ei = W @ np.diag(1.0 / np.concatenate([scaling.states, np.ones(k - n)]))
    return w_loop, Ei, g0


@dataclass
class _OutputAnalysis:
    """Corollary 3.1 (``d_bar`` None) or Theorem 3.3 for a fixed output feedback, posed in
    the balanced coordinates of :func:`_balanced` and verified in the original ones."""

    plant: object
    ss: object
    controller: OutputFeedback
    C: np.ndarray
    d_bar: float | None
    mu: float
    u: float | None
    rho: float
    what: str
    settings: dict
    w_loop: tuple
    Ei: np.ndarray
    g0: float

    def variables(self) -> tuple[dict, dict, tuple]:
        """(variables, LMI blocks, names of the positive definite variables)."""
        k, nw = self.w_loop[0].shape[0], self.w_loop[2].shape[1]
        u_scaled = None if self.u is None else 1.0
        if self.d_bar is not None:
            v = {key: cp.Variable((k, k), symmetric=True) for key in ("P", "Q", "S", "R")}
            v["M"] = cp.Variable((3 * k + nw, k))
            v["N"] = cp.Variable((3 * k + nw, k))
            v["g"] = cp.Variable(nonneg=True)
            blocks = _theorem_3_3_blocks(
                self.w_loop, v, self.d_bar, self.mu, u_scaled, self.rho, cp
            )
            return v, blocks, ("P", "Q", "S", "R")
        v = {"P": cp.Variable((k, k), symmetric=True), "g": cp.Variable(nonneg=True)}
        w = self.w_loop
        blocks = _analysis_blocks(
            w[0] + w[1], w[2], w[3] + w[4], w[5], w[6], v["P"], v["g"], u_scaled, self.rho, cp
        )
        return v, blocks, ("P",)

    def attempt(self, m: float) -> Design:
        """Solves at the strictness margin ``m``, transforms back and verifies."""
        v, blocks, positive = self.variables()
        k, nw = self.w_loop[0].shape[0], self.w_loop[2].shape[1]
        constraints = [v[key] >> m * np.eye(k) for key in positive]
        constraints += strictly_negative(blocks.values(), m)
        solved = solve(cp.Problem(cp.Minimize(v["g"]), constraints), self.what)
        Ei = self.Ei
        orig = {key: Ei.T @ v[key].value @ Ei for key in positive}
        orig["g"] = v["g"].value * self.g0**2
        if self.d_bar is not None:
            Exi = xi_congruence(Ei, 3, nw, w_scale=self.g0)  # the w block carries w_w = g0 w
            for key in ("M", "N"):
                orig[key] = Exi.T @ v[key].value @ Ei
        verification = _rebuilt_3_1(
            self.original, orig, positive, self.d_bar, self.mu, self.u, self.rho
        )
        check_verified(verification, self.what, solved.status)
        return solved_design(
            "Corollary 3.1" if self.d_bar is None else "Theorem 3.3",
            solved,
            K=self.controller,
            gamma=math.sqrt(orig["g"]),
            plant=self.plant,
            settings=dict(self.settings),
            certificate=orig,
            verification=verification,
            hinf_norm=output_feedback_hinf_norm(self.ss, self.controller),
        )

    @cached_property
    def original(self) -> tuple:
        """The closed loop (3.47) in the plant's own units."""
        ss, c = self.ss, self.controller
        return _closed_loop_3_47(
            ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, self.C, c.Ac, c.Acd, c.Bc, c.Cc
        )


# ------------------------------------------------------------------ with an actuator delay


def _delay_theta(xp, F11, F12, F14, Q, S, g, mu):
    """Theta11 of (3.50)/(3.63) without its free-weighting part, over xi = [x(t), x(t - d),
    x(t - d_bar), w]: [sym(F11) + Q + S, F12, 0, F14; *, -(1 - mu) S, 0, 0; *, *, -Q, 0;
    *, *, *, -gamma^2 I]."""
    bmat = cp.bmat if xp is cp else np.block
    k, nw = F11.shape[0], F14.shape[1]
    Z = np.zeros
    return bmat(
        [
            [F11 + F11.T + Q + S, F12, Z((k, k)), F14],
            [F12.T, -(1 - mu) * S, Z((k, k)), Z((k, nw))],
            [Z((k, k)), Z((k, k)), -Q, Z((k, nw))],
            [F14.T, Z((nw, k)), Z((nw, k)), -g * np.eye(nw)],
        ]
    )


def _delay_lmi(xp, F11, F12, F14, Q, S, M, N, g, z_col, r_col, r_diag, R_m, d_bar, mu):
    """The common form of (3.50)/(3.51) and (3.63)/(3.64) over xi = [x(t), x(t - d),
    x(t - d_bar), w]:
      Theta11 = [sym(F11) + Q + S, F12, 0, F14; *, -(1 - mu) S, 0, 0; *, *, -Q, 0; *, *, *,
                 -gamma^2 I] + sym([M, N - M, -N, 0]),
      [Theta11, sqrt(d_bar) M (or N), z_col, r_col; *, -R_m, 0, 0; *, *, -I, 0; *, *, *, r_diag]
    with z_col, r_col given as their four row blocks."""
    bmat = cp.bmat if xp is cp else np.block
    k = F11.shape[0]
    nw = F14.shape[1]
    nz = z_col[0].shape[1]
    nr = r_col[0].shape[1]
    Z = np.zeros
    sd = math.sqrt(d_bar)
    theta = _delay_theta(xp, F11, F12, F14, Q, S, g, mu)
    cols = bmat([[M, N - M, -N, Z((3 * k + nw, nw))]])
    theta = theta + cols + cols.T
    zc = bmat([[z] for z in z_col])
    rc = bmat([[r] for r in r_col])
    out = []
    for W in (M, N):
        out.append(
            bmat(
                [
                    [theta, sd * W, zc, rc],
                    [sd * W.T, -R_m, Z((k, nz)), Z((k, nr))],
                    [zc.T, Z((nz, k)), -np.eye(nz), Z((nz, nr))],
                    [rc.T, Z((nr, k)), Z((nr, nz)), r_diag],
                ]
            )
        )
    return out


def _reciprocal_delay_lmi(xp, F11, F12, F14, Q, S, Sr, g, z_col, r_col, r_diag, R_m, d_bar, mu):
    """(3.63)/(3.64) in the reciprocally convex form (:mod:`.reciprocal`, exact): M, N and
    their column replaced by Psi = [[R_m, Sr], [Sr^T, R_m]], one inequality in the
    coordinates of :func:`.reciprocal.interval_congruence` (x(t - d) = x(t) - sqrt(d_bar)
    alpha, x(t - d_bar) = x(t - d) - sqrt(d_bar) beta). Returns (the inequality, Psi)."""
    bmat = cp.bmat if xp is cp else np.block
    k, nw = F11.shape[0], F14.shape[1]
    nz, nr = z_col[0].shape[1], r_col[0].shape[1]
    Z = np.zeros
    theta = _delay_theta(xp, F11, F12, F14, Q, S, g, mu)
    T = interval_congruence([k, k, k, nw], 0, 1, 2, d_bar)
    psi = bmat([[R_m, Sr], [Sr.T, R_m]])
    placed = bmat(
        [
            [Z((k, k)), Z((k, 2 * k)), Z((k, nw))],
            [Z((2 * k, k)), psi, Z((2 * k, nw))],
            [Z((nw, k)), Z((nw, 2 * k)), Z((nw, nw))],
        ]
    )
    zc = T.T @ bmat([[z] for z in z_col])
    rc = T.T @ bmat([[r] for r in r_col])
    lmi = bmat(
        [
            [T.T @ theta @ T - placed, zc, rc],
            [zc.T, -np.eye(nz), Z((nz, nr))],
            [rc.T, Z((nr, nz)), r_diag],
        ]
    )
    return lmi, psi


def _closed_loop_3_47(A, B, B1, C1, D1, C2, C, Ac, Acd, Bc, Cc):
    """(A-bar, B-bar, B1-bar, C1-bar, D1-bar, C2-bar, Cc-bar) of (3.47)."""
    n, nc = A.shape[0], Ac.shape[0]
    Ab = np.block([[A, np.zeros((n, nc))], [Bc @ C, Ac]])
    Bb = np.block([[np.zeros((n, n)), B @ Cc], [np.zeros((nc, n)), Acd]])
    B1b = np.vstack([B1, np.zeros((nc, B1.shape[1]))])
    C1b = np.hstack([C1, np.zeros((C1.shape[0], nc))])
    D1b = np.hstack([np.zeros((C1.shape[0], n)), D1 @ Cc])
    C2b = np.hstack([C2, np.zeros((C2.shape[0], nc))])
    Ccb = np.hstack([np.zeros((Cc.shape[0], n)), Cc])
    return Ab, Bb, B1b, C1b, D1b, C2b, Ccb


def _theorem_3_3_blocks(loop, v, d_bar, mu, u_max, rho, xp) -> dict:
    """(3.50)-(3.53) for a fixed controller, linear in P, Q, S, R, M, N and gamma^2."""
    bmat = cp.bmat if xp is cp else np.block
    Ab, Bb, B1b, C1b, D1b, C2b, Ccb = loop
    P, Q, S, R, M, N, g = (v[k] for k in ("P", "Q", "S", "R", "M", "N", "g"))
    k, nz = Ab.shape[0], C1b.shape[0]
    sd, sr = math.sqrt(d_bar), math.sqrt(rho)
    z_col = [C1b.T, D1b.T, np.zeros((k, nz)), np.zeros((B1b.shape[1], nz))]
    r_col = [sd * Ab.T @ R, sd * Bb.T @ R, np.zeros((k, k)), sd * B1b.T @ R]
    perf = _delay_lmi(xp, P @ Ab, P @ Bb, P @ B1b, Q, S, M, N, g, z_col, r_col, -R, R, d_bar, mu)
    out = {"(3.50) performance": perf[0], "(3.51) performance": perf[1]}
    for q in range(C2b.shape[0]):
        cq = C2b[q : q + 1, :]
        out[f"(3.52) constraint {q + 1}"] = bmat([[-P, sr * cq.T], [sr * cq, -np.eye(1)]])
    if u_max is not None:
        nu = Ccb.shape[0]
        out["(3.53) force"] = bmat([[-(u_max**2) * P, sr * Ccb.T], [sr * Ccb, -np.eye(nu)]])
    return out


def _theorem_3_4_blocks(
    A, B, B1, C1, D1, C2, C, v, d_bar, mu, theta_r, u_max, rho, xp, reciprocal=False
):
    """(3.63)-(3.67) in the variables of Theorem 3.4 (typos read as in the module notes); with
    ``reciprocal``, (3.63)/(3.64) in the reciprocally convex form (v['Sr'] in place of Mb,
    Nb)."""
    bmat = cp.bmat if xp is cp else np.block
    R, S, sA, sAd, sB, sC, g = (v[k] for k in ("R", "S", "sA", "sAd", "sB", "sC", "g"))
    n, nu = B.shape
    nz = C1.shape[0]
    eye, Z = np.eye(n), np.zeros
    sd = math.sqrt(d_bar)
    # Phi2^T A-bar Phi1, Phi2^T B-bar Phi1, Phi2^T B1-bar and the z1 rows, by (3.73)
    FA = bmat([[A @ R, A], [sA, S @ A + sB @ C]])
    FB = bmat([[B @ sC, Z((n, n))], [sAd, Z((n, n))]])
    FB1 = bmat([[B1], [S @ B1]])
    Pi = bmat([[R, eye], [eye, S]])
    z_col = [
        bmat([[R @ C1.T], [C1.T]]),
        bmat([[sC.T @ D1.T], [Z((n, nz))]]),
        Z((2 * n, nz)),
        Z((B1.shape[1], nz)),
    ]
    r_col = [sd * FA.T, sd * FB.T, Z((2 * n, 2 * n)), sd * FB1.T]
    r_diag = theta_r**2 * v["Rb"] - 2 * theta_r * Pi  # Theta-bar_44
    common = dict(F11=FA, F12=FB, F14=FB1, Q=v["Qb"], S=v["Sb"], g=g, z_col=z_col)
    common.update(r_col=r_col, r_diag=r_diag, R_m=v["Rb"], d_bar=d_bar, mu=mu)
    if reciprocal:
        lmi, psi = _reciprocal_delay_lmi(xp, Sr=v["Sr"], **common)
        out = {"(3.63)-(3.64) reciprocally convex": lmi, "Psi > 0": -psi}
    else:
        perf = _delay_lmi(xp, M=v["Mb"], N=v["Nb"], **common)
        out = {"(3.63) performance": perf[0], "(3.64) performance": perf[1]}
    out.update(_limits(R, S, sC, C2, u_max, rho, bmat, ("(3.65)", "(3.66)", "(3.67)")))
    for k in ("Qb", "Sb", "Rb"):
        out[f"{k} > 0"] = -v[k]
    return out


def _delay_settings(delay_max, mu, theta_r):
    """(d_bar, mu, theta_R): a positive delay bound (s), 0 <= mu < 1, a positive theta_R."""
    d_bar, mu = delay_rate(delay_max, mu)
    return d_bar, mu, positive(theta_r, "theta_r")


def _theorem_3_4(ss, C, u_max, d_bar, mu, theta_r, rho, s_bound, margin, plant, settings):
    """The solve of Theorem 3.4 at one strictness margin, (3.63)/(3.64) in the reciprocally
    convex form; the certificate in the thesis's form, M and N included, verified."""
    n, nu = ss.B.shape
    scaling = Scaling.for_constraints(ss.C2, u_max)
    A, B, B1, C1, D1, C2 = scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)
    Cs = C @ scaling.T
    ny, nw = C.shape[0], B1.shape[1]
    k = 2 * n
    v = {
        "R": cp.Variable((n, n), symmetric=True),
        "S": cp.Variable((n, n), symmetric=True),
        "sA": cp.Variable((n, n)),
        "sAd": cp.Variable((n, n)),
        "sB": cp.Variable((n, ny)),
        "sC": cp.Variable((nu, n)),
        "Qb": cp.Variable((k, k), symmetric=True),
        "Sb": cp.Variable((k, k), symmetric=True),
        "Rb": cp.Variable((k, k), symmetric=True),
        "Sr": cp.Variable((k, k)),
        "g": cp.Variable(nonneg=True),
    }
    blocks = _theorem_3_4_blocks(
        A, B, B1, C1, D1, C2, Cs, v, d_bar, mu, theta_r, 1.0, rho, cp, reciprocal=True
    )
    constraints = strictly_negative(blocks.values(), margin)
    if s_bound is not None:
        constraints.append(v["S"] << s_bound * np.eye(n))
    what = "Theorem 3.4 delayed output feedback"
    solved = solve(cp.Problem(cp.Minimize(v["g"]), constraints), what, advice=S_BOUND_ADVICE)
    orig = _original_units_3_4(v, scaling, u_max, d_bar, nw)
    Ac, Acd, Bc, Cc, M = _reconstruct_delayed(ss.A, ss.B, C, orig)
    controller = OutputFeedback(Ac, Acd, Bc, Cc, C=C)
    certificate = {k: orig[k] for k in ("R", "S", "g", "Qb", "Sb", "Rb", "Mb", "Nb")}
    certificate["M"] = M
    verification = _rebuilt_3_4(ss, controller, certificate, d_bar, mu, theta_r, u_max, rho)
    check_verified(verification, what, solved.status)
    return solved_design(
        "Theorem 3.4",
        solved,
        K=controller,
        gamma=math.sqrt(orig["g"]),
        plant=plant,
        settings=dict(settings),
        certificate=certificate,
        verification=verification,
        hinf_norm=output_feedback_hinf_norm(ss, controller),
        delayed_hinf_norm=delayed_hinf_norms([ss], [controller], (d_bar,)),
    )


def _original_units_3_4(v, scaling, u_max: float, d_bar: float, nw: int) -> dict:
    """Theorem 3.4's solved variables in original units (the Phi1 coordinates scale as
    D = diag(T, T^-1) per x-bar block), with M and N of (3.63)/(3.64) computed from the
    reciprocal form's Sr (:func:`.reciprocal.free_matrices`)."""
    T, Ti = scaling.T, np.diag(1.0 / scaling.states)
    n = T.shape[0]
    k = 2 * n
    D = np.block([[T, np.zeros((n, n))], [np.zeros((n, n)), Ti]])
    Dxi = xi_congruence(D, 3, nw)
    orig = {
        "R": T @ v["R"].value @ T,
        "S": Ti @ v["S"].value @ Ti,
        "sA": Ti @ v["sA"].value @ T,
        "sAd": Ti @ v["sAd"].value @ T,
        "sB": Ti @ v["sB"].value,
        "sC": u_max * v["sC"].value @ T,
        "g": v["g"].value,
    }
    for key in ("Qb", "Sb", "Rb"):
        orig[key] = D @ v[key].value @ D
    e1, e2 = interval_selectors([k, k, k, nw], 0, 1, 2)
    free = free_matrices(v["Rb"].value, v["Sr"].value, e1, e2, d_bar)
    for key, value in zip(("Mb", "Nb"), free):
        orig[key] = Dxi @ value @ D
    return orig


def _rebuilt_3_4(ss, controller, certificate, d_bar, mu, theta_r, u_max, rho) -> Verification:
    """Theorem 3.4's (3.63)-(3.67) rebuilt in numpy from the controller that runs, the
    certificate (R, S, M, Qb, Sb, Rb, Mb, Nb, gamma^2) as the witness."""
    v = _law_variables(ss, controller, certificate, delay=True)
    verification = Verification()
    for name, M in _theorem_3_4_blocks(
        ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, controller.C, v, d_bar, mu, theta_r, u_max, rho, np
    ).items():
        verification.add(name, M)
    return verification


def _reconstruct_delayed(A, B, C, v):
    """(3.68)-(3.71), with (3.69) read as S B C_c M^T, and the balanced split of (3.72); the
    split's M last."""
    R, S = v["R"], v["S"]
    M, N = _split(R, S)
    Ni, Mti = np.linalg.inv(N), np.linalg.inv(M).T
    Bc = Ni @ v["sB"]  # (3.70)
    Cc = v["sC"] @ Mti  # (3.71)
    Ac = Ni @ (v["sA"] - N @ Bc @ C @ R - S @ A @ R) @ Mti  # (3.68)
    Acd = Ni @ (v["sAd"] - S @ B @ Cc @ M.T) @ Mti  # (3.69)
    return Ac, Acd, Bc, Cc, M


analysis_of(analyze_output_feedback, "Corollary 3.1", "Corollary 3.2", "Theorem 3.3", "Theorem 3.4")
