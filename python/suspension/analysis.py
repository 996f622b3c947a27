"""Closed-loop analysis beside the LMI bounds: the true H-infinity norm from w to z1."""

from __future__ import annotations

import numpy as np


def closed_loop(ss, K):
    """(A + B K, B1, C1 + D1 K, 0) of u = K x on a StateSpace."""
    K = np.asarray(K, float)
    return ss.A + ss.B @ K, ss.B1, ss.C1 + ss.D1 @ K, np.zeros((ss.C1.shape[0], ss.B1.shape[1]))


def hinf_norm(A, B, C, D=None) -> float:
    """H-infinity norm of (A, B, C, D) (python-control's linfnorm, SLICOT AB13DD); inf when A
    is not Hurwitz."""
    import control

    A = np.asarray(A, float)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    D = np.zeros((np.shape(C)[0], np.shape(B)[1])) if D is None else D
    gpeak, _ = control.linfnorm(control.ss(A, B, C, D))
    return float(gpeak)


def state_feedback_hinf_norm(ss, K) -> float:
    """The delay-free closed-loop H-infinity norm from w to z1 under u = K x."""
    return hinf_norm(*closed_loop(ss, K))
