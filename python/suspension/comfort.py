"""ISO 2631-1 whole-body vibration comfort: the frequency weighting W_k (vertical, seated) as
an analog filter, its discretisation at a sample step, and the weighted RMS of a trace.

The simulator streams the same discretised W_k over a run's output when asked
(``simulate(..., wk_output=0)``), so a Monte Carlo need not store traces to weigh them.
"""

from __future__ import annotations

import functools

import numpy as np

# ISO 2631-1:1997 Annex A, frequency weighting W_k (vertical whole-body vibration, seated):
# band limits f1 = 0.4 Hz, f2 = 100 Hz; a-v transition f3 = f4 = 12.5 Hz, Q4 = 0.63; upward
# step f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91.
_WK = dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91)


def iso2631_wk(frequency_hz) -> np.ndarray:
    """``|W_k(j 2 pi f)|`` of ISO 2631-1 (the product of its band-limiting, transition and
    upward-step filters).

    Parameters
    ----------
    frequency_hz : array_like
        Frequencies, Hz (the unit ISO 2631-1 tabulates W_k in).

    Returns
    -------
    numpy.ndarray
        The weighting's magnitude at each frequency.
    """
    from scipy import signal

    b, a = iso2631_wk_filter()
    _, h = signal.freqs(b, a, worN=2 * np.pi * np.atleast_1d(np.asarray(frequency_hz, float)))
    return np.abs(h)


def iso2631_wk_filter() -> tuple[np.ndarray, np.ndarray]:
    """The analog W_k as polynomial coefficients (b, a) in s.

    Returns
    -------
    b, a : numpy.ndarray
        The numerator and denominator, highest power first.
    """
    b, a = np.array([1.0]), np.array([1.0])
    for num, den in _wk_sections():
        b, a = np.polymul(b, num), np.polymul(a, den)
    return b, a


def _wk_sections() -> list[tuple[list, list]]:
    """The four analog sections of W_k (ISO 2631-1 Annex A), each (numerator, denominator)
    in s, highest power first."""
    w = {k: 2 * np.pi * v for k, v in _WK.items() if k.startswith("f")}
    q4, q5, q6 = _WK["q4"], _WK["q5"], _WK["q6"]
    # high-pass: s^2 / (s^2 + sqrt2 w1 s + w1^2); low-pass: w2^2 / (s^2 + sqrt2 w2 s + w2^2)
    hp = ([1.0, 0.0, 0.0], [1.0, np.sqrt(2) * w["f1"], w["f1"] ** 2])
    lp = ([w["f2"] ** 2], [1.0, np.sqrt(2) * w["f2"], w["f2"] ** 2])
    # a-v transition: (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
    tr = ([w["f4"] ** 2 / w["f3"], w["f4"] ** 2], [1.0, w["f4"] / q4, w["f4"] ** 2])
    # upward step: (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2), (f5/f6)^2 at 0 Hz, 1 at high f
    st = ([1.0, w["f5"] / q5, w["f5"] ** 2], [1.0, w["f6"] / q6, w["f6"] ** 2])
    return [hp, lp, tr, st]


def _roots(poly) -> list[complex]:
    """The roots of a polynomial of degree at most 2 in closed form (IEEE arithmetic only, the
    same bits on every machine; no eigenvalue solver)."""
    poly = [float(c) for c in poly]
    if len(poly) == 1:
        return []
    if len(poly) == 2:
        return [complex(-poly[1] / poly[0])]
    a, b, c = poly
    disc = b * b - 4 * a * c
    if disc >= 0:
        # the root of larger magnitude first, the other from the product c / a (no cancellation)
        big = -(b + np.copysign(np.sqrt(disc), b)) / 2
        return [complex(big / a), complex(c / big)] if big != 0 else [0j, 0j]
    re, im = -b / (2 * a), np.sqrt(-disc) / (2 * a)
    return [complex(re, im), complex(re, -im)]


def _wk_zpk() -> tuple[np.ndarray, np.ndarray, float]:
    """The analog W_k's zeros, poles and gain, section by section in closed form."""
    zeros, poles, gain = [], [], 1.0
    for num, den in _wk_sections():
        zeros += _roots(num)
        poles += _roots(den)
        gain *= num[0] / den[0]
    return np.array(zeros, complex), np.array(poles, complex), gain


@functools.lru_cache(maxsize=64)
def discrete_wk(dt: float) -> np.ndarray:
    """W_k discretised by the bilinear transform at the step ``dt``, as second-order sections
    (rows [b0, b1, b2, 1, a1, a2], as scipy's ``zpk2sos``); computed once per step and
    read-only (a Monte Carlo weighs thousands of runs of one rate). The transform maps the
    analog zeros and poles, found section by section in closed form, so the sections are
    well conditioned and the same on every machine (the route through the transfer
    function's degree-8 polynomial put the gain 0.9 % off at 1 kHz and was useless at 10 kHz,
    and its eigenvalue solver followed the CPU).

    Parameters
    ----------
    dt : float
        The sample step, s.

    Returns
    -------
    numpy.ndarray
        The sections, shape (4, 6).
    """
    from scipy import signal

    z, p, k = _wk_zpk()
    sos = signal.zpk2sos(*signal.bilinear_zpk(z, p, k, fs=1.0 / dt))
    sos.setflags(write=False)
    return sos


def weighted_rms(t, acceleration) -> float:
    """The ISO 2631-1 W_k frequency-weighted RMS of an acceleration trace (the analog W_k
    discretised by the bilinear transform at the trace's rate).

    Parameters
    ----------
    t : array_like
        Uniformly spaced times, s.
    acceleration : array_like
        The vertical acceleration at those times, m/s^2.

    Returns
    -------
    float
        The weighted RMS, m/s^2.
    """
    from scipy import signal

    t = np.asarray(t, float)
    acc = np.asarray(acceleration, float)
    # a copy: sosfilt needs a writable array, the cached sections stay read-only
    weighted = signal.sosfilt(discrete_wk(float(t[1] - t[0])).copy(), acc)
    return float(np.sqrt(np.trapezoid(weighted**2, t) / (t[-1] - t[0])))
