"""Any linear plant, written as a StateSpace: simulated, batched, designed on and driven by
roads as the built-in cars are."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import suspension as s
from suspension import roads, synthesis

# a quarter car with a seat (Table 2.1's car, an 80 kg seat on a 4 Hz mount)
M_P, K_P, C_P = 80.0, 5.0e4, 1.0e3


def seat_car(stroke_limit=0.08) -> s.StateSpace:
    """x = [z_p - z_s, z_s - z_u, z_u - z_r, z_p', z_s', z_u'], w = z_r'; z1 the seat's
    acceleration, z2 the stroke and the dynamic tyre load, each over its limit."""
    q = s.QuarterCar().params
    m_s, m_u, k_s, c_s, k_t = q["m_s"], q["m_u"], q["k_s"], q["c_s"], q["k_t"]
    A = np.array(
        [
            [0, 0, 0, 1, -1, 0],
            [0, 0, 0, 0, 1, -1],
            [0, 0, 0, 0, 0, 1],
            [-K_P / M_P, 0, 0, -C_P / M_P, C_P / M_P, 0],
            [K_P / m_s, -k_s / m_s, 0, C_P / m_s, -(C_P + c_s) / m_s, c_s / m_s],
            [0, k_s / m_u, -k_t / m_u, 0, c_s / m_u, -c_s / m_u],
        ]
    )
    B = np.array([[0], [0], [0], [0], [1 / m_s], [-1 / m_u]])
    B1 = np.array([[0], [0], [-1], [0], [0], [0]])
    static_load = (M_P + m_s + m_u) * q["g"]
    C2 = np.array([[0, 1 / stroke_limit, 0, 0, 0, 0], [0, 0, k_t / static_load, 0, 0, 0]])
    return s.StateSpace(
        A,
        B,
        B1,
        A[3:4],
        np.zeros((1, 1)),
        C2,
        state_names=(
            "seat_deflection",
            "suspension_stroke",
            "tyre_deflection",
            "seat_velocity",
            "sprung_velocity",
            "unsprung_velocity",
        ),
        input_names=("actuator_force",),
        performance_names=("seat_acceleration",),
        constraint_names=("stroke_ratio", "tyre_load_ratio"),
        disturbance_names=("road_velocity",),
    )


BUMP = roads.Bump(0.06, 5, 30)


def reference(ss, K, road, duration, dt):
    """solve_ivp (DOP853, rtol 1e-11) of x' = (A + B K) x + B1 w(t), w from the road's own
    signal, integrated piecewise between the bump's ends."""
    acl = ss.A + ss.B @ K
    t_all = np.arange(round(duration / dt) + 1) * dt
    edges = [0.0, road.passage_time, duration]
    x_all, x0 = np.zeros((len(t_all), ss.A.shape[0])), np.zeros(ss.A.shape[0])
    for a, b in zip(edges[:-1], edges[1:]):
        mask = (t_all >= a - 1e-12) & (t_all <= b + 1e-12)
        sol = solve_ivp(
            lambda t, x: acl @ x + ss.B1 @ road.signal([t], ss)[0],
            (a, b),
            x0,
            method="DOP853",
            rtol=1e-11,
            atol=1e-14,
            t_eval=np.clip(t_all[mask], a, b),
        )
        x_all[mask] = sol.y.T
        x0 = sol.y[:, -1]
    return x_all, x_all @ (ss.C1 + ss.D1 @ K).T


def trapezoid_rms(y, dt, duration):
    return math.sqrt((np.sum(y**2) - 0.5 * (y[0] ** 2 + y[-1] ** 2)) * dt / duration)


@pytest.fixture(scope="module")
def seat_design():
    return synthesis.state_feedback(seat_car(), u_max=1500)


@pytest.mark.parametrize("law", ["passive", "designed"])
def test_the_seat_model_matches_solve_ivp_on_a_bump(law, seat_design):
    ss, duration, dt = seat_car(), 3.0, 2.5e-4
    K = np.zeros((1, 6)) if law == "passive" else seat_design.K
    controller = s.Passive() if law == "passive" else s.StateFeedback(K)
    res = s.simulate(ss, controller, BUMP, duration, dt)
    x_ref, z1_ref = reference(ss, K, BUMP, duration, dt)
    acc = z1_ref[:, 0]
    assert res.peak()["seat_acceleration"] == pytest.approx(np.max(np.abs(acc)), rel=1e-6)
    assert res.rms()["seat_acceleration"] == pytest.approx(
        trapezoid_rms(acc, dt, duration), rel=1e-6
    )
    np.testing.assert_allclose(res.x, x_ref, rtol=0, atol=1e-6 * np.max(np.abs(x_ref)))
    if law == "designed":
        assert seat_design.verified
        assert res.constraints_ok(u_max=1500)


def test_results_carry_the_plants_own_names(seat_design):
    res = seat_design.simulate(BUMP, 2.0)
    assert set(res.rms()) == {
        "seat_acceleration",
        "stroke_ratio",
        "tyre_load_ratio",
        "commanded_actuator_force",
        "applied_actuator_force",
    }
    assert res.names["x"][0] == "seat_deflection"
    assert res.names["w"] == ("road_velocity",)
    assert res.names["u_applied"] == ("applied_actuator_force",)
    assert set(res.peak("x")) == set(seat_car().state_names)


def test_the_seat_model_batches_alone_and_in_parallel(seat_design):
    road = roads.RandomRoad.iso("C", 60, seed=4)
    law = seat_design.controller()
    for method in ("rk4", "exact"):
        run = dict(method=method, delay=2e-3)
        batch = s.simulate_batch(seat_car(), law, road, 5.0, n_runs=6, threads=2, **run)
        alone = [
            s.simulate(seat_car(), law, road.with_seed(s.batch_seed(4, i)), 5.0, **run)
            for i in range(6)
        ]
        for b, a in zip(batch, alone):
            assert b.rms() == a.rms() and b.peak() == a.peak()
        assert len({r.rms()["seat_acceleration"] for r in batch}) == 6


@pytest.mark.parametrize("model", [s.QuarterCar(), s.HalfCar(), s.FullCar()])
@pytest.mark.parametrize("method", ["rk4", "exact"])
def test_a_cars_state_space_simulates_as_the_car_bitwise(model, method):
    ss = model.state_space(stroke_limit=0.1)
    inputs, states = ss.B.shape[1], ss.A.shape[0]
    K = -30 * np.cos(np.arange(inputs * states)).reshape(inputs, states)
    road = roads.RandomRoad.iso("C", 40, seed=2, independent_tracks=True)
    common = dict(duration=1.0, delay=2e-3, method=method, record_every=3)
    car = s.simulate(model, s.StateFeedback(K), road, stroke_limit=0.1, **common)
    plant = s.simulate(ss, s.StateFeedback(K), road, **common)
    for group in ("x", "z1", "z2", "u_applied", "w"):
        assert np.array_equal(getattr(car, group), getattr(plant, group)), group
    batch = s.simulate_batch([ss] * 9, s.StateFeedback(K), road, n_runs=9, **common)
    lanes_off = s.simulate_batch([ss] * 9, s.StateFeedback(K), road, lanes=False, **common)
    for a, b in zip(batch, lanes_off):
        assert np.array_equal(a.z1, b.z1) and a.rms() == b.rms()


def test_a_road_is_a_signal_the_plant_reads():
    car = s.HalfCar()
    t = np.linspace(0, 3, 301)
    w = BUMP.signal(t, car)
    v, length = BUMP.speed_kmh / 3.6, BUMP.length
    om = 2 * math.pi * v / length
    lag = (car.params["l1"] + car.params["l2"]) / v

    def velocity(s_):
        return np.where((s_ >= 0) & (s_ <= length / v), 0.5 * BUMP.height * om * np.sin(om * s_), 0)

    np.testing.assert_allclose(w[:, 0], velocity(t), atol=1e-12)
    np.testing.assert_allclose(w[:, 1], velocity(t - lag), atol=1e-12)
    # the full car takes the road's displacement
    z = BUMP.signal(t, s.FullCar())
    assert z.shape == (301, 4) and np.max(z) == pytest.approx(BUMP.height, rel=1e-3)
    # what the simulator records is the same signal
    res = s.simulate(car, None, BUMP, 3.0, dt=1e-2)
    np.testing.assert_allclose(res.w, w, atol=1e-12)
    with pytest.raises(s.RoadError, match="^t: expected non-decreasing"):
        BUMP.signal([1.0, 0.5], car)
    with pytest.raises(s.RoadError, match="^plant"):
        BUMP.signal(t, "quarter")


def test_a_measured_road_drives_w_directly():
    t = np.linspace(0, 2, 2001)
    w = 0.3 * np.sin(2 * math.pi * 1.5 * t)
    measured = roads.SampledRoad(t, w)
    res = s.simulate(seat_car(), None, measured, 2.0)
    np.testing.assert_allclose(res.w[:, 0], w, atol=1e-12)
    np.testing.assert_allclose(measured.signal(t, seat_car())[:, 0], w, atol=1e-12)
    # the same road given as the bump's own signal gives the bump's response
    t_fine = np.linspace(0, 3, 30001)
    as_samples = roads.SampledRoad(t_fine, BUMP.signal(t_fine, seat_car()))
    a = s.simulate(seat_car(), None, as_samples, 3.0)
    b = s.simulate(seat_car(), None, BUMP, 3.0)
    assert a.peak()["seat_acceleration"] == pytest.approx(b.peak()["seat_acceleration"], 1e-4)
    with pytest.raises(s.RoadError, match="2 channels"):
        s.simulate(seat_car(), None, roads.SampledRoad(t, np.c_[w, w]), 2.0)
    with pytest.raises(s.RoadError, match="span"):
        s.simulate(seat_car(), None, measured, 3.0)
    with pytest.raises(s.RoadError, match="^w: expected shape"):
        roads.SampledRoad(t, w[:-1])


def test_laws_premised_on_masses_need_a_car():
    fuzzy = s.FuzzyStateFeedback([np.zeros((1, 6))] * 4, {"m_s": (900, 1000), "m_u": (100, 120)})
    with pytest.raises(s.ControllerError, match="premises are masses.*has none"):
        s.simulate(seat_car(), fuzzy, BUMP, 1.0)


def test_a_state_space_carries_its_own_normalisation():
    with pytest.raises(s.SettingsError, match="^stroke_limit: a StateSpace"):
        s.simulate(seat_car(), None, BUMP, 1.0, stroke_limit=0.1)
    with pytest.raises(s.SettingsError, match="^tyre_rows: a StateSpace"):
        s.simulate(seat_car(), None, BUMP, 1.0, tyre_rows="printed")
    with pytest.raises(s.SettingsError, match="^stroke_limit: a StateSpace"):
        synthesis.state_feedback(seat_car(), u_max=1500, stroke_limit=0.1)


def test_bad_state_spaces_are_refused_by_name():
    ss = seat_car()
    parts = [ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2]
    with pytest.raises(s.ModelError, match=r"^C2: expected shape \(2, 6\)"):
        s.StateSpace(*parts[:5], ss.C2[:, :5])
    with pytest.raises(s.ModelError, match="^A: expected finite"):
        s.StateSpace(np.full((6, 6), np.nan), *parts[1:])
    with pytest.raises(s.ModelError, match="^A: expected an array of real numbers"):
        s.StateSpace(ss.A + 1j, *parts[1:])
    with pytest.raises(s.ModelError, match="repeated"):
        s.StateSpace(*parts, performance_names=("x1",))
    with pytest.raises(s.ModelError, match="^state_names: expected 6"):
        s.StateSpace(*parts, state_names=("a", "b"))
    with pytest.raises(s.ModelError, match="^disturbance"):
        s.StateSpace(*parts, disturbance="road_acceleration")
    with pytest.raises(s.ModelError, match="^wheel_offsets"):
        s.StateSpace(*parts, wheel_offsets=(-1.0,))
    with pytest.raises(s.SettingsError, match="^plant: expected a QuarterCar.*got ndarray"):
        s.simulate(ss.A, None, BUMP, 1.0)
    assert s.StateSpace(*parts) == s.StateSpace(*parts)
    assert s.StateSpace(*parts) != s.StateSpace(*parts[:5], 2 * ss.C2)


def test_every_linear_law_and_fault_runs_on_a_state_space():
    ss = seat_car()
    faults = s.MarkovFaults(np.array([[-2.0, 2.0], [1.0, -1.0]]), ((1.0, 1.0), (0.3, 0.5)))
    d = synthesis.fault_tolerant_state_feedback(
        ss, generator=faults.generator, modes=faults.modes, u_max=1500
    )
    res = d.simulate(BUMP, 2.0)  # the design's own fault process and actuator limit
    # Theorem 4.2 bounds the applied force: the command is not clipped, the actuator's
    # limit on the applied force is u_max
    report = res.constraints_ok()
    assert set(np.unique(res.mode)) == {0, 1} and report.limits_kept
    assert report.force_bound == (1500.0,)
    by_hand = s.simulate(ss, s.ModeFeedback(d.K), BUMP, 2.0, faults=faults, force_limit=1500.0)
    assert by_hand.rms() == res.rms()
    # a dynamic output feedback from the stroke and the body velocity
    C = np.zeros((2, 6))
    C[0, 1], C[1, 4] = 1.0, 1.0
    of = synthesis.output_feedback(ss, u_max=1500, C=C, s_bound=None)
    assert of.verified and of.K.C.shape == (2, 6)
    out = of.simulate(BUMP, 2.0, delay=1e-3)
    assert out.xc.shape == (2001, 6) and out.constraints_ok(u_max=1500)
