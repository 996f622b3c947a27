"""Test configuration: the hypothesis profiles of the property tests, and the fixture
``nothing_computed``.

'ci' (the default) draws the same 150 examples per test on every run, so a run cannot turn
red by chance; 'thorough' draws 3000 fresh ones per test, for a search by hand:
``pytest tests/test_properties.py --hypothesis-profile=thorough``."""

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough",
    max_examples=3000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("ci")


@pytest.fixture
def nothing_computed(monkeypatch):
    """Fails the test if it simulates (the native runs) or solves an LMI (cvxpy): for
    commands that must refuse their input before any work."""

    def computed(*args, **kwargs):
        raise AssertionError("a simulation or solve ran before the input was refused")

    import cvxpy

    from suspension import _native

    monkeypatch.setattr(_native, "simulate", computed)
    monkeypatch.setattr(_native, "simulate_batch", computed)
    monkeypatch.setattr(cvxpy.Problem, "solve", computed)
