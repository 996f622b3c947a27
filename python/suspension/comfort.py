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
    w = {k: 2 * np.pi * v for k, v in _WK.items() if k.startswith("f")}
    q4, q5, q6 = _WK["q4"], _WK["q5"], _WK["q6"]
    # high-pass: s^2 / (s^2 + sqrt2 w1 s + w1^2); low-pass: w2^2 / (s^2 + sqrt2 w2 s + w2^2)
    hp = ([1.0, 0.0, 0.0], [1.0, np.sqrt(2) * w["f1"], w["f1"] ** 2])
    lp = ([w["f2"] ** 2], [1.0, np.sqrt(2) * w["f2"], w["f2"] ** 2])
    # a-v transition: (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
    tr = ([w["f4"] ** 2 / w["f3"], w["f4"] ** 2], [1.0, w["f4"] / q4, w["f4"] ** 2])
    # upward step: (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2), (f5/f6)^2 at 0 Hz, 1 at high f
    st = ([1.0, w["f5"] / q5, w["f5"] ** 2], [1.0, w["f6"] / q6, w["f6"] ** 2])
    b, a = np.array([1.0]), np.array([1.0])
    for num, den in (hp, lp, tr, st):
        b, a = np.polymul(b, num), np.polymul(a, den)
    return b, a


@functools.lru_cache(maxsize=64)
def discrete_wk(dt: float) -> np.ndarray:
    """W_k discretised by the bilinear transform at the step ``dt``, as second-order sections
    (scipy's ``tf2sos`` rows [b0, b1, b2, 1, a1, a2]); computed once per step and read-only (a
    Monte Carlo weighs thousands of runs of one rate).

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

    b, a = iso2631_wk_filter()
    sos = signal.tf2sos(*signal.bilinear(b, a, fs=1.0 / dt))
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
