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
import multiprocessing
import os
import sys
import threading
import time
import warnings
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from .._validate import matrix
from ..errors import SettingsError, SynthesisError

MARGIN = 1e-6
"""Strictness margin of every LMI in scaled units: M <= -MARGIN I."""

WIDE_MARGIN = 1e-5
"""The strictness margin of the problems whose solutions at :data:`MARGIN` fail their rebuilt
check by rounding: the delay-partitioned Theorems 3.1/3.2 (Clarabel ends them 'almost
solved') and the analyses of dynamic output feedback, Corollary 3.1 and Theorem 3.3 (loops
with poles from -1 to -1e5 rad/s)."""

RHO = 1.0
"""The level rho of the ellipsoid x^T P x < rho on which the constraints are certified, where
none is given: the thesis's case studies take rho = 1."""

ACCEPTED = ("optimal", "optimal_inaccurate")


def sym(m):
    """M + M^T, the thesis's sym(.).

    Parameters
    ----------
    m : numpy.ndarray or cvxpy expression
        A square matrix.

    Returns
    -------
    numpy.ndarray or cvxpy.Expression
        M + M^T.
    """
    return m + m.T


def symmetric(m):
    """The symmetric part (M + M^T)/2 of a block expression: cvxpy's PSD constraints need an
    expression it can see is symmetric.

    Parameters
    ----------
    m : numpy.ndarray or cvxpy expression
        A square matrix.

    Returns
    -------
    numpy.ndarray or cvxpy.Expression
        (M + M^T)/2.
    """
    return 0.5 * (m + m.T)


def force_constraint(bmat, Pb, Kb, u_max: float, rho: float):
    """``[-u_max^2 Pb, sqrt(rho) Kb^T; *, -I] < 0``: ``|K x| <= u_max`` on the ellipsoid
    x^T Pb^-1 x < rho with Kb = K Pb ((4.31), and the same form for Theorem 3.2 and the fuzzy
    designs); with the Lyapunov P for Pb and K for Kb, the analysis form (3.53): rho K^T K <
    u_max^2 P either way.

    Parameters
    ----------
    bmat : callable
        ``np.block`` or ``cp.bmat``.
    Pb : numpy.ndarray or cvxpy expression
        P^-1 (or P in the analysis form), n x n.
    Kb : numpy.ndarray or cvxpy expression
        K Pb (or K), inputs x n.
    u_max : float
        The force limit, in the units of Kb's rows.
    rho : float
        The ellipsoid's level.

    Returns
    -------
    numpy.ndarray or cvxpy.Expression
        The block matrix, negative definite when the limit holds.
    """
    nu = Kb.shape[0]
    return bmat(
        [
            [-(u_max**2) * Pb, math.sqrt(rho) * Kb.T],
            [math.sqrt(rho) * Kb, -np.eye(nu)],
        ]
    )


def output_constraint(bmat, Pb, cq, rho: float):
    """``[-Pb, sqrt(rho) Pb c_q^T; *, -1] < 0``: ``|z2_q| <= 1`` on the ellipsoid x^T Pb^-1 x < rho
    ((4.32), (4.29), (5.18)/(5.28), (6.10)).

    Parameters
    ----------
    bmat : callable
        ``np.block`` or ``cp.bmat``.
    Pb : numpy.ndarray or cvxpy expression
        P^-1, n x n.
    cq : numpy.ndarray
        Row q of C2, 1 x n.
    rho : float
        The ellipsoid's level.

    Returns
    -------
    numpy.ndarray or cvxpy.Expression
        The block matrix, negative definite when the limit holds.
    """
    return bmat(
        [
            [-Pb, math.sqrt(rho) * Pb @ cq.T],
            [math.sqrt(rho) * cq @ Pb, -np.eye(1)],
        ]
    )


def strictly_negative(blocks, margin: float) -> list:
    """cvxpy constraints M <= -margin I for every block expression M.

    Parameters
    ----------
    blocks : iterable of cvxpy expressions
        Square block matrices.
    margin : float
        The strictness margin.

    Returns
    -------
    list
        The cvxpy constraints.
    """
    return [symmetric(M) << -margin * np.eye(M.shape[0]) for M in blocks]


@dataclass(frozen=True, eq=False)
class Scaling:
    """The solver's units: x = T x_s (T diagonal), u = u_scale u_s.

    Parameters
    ----------
    states : numpy.ndarray
        The diagonal of T.
    force : float
        u_scale, N.
    """

    states: np.ndarray
    force: float

    @classmethod
    def for_constraints(cls, c2: np.ndarray, force: float) -> Scaling:
        """States scaled by their constraint range (1 / largest ``|C2|`` entry of the column, for
        example z_max for a stroke), the others by 1; the force by ``force`` (u_max)."""
        c2 = np.asarray(c2, float)
        col = np.max(np.abs(c2), axis=0)
        t = np.where(col > 0, 1.0 / np.where(col > 0, col, 1.0), 1.0)
        return cls(t, float(force))

    @property
    def T(self) -> np.ndarray:
        return np.diag(self.states)

    def plant(self, A, B, B1, C1, D1, C2):
        """The scaled plant (A_s, B_s, B1_s, C1_s, D1_s, C2_s).

        Parameters
        ----------
        A, B, B1, C1, D1, C2 : numpy.ndarray
            The plant in original units.

        Returns
        -------
        tuple of numpy.ndarray
            The six scaled matrices.
        """
        t, ti = self.T, np.diag(1.0 / self.states)
        return (ti @ A @ t, ti @ B * self.force, ti @ B1, C1 @ t, D1 * self.force, C2 @ t)

    def gain_back(self, K_s: np.ndarray) -> np.ndarray:
        """The gain in original units: u = u_scale K_s x_s = (u_scale K_s T^-1) x.

        Parameters
        ----------
        K_s : numpy.ndarray
            The gain in scaled units.

        Returns
        -------
        numpy.ndarray
            K in original units.
        """
        return self.force * K_s @ np.diag(1.0 / self.states)

    def gain_in(self, K: np.ndarray) -> np.ndarray:
        """The gain in scaled units, K T / u_scale.

        Parameters
        ----------
        K : numpy.ndarray
            The gain in original units.

        Returns
        -------
        numpy.ndarray
            K_s in scaled units.
        """
        return K @ self.T / self.force


def xi_congruence(E: np.ndarray, blocks: int, nw: int, w_scale: float = 1.0) -> np.ndarray:
    """diag(E, ..., E, w_scale I_nw): the congruence carrying a free-weighting matrix over
    xi = [x-blocks..., w] between the solver's and the original coordinates (the rows of M,
    N, X, Y of the delay theorems).

    Parameters
    ----------
    E : numpy.ndarray
        The state congruence.
    blocks : int
        The copies of E.
    nw : int
        The disturbances.
    w_scale : float
        The scale of the w block.

    Returns
    -------
    numpy.ndarray
        The block-diagonal congruence.
    """
    k = E.shape[0] * blocks
    return np.block(
        [
            [np.kron(np.eye(blocks), E), np.zeros((k, nw))],
            [np.zeros((nw, k)), w_scale * np.eye(nw)],
        ]
    )


@dataclass
class Verification:
    """The largest eigenvalue of each rebuilt inequality, normalised by its diagonal.

    Attributes
    ----------
    margins : dict
        {inequality name: its largest normalised eigenvalue} (negative where it holds).
    """

    margins: dict[str, float] = field(default_factory=dict)

    def add(self, name: str, matrix: np.ndarray, sense: str = "neg") -> None:
        """Records lambda_max of D M D (``D = |diag M|^-1/2``), or of -D M D.

        Parameters
        ----------
        name : str
            The inequality, e.g. '(4.30) performance'.
        matrix : numpy.ndarray
            Its matrix M, rebuilt in original units.
        sense : {'neg', 'pos'}
            'neg' when M < 0 is wanted, 'pos' when M > 0.
        """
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
        """Whether every rebuilt inequality holds: each margin a number below zero (a NaN
        margin proves nothing)."""
        return all(v < 0.0 for v in self.margins.values())


@dataclass
class Solved:
    """A solved problem.

    Attributes
    ----------
    problem : cvxpy.Problem
        The problem, its variables holding the solution.
    status : str
        The solver's status.
    compile_time, solve_time : float
        s.
    """

    problem: cp.Problem
    status: str
    compile_time: float
    solve_time: float


SOLVERS = ("auto", "clarabel", "sdpa")
"""``solver`` choices of the large delay designs: Clarabel (always there), SDPA (the optional
extra ``suspension[sdpa]``, GPL-2 licensed), or 'auto': SDPA when installed, else Clarabel."""


def sdpa_installed() -> bool:
    """Whether SDPA is installed.

    Returns
    -------
    bool
        Whether the optional SDPA solver (the ``sdpa`` extra) can be imported.
    """
    try:
        import sdpap  # noqa: F401
    except ImportError:
        return False
    return True


def solver_choice(solver: str) -> str:
    """The solver ``solver`` names, 'auto' resolved, or a SettingsError.

    Parameters
    ----------
    solver : {'auto', 'clarabel', 'sdpa'}
        As in :data:`SOLVERS`.

    Returns
    -------
    str
        'clarabel' or 'sdpa'.
    """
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
    solved again with Clarabel, so 'auto' is never less reliable than Clarabel alone.

    Parameters
    ----------
    design : callable
        ``design(solver_name) -> Design``.
    solver : {'auto', 'clarabel', 'sdpa'}
        As in :func:`solver_choice`.

    Returns
    -------
    Design
        What ``design`` returned.
    """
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


def _run_solver(problem: cp.Problem, solver: str, options: dict):
    """Solves ``problem`` (compiled already) with ``solver``: (status, the solver's own solve
    time or None)."""
    with warnings.catch_warnings():
        # an inaccurate solve is reported by the status and caught by the verification
        warnings.simplefilter("ignore", UserWarning)
        if solver == "sdpa":
            # SDPA's own feasibility recomputation warns when its eigenvalue solve fails
            warnings.simplefilter("ignore", RuntimeWarning)
            with _native_output_silenced():
                problem.solve(solver=cp.SDPA, **options)
        else:
            problem.solve(solver=cp.CLARABEL, **options)
    stats = problem.solver_stats
    reported = float(stats.solve_time) if stats and stats.solve_time is not None else None
    return problem.status, reported


POLL = 0.02
"""s between looks at Ctrl-C while a solve runs in its own process."""


def can_fork() -> bool:
    """Whether this process may fork children that it waits for.

    Returns
    -------
    bool
        True on the main thread (where Ctrl-C arrives) of a process that is not daemonic (a
        Dask or multiprocessing worker may not have children), where the platform can fork.
    """
    return (
        threading.current_thread() is threading.main_thread()
        and not multiprocessing.current_process().daemon
        and "fork" in multiprocessing.get_all_start_methods()
    )


def interruptible(run, variables):
    """``run()`` for a cvxpy solve, in a forked process, so that Ctrl-C stops it within
    :data:`POLL` s (neither Clarabel's nor SDPA's Python interface checks for signals, so a
    solve in this process would hold the interrupt until it ends). The child sends back the
    values of the problem's variables, which are set here as cvxpy sets them. ``run()`` runs
    here where no interrupt can reach it or no child can be made: off the main thread (Python
    delivers signals to the main thread only), in a daemonic process (a Dask or
    multiprocessing worker, which may not have children), where processes cannot be forked.

    Parameters
    ----------
    run : callable
        A function of no arguments that solves a problem (``problem.solve``, which leaves its
        variables set) and returns a picklable result.
    variables : list of cvxpy.Variable
        The variables ``run`` sets.

    Returns
    -------
    object
        What ``run()`` returned, the variables' values set in this process.
    """
    if not can_fork():
        return run()
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)

    def child():
        try:
            result = run()
            send.send(("ok", result, [v.value for v in variables]))
        except cp.error.SolverError as e:
            send.send(("solver_error", str(e), None))
        except BaseException as e:  # noqa: BLE001 - reported to the parent, which raises it
            send.send(("error", f"{type(e).__name__}: {e}", None))

    process = context.Process(target=child, daemon=True)
    process.start()
    send.close()
    try:
        while not receive.poll(POLL):
            if not process.is_alive() and not receive.poll(0):
                raise SynthesisError(
                    f"the solver's process ended without a result (exit code {process.exitcode})",
                    status="solver_error",
                )
        kind, result, values = receive.recv()
    except BaseException:
        process.kill()
        raise
    finally:
        process.join()
        receive.close()
    if kind == "solver_error":
        raise cp.error.SolverError(result)
    if kind == "error":
        raise SynthesisError(f"the solve failed: {result}", status="solver_error")
    for variable, value in zip(variables, values):
        if value is not None:
            variable.save_value(value)
    return result


ADVICE = "a larger strictness margin (margin=...) or other limits may let it solve"
"""What a failed solve's message suggests: options every synthesis function takes."""


def solve(
    problem: cp.Problem,
    what: str,
    solver: str = "clarabel",
    advice: str = ADVICE,
    **solver_options,
) -> Solved:
    """Solves with Clarabel (or SDPA); raises SynthesisError unless the status is
    (inaccurately) optimal.

    Parameters
    ----------
    problem : cvxpy.Problem
        The problem.
    what : str
        What is solved, for messages ('Corollary 4.2 state feedback').
    solver : {'clarabel', 'sdpa'}
        The solver.
    advice : str
        What the message of a failed solve suggests (options the caller takes).
    **solver_options
        Passed to the solver through cvxpy.

    Returns
    -------
    Solved
        The status and the compile and solve times, s.
    """
    start = time.perf_counter()
    name = cp.SDPA if solver == "sdpa" else cp.CLARABEL
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            problem.get_problem_data(name)  # compiled here, so the cache stays with the caller
        compiling = time.perf_counter() - start
        status, reported = interruptible(
            lambda: _run_solver(problem, solver, solver_options), problem.variables()
        )
    except cp.error.SolverError as e:
        # cvxpy's own advice (another solver, verbose=True) names options this library's
        # functions do not take; say what failed, and what can be changed
        failure = str(e).split(". ")[0]
        raise SynthesisError(
            f"{what}: {failure} (a numerical failure, not a proof of infeasibility); {advice}",
            status="solver_error",
        ) from e
    total = time.perf_counter() - start
    # SDPA's interface reports no solve time: then everything after the compilation
    solve_time = reported if reported is not None else max(total - compiling, 0.0)
    if status not in ACCEPTED:
        raise SynthesisError(
            f"{what}: no solution, solver status '{status}' (the requested limits cannot be "
            f"met with these conditions; {advice})",
            status=status,
        )
    return Solved(problem, status, max(total - solve_time, 0.0), solve_time)


def check_verified(verification: Verification, what: str, status: str) -> None:
    """Raises SynthesisError (status 'unverified') unless every rebuilt inequality holds.

    Parameters
    ----------
    verification : Verification
        The rebuilt inequalities.
    what : str
        What was solved, for the message.
    status : str
        The solver's status, for the message.
    """
    if not verification.ok:
        bad = sorted(((v, k) for k, v in verification.margins.items() if v >= 0), reverse=True)
        worst = ", ".join(f"{k}: {v:.3g}" for v, k in bad[:3])
        raise SynthesisError(
            f"{what}: the solver reported '{status}' but {len(bad)} of "
            f"{len(verification.margins)} rebuilt inequalities fail (largest eigenvalues after "
            f"diagonal normalisation: {worst}{', ...' if len(bad) > 3 else ''}); {ADVICE}",
            status="unverified",
        )


def as_matrix(value, name: str, shape=None) -> np.ndarray:
    """A finite, real float64 matrix, optionally of a given shape, or a SettingsError.

    Parameters
    ----------
    value : array_like
        The matrix (a 1-D array is one row).
    name : str
        The argument, for messages.
    shape : tuple of int, optional
        The shape it must have.

    Returns
    -------
    numpy.ndarray
        A read-only copy.
    """
    return matrix(value, name, SettingsError, shape)


def with_margin_retry(design, margin: float, attempts: int = 3):
    """``design(margin)``, retried with a ten times larger strictness margin when the solver
    fails or its point fails the rebuilt check (Clarabel ends the delay problems of Chapter 3
    with 'almost solved' points whose accuracy varies with the data): a larger margin asks
    for a more interior point and costs a slightly larger gamma. The margin used is recorded
    in the design's settings; the last error is raised when every attempt fails.

    Parameters
    ----------
    design : callable
        ``design(margin) -> Design``.
    margin : float
        The first margin.
    attempts : int
        How many margins to try.

    Returns
    -------
    Design
        The first design that verified, its margin in its settings.
    """
    error = None
    for k in range(attempts):
        m = float(f"{margin * 10**k:.15g}")  # 1e-05, not 9.999999999999999e-06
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
