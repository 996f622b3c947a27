"""The actuator's force limit on the applied force (Theorem 4.2 certifies |m_a u| <= u_max):
against independent numpy/scipy loops, bitwise unchanged without it, the same alone and in
lanes; the commanded and applied forces told apart in the statistics; and the honest
constraint report with its streamed count of samples at a limit."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from reference_loop import bump_velocity, close, reference
from scipy.integrate import solve_ivp

import suspension as s
from suspension import roads
from suspension.results import ConstraintReport

K = np.array([[-26.1, 3888.6, -5262.0, -200.3]]) * 5
"""The Chapter 4 gain K_s of (4.33), five times: it asks for more force than the actuator has."""

HALF = s.MarkovFaults.fixed(0.5)
"""A permanent fault of 0.5 effectiveness."""

BUMP = roads.Bump(0.06, 5, 30)
STORED = Path(__file__).parent / "data" / "runs_before_force_limit.npz"
FIELDS = ("x", "z1", "z2", "u", "u_applied")
SUMS = ("integral_sq", "integral", "peak", "peak_time")


def test_rk4_saturates_the_applied_force_as_an_independent_loop():
    car = s.QuarterCar()
    res = s.simulate(
        car, s.StateFeedback(K, u_max=500), BUMP, 1.5, delay=0.005, faults=HALF, force_limit=150
    )

    def law(t, x, xc, _):
        return K @ x, np.zeros(0)

    x, _, z1, u = reference(
        car,
        law,
        np.zeros(0),
        1.5,
        1e-3,
        bump=BUMP,
        delay=lambda t: 0.005,
        effectiveness=lambda t: 0.5,
        u_max=500,
        force_limit=150,
    )
    close(res.x, x)
    close(res.z1, z1)
    assert np.max(np.abs(res.u_applied)) == 150.0  # reached, never passed
    # the law's clip is on the command; the fault halves it; the limit caps what is left
    delayed = np.vstack([np.zeros((5, 1)), res.u[:-5]])
    np.testing.assert_allclose(res.u_applied, np.clip(0.5 * delayed, -150, 150), rtol=1e-9)


def test_rk4_without_a_delay_matches_scipy_on_the_saturated_loop():
    car = s.QuarterCar()
    # four RK4 steps per output step: the saturation's kinks leave RK4 second order there
    res = s.simulate(car, s.StateFeedback(K), BUMP, 1.0, faults=HALF, force_limit=120, substeps=4)
    ss = car.state_space(stroke_limit=s.models.STROKE_LIMIT)

    def rhs(t, x):
        f = np.clip(0.5 * (K @ x), -120, 120)
        return ss.A @ x + ss.B @ f + ss.B1 @ [bump_velocity(BUMP, t)]

    sol = solve_ivp(
        rhs,
        (0, 1.0),
        np.zeros(4),
        method="DOP853",
        rtol=1e-10,
        atol=1e-13,
        t_eval=res.t,
        max_step=1e-3,
    )
    scale = np.max(np.abs(sol.y))
    assert np.max(np.abs(res.x - sol.y.T)) <= 2e-6 * scale
    assert np.sum(np.abs(res.u_applied) == 120) > 50  # the limit held the force a while


def test_the_exact_step_saturates_as_a_hand_first_order_hold():
    car, h, lag = s.QuarterCar(), 1e-3, 5
    res = s.simulate(
        car,
        s.StateFeedback(K),
        BUMP,
        1.0,
        delay=lag * h,
        faults=HALF,
        method="exact",
        force_limit=100,
    )
    ss = car.state_space(stroke_limit=s.models.STROKE_LIMIT)
    n, m = 4, 2  # the force and the road velocity, both held linearly over a step
    generator = np.zeros((n + 2 * m, n + 2 * m))
    generator[:n, :n], generator[:n, n : n + m] = ss.A, np.hstack([ss.B, ss.B1])
    generator[n : n + m, n + m :] = np.eye(m) / h
    e = scipy.linalg.expm(generator * h)
    phi, gamma0, gamma1 = e[:n, :n], e[:n, n : n + m], e[:n, n + m :]
    w = [bump_velocity(BUMP, t) for t in res.t]
    x = np.zeros(4)
    commands = []

    def force(k):  # the applied force at step k: the command lag steps before, halved, capped
        return 0.0 if k < lag else float(np.clip(0.5 * commands[k - lag], -100, 100))

    xs = []
    for k in range(len(res.t) - 1):
        xs.append(x)
        commands.append((K @ x)[0])
        v0, v1 = np.array([force(k), w[k]]), np.array([force(k + 1), w[k + 1]])
        x = phi @ x + gamma0 @ v0 + gamma1 @ (v1 - v0)
    close(res.x[:-1], np.array(xs), rel=1e-9)
    assert np.max(np.abs(res.u_applied)) == 100.0


def run_pairs():
    """(name, simulate's arguments) of the runs stored from the simulator before the limit."""
    noise = roads.RandomRoad(256e-6, 25, seed=3)
    return {
        "rk4": dict(controller=s.StateFeedback(K, u_max=500), road=BUMP, delay=0.005, faults=HALF),
        "exact": dict(
            controller=s.StateFeedback(K, u_max=500),
            road=noise,
            delay=0.005,
            faults=HALF,
            method="exact",
        ),
        "lean": dict(controller=s.StateFeedback(K), road=noise, delay=0.005, method="exact"),
        "nonlinear": dict(
            controller=s.StateFeedback(K),
            road=BUMP,
            delay=0.005,
            actuator_nonlinearity=[[0.0, 500.0, 0.0, 0.0]],
        ),
    }


@pytest.mark.parametrize("name", list(run_pairs()))
def test_without_a_force_limit_the_run_is_bitwise_the_stored_one(name):
    kw = run_pairs()[name]
    stored = np.load(STORED)
    runs = [
        s.simulate(s.QuarterCar(), duration=0.5, **kw),
        s.simulate(s.QuarterCar(), duration=0.5, force_limit=None, **kw),
    ]
    if name != "exact":  # the exact step under u_max with a delay: a limit never reached
        runs.append(s.simulate(s.QuarterCar(), duration=0.5, force_limit=1e30, **kw))
    gamma = np.array(kw.get("actuator_nonlinearity", np.zeros((1, 4))))
    for run in runs:
        for f in FIELDS:
            want = stored[f"{name}_{f}"]
            if f == "u_applied":  # now the whole force on the plant, g(x) included
                want = want + run.x @ gamma.T
            np.testing.assert_array_equal(getattr(run, f), want, err_msg=f"{name} {f}")
        if name != "nonlinear":
            for k in SUMS:
                np.testing.assert_array_equal(run._stats[k], stored[f"{name}_stats_{k}"])


@pytest.mark.parametrize("method", ["rk4", "exact"])
def test_a_force_limit_gives_the_same_bits_alone_and_in_lanes(method):
    noise = roads.RandomRoad(256e-6, 25, seed=11)
    kw = dict(
        delay=0.004,
        faults=s.MarkovFaults.fixed(0.5, 0.9, "uniform"),
        method=method,
        force_limit=[90.0],
        record_every=1,
    )
    batch_kw = dict(n_runs=10, **kw)
    lanes = s.simulate_batch(s.QuarterCar(), s.StateFeedback(K), noise, 0.5, threads=2, **batch_kw)
    alone = s.simulate_batch(
        s.QuarterCar(), s.StateFeedback(K), noise, 0.5, threads=1, lanes=False, **batch_kw
    )
    for a, b in zip(lanes, alone, strict=True):
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
        for k in (*SUMS, "limited_samples"):
            np.testing.assert_array_equal(a._stats[k], b._stats[k])
        assert np.max(np.abs(a.u_applied)) == 90.0
    run_3 = dict(kw, faults=kw["faults"].with_seed(s.batch_seed(kw["faults"].seed, 3)))
    road_3 = noise.with_seed(s.batch_seed(noise.seed, 3))
    single = s.simulate(s.QuarterCar(), s.StateFeedback(K), road_3, 0.5, **run_3)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(single, f), getattr(lanes[3], f))


def test_a_delay_longer_than_the_run_applies_nothing_whatever_is_commanded():
    res = s.simulate(s.QuarterCar(), s.StateFeedback(K, u_max=500), BUMP, 3.0, delay=20.0)
    rms, peak = res.rms(), res.peak()
    assert rms["applied_force"] == 0.0 and peak["applied_force"] == 0.0
    assert rms["commanded_force"] > 100.0 and peak["commanded_force"] == 500.0
    assert "force" not in rms  # no channel that could be read as either
    np.testing.assert_array_equal(res.u_applied, 0.0)
    report = res.constraints_ok()
    assert report.clipped and not report  # the law clipped its (never applied) command


@pytest.mark.parametrize("record_every", [1, 0])
def test_the_saturated_fraction_is_the_traces_own_count(record_every):
    kw = dict(delay=0.005, faults=HALF, force_limit=150, record_every=1)
    traced = s.simulate(s.QuarterCar(), s.StateFeedback(K, u_max=500), BUMP, 2.0, **kw)
    at_limit = (np.abs(traced.u) >= 500).any(1) | (np.abs(traced.u_applied) >= 150).any(1)
    assert 0 < at_limit.sum() < len(traced.t)
    batch = s.simulate_batch(
        s.QuarterCar(),
        s.StateFeedback(K, u_max=500),
        BUMP,
        2.0,
        **{**kw, "record_every": record_every},
        n_runs=3,
    )
    assert traced.constraints_ok().saturated_fraction == at_limit.sum() / len(traced.t)
    np.testing.assert_array_equal(batch.saturated_fraction(), at_limit.sum() / len(traced.t))
    np.testing.assert_array_equal(batch.constraints_ok(), False)


def test_the_report_is_truthy_only_for_an_unclipped_run_within_its_limits():
    car = s.QuarterCar()
    gentle = s.simulate(car, s.StateFeedback(K / 5, u_max=5000), BUMP, 2.0, force_limit=4000)
    report = gentle.constraints_ok()
    assert isinstance(report, ConstraintReport) and report
    assert (report.z2_ok, report.force_ok, report.clipped) == (True, True, False)
    assert report.force_bound == (4000.0,) and report.saturated_fraction == 0.0
    peak = gentle.peak("u_applied")["applied_force"]
    tight = gentle.constraints_ok(u_max=peak / 2)  # Theorem 4.2's bound, given
    assert not tight and not tight.force_ok and tight.z2_ok and tight.limits_kept is False
    clipped = s.simulate(car, s.StateFeedback(K, u_max=500), BUMP, 2.0).constraints_ok()
    assert clipped.z2_ok and clipped.force_ok and clipped.clipped and not clipped
    assert clipped.limits_kept  # the outputs kept their limits, but by clipping
    if clipped:
        pytest.fail("a clipped run reads as certified")


@pytest.mark.parametrize(
    "bad, match",
    [
        (-1.0, "positive"),
        (0.0, "positive"),
        (np.nan, "finite"),
        ([100.0, 200.0], "one per"),
        ("100", "number"),
        ([[100.0]], "1-D"),
        ([np.inf], "finite"),
    ],
)
def test_bad_force_limits_are_refused_by_name(bad, match):
    with pytest.raises(s.SettingsError, match=f"^force_limit: .*{match}"):
        s.simulate(s.QuarterCar(), s.Passive(), BUMP, 0.1, force_limit=bad)


def test_the_exact_step_refuses_a_limit_it_cannot_honour():
    with pytest.raises(s.SettingsError, match="force_limit"):
        s.simulate(s.QuarterCar(), s.StateFeedback(K), BUMP, 0.1, method="exact", force_limit=10)
