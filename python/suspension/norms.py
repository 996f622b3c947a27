"""The H-infinity norm of a stable linear system, by the level-set iteration of Bruinsma and
Steinbuch (Systems & Control Letters 14, 1990) over the eigenvalues of a Hamiltonian matrix:
no Fortran, scipy only.

gamma > sigma_max(D) is a singular value of G(jw) = C (jwI - A)^-1 B + D exactly when jw is
an eigenvalue of

    H(gamma) = [ A - B R^-1 D^T C       -gamma B R^-1 B^T         ]
               [ gamma C^T S^-1 C       -(A - B R^-1 D^T C)^T     ],

R = D^T D - gamma^2 I, S = D D^T - gamma^2 I. From a lower bound gamma_lb (the largest
singular value at w = 0, w = inf and the frequency of the least damped pole), each step takes
the level gamma = (1 + 2 tol) gamma_lb: when H has no imaginary eigenvalue, the norm lies in
[gamma_lb, gamma]; otherwise the imaginary eigenvalues j w_1 < ... < j w_k cut the axis into
intervals where sigma_max > gamma, and the largest singular value at their midpoints is the
next gamma_lb (quadratic convergence).

The iteration runs on a balanced realization of the system's minimal part (the square-root
method of Tombs and Postlethwaite, Int. J. Control 46, 1987, from the Gramians that scipy's
Lyapunov solver gives): G(jw) is the same, but there the Hamiltonian's eigenvalues stay well
conditioned. Without it, on the stiff loops of the Theorem 6.1 designs (poles from 3 to 2e7
rad/s, A's condition number 2e9) the crossings were lost and the norm fell short of a dense
frequency sweep by up to 2e-4 (SLICOT's AB13DD too). States whose Hankel singular values are
below n eps sigma_1 are dropped: they change the norm by at most twice their sum (Glover, Int.
J. Control 39, 1984), a relative 2 n^2 eps.

Against SLICOT's AB13DD (python-control's ``linfnorm`` with slycot, the library's norm up to
0.4.0): equal to 1e-8 on every closed loop of the thesis's printed gains and on random
strictly proper systems; on the stiff loops above, never below the dense sweep
(tests/test_norms.py). With a feedthrough D, python-control 0.10.2's ``linfnorm`` returned,
for 13 of 2000 random stable systems, values up to 5 % below the singular value sampled at a
frequency this iteration found (a dense sweep confirms this one); the tests hold this one to a
dense sweep there.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .errors import SettingsError

TOLERANCE = 1e-10
"""The relative width of the final bracket [gamma_lb, (1 + 2 tol) gamma_lb]."""

MAX_ITERATIONS = 100
"""Level-set steps before giving up (convergence is quadratic: a handful suffice)."""


def largest_singular_value(A, B, C, D, omega: float) -> float:
    """sigma_max(G(j omega)) of G(s) = C (sI - A)^-1 B + D.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        The system's matrices.
    omega : float
        The frequency, rad/s (inf gives sigma_max(D)).

    Returns
    -------
    float
        The largest singular value.
    """
    if not np.isfinite(omega):
        return float(np.linalg.norm(D, 2)) if D.size else 0.0
    n = A.shape[0]
    G = C @ np.linalg.solve(1j * omega * np.eye(n) - A, B) + D
    return float(np.linalg.norm(G, 2))


def hamiltonian(A, B, C, D, gamma: float) -> np.ndarray:
    """H(gamma) of the module's docstring, for gamma > sigma_max(D).

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        The system's matrices.
    gamma : float
        The level.

    Returns
    -------
    numpy.ndarray
        The 2n x 2n Hamiltonian matrix.
    """
    R = D.T @ D - gamma**2 * np.eye(D.shape[1])
    S = D @ D.T - gamma**2 * np.eye(D.shape[0])
    F = A - B @ np.linalg.solve(R, D.T @ C)
    return np.block(
        [
            [F, -gamma * B @ np.linalg.solve(R, B.T)],
            [gamma * C.T @ np.linalg.solve(S, C), -F.T],
        ]
    )


def imaginary_frequencies(H: np.ndarray, scale: float) -> np.ndarray:
    """The sorted positive w of the eigenvalues j w of ``H`` on the imaginary axis (real part
    below 1e-8 times ``scale``, the size of the system's poles).

    Parameters
    ----------
    H : numpy.ndarray
        A Hamiltonian matrix.
    scale : float
        The magnitude that sets the tolerance on the real part.

    Returns
    -------
    numpy.ndarray
        The frequencies, rad/s.
    """
    eig = scipy.linalg.eigvals(H)
    on_axis = np.abs(eig.real) < 1e-8 * max(scale, 1.0)
    return np.sort(np.abs(eig.imag[on_axis & (eig.imag > 0)]))


START_FREQUENCIES = 32
"""Log-spaced frequencies, from a tenth of the slowest pole's magnitude to ten times the
fastest's, where the start's lower bound is also sought."""


def _initial_lower_bound(A, B, C, D, poles) -> tuple[float, float]:
    """(gamma_lb, omega): the largest singular value at w = 0, at w = inf, at each pole's
    magnitude (Bruinsma and Steinbuch take the least damped one) and on a log grid across
    the poles, so that a finite-frequency peak is not mistaken for sigma_max(D), where the
    Hamiltonian is too ill-conditioned to show it."""
    magnitudes = np.abs(poles)
    low, high = max(magnitudes.min(), 1e-12) / 10, max(magnitudes.max(), 1e-12) * 10
    grid = np.geomspace(low, high, START_FREQUENCIES)
    candidates = [0.0, np.inf, *magnitudes, *grid]
    values = [largest_singular_value(A, B, C, D, w) for w in candidates]
    best = int(np.argmax(values))
    return values[best], float(candidates[best])


def hinf_norm_and_peak(A, B, C, D=None, tol: float = TOLERANCE) -> tuple[float, float]:
    """The H-infinity norm of a stable (A, B, C, D) and a frequency where it is reached.

    Parameters
    ----------
    A, B, C : array_like
        The system's matrices; A must be Hurwitz.
    D : array_like, optional
        The feedthrough (zero when omitted).
    tol : float
        The relative accuracy of the norm.

    Returns
    -------
    (float, float)
        The norm (within ``tol`` relative, from below) and its frequency, rad/s (inf when
        the norm is sigma_max(D)).

    Raises
    ------
    ValueError
        A is not Hurwitz, or the iteration did not converge.
    """
    A, B, C, D = _as_system(A, B, C, D)
    poles = np.linalg.eigvals(A)
    if np.max(poles.real) >= 0:
        raise ValueError("A is not Hurwitz: the H-infinity norm is infinite")
    return _level_sets(*balanced_realization(A, B, C, D), tol)


def balanced_realization(A, B, C, D) -> tuple:
    """A balanced realization of the minimal part of a stable (A, B, C, D), by the
    square-root method: Gramians W_c = L_c L_c^T and W_o = L_o L_o^T, the SVD
    L_o^T L_c = U S V^T, T = L_c V S^-1/2 and T^-1 = S^-1/2 U^T L_o^T, keeping the Hankel
    singular values S above n eps S_1.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        The system's matrices; A Hurwitz.

    Returns
    -------
    tuple
        (A_b, B_b, C_b, D, poles of A_b): the same transfer function up to twice the sum of
        the dropped Hankel singular values.
    """
    controllable = _gramian_factor(A, B @ B.T)
    observable = _gramian_factor(A.T, C.T @ C)
    U, hankel, Vt = np.linalg.svd(observable.T @ controllable)
    kept = hankel > A.shape[0] * np.finfo(float).eps * max(hankel[0] if hankel.size else 0, 1e-300)
    root = 1 / np.sqrt(hankel[kept])
    T = controllable @ Vt[kept].T * root
    T_inv = root[:, None] * (U[:, kept].T @ observable.T)
    A_b = T_inv @ A @ T
    return A_b, T_inv @ B, C @ T, D, np.linalg.eigvals(A_b)


def _gramian_factor(A, Q) -> np.ndarray:
    """L with L L^T the solution W of A W + W A^T + Q = 0 (A Hurwitz, Q >= 0), from W's
    eigendecomposition, its rounding-level negative eigenvalues set to zero."""
    W = scipy.linalg.solve_continuous_lyapunov(A, -Q)
    values, vectors = np.linalg.eigh((W + W.T) / 2)
    return vectors * np.sqrt(np.clip(values, 0, None))


def _as_system(A, B, C, D) -> tuple:
    """(A, B, C, D) as 2-D float arrays, D zero when None; a SettingsError (a ValueError)
    naming the matrix whose shape does not fit A's."""
    A, B, C = (np.atleast_2d(np.asarray(m, float)) for m in (A, B, C))
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else np.atleast_2d(np.asarray(D, float))
    n = A.shape[0]
    expected = {
        "A": (n, n),
        "B": (n, B.shape[1]),
        "C": (C.shape[0], n),
        "D": (C.shape[0], B.shape[1]),
    }
    for name, m in zip("ABCD", (A, B, C, D)):
        if m.ndim != 2 or m.shape != expected[name]:
            raise SettingsError(f"{name}: expected shape {expected[name]} to fit A, got {m.shape}")
    return A, B, C, D


def _level_sets(A, B, C, D, poles, tol: float) -> tuple[float, float]:
    """(norm, peak frequency) of a stable system with poles ``poles`` by the iteration of
    the module's docstring."""
    if A.shape[0] == 0:
        return largest_singular_value(A, B, C, D, np.inf), np.inf
    scale = float(np.max(np.abs(poles)))
    lower, peak = _initial_lower_bound(A, B, C, D, poles)
    if lower == 0.0:
        return 0.0, 0.0
    for _ in range(MAX_ITERATIONS):
        gamma = (1 + 2 * tol) * lower
        omegas = imaginary_frequencies(hamiltonian(A, B, C, D, gamma), scale)
        if omegas.size < 2:
            return lower, peak
        middles = (omegas[:-1] + omegas[1:]) / 2
        values = [largest_singular_value(A, B, C, D, w) for w in middles]
        best = int(np.argmax(values))
        if values[best] <= lower:
            return lower, peak  # the intervals are numerical noise around the peak
        lower, peak = values[best], float(middles[best])
    raise ValueError(f"the H-infinity norm did not converge in {MAX_ITERATIONS} steps")


def hinf_norm(A, B, C, D=None, tol: float = TOLERANCE) -> float:
    """The H-infinity norm of (A, B, C, D): sup over w of sigma_max(G(jw)).

    Parameters
    ----------
    A, B, C : array_like
        The system's matrices.
    D : array_like, optional
        The feedthrough (zero when omitted).
    tol : float
        The relative accuracy (:data:`TOLERANCE`).

    Returns
    -------
    float
        The norm; inf when A is not Hurwitz.
    """
    A, B, C, D = _as_system(A, B, C, D)
    poles = np.linalg.eigvals(A)
    if np.max(poles.real) >= 0:
        return float("inf")
    return _level_sets(*balanced_realization(A, B, C, D), tol)[0]


__all__ = [
    "MAX_ITERATIONS",
    "START_FREQUENCIES",
    "TOLERANCE",
    "balanced_realization",
    "hamiltonian",
    "hinf_norm",
    "hinf_norm_and_peak",
    "imaginary_frequencies",
    "largest_singular_value",
]
