"""The certified bound of a fixed gain over sampled plants (Corollary 4.1, native and cvxpy)."""

import numpy as np
import pytest

import suspension as s
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.synthesis import certified_bound_samples
from suspension.synthesis import samples as samples_module
from suspension.uncertainty import sampled_plants

native = pytest.mark.skipif(
    not samples_module.native_available(), reason="built without the native-lmi feature"
)

MASSES = {"m_s": (200.0, 360.0), "m_u": (35.0, 45.0)}
LIMITS = dict(u_max=1500.0, stroke_limit=0.08)


@pytest.fixture(scope="module")
def plants():
    return sampled_plants(s.QuarterCar(), MASSES, 24, seed=3, stroke_limit=0.08)


@native
def test_native_and_cvxpy_agree_and_match_the_single_analysis(plants):
    """The thesis's printed gain (4.33) over 24 sampled masses: the two backends give the
    same bounds to 1e-5 relative, each sample verified, and both equal the one-plant
    analysis of Corollary 4.1 on the samples it is checked on."""
    by_native = certified_bound_samples(plants, T.K_4_33, u_max=1500.0, backend="native")
    compiled = certified_bound_samples(plants, T.K_4_33, u_max=1500.0, backend="cvxpy")
    assert by_native.backend == "native" and compiled.backend == "cvxpy"
    assert by_native.verified.all() and compiled.verified.all()
    np.testing.assert_allclose(by_native.gamma, compiled.gamma, rtol=1e-5)
    for i in (0, 11):
        one = syn.analyze_state_feedback(plants[i], T.K_4_33, u_max=1500.0)
        assert by_native.gamma[i] == pytest.approx(one.gamma, rel=1e-5)
    # a zero-width interval at the nominal mass is the nominal car: the thesis case
    m_s = s.QuarterCar().params["m_s"]
    nominal = sampled_plants(s.QuarterCar(), {"m_s": (m_s, m_s)}, 1, stroke_limit=0.08)
    one = certified_bound_samples(nominal, T.K_4_33, u_max=1500.0, backend="native")
    thesis_case = syn.analyze_state_feedback(s.QuarterCar(), T.K_4_33, **LIMITS)
    assert one.gamma[0] == pytest.approx(thesis_case.gamma, rel=1e-5)


def test_without_force_limit_the_bound_is_not_larger(plants):
    free = certified_bound_samples(plants[:6], T.K_4_33)
    limited = certified_bound_samples(plants[:6], T.K_4_33, u_max=1500.0)
    assert (free.gamma <= limited.gamma * (1 + 1e-6)).all()


@native
def test_results_do_not_depend_on_the_thread_count(plants):
    args = dict(u_max=1500.0, backend="native")
    one = certified_bound_samples(plants[:8], T.K_4_33, threads=1, **args)
    two = certified_bound_samples(plants[:8], T.K_4_33, threads=2, **args)
    np.testing.assert_array_equal(one.gamma, two.gamma)


def test_a_loop_that_cannot_be_certified_gets_nan(plants):
    """A gain that destabilises the car: NaN and the solver's status on every sample, from
    both backends, never a number."""
    unstable = np.array([[0.0, 0.0, 5e4, 0.0]])
    for backend in ("auto", "cvxpy"):
        out = certified_bound_samples(plants[:2], unstable, backend=backend)
        assert np.isnan(out.gamma).all() and not out.certified.any()
        assert not any(st in ("Solved", "AlmostSolved", "optimal") for st in out.status)


def test_half_car_samples():
    design = syn.state_feedback(s.HalfCar(), u_max=2000.0, stroke_limit=0.08)
    plants = sampled_plants(s.HalfCar(), {"m_uf": (36, 44), "m_ur": (40.5, 49.5)}, 4, seed=1)
    out = certified_bound_samples(plants, design.K, u_max=2000.0)
    assert out.verified.all()
    ref = syn.analyze_state_feedback(plants[2], design.K, u_max=2000.0)
    assert out.gamma[2] == pytest.approx(ref.gamma, rel=1e-5)
    compiled = certified_bound_samples(plants, design.K, u_max=2000.0, backend="cvxpy")
    np.testing.assert_allclose(out.gamma, compiled.gamma, rtol=1e-5)


def test_sampling_is_seeded_and_within_the_intervals():
    a = sampled_plants(s.QuarterCar(), MASSES, 5, seed=7)
    b = sampled_plants(s.QuarterCar(), MASSES, 5, seed=7)
    assert all(np.array_equal(x.A, y.A) for x, y in zip(a, b))
    c = sampled_plants(s.QuarterCar(), MASSES, 5, seed=8)
    assert not np.array_equal(a[0].A, c[0].A)
    with pytest.raises(s.ModelError, match="^count"):
        sampled_plants(s.QuarterCar(), MASSES, 0)
    with pytest.raises(s.ModelError, match="^mass_ranges"):
        sampled_plants(s.QuarterCar(), {"m_x": (1, 2)}, 3)


def test_native_backend_when_not_built(plants, monkeypatch):
    monkeypatch.setattr(samples_module, "native_available", lambda: False)
    with pytest.raises(s.SettingsError, match="^backend: 'native' needs the extension"):
        certified_bound_samples(plants, T.K_4_33, backend="native")
    assert certified_bound_samples(plants[:1], T.K_4_33).backend == "cvxpy"


def test_bad_input_names_the_argument(plants):
    with pytest.raises(s.SettingsError, match="^backend"):
        certified_bound_samples(plants, T.K_4_33, backend="mosek")
    with pytest.raises(s.SettingsError, match="^plants: expected at least one"):
        certified_bound_samples([], T.K_4_33)
    with pytest.raises(s.SettingsError, match=r"^K: expected shape \(1, 4\)"):
        certified_bound_samples(plants, np.zeros((2, 4)))
    with pytest.raises(s.SettingsError, match="^u_max"):
        certified_bound_samples(plants, T.K_4_33, u_max=-1.0)
    with pytest.raises(s.SettingsError, match="^threads"):
        certified_bound_samples(plants, T.K_4_33, threads=-1)
    with pytest.raises(s.SettingsError, match=r"^plants\[1\]"):
        certified_bound_samples([plants[0], s.HalfCar()], T.K_4_33)
