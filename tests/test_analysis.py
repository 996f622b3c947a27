"""Analysis helpers beside the LMI bounds: the ISO 2631-1 W_k weighting."""

import numpy as np
import pytest

from suspension.analysis import iso2631_wk, weighted_rms

# ISO 2631-1:1997 Table 3, W_k x 1000 at one-third-octave band centres
ISO_TABLE_3 = {0.5: 418, 1.0: 482, 2.0: 531, 5.0: 1039, 8.0: 1036, 10.0: 988, 31.5: 405, 63.0: 186}


def test_wk_matches_the_iso_table():
    f = np.array(list(ISO_TABLE_3))
    np.testing.assert_allclose(iso2631_wk(f) * 1000, list(ISO_TABLE_3.values()), rtol=0.01)


def test_weighted_rms_of_sines():
    t = np.arange(0, 20, 1e-3)
    for f, w in ((1.0, 0.482), (5.0, 1.039), (31.5, 0.405)):
        acc = np.sin(2 * np.pi * f * t)
        # after the filter's start-up, the RMS of a sine is its weight / sqrt(2)
        assert weighted_rms(t[5000:], acc[5000:]) == pytest.approx(w / np.sqrt(2), rel=0.03)
