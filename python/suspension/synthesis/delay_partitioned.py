"""Delay-partitioned robust H-infinity state feedback under an interval time-varying input
delay: Theorem 3.2 (synthesis) and Theorem 3.1 (analysis), over a polytope of vertex plants.

Closed loop (3.4): x' = A(l) x + B(l) K x(t - d) + B1(l) w, eta_m <= d(t) <= eta_M, with the
constant part eta_m split into m equal pieces (3.10)-(3.13). The augmented vector (3.15) is

  xi = [x(t), x(t - eta_m/m), ..., x(t - (m-1) eta_m/m) | x(t - eta_m) | x(t - eta_M) |
        x(t - d(t)) | w(t)]                                      (m + 3 blocks of n, then w),

and every inequality is assembled here block by block on that grid (no selector products in
the expression tree). Each (i, j) inequality splits as F_i + G_j + H: F_i holds the vertex data,
G_j the free matrices X_j, Y_j, M_j, H the rest, so the pairs i < j of (3.27) are sums of
parts built once.

Reading of the printed conditions (docs/reproduction.md): (3.9) reads M_j where N_j is
printed; A_I = [sqrt(eta_m/m) I_n, sqrt(eta_M - eta_m) I_n] and the (1, 4) block is
W-bar_Ai^T A_I; the scalars '1' and '-1' sized for w and z1 are identity matrices of their
dimensions (2 x 2 on the half car); C2 already carries 1/z_max, so every output bound is 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .._validate import integer
from ..analysis import delayed_hinf_norms, state_feedback_hinf_norm
from ..controllers import StateFeedback
from ..errors import SettingsError, SynthesisError
from ..linear import StateSpace
from ..uncertainty import polytope
from ._common import (
    around_the_car,
    constrained_states,
    delay_interval,
    plant_of,
    positive,
    solve_settings,
)
from .design import Design, analysis_of, verified_design, verifier
from .lmi import (
    RHO,
    WIDE_MARGIN,
    Scaling,
    Verification,
    as_matrix,
    force_constraint,
    output_constraint,
    solve,
    strictly_negative,
    symmetric,
    with_margin_retry,
    with_solver_fallback,
    xi_congruence,
)
from .reciprocal import free_matrices, interval_selectors, interval_substitution

MAX_PARTITIONS = 32
"""The most delay partitions taken: the inequalities grow as the square of the partitions (the
thesis uses up to 4; 32 on a quarter car is already a matrix of order about 300 per vertex)."""


def _solver_options(solver: str, vertices) -> dict:
    """The solver's options: Clarabel's chordal decomposition with parent-child merging on
    one vertex (faster there, docs/performance.md), its equilibration off on a polytope (with
    it, Clarabel stops both thesis polytopes with a numerical error one iteration from the
    end). SDPA runs with its defaults."""
    if solver != "clarabel":
        return {}
    if len(vertices) == 1:
        return {"chordal_decomposition_merge_method": "parent_child"}
    return {"equilibrate_enable": False}


def _solved(problem: cp.Problem, what: str, solver: str, vertices):
    """:func:`.lmi.solve` with the options of :func:`_solver_options`, and once more with the
    solver's defaults when it stops with a numerical error under them (the options were chosen
    on the thesis's cars; another plant may solve only with the defaults)."""
    options = _solver_options(solver, vertices)
    try:
        return solve(problem, what, solver, **options)
    except SynthesisError as e:
        if not options or e.status != "solver_error":
            raise
    return solve(problem, what, solver)


class _Grid:
    """A symmetric block matrix assembled from placed blocks (zeros elsewhere)."""

    def __init__(self, sizes: list[int], xp):
        self.sizes = sizes
        self.xp = xp
        self.blocks: dict[tuple[int, int], object] = {}

    def add(self, r: int, c: int, e) -> None:
        self.blocks[(r, c)] = e if (r, c) not in self.blocks else self.blocks[(r, c)] + e

    def add_sym(self, r: int, c: int, e) -> None:
        """e at (r, c) and e^T at (c, r): the contribution of sym(.) or of an off-diagonal
        pair (on the diagonal it adds e + e^T)."""
        self.add(r, c, e)
        self.add(c, r, e.T)

    def build(self):
        rows = [
            [self.blocks.get((r, c), np.zeros((sr, sc))) for c, sc in enumerate(self.sizes)]
            for r, sr in enumerate(self.sizes)
        ]
        return cp.bmat(rows) if self.xp is cp else np.block(rows)

    def substituted(self, rules: dict) -> _Grid:
        """The congruence T^T M T of the substitution ``rules``: {block r: [(block, a), ...]}
        expresses block r of the old vector as sum a * (that block of the new one); blocks
        without a rule stay."""
        out = _Grid(self.sizes, self.xp)
        for (r, c), e in self.blocks.items():
            for rr, a in rules.get(r, [(r, 1.0)]):
                for cc, b in rules.get(c, [(c, 1.0)]):
                    out.add(rr, cc, (a * b) * e if a * b != 1.0 else e)
        return out

    def difference_coordinates(self, h: float) -> _Grid:
        """The congruence T^T M T with x_1 = x_0 - sqrt(h) delta (block 1 of xi becomes the
        scaled difference delta = (x(t) - x(t - h)) / sqrt(h)). Exact; it removes the
        cancellation of the large -(1/h) (x_0 - x_1)^T R (x_0 - x_1) term, on which
        Clarabel otherwise stops with a numerical error."""
        return self.substituted({1: [(0, 1.0), (1, -math.sqrt(h))]})

    def interval_coordinates(self, L: dict, h: float) -> _Grid:
        """The congruence of :func:`.reciprocal.interval_substitution` on the blocks of
        x(t - eta_m), x(t - d), x(t - eta_M) (exact): the reciprocally convex term
        -(1/h) [e1; e2]^T Psi [e1; e2] becomes -[alpha; beta]^T Psi [alpha; beta]."""
        return self.substituted(interval_substitution(L["x_eta_m"], L["x_d"], L["x_eta_M"], h))

    def merge(self, other: _Grid, scale: float = 1.0) -> None:
        for (r, c), e in other.blocks.items():
            self.add(r, c, scale * e if scale != 1.0 else e)


def _layout(n: int, nw: int, nz: int, m: int, with_x: bool = True, with_ym: bool = True) -> dict:
    """Block indices of xi (3.15) and of the extra columns of (3.29)/(3.30) (without the X_j
    column when it is eliminated, without the Y_j/M_j column in the reciprocally convex form)."""
    up = m + 3  # index of the w block
    extra = [c for c, kept in (("X", with_x), ("YM", with_ym)) if kept] + ["S1", "S2", "z1"]
    layout = {
        "n": n,
        "x_eta_m": m,
        "x_eta_M": m + 1,
        "x_d": m + 2,
        "w": up,
        "xi_sizes": [n] * (m + 3) + [nw],
    }
    for k, name in enumerate(extra):
        layout[name] = up + 1 + k
    layout["sizes"] = layout["xi_sizes"] + [n] * (len(extra) - 1) + [nz]
    return layout


def _free_part(grid: _Grid, L: dict, X, Y, M) -> None:
    """sym(Z W_Z), Z = [X, Y, M] (each a list of blocks over xi; X None when eliminated): the
    free-weighting terms of Pi_1, Pi_2, Pi_3 in the proof of Proposition 3.1."""
    for r, (y, mm) in enumerate(zip(Y, M)):
        if X is not None:
            grid.add_sym(r, 0, X[r])
            grid.add_sym(r, 1, -X[r])
        grid.add_sym(r, L["x_eta_m"], y)
        grid.add_sym(r, L["x_d"], mm - y)
        grid.add_sym(r, L["x_eta_M"], -mm)


def _lyapunov_q_part(grid: _Grid, L: dict, m: int, Q1, Q2) -> None:
    """W_Q1^T diag(Q1, -Q1) W_Q1 + W_Q2^T diag(Q2, -Q2) W_Q2: Upsilon(t) and
    Upsilon(t - eta_m/m) against Q1 (mn x mn), x(t - eta_m) and x(t - eta_M) against Q2."""
    n = L["n"]
    for a in range(m):
        for b in range(m):
            q = Q1[a * n : (a + 1) * n, b * n : (b + 1) * n]
            grid.add(a, b, q)
            grid.add(a + 1, b + 1, -q)
    grid.add(L["x_eta_m"], L["x_eta_m"], Q2)
    grid.add(L["x_eta_M"], L["x_eta_M"], -Q2)


def _jensen_x(grid: _Grid, L: dict, R, h: float) -> None:
    """-(1/h) (E_0 - E_1)^T R (E_0 - E_1): the X_j terms sym(X_j (E_0 - E_1)) + h X_j R^-1
    X_j^T at their Loewner minimum X_j = -(1/h) (E_0 - E_1)^T R, the same for every j and
    both families (R = 2 Pb - S1b in (3.29)/(3.30), S1 in (3.8)/(3.9)). Eliminating X_j so
    is exact and removes n rows and (m + 3) n^2 + n nw variables per vertex."""
    grid.add(0, 0, -R / h)
    grid.add(1, 1, -R / h)
    grid.add_sym(0, 1, R / h)


def _jensen_x_value(R, L: dict, h: float) -> list:
    """X_j = -(1/h) (E_0 - E_1)^T R as blocks over xi."""
    n = L["n"]
    blocks = [np.zeros((s, n)) for s in L["xi_sizes"]]
    blocks[0] = blocks[0] - R / h
    blocks[1] = blocks[1] + R / h
    return blocks


def _vertex_grids(vertices, L: dict, Pb, Kb, a: float, b: float, xp) -> list:
    """F_i of (3.29)/(3.30): each vertex's data, W-bar_Ai and W-bar_z1i, in its columns."""
    F = []
    for A, B, B1, C1, D1, _ in vertices:
        grid = _Grid(L["sizes"], xp)
        # W-bar_Ai = [A_i Pb, 0, B_i Kb, B1_i] as its three nonzero column blocks
        wa = {0: A @ Pb, L["x_d"]: B @ Kb, L["w"]: B1}
        for c, e in wa.items():
            grid.add_sym(c, 0, e.T)  # sym(W-bar_Ai^T W_B)
            grid.add_sym(c, L["S1"], a * e.T)  # W-bar_Ai^T A_I
            grid.add_sym(c, L["S2"], b * e.T)
        grid.add_sym(0, L["z1"], Pb @ C1.T)  # W-bar_z1i^T
        grid.add_sym(L["x_d"], L["z1"], (D1 @ Kb).T)
        F.append(grid)
    return F


def _shared_grid(L: dict, v: dict, m: int, nw: int, nz: int, a: float, eliminate_x, xp) -> _Grid:
    """H of (3.29)/(3.30): the Lyapunov-Krasovskii terms every vertex and family shares (the
    Y_j/M_j column's diagonal block only when the layout has that column)."""
    Pb = v["Pb"]
    H = _Grid(L["sizes"], xp)
    _lyapunov_q_part(H, L, m, v["Q1"], v["Q2"])
    H.add(L["w"], L["w"], -v["g"] * np.eye(nw))
    if eliminate_x:
        _jensen_x(H, L, 2 * Pb - v["S1"], a * a)
    else:
        H.add(L["X"], L["X"], v["S1"] - 2 * Pb)
    if "YM" in L:
        H.add(L["YM"], L["YM"], v["S2"] - 2 * Pb)
    H.add(L["S1"], L["S1"], -v["S1"])
    H.add(L["S2"], L["S2"], -v["S2"])
    H.add(L["z1"], L["z1"], -np.eye(nz))
    return H


def _output_parts(vertices, Pb, rho, xp) -> dict:
    """(3.31) for every vertex and every row of C2."""
    bmat = cp.bmat if xp is cp else np.block
    out = {}
    for i, (*_, C2) in enumerate(vertices):
        for q in range(C2.shape[0]):
            out[f"(3.31) vertex {i + 1} constraint {q + 1}"] = output_constraint(
                bmat, Pb, C2[q : q + 1, :], rho
            )
    return out


def _synthesis_parts(vertices, v, eta_m, eta_M, m, rho, xp, eliminate_x=False, u_max=None):
    """(3.29)-(3.31) with the free matrices Y_j, M_j as printed, {name: matrix} (each < 0),
    every Sigma_s,ij assembled as F_i + G_s,j + H; numpy or cvxpy (the solve with
    vertex-dependent free matrices, and every verification). With ``eliminate_x`` the X_j
    column is replaced by its exact minimum (_jensen_x); with ``u_max`` the force bound
    (:func:`_force_part`)."""
    A0, B0, B10, C10 = vertices[0][:4]
    n, nw, nz = A0.shape[0], B10.shape[1], C10.shape[0]
    L = _layout(n, nw, nz, m, with_x=not eliminate_x)
    a, b = math.sqrt(eta_m / m), math.sqrt(eta_M - eta_m)
    F = _vertex_grids(vertices, L, v["Pb"], v["Kb"], a, b, xp)
    G = {1: [], 2: []}
    for j in range(len(v["Y"])):
        X = None if eliminate_x else v["X"][j]
        Y, M = v["Y"][j], v["M"][j]
        for s, col in ((1, Y), (2, M)):
            grid = _Grid(L["sizes"], xp)
            _free_part(grid, L, X, Y, M)
            for r, c in enumerate(col):
                grid.add_sym(r, L["YM"], b * c)
                if X is not None:
                    grid.add_sym(r, L["X"], a * X[r])
            G[s].append(grid)
    H = _shared_grid(L, v, m, nw, nz, a, eliminate_x, xp)
    h = a * a if eliminate_x else None
    out = _pairs(F, G, H, L["sizes"], xp, ("(3.29)", "(3.30)"), difference_h=h)
    out.update(_output_parts(vertices, v["Pb"], rho, xp))
    out.update(_force_part(v["Pb"], v["Kb"], u_max, rho, xp))
    return out


def _force_part(Pb, Kb, u_max, rho, xp) -> dict:
    """|u(t)| = |K x(t - d)| <= u_max, {} without ``u_max``: [-u_max^2 Pb, sqrt(rho) Kb^T; *,
    -I] < 0, the form of (3.49)/(4.31). It holds on x^T Pb^-1 x < rho, and the delayed state
    x(t - d) lies there too, since V (>= x^T Pb^-1 x) does not grow above rho; with P and K for
    Pb and Kb, Theorem 3.1's form."""
    if u_max is None:
        return {}
    bmat = cp.bmat if xp is cp else np.block
    return {"force": force_constraint(bmat, Pb, Kb, u_max, rho)}


def _reciprocal_part(grid: _Grid, L: dict, R, S, h: float) -> None:
    """-(1/h) [e1; e2]^T [[R, S], [S^T, R]] [e1; e2] with e1 = E_eta_m - E_d and
    e2 = E_d - E_eta_M: the reciprocally convex bound (Park, Ko and Jeong 2011) of the
    interval part, which replaces the free matrices Y_j, M_j exactly (docs/reproduction.md)."""
    c = -1.0 / h
    lo, d, hi = L["x_eta_m"], L["x_d"], L["x_eta_M"]
    grid.add(lo, lo, c * R)
    grid.add(d, d, (2 * c) * R)
    grid.add(hi, hi, c * R)
    grid.add_sym(lo, d, -c * R)
    grid.add_sym(d, hi, -c * R)
    grid.add_sym(lo, d, c * S)
    grid.add_sym(lo, hi, -c * S)
    grid.add_sym(d, d, -c * S)
    grid.add_sym(d, hi, c * S)


def _free_from_reciprocal(R, S, L: dict, h: float) -> tuple[list, list]:
    """The free matrices Y, M of :func:`.reciprocal.free_matrices` as blocks over xi: with
    them (3.29) and (3.30) hold wherever the reciprocally convex inequality does, so the
    certificate keeps the thesis's form."""
    xi = L["xi_sizes"]
    e1, e2 = interval_selectors(xi, L["x_eta_m"], L["x_d"], L["x_eta_M"])
    Y, M = free_matrices(R, S, e1, e2, h)
    return _split(Y, xi), _split(M, xi)


def _reciprocal_synthesis_parts(vertices, v, eta_m, eta_M, m, rho, u_max=None) -> dict:
    """(3.29)-(3.31) in cvxpy with one reciprocally convex inequality per vertex in place of
    the pair (3.29), (3.30) and their free matrices (X_j eliminated, one S for all vertices),
    and [[R, S], [S^T, R]] (R = 2 Pb - S2b) as the part named 'reciprocal'."""
    A0, B0, B10, C10 = vertices[0][:4]
    n, nw, nz = A0.shape[0], B10.shape[1], C10.shape[0]
    L = _layout(n, nw, nz, m, with_x=False, with_ym=False)
    a, b = math.sqrt(eta_m / m), math.sqrt(eta_M - eta_m)
    F = _vertex_grids(vertices, L, v["Pb"], v["Kb"], a, b, cp)
    H = _shared_grid(L, v, m, nw, nz, a, True, cp)
    R = 2 * v["Pb"] - v["S2"]
    _reciprocal_part(H, L, R, v["S"], b * b)

    def coordinates(grid):
        return grid.interval_coordinates(L, b * b).difference_coordinates(a * a)

    H = coordinates(H)
    out = {}
    for i, f in enumerate(F):
        grid = _Grid(L["sizes"], cp)
        grid.merge(H)
        grid.merge(coordinates(f))
        out[f"(3.29)-(3.30) reciprocally convex, vertex {i + 1}"] = grid.build()
    out.update(_output_parts(vertices, v["Pb"], rho, cp))
    out.update(_force_part(v["Pb"], v["Kb"], u_max, rho, cp))
    out["reciprocal"] = cp.bmat([[R, v["S"]], [v["S"].T, R]])
    return out


def _pairs(F, G, H, sizes, xp, names, difference_h=None) -> dict:
    """Sigma_ii < 0 and Sigma_ij + Sigma_ji < 0 (i < j) for both families, each assembled once
    (in difference coordinates when ``difference_h`` is given). With one set of free matrices
    for all vertices the pairs are sums of the diagonal inequalities and are left out."""
    if difference_h is not None:
        F = [f.difference_coordinates(difference_h) for f in F]
        G = {s: [g.difference_coordinates(difference_h) for g in gs] for s, gs in G.items()}
        H = H.difference_coordinates(difference_h)
    out = {}
    r = len(F)
    common = len(G[1]) == 1  # one set of free matrices: Sigma_ij + Sigma_ji = Sigma_ii + Sigma_jj
    if common:
        G = {s: gs * r for s, gs in G.items()}
    for s, name in zip((1, 2), names):
        for i in range(r):
            for j in range(i, i + 1 if common else r):
                grid = _Grid(sizes, xp)
                grid.merge(H, 1.0 if i == j else 2.0)
                for part in (F[i], G[s][j]) if i == j else (F[i], F[j], G[s][i], G[s][j]):
                    grid.merge(part)
                label = f"{name} i={i + 1}" if i == j else f"{name} i={i + 1} j={j + 1}"
                out[label] = grid.build()
    return out


def _analysis_parts(vertices, K, v, eta_m, eta_M, m, rho, xp, eliminate_x=False, u_max=None):
    """Theorem 3.1's (3.8), (3.9), (3.22) for a fixed gain K, linear in P, Q1, Q2, S1, S2,
    X_j, Y_j, M_j; numpy or cvxpy. With ``eliminate_x`` the X_j column is replaced by its
    exact minimum (_jensen_x); with ``u_max`` the force bound (:func:`_force_part`)."""
    A0, B0, B10, C10 = vertices[0][:4]
    n, nw, nz = A0.shape[0], B10.shape[1], C10.shape[0]
    L = _layout(n, nw, nz, m)
    nxi = len(L["xi_sizes"])
    XI, YM = (nxi, nxi + 1) if not eliminate_x else (None, nxi)
    sizes = L["xi_sizes"] + ([n, n] if not eliminate_x else [n])
    a2, b2 = eta_m / m, eta_M - eta_m
    P, S1, S2, g = v["P"], v["S1"], v["S2"], v["g"]
    F = []
    for A, B, B1, C1, D1, _ in vertices:
        grid = _Grid(sizes, xp)
        wa = {0: A, L["x_d"]: B @ K, L["w"]: B1}  # W_Ai = [A_i, 0, B_i K, B1_i]
        wz = {0: C1, L["x_d"]: D1 @ K}  # W_z1i = [C1_i, 0, D1_i K, 0]
        for r, er in wa.items():
            grid.add_sym(r, 0, er.T @ P)  # sym(W_Ai^T P W_B)
            for c, ec in wa.items():
                grid.add(r, c, er.T @ (a2 * S1 + b2 * S2) @ ec)
        for r, er in wz.items():
            for c, ec in wz.items():
                grid.add(r, c, er.T @ ec)  # W_z1i^T W_z1i
        F.append(grid)
    sa, sb = math.sqrt(a2), math.sqrt(b2)
    G = {1: [], 2: []}
    for j in range(len(v["Y"])):
        X = None if eliminate_x else v["X"][j]
        Y, M = v["Y"][j], v["M"][j]
        for s, col in ((1, Y), (2, M)):
            grid = _Grid(sizes, xp)
            _free_part(grid, L, X, Y, M)
            for r, c in enumerate(col):
                grid.add_sym(r, YM, sb * c)
                if X is not None:
                    grid.add_sym(r, XI, sa * X[r])
            G[s].append(grid)
    H = _Grid(sizes, xp)
    _lyapunov_q_part(H, L, m, v["Q1"], v["Q2"])
    H.add(L["w"], L["w"], -g * np.eye(nw))
    if eliminate_x:
        _jensen_x(H, L, S1, a2)
    else:
        H.add(XI, XI, -S1)
    H.add(YM, YM, -S2)
    out = _pairs(F, G, H, sizes, xp, ("(3.8)", "(3.9)"), difference_h=a2 if eliminate_x else None)
    bmat = cp.bmat if xp is cp else np.block
    for i, (*_, C2) in enumerate(vertices):
        for q in range(C2.shape[0]):
            cq = C2[q : q + 1, :]
            out[f"(3.22) vertex {i + 1} constraint {q + 1}"] = bmat(
                [[-P, math.sqrt(rho) * cq.T], [math.sqrt(rho) * cq, -np.eye(1)]]
            )
    out.update(_force_part(P, K, u_max, rho, xp))
    return out


def _vertices(plant, mass_ranges, stroke_limit, tyre_rows) -> list[StateSpace]:
    """The vertex plants: a car (with ``mass_ranges``: its polytope), a StateSpace, or a
    non-empty list of StateSpaces of equal dimensions."""
    if mass_ranges is not None:
        if isinstance(plant, StateSpace | list | tuple):
            raise SettingsError(
                "mass_ranges: a polytope of masses needs a car (QuarterCar, HalfCar, FullCar) "
                f"as plant, got {type(plant).__name__}"
            )
        around_the_car(plant, mass_ranges)
        vertices = polytope(plant, mass_ranges, stroke_limit, tyre_rows)
        constrained_states(vertices)
        return vertices
    if isinstance(plant, list | tuple):
        if not plant:
            raise SettingsError("plant: expected at least one vertex StateSpace, got []")
        for k, p in enumerate(plant):
            if not isinstance(p, StateSpace):
                raise SettingsError(f"plant[{k}]: expected a StateSpace, got {p!r}")
            if p.B.shape != plant[0].B.shape or p.B1.shape != plant[0].B1.shape:
                raise SettingsError(f"plant[{k}]: dimensions differ from plant[0]")
        constrained_states(plant)
        return list(plant)
    return [plant_of(plant, stroke_limit, tyre_rows)]


def _delay_range(delay_min, delay_max, partitions) -> tuple[float, float, int]:
    eta_m, eta_M = delay_interval(delay_min, delay_max)
    m = integer(partitions, "partitions", SettingsError, low=1, high=MAX_PARTITIONS)
    return eta_m, eta_M, m


def _split(var, sizes):
    """A tall variable as its list of row blocks."""
    out, start = [], 0
    for s in sizes:
        out.append(var[start : start + s, :])
        start += s
    return out


def _variables(lyapunov: str, n: int, m: int, xi: list, sets: int) -> tuple[dict, dict]:
    """The Lyapunov-Krasovskii matrices (``lyapunov``, Q1, Q2, S1, S2), gamma^2 and ``sets``
    free matrices Y_j, M_j over xi (v[k] as row blocks, free[k] whole; none when ``sets`` is 0,
    the reciprocally convex form)."""
    v = {k: cp.Variable((n, n), symmetric=True) for k in (lyapunov, "Q2", "S1", "S2")}
    v["Q1"] = cp.Variable((m * n, m * n), symmetric=True)
    v["g"] = cp.Variable(nonneg=True)
    free = {k: [cp.Variable((sum(xi), n)) for _ in range(sets)] for k in ("Y", "M")}
    for k in ("Y", "M"):
        v[k] = [_split(z, xi) for z in free[k]]
    return v, free


def _original_units(v, free, E, lyapunov, m, nw, xi, copies) -> tuple[dict, dict]:
    """The solved matrices by the congruence E back to original units: E V E for the n x n
    ones, (I_m kron E) Q1 (I_m kron E), diag(E, ..., E, I) Y E and likewise M (``free``: their
    values in the solver's units), each free set repeated ``copies`` times (one per vertex)."""
    Em = np.kron(np.eye(m), E)
    Exi = xi_congruence(E, m + 3, nw)
    orig = {k: E @ v[k].value @ E for k in (lyapunov, "Q2", "S1", "S2")}
    orig["Q1"] = Em @ v["Q1"].value @ Em
    orig["g"] = v["g"].value
    full = {k: [Exi @ z @ E for z in free[k]] * copies for k in ("Y", "M")}
    for k in ("Y", "M"):
        orig[k] = [_split(z, xi) for z in full[k]]
    return orig, full


def _add_jensen_x(orig, full, R, layout, h, vertices) -> None:
    """The eliminated X_j at its minimum (the same for every vertex), for the rebuilt check."""
    x_blocks = _jensen_x_value(R, layout, h)
    orig["X"] = [x_blocks for _ in vertices]
    full["X"] = [np.vstack(x_blocks) for _ in vertices]


def _verification(orig, positive, parts) -> Verification:
    """Every positive matrix and every rebuilt inequality of ``parts`` (name -> matrix)."""
    verification = Verification()
    for k in positive:
        verification.add(f"{k} > 0", orig[k], sense="pos")
    for name, M in parts.items():
        verification.add(name, M)
    return verification


SYNTHESIS_POSITIVE = ("Pb", "Q1", "Q2", "S1", "S2")
ANALYSIS_POSITIVE = ("P", "Q1", "Q2", "S1", "S2")


def _rebuilt(design: Design, matrices) -> tuple:
    """From a design: its vertex plants (original units), delay interval, partitions, rho,
    and its certificate with the free matrices X, Y, M split by the blocks of xi (3.15)."""
    s, c = design.settings, design.certificate
    vertices = _vertices(design.plant, s["mass_ranges"], s["stroke_limit"], s["tyre_rows"])
    n, nw = vertices[0].A.shape[0], vertices[0].B1.shape[1]
    xi = _layout(n, nw, 1, s["partitions"])["xi_sizes"]
    orig = {k: c[k] for k in matrices}
    orig["g"] = c["g"]
    for k in ("X", "Y", "M"):
        orig[k] = [_split(z, xi) for z in c[k]]
    originals = [(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in vertices]
    return originals, s["delay_min"], s["delay_max"], s["partitions"], s["rho"], orig


def _gain(design: Design, originals) -> np.ndarray:
    """The design's state-feedback gain, one row per input of its plant."""
    _, B, *_ = originals[0]
    return as_matrix(design.K, "K", shape=(B.shape[1], B.shape[0]))


@verifier("Theorem 3.2")
def _verify_3_2(design: Design) -> Verification:
    """(3.26)-(3.30) rebuilt for the design's gain K (Kb = K Pb), the certificate's Pb, Q_i,
    S_i, X_j, Y_j, M_j as the witness."""
    originals, eta_m, eta_M, m, rho, orig = _rebuilt(design, SYNTHESIS_POSITIVE)
    orig["Kb"] = _gain(design, originals) @ orig["Pb"]
    u_max = design.settings["u_max"]
    parts = _synthesis_parts(originals, orig, eta_m, eta_M, m, rho, np, u_max=u_max)
    return _verification(orig, SYNTHESIS_POSITIVE, parts)


@verifier("Theorem 3.1")
def _verify_3_1(design: Design) -> Verification:
    """(3.23)-(3.25) rebuilt from the design's certificate for its gain."""
    originals, eta_m, eta_M, m, rho, orig = _rebuilt(design, ANALYSIS_POSITIVE)
    K, u_max = _gain(design, originals), design.settings["u_max"]
    parts = _analysis_parts(originals, K, orig, eta_m, eta_M, m, rho, np, u_max=u_max)
    return _verification(orig, ANALYSIS_POSITIVE, parts)


@dataclass(frozen=True)
class _Problem:
    """The data of Theorems 3.1/3.2: the plant as given and its vertex plants, the delay
    interval and its partitions, and the record of every setting."""

    plant: object
    vertices: list
    eta_m: float
    eta_M: float
    m: int
    rho: float
    force_scale: float
    vertex_free_matrices: bool
    settings: dict


def _problem(
    plant,
    delay_min,
    delay_max,
    partitions,
    rho,
    mass_ranges,
    stroke_limit,
    tyre_rows,
    force_scale,
    vertex_free_matrices,
    margin,
    u_max,
) -> _Problem:
    """The checked data of a Theorem 3.1/3.2 problem."""
    vertices = _vertices(plant, mass_ranges, stroke_limit, tyre_rows)
    eta_m, eta_M, m = _delay_range(delay_min, delay_max, partitions)
    rho = positive(rho, "rho")
    margin = positive(margin, "margin")
    force_scale = positive(force_scale, "force_scale")
    settings = {
        "delay_min": eta_m,
        "delay_max": eta_M,
        "partitions": m,
        "mass_ranges": None if mass_ranges is None else dict(mass_ranges),
        "u_max": None if u_max is None else positive(u_max, "u_max"),
        "vertex_free_matrices": vertex_free_matrices,
        **solve_settings(plant, stroke_limit, tyre_rows, rho, margin, force_scale=force_scale),
    }
    return _Problem(
        plant, vertices, eta_m, eta_M, m, rho, force_scale, vertex_free_matrices, settings
    )


def delay_partitioned_state_feedback(
    plant,
    *,
    delay_min: float,
    delay_max: float,
    u_max: float | None = None,
    partitions: int = 1,
    rho: float = RHO,
    mass_ranges: dict | None = None,
    stroke_limit=None,
    tyre_rows: str | None = None,
    force_scale: float = 1e2,
    vertex_free_matrices: bool = False,
    margin: float = WIDE_MARGIN,
    solver: str = "auto",
) -> Design:
    problem = _problem(
        plant,
        delay_min,
        delay_max,
        partitions,
        rho,
        mass_ranges,
        stroke_limit,
        tyre_rows,
        force_scale,
        vertex_free_matrices,
        margin,
        u_max,
    )
    return with_solver_fallback(
        lambda name: with_margin_retry(
            lambda mg: _theorem_3_2(problem, mg, name), problem.settings["margin"], attempts=2
        ),
        solver,
    )


_PARAMETERS = """
    delay_min, delay_max : float
        The interval 0 < delay_min <= d(t) <= delay_max of the input delay, s (the thesis's
        eta_m, eta_M); d(t) may vary at any rate.
    u_max : float, optional
        The actuator force limit, N: ``|u| <= u_max`` certified with the other limits (an
        inequality of the form of (3.49)/(4.31), which the thesis's Theorem 3.2 does not
        have); none when omitted.
    partitions : int
        m, the number of pieces the constant part delay_min is split into (3.10)-(3.13).
    rho : float
        The level of the ellipsoid on which ``|z2_q| <= 1`` is certified.
    mass_ranges : dict, optional
        With a car as plant, the mass ranges whose polytope of vertex plants is certified
        (Section 3.2.3: ``{"m_uf": (36, 44), "m_ur": (40.5, 49.5)}``).
    stroke_limit, tyre_rows
        Normalise a car's z2, as in ``HalfCar.state_space`` (default 0.08 m and 'physical').
    force_scale : float
        Rescales the force for the solver only, N.
    vertex_free_matrices : bool
        On a polytope, let the free matrices Y_j, M_j depend on the vertex (with the pair
        conditions (3.27)), as the thesis does; False (the default) uses one set for all
        vertices, a restriction that is much cheaper (docs/reproduction.md says what it
        costs in gamma). X_j is eliminated exactly either way.
    margin : float
        The strictness margin (:data:`~suspension.synthesis.lmi.WIDE_MARGIN`): Clarabel ends
        these problems with 'almost solved' points, which at 1e-6 fail the rebuilt check
        (retried with a ten times larger margin when the check fails).
    solver : {'auto', 'clarabel', 'sdpa'}
        'sdpa' needs the optional extra ``suspension[sdpa]``; 'auto' takes SDPA when installed
        and Clarabel if SDPA fails in any way (docs/performance.md)."""


delay_partitioned_state_feedback.__doc__ = (
    """Theorem 3.2: the state feedback u = K x(t - d(t)) minimising gamma for every input delay
    delay_min <= d(t) <= delay_max, with ``|z2_q| <= 1``, over the vertices of the plant.

    Parameters
    ----------
    plant : QuarterCar, HalfCar, StateSpace or list of StateSpace
        The plant: a car (with ``mass_ranges``, its polytope), a StateSpace, or the vertex
        StateSpaces of a polytope."""
    + _PARAMETERS
    + """

    Returns
    -------
    Design
        ``K``, ``gamma``, the certificate, ``hinf_norm`` per vertex and ``delayed_hinf_norm``
        at delay_min and delay_max.

    Raises
    ------
    SynthesisError
        No gain exists, or no solution passes the rebuilt check.

    Examples
    --------
    Section 3.2.3 (thesis 7.1277, computed with ``tyre_rows="printed"``)::

        delay_partitioned_state_feedback(HalfCar(), delay_min=1e-3, delay_max=5e-3)

    and its four-vertex polytope (thesis 7.9560)::

        delay_partitioned_state_feedback(
            HalfCar(), delay_min=1e-3, delay_max=5e-3,
            mass_ranges={"m_uf": (36, 44), "m_ur": (40.5, 49.5)})
    """
)


def _scaled_limit(p: _Problem, scaling) -> float | None:
    """The problem's force limit in the solver's force unit, None without one."""
    u_max = p.settings["u_max"]
    return None if u_max is None else u_max / scaling.force


def _theorem_3_2(p: _Problem, margin: float, solver: str) -> Design:
    """The solve of Theorem 3.2 at one strictness margin: with one set of free matrices in
    the reciprocally convex form (exact, docs/reproduction.md), with vertex-dependent ones as
    the thesis prints (3.26)-(3.30)."""
    vertices, eta_m, eta_M, m = p.vertices, p.eta_m, p.eta_M, p.m
    scaling = Scaling.for_constraints(vertices[0].C2, p.force_scale)
    scaled = [scaling.plant(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in vertices]
    n, nu = vertices[0].B.shape
    nw = vertices[0].B1.shape[1]
    layout = _layout(n, nw, 1, m)
    xi = layout["xi_sizes"]
    sets = len(vertices) if p.vertex_free_matrices else 0
    v, free = _variables("Pb", n, m, xi, sets)
    v["Kb"] = cp.Variable((nu, n))
    constraints = [v[k] >> margin * np.eye(v[k].shape[0]) for k in SYNTHESIS_POSITIVE]
    u_scaled = _scaled_limit(p, scaling)
    if p.vertex_free_matrices:
        blocks = _synthesis_parts(
            scaled, v, eta_m, eta_M, m, p.rho, cp, eliminate_x=True, u_max=u_scaled
        )
    else:
        v["S"] = cp.Variable((n, n))
        blocks = _reciprocal_synthesis_parts(scaled, v, eta_m, eta_M, m, p.rho, u_max=u_scaled)
        reciprocal = blocks.pop("reciprocal")
        constraints.append(symmetric(reciprocal) >> margin * np.eye(2 * n))
    # 2 Pb - S1b > 0, the X_j column's diagonal block of (3.29)/(3.30), kept apart
    constraints += strictly_negative([*blocks.values(), v["S1"] - 2 * v["Pb"]], margin)
    what = "Theorem 3.2 delay-partitioned state feedback"
    solved = _solved(cp.Problem(cp.Minimize(v["g"]), constraints), what, solver, vertices)
    if not p.vertex_free_matrices:
        R = 2 * v["Pb"].value - v["S2"].value
        Y, M = _free_from_reciprocal(R, v["S"].value, layout, eta_M - eta_m)
        free = {"Y": [np.vstack(Y)], "M": [np.vstack(M)]}
    else:
        free = {k: [z.value for z in zs] for k, zs in free.items()}
    return _synthesis_design(p, scaling, solved, what, solver, v, free)


def _synthesis_design(p: _Problem, scaling, solved, what, solver, v, free) -> Design:
    """Theorem 3.2's design from a solve: the certificate in original units, its free matrices
    (``free``: Y and M in the solver's units, one set or one per vertex) repeated per vertex and
    X_j at its minimum, K = Kb Pb^-1, verified."""
    vertices, m = p.vertices, p.m
    n, nw = vertices[0].A.shape[0], vertices[0].B1.shape[1]
    layout = _layout(n, nw, 1, m)
    xi = layout["xi_sizes"]
    # back to original units: x = T x_s, so every matrix by the congruence T; Kb = u_scale Kb_s T
    T = scaling.T
    copies = len(vertices) // len(free["Y"])
    orig, full = _original_units(v, free, T, "Pb", m, nw, xi, copies)
    orig["Kb"] = scaling.force * v["Kb"].value @ T
    _add_jensen_x(orig, full, 2 * orig["Pb"] - orig["S1"], layout, p.eta_m / m, vertices)
    K = orig["Kb"] @ np.linalg.inv(orig["Pb"])
    certificate = {k: orig[k] for k in SYNTHESIS_POSITIVE}
    certificate.update({k: full[k] for k in ("X", "Y", "M")})
    certificate["g"] = float(orig["g"])
    return verified_design(
        "Theorem 3.2",
        solved,
        what,
        K=K,
        gamma=math.sqrt(orig["g"]),
        plant=p.plant,
        settings={**p.settings, "solver": solver},
        certificate=certificate,
        hinf_norm=[state_feedback_hinf_norm(q, K) for q in vertices],
        delayed_hinf_norm=delayed_hinf_norms(
            vertices, [StateFeedback(K)] * len(vertices), (p.eta_m, p.eta_M)
        ),
    )


def analyze_delay_partitioned_state_feedback(
    plant,
    K,
    *,
    delay_min: float,
    delay_max: float,
    u_max: float | None = None,
    partitions: int = 1,
    rho: float = RHO,
    mass_ranges: dict | None = None,
    stroke_limit=None,
    tyre_rows: str | None = None,
    force_scale: float = 1e2,
    vertex_free_matrices: bool = False,
    margin: float = WIDE_MARGIN,
    solver: str = "clarabel",
) -> Design:
    problem = _problem(
        plant,
        delay_min,
        delay_max,
        partitions,
        rho,
        mass_ranges,
        stroke_limit,
        tyre_rows,
        force_scale,
        vertex_free_matrices,
        margin,
        u_max,
    )
    n, nu = problem.vertices[0].B.shape
    K = as_matrix(K, "K", (nu, n))
    return with_solver_fallback(
        lambda name: with_margin_retry(
            lambda mg: _theorem_3_1(problem, K, mg, name), problem.settings["margin"], attempts=2
        ),
        solver,
    )


analyze_delay_partitioned_state_feedback.__doc__ = (
    """Theorem 3.1: the smallest gamma that (3.23)-(3.25) certify for a given gain K under every
    input delay delay_min <= d(t) <= delay_max, over the plant's vertices.

    Parameters
    ----------
    plant : QuarterCar, HalfCar, StateSpace or list of StateSpace
        As in :func:`delay_partitioned_state_feedback`.
    K : array_like
        The gain, shape (inputs, states)."""
    + _PARAMETERS.replace(
        "solver : {'auto', 'clarabel', 'sdpa'}",
        "solver : {'clarabel', 'auto', 'sdpa'}\n        Clarabel by default: on the analysis "
        "SDPA's defaults proved fragile (a false\n        'infeasible' on the quarter car at m = "
        "2).",
    )
    + """

    Returns
    -------
    Design

    Raises
    ------
    SynthesisError
        K cannot be certified.
    """
)


def _theorem_3_1(p: _Problem, K, margin: float, solver: str) -> Design:
    """The solve of Theorem 3.1 at one strictness margin."""
    vertices, eta_m, eta_M, m = p.vertices, p.eta_m, p.eta_M, p.m
    rho, force_scale, vertex_free_matrices = p.rho, p.force_scale, p.vertex_free_matrices
    n = vertices[0].B.shape[0]
    nw = vertices[0].B1.shape[1]
    scaling = Scaling.for_constraints(vertices[0].C2, force_scale)
    scaled = [scaling.plant(p.A, p.B, p.B1, p.C1, p.D1, p.C2) for p in vertices]
    layout = _layout(n, nw, 1, m)
    xi = layout["xi_sizes"]
    sets = len(vertices) if vertex_free_matrices else 1
    v, free = _variables("P", n, m, xi, sets)
    positive = ANALYSIS_POSITIVE
    constraints = [v[k] >> margin * np.eye(v[k].shape[0]) for k in positive]
    blocks = _analysis_parts(
        scaled,
        scaling.gain_in(K),
        v,
        eta_m,
        eta_M,
        m,
        rho,
        cp,
        eliminate_x=True,
        u_max=_scaled_limit(p, scaling),
    )
    constraints += strictly_negative(blocks.values(), margin)
    what = "Theorem 3.1 analysis"
    solved = _solved(cp.Problem(cp.Minimize(v["g"]), constraints), what, solver, vertices)
    # back to original units: P-form matrices by the congruence T^-1
    Ti = np.diag(1.0 / scaling.states)
    values = {k: [z.value for z in zs] for k, zs in free.items()}
    orig, full = _original_units(v, values, Ti, "P", m, nw, xi, len(vertices) // sets)
    _add_jensen_x(orig, full, orig["S1"], layout, eta_m / m, vertices)
    certificate = {k: orig[k] for k in positive}
    certificate.update(full)
    certificate["g"] = float(orig["g"])
    return verified_design(
        "Theorem 3.1",
        solved,
        what,
        K=K,
        gamma=math.sqrt(orig["g"]),
        plant=p.plant,
        settings={**p.settings, "solver": solver},
        certificate=certificate,
        hinf_norm=[state_feedback_hinf_norm(p, K) for p in vertices],
    )


analysis_of(analyze_delay_partitioned_state_feedback, "Theorem 3.1", "Theorem 3.2")
