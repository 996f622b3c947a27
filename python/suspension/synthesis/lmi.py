"""The shared LMI toolkit: symmetric blocks, an exact rescaling of states and forces, the solve
with Clarabel and status handling, and the verification of every inequality rebuilt in numpy
from the solved variables in original units.

Clarabel stalls or reports numerical errors on the raw suspension data (entries from 1e-2 to
1e5) and solves reliably once states and force are rescaled: x = T x_s with T diagonal and
u = u_scale u_s (w and z1 unscaled, so gamma is unchanged). A strictness margin of ``MARGIN`` in
scaled units keeps the solution strictly feasible; the verification then requires every rebuilt
matrix, normalised by its diagonal (which keeps its inertia), to be negative definite.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import time
import warnings
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from ..errors import SynthesisError

MARGIN = 1e-6
"""Strictness margin of every LMI in scaled units: M <= -MARGIN I."""

ACCEPTED = ("optimal", "optimal_inaccurate")


def sym(m):
    """M + M^T (the thesis's sym(.)), for numpy arrays and cvxpy expressions."""
    return m + m.T


def symmetric(m):
    """The symmetric part (M + M^T)/2 of a block expression: cvxpy's PSD constraints need an
    expression it can see is symmetric."""
    return 0.5 * (m + m.T)


def output_constraint(bmat, Pb, cq, rho: float):
    """[-Pb, sqrt(rho) Pb c_q^T; *, -1] < 0: |z2_q| <= 1 on the ellipsoid x^T Pb^-1 x < rho
    ((4.32), (4.29), (5.18)/(5.28), (6.10)); ``bmat`` is np.block or cp.bmat."""
    return bmat(
        [
            [-Pb, math.sqrt(rho) * Pb @ cq.T],
            [math.sqrt(rho) * cq @ Pb, -np.eye(1)],
        ]
    )


def strictly_negative(blocks, margin: float) -> list:
    """cvxpy constraints M <= -margin I for every block expression M."""
    return [symmetric(M) << -margin * np.eye(M.shape[0]) for M in blocks]


@dataclass(frozen=True)
class Scaling:
    """x = T x_s (T diagonal), u = u_scale u_s."""

    states: np.ndarray
    force: float

    @classmethod
    def for_constraints(cls, c2: np.ndarray, force: float) -> Scaling:
        """States scaled by their constraint range (1 / largest |C2| entry of the column, for
        example z_max for a stroke), the others by 1; the force by ``force`` (u_max)."""
        c2 = np.asarray(c2, float)
        col = np.max(np.abs(c2), axis=0)
        t = np.where(col > 0, 1.0 / np.where(col > 0, col, 1.0), 1.0)
        return cls(t, float(force))

    @property
    def T(self) -> np.ndarray:
        return np.diag(self.states)

    def plant(self, A, B, B1, C1, D1, C2):
        """The scaled plant (A_s, B_s, B1_s, C1_s, D1_s, C2_s)."""
        t, ti = self.T, np.diag(1.0 / self.states)
        return (ti @ A @ t, ti @ B * self.force, ti @ B1, C1 @ t, D1 * self.force, C2 @ t)

    def gain_back(self, K_s: np.ndarray) -> np.ndarray:
        """u = u_scale K_s x_s = (u_scale K_s T^-1) x."""
        return self.force * K_s @ np.diag(1.0 / self.states)

    def gain_in(self, K: np.ndarray) -> np.ndarray:
        return K @ self.T / self.force


def xi_congruence(E: np.ndarray, blocks: int, nw: int, w_scale: float = 1.0) -> np.ndarray:
    """diag(E, ..., E, w_scale I_nw) with ``blocks`` copies of E: the congruence carrying a
    free-weighting matrix over xi = [x-blocks..., w] between the solver's and the original
    coordinates (the rows of M, N, X, Y of the delay theorems)."""
    k = E.shape[0] * blocks
    return np.block(
        [
            [np.kron(np.eye(blocks), E), np.zeros((k, nw))],
            [np.zeros((nw, k)), w_scale * np.eye(nw)],
        ]
    )


@dataclass
class Verification:
    """Largest eigenvalue of each rebuilt inequality, normalised by its diagonal."""

    margins: dict[str, float] = field(default_factory=dict)

    def add(self, name: str, matrix: np.ndarray, sense: str = "neg") -> None:
        """Records lambda_max of D M D (sense 'neg': M < 0 wanted) or of -D M D ('pos')."""
        m = 0.5 * (matrix + matrix.T)
        if sense == "pos":
            m = -m
        d = np.sqrt(np.abs(np.diag(m)))
        d[d == 0] = 1.0
        normalised = m / np.outer(d, d)
        self.margins[name] = float(np.max(np.linalg.eigvalsh(normalised)))

    @property
    def worst(self) -> float:
        return max(self.margins.values()) if self.margins else -np.inf

    @property
    def ok(self) -> bool:
        return self.worst < 0.0


@dataclass
class Solved:
    problem: cp.Problem
    status: str
    compile_time: float
    solve_time: float


SOLVERS = ("auto", "clarabel", "sdpa")
"""``solver`` choices of the large delay designs: Clarabel (always there), SDPA (the optional
extra ``suspension[sdpa]``, GPL-2 licensed), or 'auto': SDPA when installed, else Clarabel."""


def sdpa_installed() -> bool:
    try:
        import sdpap  # noqa: F401
    except ImportError:
        return False
    return True


def solver_choice(solver: str) -> str:
    """The solver ``solver`` names ('auto' resolved), or a SettingsError."""
    from ..errors import SettingsError

    if solver not in SOLVERS:
        raise SettingsError(f"solver: expected one of {SOLVERS}, got {solver!r}")
    if solver == "sdpa" and not sdpa_installed():
        raise SettingsError(
            "solver: 'sdpa' needs the sdpa-python package (pip install 'suspension[sdpa]')"
        )
    if solver == "auto":
        return "sdpa" if sdpa_installed() else "clarabel"
    return solver


def with_solver_fallback(design, solver: str):
    """``design(name)`` with the solver ``solver`` names; when 'auto' chose SDPA and SDPA
    fails in any way (an error, a status, a point that fails the rebuilt check), the design is
    solved again with Clarabel, so 'auto' is never less reliable than Clarabel alone."""
    chosen = solver_choice(solver)
    try:
        return design(chosen)
    except SynthesisError:
        if solver != "auto" or chosen == "clarabel":
            raise
    return design("clarabel")


@contextlib.contextmanager
def _native_output_silenced():
    """SDPA's C++ core prints its numerical notes ('cholesky miss condition', 'step length is
    too small') straight to the process's stdout and stderr; the status and the rebuilt check
    say what matters, so both descriptors go to /dev/null for the solve (and Python's own
    streams, where its wrapper prints the notes of its feasibility recomputation)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


def solve(problem: cp.Problem, what: str, solver: str = "clarabel", **solver_options) -> Solved:
    """Solves with Clarabel (or SDPA, ``solver="sdpa"``); raises SynthesisError unless the
    status is (inaccurately) optimal."""
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            # an inaccurate solve is reported by the status and caught by the verification
            warnings.simplefilter("ignore", UserWarning)
            if solver == "sdpa":
                # SDPA's own feasibility recomputation warns when its eigenvalue solve fails
                warnings.simplefilter("ignore", RuntimeWarning)
                with _native_output_silenced():
                    problem.solve(solver=cp.SDPA, **solver_options)
            else:
                problem.solve(solver=cp.CLARABEL, **solver_options)
    except cp.error.SolverError as e:
        raise SynthesisError(f"{what}: the solver failed: {e}", status="solver_error") from e
    total = time.perf_counter() - start
    stats = problem.solver_stats
    compiling = problem.compilation_time or 0.0
    # SDPA's interface reports no solve time: then everything after cvxpy's compilation
    solve_time = (
        float(stats.solve_time)
        if stats and stats.solve_time is not None
        else max(total - compiling, 0.0)
    )
    status = problem.status
    if status not in ACCEPTED:
        raise SynthesisError(
            f"{what}: no solution, solver status '{status}' (infeasible constraints: the "
            "requested limits cannot be met with these conditions)",
            status=status,
        )
    return Solved(problem, status, max(total - solve_time, 0.0), solve_time)


def check_verified(verification: Verification, what: str, status: str) -> None:
    if not verification.ok:
        bad = {k: v for k, v in verification.margins.items() if v >= 0}
        raise SynthesisError(
            f"{what}: the solver reported '{status}' but the rebuilt inequalities fail: "
            f"{bad} (largest eigenvalues after diagonal normalisation)",
            status="unverified",
        )


def as_matrix(value, name: str, shape=None) -> np.ndarray:
    """A finite float64 matrix, optionally of a given shape, or a typed error."""
    from ..errors import SettingsError

    try:
        m = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise SettingsError(f"{name}: expected a matrix of numbers, got {value!r}") from e
    if m.ndim == 1:
        m = m[np.newaxis, :]
    if m.ndim != 2:
        raise SettingsError(f"{name}: expected a 2-D matrix, got shape {m.shape}")
    if shape is not None and m.shape != tuple(shape):
        raise SettingsError(f"{name}: expected shape {tuple(shape)}, got {m.shape}")
    if not np.all(np.isfinite(m)):
        raise SettingsError(f"{name}: expected finite entries")
    return m


def with_margin_retry(design, margin: float, attempts: int = 3):
    """``design(margin)``, retried with a ten times larger strictness margin when the solver
    fails or its point fails the rebuilt check (Clarabel ends the delay problems of Chapter 3
    with 'almost solved' points whose accuracy varies with the data): a larger margin asks
    for a more interior point and costs a slightly larger gamma. The margin used is recorded
    in the design's settings; the last error is raised when every attempt fails."""
    error = None
    for k in range(attempts):
        m = margin * 10**k
        try:
            result = design(m)
        except SynthesisError as e:
            if e.status not in ("unverified", "solver_error"):
                raise
            error = e
            continue
        result.settings["margin"] = m
        return result
    raise error
