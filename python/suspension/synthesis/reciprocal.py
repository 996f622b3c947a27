"""The reciprocally convex form of a delay interval's free-weighting inequalities.

Delay LMIs in the free-weighting form (He et al.) bound the integral over an interval
h = d_max - d_min split at the delay d(t) with two free matrices Y, M over the augmented
vector xi, and ask, after the Schur complement of their column,

  G + h Y R^-1 Y^T < 0  and  G + h M R^-1 M^T < 0,   G = Phi + sym(Y e1 + M e2),

with e1 = E_lo - E_d and e2 = E_d - E_hi the selectors of x(t - d_min) - x(t - d) and
x(t - d) - x(t - d_max) in xi and R > 0. The reciprocally convex form (Park, Ko and Jeong,
Automatica 47, 2011) asks instead, with one n x n matrix S,

  Phi - (1/h) [e1; e2]^T Psi [e1; e2] < 0,   Psi = [[R, S], [S^T, R]] > 0.

For one plant the two are equivalent (docs/reproduction.md, "Theorem 3.2 formulation"):

- from S, the free matrices of :func:`free_matrices` satisfy the free-weighting pair with
  G + h Y R^-1 Y^T = (the reciprocal matrix) - (1/h) e2^T (R - S^T R^-1 S) e2 (and with M the
  same with e1 and R - S R^-1 S^T), both subtracted terms >= 0 when Psi >= 0;
- from Y, M, S = h Y^T (-G)^-1 M gives Psi > 0 and the reciprocal inequality (completing the
  square).

So a synthesis can solve the smaller reciprocal form (no Y, M column, one inequality where
there were two) and still hand the thesis's certificate, with Y and M, to its verification.
"""

from __future__ import annotations

import math

import numpy as np


def interval_selectors(sizes: list[int], lo: int, d: int, hi: int) -> tuple:
    """e1 = E_lo - E_d and e2 = E_d - E_hi over a vector of blocks of ``sizes``.

    Parameters
    ----------
    sizes : list of int
        The block sizes of xi.
    lo, d, hi : int
        The blocks of x(t - d_min), x(t - d(t)) and x(t - d_max).

    Returns
    -------
    tuple of numpy.ndarray
        (e1, e2), each n x sum(sizes).
    """
    starts = np.concatenate([[0], np.cumsum(sizes)])
    n = sizes[lo]

    def selector(block):
        e = np.zeros((n, starts[-1]))
        e[:, starts[block] : starts[block] + n] = np.eye(n)
        return e

    return selector(lo) - selector(d), selector(d) - selector(hi)


def free_matrices(R, S, e1, e2, h: float) -> tuple:
    """The free matrices Y = -(1/h) (e1^T R + e2^T S^T) and M = -(1/h) (e1^T S + e2^T R)
    with which the free-weighting pair holds wherever the reciprocal form does.

    Parameters
    ----------
    R, S : numpy.ndarray
        The blocks of Psi = [[R, S], [S^T, R]], n x n.
    e1, e2 : numpy.ndarray
        The interval's selectors (:func:`interval_selectors`).
    h : float
        The interval's length, s.

    Returns
    -------
    tuple of numpy.ndarray
        (Y, M), each sum(sizes) x n.
    """
    return -(e1.T @ R + e2.T @ S.T) / h, -(e1.T @ S + e2.T @ R) / h


def interval_substitution(lo: int, d: int, hi: int, h: float) -> dict:
    """x(t - d) = x(t - d_min) - sqrt(h) alpha and x(t - d_max) = x(t - d) - sqrt(h) beta as
    {old block: [(new block, coefficient), ...]} (alpha, beta in the blocks ``d``, ``hi``; the
    other blocks stay): the exact change of coordinates that turns -(1/h) E^T Psi E into
    -[alpha; beta]^T Psi [alpha; beta], removing the stiff difference of nearly equal states.

    Parameters
    ----------
    lo, d, hi : int
        The blocks of x(t - d_min), x(t - d(t)) and x(t - d_max).
    h : float
        The interval's length, s.

    Returns
    -------
    dict
        The substitution of the two moved blocks.
    """
    s = math.sqrt(h)
    return {d: [(lo, 1.0), (d, -s)], hi: [(lo, 1.0), (d, -s), (hi, -s)]}


def interval_congruence(sizes: list[int], lo: int, d: int, hi: int, h: float) -> np.ndarray:
    """T with xi = T zeta for :func:`interval_substitution` (equal block sizes n at lo, d, hi).

    Parameters
    ----------
    sizes : list of int
        The block sizes of xi.
    lo, d, hi : int
        The blocks of x(t - d_min), x(t - d(t)) and x(t - d_max).
    h : float
        The interval's length, s.

    Returns
    -------
    numpy.ndarray
        The invertible T, sum(sizes) square.
    """
    starts = np.concatenate([[0], np.cumsum(sizes)])
    n = sizes[lo]
    T = np.eye(starts[-1])
    for old, terms in interval_substitution(lo, d, hi, h).items():
        T[starts[old] : starts[old] + n, :] = 0.0
        for new, a in terms:
            T[starts[old] : starts[old] + n, starts[new] : starts[new] + n] = a * np.eye(n)
    return T
