"""The bound a fixed state feedback certifies across many sampled plants: Corollary 4.1 per
sample, solved natively (Clarabel's Rust crate, in parallel) or through one compiled cvxpy
problem whose data are parameters (DPP), and every sample verified in numpy.

Both backends solve the same problem, in the scaled units of ``analyze_state_feedback``
(states by their constraint ranges, the force by u_max, the same margin) and reduced exactly:
given Pb > 0, the force LMI (4.31) ``[-u^2 Pb, sqrt(rho) Pb K^T; *, -I] < 0`` is its Schur
complement rho K Pb K^T < u^2 I (nu x nu), and each output LMI (4.32) is the scalar inequality
rho c_q Pb c_q^T < 1 (the cones become linear rows; the gain in time is in
docs/performance.md). The verification rebuilds
the thesis's own (4.30)-(4.32) in numpy, so the reduction is checked, not trusted.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from .. import interrupts
from ..errors import SettingsError
from ._common import plant_of, positive
from .lmi import MARGIN, RHO, Scaling, Verification, as_matrix, strictly_negative
from .state_feedback import corollary_4_1_blocks

BACKENDS = ("auto", "native", "cvxpy")


def native_available() -> bool:
    """Whether the extension was built with the native LMI path (cargo feature native-lmi)."""
    from .. import _native

    return bool(getattr(_native, "NATIVE_LMI", False))


def _backend(backend: str) -> str:
    if backend not in BACKENDS:
        raise SettingsError(f"backend: expected one of {BACKENDS}, got {backend!r}")
    if backend == "auto":
        return "native" if native_available() else "cvxpy"
    if backend == "native" and not native_available():
        raise SettingsError(
            "backend: 'native' needs the extension built with the native-lmi feature "
            "(MATURIN_PEP517_ARGS='--features native-lmi' pip install ., with Debian's "
            "libopenblas-dev and libgfortran-12-dev); use 'cvxpy' or 'auto'"
        )
    return backend


@dataclass
class BoundSamples:
    """The bounds certified on sampled plants.

    Attributes
    ----------
    gamma : numpy.ndarray
        Per sample, the certified bound (NaN where no certificate exists).
    verified : numpy.ndarray
        Per sample, whether the rebuilt inequalities hold.
    status : list of str
        Per sample, the solver's word.
    backend : str
        'native' or 'cvxpy'.
    solve_time, verify_time : float
        The total wall time of the solves and of the verification, s.
    solver_time : float
        The sum of Clarabel's own solve times, s (on several threads it can exceed the wall
        time).
    certificates : list
        Per sample, the solved Pbar and its verification (None where none).
    """

    gamma: np.ndarray
    verified: np.ndarray
    status: list[str]
    backend: str
    solve_time: float
    verify_time: float
    solver_time: float
    certificates: list = field(default_factory=list, repr=False)

    @property
    def certified(self) -> np.ndarray:
        """Samples with a verified bound."""
        return self.verified & np.isfinite(self.gamma)


def _scaled_samples(plants, u_max):
    out = []
    for ss in plants:
        scaling = Scaling.for_constraints(ss.C2, u_max or 1.0)
        out.append((ss, scaling, scaling.plant(ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2)))
    return out


def _native(scaled, K, u_max, rho, margin, threads):
    from .. import _native as native

    specs = [
        dict(zip(("A", "B", "B1", "C1", "D1", "C2"), data), K=scaling.gain_in(K))
        for _, scaling, data in scaled
    ]
    u = None if u_max is None else 1.0
    # in chunks, so that Ctrl-C (looked at between native calls) and interrupts from any
    # thread stop a long Monte Carlo
    out = []
    for i in range(0, len(specs), NATIVE_CHUNK):
        interrupts.check()
        chunk = native.analyze_state_feedback_samples(
            specs[i : i + NATIVE_CHUNK], u, rho, margin, threads
        )
        out += [
            (r.get("gamma_squared"), r.get("pbar"), r["status"], r.get("solve_time", 0.0))
            for r in chunk
        ]
    return out


NATIVE_CHUNK = 32
"""Samples per native call: a few tens of milliseconds of solves between looks at Ctrl-C."""


class _Compiled:
    """The reduced problem for a fixed K as one cvxpy problem with the closed-loop data as
    parameters, compiled on its first solve and reused for every sample of the same
    dimensions. DPP allows no parameter @ variable @ parameter product, so the quadratic
    forms c Pb c^T and K_i Pb K_j^T are written as sum(multiply(c^T c, Pb)) with the outer
    products as parameters."""

    def __init__(self, n, nu, nw, nz, nq, with_force, rho, margin):
        self.acl = cp.Parameter((n, n))
        self.ccl = cp.Parameter((nz, n))
        self.b1 = cp.Parameter((n, nw))
        self.kk = [[cp.Parameter((n, n)) for _ in range(nu)] for _ in range(nu)]
        self.cc = [cp.Parameter((n, n)) for _ in range(nq)]
        self.with_force = with_force
        self.pb = cp.Variable((n, n), symmetric=True)
        self.g = cp.Variable(nonneg=True)
        pb, g = self.pb, self.g
        perf = cp.bmat(
            [
                [self.acl @ pb + pb @ self.acl.T, self.b1, pb @ self.ccl.T],
                [self.b1.T, -g * np.eye(nw), np.zeros((nw, nz))],
                [self.ccl @ pb, np.zeros((nz, nw)), -np.eye(nz)],
            ]
        )
        blocks = [perf]
        if with_force:  # rho K Pb K^T < I (u_max = 1 in scaled units)
            kpk = cp.bmat([[rho * cp.sum(cp.multiply(w, pb)) for w in row] for row in self.kk])
            blocks.append(kpk - np.eye(nu))
        constraints = [pb >> margin * np.eye(n), *strictly_negative(blocks, margin)]
        # rho c_q Pb c_q^T < 1 for each constrained output
        constraints += [rho * cp.sum(cp.multiply(c, pb)) <= 1 - margin for c in self.cc]
        self.problem = cp.Problem(cp.Minimize(g), constraints)

    def solve(self, data, Ks):
        A, B, B1, C1, D1, C2 = data
        self.acl.value = A + B @ Ks
        self.ccl.value = C1 + D1 @ Ks
        self.b1.value = B1
        for i, row in enumerate(self.kk):
            for j, w in enumerate(row):
                w.value = np.outer(Ks[i], Ks[j])
        for q, c in enumerate(self.cc):
            c.value = np.outer(C2[q], C2[q])
        try:
            self.problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return None, None, "solver_error", 0.0
        own = self.problem.solver_stats.solve_time or 0.0
        if self.problem.status not in ("optimal", "optimal_inaccurate"):
            return None, None, self.problem.status, own
        return float(self.g.value), self.pb.value, self.problem.status, own


def _cvxpy(scaled, K, u_max, rho, margin):
    compiled: dict[tuple, _Compiled] = {}
    out = []
    for ss, scaling, data in scaled:
        n, nu = ss.B.shape
        key = (n, nu, ss.B1.shape[1], ss.C1.shape[0], ss.C2.shape[0])
        if key not in compiled:
            compiled[key] = _Compiled(*key, u_max is not None, rho, margin)
        out.append(compiled[key].solve(data, scaling.gain_in(K)))
    return out


def _verified(scaled, solved, K, u, rho) -> tuple:
    """(gamma, verified, certificates) of each sample: its solved Pb back in original units
    and (4.30)-(4.32) rebuilt in numpy; NaN and None where the solve found no certificate."""
    gamma = np.full(len(scaled), np.nan)
    verified = np.zeros(len(scaled), dtype=bool)
    certificates = []
    for i, ((ss, scaling, _), (g, pb_s, _, _)) in enumerate(zip(scaled, solved, strict=True)):
        if g is None:
            certificates.append(None)
            continue
        pb = scaling.T @ np.asarray(pb_s) @ scaling.T
        check = Verification()
        check.add("Pb > 0", pb, sense="pos")
        for name, M in corollary_4_1_blocks(
            ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2, pb, K @ pb, g, u, rho, np
        ).items():
            check.add(name, M)
        gamma[i] = math.sqrt(g)
        verified[i] = check.ok
        certificates.append({"Pbar": pb, "verification": check})
    return gamma, verified, certificates


@interrupts.watched
def certified_bound_samples(
    plants,
    K,
    *,
    u_max: float | None = None,
    rho: float = RHO,
    stroke_limit=None,
    tyre_rows: str | None = None,
    backend: str = "auto",
    threads: int = 0,
    margin: float = MARGIN,
) -> BoundSamples:
    """Corollary 4.1 for the gain ``K`` on each of ``plants``: the distribution of the
    certified H-infinity bound over sampled masses.

    Parameters
    ----------
    plants : sequence of StateSpace or cars
        The plants, for example ``uncertainty.sampled_plants(...)``.
    K : array_like
        The gain, shape (inputs, states).
    u_max : float, optional
        The force limit, N: the force LMI (4.31) only when given.
    rho : float
        The level of the ellipsoid on which the limits are certified.
    stroke_limit, tyre_rows
        Normalise the z2 of plants given as cars, as in ``QuarterCar.state_space``.
    backend : {'auto', 'native', 'cvxpy'}
        'native' (Clarabel's Rust crate, an opt-in build feature), 'cvxpy' (one compiled DPP
        problem reused) or 'auto' (native when built); the values agree to about 1e-8.
    threads : int
        The native backend's threads, 0 for all.
    margin : float
        The strictness margin of every LMI in scaled units.

    Returns
    -------
    BoundSamples
        A sample whose loop K cannot certify gets gamma NaN and the solver's status; every
        other sample is rebuilt and checked in numpy in original units (``verified``).
    """
    backend = _backend(backend)
    if isinstance(plants, (str, bytes)) or not hasattr(plants, "__iter__"):
        raise SettingsError(f"plants: expected a list of plants, got {plants!r}")
    plants = [plant_of(p, stroke_limit, tyre_rows) for p in plants]
    if not plants:
        raise SettingsError("plants: expected at least one plant")
    n, nu = plants[0].B.shape
    K = as_matrix(K, "K", (nu, n))
    rho = positive(rho, "rho")
    u = None if u_max is None else positive(u_max, "u_max")
    margin = positive(margin, "margin")
    if not isinstance(threads, int) or threads < 0:
        raise SettingsError(f"threads: expected a non-negative integer, got {threads!r}")
    for i, p in enumerate(plants):
        if p.B.shape != (n, nu):
            raise SettingsError(f"plants[{i}]: expected B of shape {(n, nu)}, got {p.B.shape}")

    scaled = _scaled_samples(plants, u)
    start = time.perf_counter()
    if backend == "native":
        solved = _native(scaled, K, u, rho, margin, threads)
    else:
        solved = _cvxpy(scaled, K, u, rho, margin)
    solve_time = time.perf_counter() - start

    start = time.perf_counter()
    gamma, verified, certificates = _verified(scaled, solved, K, u, rho)
    verify_time = time.perf_counter() - start
    return BoundSamples(
        gamma=gamma,
        verified=verified,
        status=[s for _, _, s, _ in solved],
        backend=backend,
        solve_time=solve_time,
        solver_time=sum(t for *_, t in solved),
        verify_time=verify_time,
        certificates=certificates,
    )
