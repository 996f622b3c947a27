"""Actuator faults: Markov mode chains (4.2) and their statistics, the effectiveness within
each mode's bounds, mode feedback under faults against numpy, and refused fault specs."""

import math

import numpy as np
import pytest
from reference_loop import close, reference

import suspension as s
from suspension import roads
from suspension import thesis as T


def test_mode_feedback_with_markov_faults_matches_numpy():
    car = s.QuarterCar()
    faults = s.MarkovFaults(
        T.GENERATOR_4_4, T.MODES_4_35, initial_mode=0, seed=5, effectiveness=0.25
    )
    ctrl = s.ModeFeedback(T.K_4_35, u_max=1500)
    bump = roads.Bump(0.06, 5, 30)
    res = s.simulate(car, ctrl, bump, 2.0, faults=faults)
    times, modes = faults.sample_path(2.0)

    def mode_at(t):
        return int(modes[np.searchsorted(times, t, side="right") - 1])

    def m_a(t):
        lo, hi = T.MODES_4_35[mode_at(t)]
        return lo + 0.25 * (hi - lo)

    def law(t, x, xc, _):
        return T.K_4_35[mode_at(t)] @ x, np.zeros(0)

    x, _, z1, u = reference(
        car, law, np.zeros(0), 2.0, 1e-3, bump=bump, effectiveness=m_a, u_max=1500
    )
    close(res.x, x)
    close(res.z1, z1)
    assert len(times) > 3  # the path switched modes during the run
    np.testing.assert_array_equal(res.mode[:-1], [mode_at(t) for t in res.t[:-1]])
    np.testing.assert_allclose(res.effectiveness[:-1], [m_a(t) for t in res.t[:-1]])
    np.testing.assert_allclose(res.u_applied[:, 0], res.effectiveness * res.u[:, 0])


def test_markov_chain_statistics_follow_the_generator():
    gen = T.GENERATOR_4_4
    faults = s.MarkovFaults(gen, T.MODES_4_35, initial_mode=0, seed=123)
    times, modes = faults.sample_path(50000.0)
    durations = np.diff(times)
    sojourn_modes = modes[:-1]
    for i in range(3):
        d = durations[sojourn_modes == i]
        rate = -gen[i, i]
        se = (1 / rate) / math.sqrt(len(d))
        assert abs(d.mean() - 1 / rate) < 3 * se
        nxt = modes[1:][sojourn_modes == i]
        for j in range(3):
            if j == i:
                assert not np.any(nxt == j)
                continue
            p = gen[i, j] / rate
            freq = np.mean(nxt == j)
            assert abs(freq - p) < 3 * math.sqrt(p * (1 - p) / len(nxt))
    # occupation fractions against the stationary distribution
    occupation = np.array([durations[sojourn_modes == i].sum() for i in range(3)]) / times[-1]
    np.testing.assert_allclose(occupation, faults.stationary_distribution(), atol=0.01)


@pytest.mark.parametrize(
    "generator, message",
    [
        ([[-1.0, 1.0], [-0.5, 0.5]], "negative"),
        ([[-1.0, 2.0], [1.0, -1.0]], "sums to"),
        ([[-1.0, 1.0, 0.0], [1.0, -1.0, 0.0]], "square"),
    ],
)
def test_non_generators_are_rejected(generator, message):
    with pytest.raises(s.ControllerError, match=f"^generator: .*{message}"):
        s.MarkovFaults(np.array(generator), ((0.1, 0.9),) * len(generator))


def test_bad_fault_specs():
    bump = roads.Bump()
    with pytest.raises(s.ControllerError, match="^modes: mode 0"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(np.zeros((1, 1)), ((0.6, 0.4),)),
        )
    with pytest.raises(s.ControllerError, match="^modes: mode 0"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(np.zeros((1, 1)), ((-0.1, 0.4),)),
        )
    with pytest.raises(s.ControllerError, match="^modes: expected one"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(T.GENERATOR_4_4, ((0.1, 0.4),)),
        )
    with pytest.raises(s.ControllerError, match="^faults"):
        s.simulate(s.QuarterCar(), s.ModeFeedback(T.K_4_35), bump, 1.0)
    with pytest.raises(s.ControllerError, match="^gains: expected one gain per fault mode"):
        s.simulate(
            s.QuarterCar(),
            s.ModeFeedback(T.K_4_35[:2]),
            bump,
            1.0,
            faults=s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35),
        )
    with pytest.raises(s.ControllerError, match="^initial_mode"):
        s.simulate(
            s.QuarterCar(),
            s.Passive(),
            bump,
            1.0,
            faults=s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, initial_mode=3),
        )
    with pytest.raises(s.ControllerError, match="^effectiveness"):
        s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, effectiveness="often")._spec()


def test_uniform_effectiveness_stays_in_each_mode_and_is_seeded():
    faults = s.MarkovFaults(T.GENERATOR_4_4, T.MODES_4_35, seed=2, effectiveness="uniform")
    a = s.simulate(s.QuarterCar(), s.ModeFeedback(T.K_4_35), roads.Bump(), 20.0, faults=faults)
    b = s.simulate(s.QuarterCar(), s.ModeFeedback(T.K_4_35), roads.Bump(), 20.0, faults=faults)
    assert np.array_equal(a.effectiveness, b.effectiveness)
    lo = np.array([T.MODES_4_35[m][0] for m in a.mode])
    hi = np.array([T.MODES_4_35[m][1] for m in a.mode])
    assert np.all((lo <= a.effectiveness) & (a.effectiveness <= hi))
    assert len(np.unique(a.effectiveness)) > 5


def test_fixed_partial_fault_of_chapter_5():
    res = s.simulate(
        s.QuarterCar(),
        s.StateFeedback(T.K_4_33),
        roads.Bump(),
        2.0,
        faults=s.MarkovFaults.fixed(0.1, 0.5),
    )
    assert np.all(res.mode == 0) and np.all(res.effectiveness == 0.1)
    np.testing.assert_allclose(res.u_applied, 0.1 * res.u)
