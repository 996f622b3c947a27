"""The reciprocally convex form of the delay interval's free-weighting inequalities: both
directions of the equivalence the syntheses of Theorems 3.2 and 3.4 rest on
(docs/reproduction.md), on random data."""

import numpy as np
import pytest

from suspension.synthesis.reciprocal import (
    free_matrices,
    interval_congruence,
    interval_selectors,
)

N, BLOCKS, H = 3, 4, 0.004
SIZES = [N] * BLOCKS + [1]
LO, D, HI = 1, 3, 2  # as in Theorem 3.2's xi at m = 1: x(t), x(t - eta_m), x(t - eta_M), x(t - d)


def _positive(rng, n):
    g = rng.normal(size=(n, n))
    return g @ g.T + n * np.eye(n)


def _largest(m):
    return np.max(np.linalg.eigvalsh(0.5 * (m + m.T)))


def _contraction_s(rng, R, norm):
    """S = R^1/2 C R^1/2 with ||C|| = norm (< 1: Psi > 0)."""
    w, V = np.linalg.eigh(R)
    Rh = V @ np.diag(np.sqrt(w)) @ V.T
    c = rng.normal(size=R.shape)
    return Rh @ (norm * c / np.linalg.norm(c, 2)) @ Rh


@pytest.mark.parametrize("seed", range(5))
def test_free_matrices_from_the_reciprocal_form_satisfy_the_free_weighting_pair(seed):
    """Both free-weighting ends sym(Y e1 + M e2) + h Z R^-1 Z^T (Z = Y, M) lie below
    -(1/h) E^T Psi E, and the gap is the Schur term the module docstring names."""
    rng = np.random.default_rng(seed)
    R = _positive(rng, N)
    S = _contraction_s(rng, R, 0.9)
    e1, e2 = interval_selectors(SIZES, LO, D, HI)
    Y, M = free_matrices(R, S, e1, e2, H)
    E = np.vstack([e1, e2])
    rcc = -(E.T @ np.block([[R, S], [S.T, R]]) @ E) / H
    sym = Y @ e1 + M @ e2
    gaps = {
        "Y": e2.T @ (R - S.T @ np.linalg.solve(R, S)) @ e2 / H,
        "M": e1.T @ (R - S @ np.linalg.solve(R, S.T)) @ e1 / H,
    }
    scale = np.abs(rcc).max()
    for name, Z in (("Y", Y), ("M", M)):
        fwm = sym + sym.T + H * Z @ np.linalg.solve(R, Z.T)
        assert np.allclose(fwm, rcc - gaps[name], atol=1e-12 * scale)
        assert _largest(fwm - rcc) <= 1e-12 * scale


@pytest.mark.parametrize("seed", range(5))
def test_free_weighting_points_have_a_reciprocal_one(seed):
    """Given Y, M with G + h Y R^-1 Y^T < 0 and G + h M R^-1 M^T < 0, S = h Y^T (-G)^-1 M
    gives Psi > 0 and Phi - (1/h) E^T Psi E < 0."""
    rng = np.random.default_rng(100 + seed)
    R = _positive(rng, N)
    size = sum(SIZES)
    Y, M = (0.3 * rng.normal(size=(size, N)) for _ in range(2))
    F = rng.normal(size=(size, size))
    spread = H * (Y @ np.linalg.solve(R, Y.T) + M @ np.linalg.solve(R, M.T))
    G = -(F @ F.T + spread + 1e-3 * np.eye(size))
    e1, e2 = interval_selectors(SIZES, LO, D, HI)
    sym = Y @ e1 + M @ e2
    Phi = G - sym - sym.T
    S = H * Y.T @ np.linalg.solve(-G, M)
    Psi = np.block([[R, S], [S.T, R]])
    E = np.vstack([e1, e2])
    assert np.min(np.linalg.eigvalsh(Psi)) > 0
    assert _largest(Phi - E.T @ Psi @ E / H) < 0


def test_the_interval_congruence_puts_psi_on_alpha_and_beta():
    rng = np.random.default_rng(7)
    R = _positive(rng, N)
    S = _contraction_s(rng, R, 0.5)
    e1, e2 = interval_selectors(SIZES, LO, D, HI)
    E = np.vstack([e1, e2])
    T = interval_congruence(SIZES, LO, D, HI, H)
    moved = T.T @ (-(E.T @ np.block([[R, S], [S.T, R]]) @ E) / H) @ T
    expected = np.zeros_like(moved)
    rows = np.r_[D * N : (D + 1) * N, HI * N : (HI + 1) * N]
    expected[np.ix_(rows, rows)] = -np.block([[R, S], [S.T, R]])
    assert np.allclose(moved, expected, atol=1e-10 * np.abs(moved).max())
    assert abs(np.linalg.det(T)) > 0
