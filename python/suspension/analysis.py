"""Closed-loop analysis beside the LMI bounds: the true H-infinity norm from w to z1, the exact
delayed frequency response and its stability, ISO 2631-1 comfort weighting, an LQR baseline.

Every function taking a plant takes a built-in car (with its default z2 normalisation) or any
:class:`~suspension.linear.StateSpace`; delays are in s."""

from __future__ import annotations

import numpy as np

from ._validate import matrix, real_array

# the ISO 2631-1 weighting lives in comfort.py; its functions stay importable from here
from .comfort import iso2631_wk as iso2631_wk
from .comfort import iso2631_wk_filter as iso2631_wk_filter
from .comfort import weighted_rms as weighted_rms
from .controllers import OutputFeedback, Passive, StateFeedback
from .errors import ControllerError, SettingsError
from .models import as_state_space
from .norms import hinf_norm  # the loops' norm, here beside the analyses that use it


def closed_loop(plant, K):
    """(A + B K, B1, C1 + D1 K, 0): the loop from w to z1 under u = K x.

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant (a car with its default normalisation).
    K : array_like
        The gain, shape (inputs, states).

    Returns
    -------
    tuple of numpy.ndarray
        The closed loop's (A, B, C, D).
    """
    ss = as_state_space(plant)
    K = np.asarray(K, float)
    return ss.A + ss.B @ K, ss.B1, ss.C1 + ss.D1 @ K, np.zeros((ss.C1.shape[0], ss.B1.shape[1]))


def state_feedback_hinf_norm(plant, K) -> float:
    """The delay-free closed-loop H-infinity norm from w to z1 under u = K x.

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant (a car with its default normalisation).
    K : array_like
        The gain, shape (inputs, states).

    Returns
    -------
    float
        The norm (inf for an unstable loop).
    """
    ss = as_state_space(plant)
    return hinf_norm(*closed_loop(ss, K))


def output_feedback_hinf_norm(plant, controller) -> float:
    """The delay-free closed-loop H-infinity norm from w to z1 under a dynamic output feedback
    (3.58) or (3.46) with d = 0 (Acd acting on the current controller state).

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant.
    controller : OutputFeedback
        The controller.

    Returns
    -------
    float
        The norm (inf for an unstable loop).
    """
    a0, ad, b1, c0, cd = delayed_closed_loop(plant, controller)
    return hinf_norm(a0 + ad, b1, c0 + cd)


def delayed_closed_loop(plant, controller):
    """(A0, Ad, B1, C0, Cd) of the loop x' = A0 x + Ad x(t - d) + B1 w, z1 = C0 x + Cd x(t - d)
    for passive, state-feedback (3.4) and dynamic output-feedback (3.47) controllers.

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant.
    controller : Passive, StateFeedback or OutputFeedback
        The law (None is passive); the force limit is not part of a linear loop.

    Returns
    -------
    tuple of numpy.ndarray
        (A0, Ad, B1, C0, Cd) on the stacked state of plant and controller.
    """
    ss = as_state_space(plant)
    n = ss.A.shape[0]
    if isinstance(controller, Passive) or controller is None:
        z = np.zeros((n, n))
        return ss.A, z, ss.B1, ss.C1, np.zeros_like(ss.C1)
    if isinstance(controller, StateFeedback):
        return ss.A, ss.B @ controller.K, ss.B1, ss.C1, ss.D1 @ controller.K
    if isinstance(controller, OutputFeedback):
        nc = controller.Ac.shape[0]
        a0 = np.block([[ss.A, np.zeros((n, nc))], [controller.Bc @ controller.C, controller.Ac]])
        ad = np.block(
            [[np.zeros((n, n)), ss.B @ controller.Cc], [np.zeros((nc, n)), controller.Acd]]
        )
        b1 = np.vstack([ss.B1, np.zeros((nc, ss.B1.shape[1]))])
        c0 = np.hstack([ss.C1, np.zeros((ss.C1.shape[0], nc))])
        cd = np.hstack([np.zeros_like(ss.C1), ss.D1 @ controller.Cc])
        return a0, ad, b1, c0, cd
    raise ControllerError(
        f"controller: expected Passive, StateFeedback or OutputFeedback (a linear loop), got "
        f"{type(controller).__name__}"
    )


def fastest_pole(plant, controller) -> float:
    """The largest ``|lambda|`` of the delay-free closed loop: the eigenvalue an explicit
    integration step must resolve. A mode-dependent, fuzzy or sliding-mode law counts each of
    its gains (on the nominal plant).

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant (a car's masses at t = 0).
    controller : a law of :mod:`suspension.controllers`, or None (passive)
        The law.

    Returns
    -------
    float
        The largest pole magnitude, rad/s.
    """
    ss = as_state_space(plant)
    if isinstance(controller, Passive | StateFeedback | OutputFeedback) or controller is None:
        a0, ad, *_ = delayed_closed_loop(plant, controller)
        loops = [a0 + ad]
    elif hasattr(controller, "gains"):
        loops = [ss.A + ss.B @ k for k in controller.gains]
    else:
        raise ControllerError(f"controller: expected a law, got {type(controller).__name__}")
    return float(max(np.max(np.abs(np.linalg.eigvals(a))) for a in loops))


def stable_substeps(plant, controller, dt: float) -> int:
    """RK4 steps per output step ``dt`` that resolve the loop's fastest pole: the smallest k
    with ``|lambda|`` dt / k < 1, well inside RK4's stability region (``|lambda h| < 2.78`` on the
    real axis). The output-feedback designs of Section 3.3 have poles near -5e4 rad/s, the
    sliding-mode gains of Theorem 6.1 near -1e6 rad/s.

    Parameters
    ----------
    plant, controller
        As in :func:`fastest_pole`.
    dt : float
        The output step, s.

    Returns
    -------
    int
        The number of RK4 substeps, at least 1.
    """
    return max(1, int(np.floor(fastest_pole(plant, controller) * dt)) + 1)


def _chebyshev(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points x_j = cos(j pi / n) on [-1, 1] and their differentiation matrix
    (Trefethen, Spectral Methods in MATLAB, cheb.m)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    return x, D - np.diag(D.sum(axis=1))


def delayed_spectral_abscissa(a0, ad, delay: float, nodes: int = 40) -> float:
    """The largest real part of the characteristic roots of x' = A0 x + Ad x(t - delay), from
    the pseudospectral discretisation of the delay equation's infinitesimal generator on
    [-delay, 0] (Breda, Maset and Vermiglio, SIAM J. Sci. Comput. 27, 2005), whose rightmost
    eigenvalues converge spectrally to the system's. The loop is stable when it is < 0.

    Parameters
    ----------
    a0, ad : array_like
        The undelayed and delayed state matrices.
    delay : float
        The constant delay, s.
    nodes : int
        The Chebyshev nodes of the discretisation.

    Returns
    -------
    float
        The largest real part, 1/s (negative for a stable loop).
    """
    a0, ad = np.asarray(a0, float), np.asarray(ad, float)
    if delay <= 0.0:
        return float(np.max(np.linalg.eigvals(a0 + ad).real))
    n = a0.shape[0]
    _, D = _chebyshev(nodes)
    # nodes theta_j = delay (x_j - 1)/2 from 0 (j = 0) to -delay (j = N); d/dtheta = (2/delay) d/dx
    gen = np.kron(2.0 / delay * D, np.eye(n))
    gen[:n, :] = 0.0
    gen[:n, :n] = a0  # the boundary row: the equation itself at theta = 0
    gen[:n, -n:] += ad
    return float(np.max(np.linalg.eigvals(gen).real))


def delayed_loop_is_stable(plant, controller, delay: float) -> bool:
    """Whether the loop of ``controller`` on ``plant`` is stable under a constant input delay:
    the condition under which its frequency response is its steady state.

    Parameters
    ----------
    plant, controller
        As in :func:`delayed_closed_loop`.
    delay : float
        The constant delay, s.

    Returns
    -------
    bool
        Whether every characteristic root lies in the left half plane.
    """
    a0, ad, *_ = delayed_closed_loop(plant, controller)
    return delayed_spectral_abscissa(a0, ad, delay) < 0.0


def frequency_response(plant, controller, omega, delay: float = 0.0, output=None) -> np.ndarray:
    """The exact closed-loop response from w to z1 (or to ``output`` x) with a constant
    actuator delay, evaluated with e^{-j w d} (no Pade):
    T(jw) = (C0 + Cd e^{-jwd}) (jw I - A0 - Ad e^{-jwd})^-1 B1.

    Parameters
    ----------
    plant, controller
        As in :func:`delayed_closed_loop`.
    omega : array_like
        Angular frequencies, rad/s.
    delay : float
        The constant delay, s.
    output : array_like, optional
        A matrix on the plant's states (C2, say) whose response to give instead of z1's; the
        controller's states, if any, do not enter it.

    Returns
    -------
    numpy.ndarray
        Complex, shape (len(omega), outputs, disturbances).
    """
    omega = real_array(np.atleast_1d(omega), "omega", SettingsError, ndim=1)
    if output is not None:
        states = as_state_space(plant).A.shape[0]
        output = matrix(output, "output", SettingsError)
        if output.shape[1] != states:
            raise SettingsError(
                f"output: expected {states} columns (one per state of the plant), got shape "
                f"{output.shape}"
            )
    return _loop_response(delayed_closed_loop(plant, controller), omega, delay, output)


def _loop_response(loop: tuple, omega, delay: float, output=None) -> np.ndarray:
    """:func:`frequency_response` of a closed loop (A0, Ad, B1, C0, Cd) already formed: one
    batched solve over the frequencies."""
    a0, ad, b1, c0, cd = loop
    n = a0.shape[0]
    w = np.atleast_1d(np.asarray(omega, float))[:, None, None]
    e = np.exp(-1j * w * delay)
    x = np.linalg.solve(1j * w * np.eye(n) - a0 - ad * e, np.broadcast_to(b1, (len(w), *b1.shape)))
    if output is None:
        return (c0 + cd * e) @ x
    rows = np.asarray(output, float)
    return np.hstack([rows, np.zeros((rows.shape[0], n - rows.shape[1]))]) @ x


def frequency_response_peak(plant, controller, delay: float = 0.0, omega=None) -> tuple:
    """(peak gain, frequency in rad/s) of the largest singular value of
    :func:`frequency_response`, refined around the grid's maximum. It equals the H-infinity
    norm when the delayed loop is stable; it does not check stability.

    Parameters
    ----------
    plant, controller
        As in :func:`delayed_closed_loop`.
    delay : float
        The constant delay, s.
    omega : array_like, optional
        The grid, rad/s (default 0.01-1000 rad/s, log-spaced).

    Returns
    -------
    peak, omega : float
        The largest gain and the angular frequency where it occurs, rad/s.
    """
    from scipy.optimize import minimize_scalar

    grid = np.logspace(-2, 3, 2000) if omega is None else np.asarray(omega, float)

    loop = delayed_closed_loop(plant, controller)

    def gain(w):
        return float(np.linalg.norm(_loop_response(loop, [w], delay)[0], 2))

    values = np.linalg.norm(_loop_response(loop, grid, delay), 2, axis=(1, 2))
    k = int(np.argmax(values))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    best = minimize_scalar(
        lambda w: -gain(w), bounds=(lo, hi), method="bounded", options={"xatol": 1e-10 * hi}
    )
    if -best.fun > values[k]:
        return float(-best.fun), float(best.x)
    return float(values[k]), float(grid[k])


def delayed_hinf_norms(plants, controllers, delays) -> dict:
    """{delay: [peak gain per vertex]} of the exact delayed closed loop at constant delays.
    For a design whose LMI certifies stability over the delay range, each value is the true
    H-infinity norm from w to z1 at that delay.

    Parameters
    ----------
    plants : sequence of StateSpace
        The vertex plants.
    controllers : sequence
        Each vertex's law (as in :func:`delayed_closed_loop`).
    delays : sequence of float
        The constant delays, s.

    Returns
    -------
    dict
        Delay (s) -> list of the peak gain on each vertex.
    """
    return {
        float(d): [
            frequency_response_peak(p, c, delay=float(d))[0] for p, c in zip(plants, controllers)
        ]
        for d in delays
    }


def lqr_baseline(plant, u_max: float) -> np.ndarray:
    """A linear-quadratic regulator to compare the LMI designs with: u = K x minimising
    the integral of ``|z1|^2 + |z2|^2 + |u / u_max|^2`` (body acceleration, the normalised
    stroke and tyre load, and the force relative to its limit), with the cross term z1 carries
    through D1 (N = C1^T D1; scipy's Riccati solver: K = -R^-1 (B^T X + N^T)).

    Parameters
    ----------
    plant : QuarterCar, HalfCar, FullCar or StateSpace
        The plant.
    u_max : float
        The force that weighs as much as a unit of z1 or z2, N.

    Returns
    -------
    numpy.ndarray
        The gain K, of shape (inputs, states), for u = K x.
    """
    import scipy.linalg

    ss = as_state_space(plant)
    C1, D1, C2 = ss.C1, ss.D1, ss.C2
    nu = ss.B.shape[1]
    Q = C1.T @ C1 + C2.T @ C2
    R = D1.T @ D1 + np.eye(nu) / float(u_max) ** 2
    N = C1.T @ D1
    X = scipy.linalg.solve_continuous_are(ss.A, ss.B, Q, R, s=N)
    return -np.linalg.solve(R, ss.B.T @ X + N.T)
