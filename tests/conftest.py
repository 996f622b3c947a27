"""Test configuration: the hypothesis profiles of the property tests.

'ci' (the default) draws the same 150 examples per test on every run, so a run cannot turn
red by chance; 'thorough' draws 3000 fresh ones per test, for a search by hand:
``pytest tests/test_properties.py --hypothesis-profile=thorough``."""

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
