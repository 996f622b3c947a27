"""The Chapter 2 models against independent expressions of the thesis equations.

Each reference builds the matrices from the equations of motion, not from the matrices the core
fills: the quarter and half car by evaluating (2.1) and (2.8) on unit states (they are linear,
so that is the Jacobian), the full car from the block formulas of (2.21).
"""

import math

import numpy as np
import pytest

import suspension as s

G = 9.8


def jacobian(f, n_x, n_in):
    """Columns f(e_j) of a linear map of the stacked vector [x, inputs]."""
    cols = []
    for j in range(n_x + n_in):
        e = np.zeros(n_x + n_in)
        e[j] = 1.0
        cols.append(f(e[:n_x], e[n_x:]))
    return np.array(cols).T


# ---------------------------------------------------------------- quarter car, eqs (2.1)-(2.5)

QP = dict(m_s=973.0, m_u=114.0, k_s=42720.0, k_t=101115.0, c_s=1095.0, c_t=14.6)


def quarter_reference(p, z_max):
    def motion(x, inputs):
        u, w = inputs  # force, road velocity z_r'
        stroke, tyre, v_s, v_u = x  # z_s - z_u, z_u - z_r, z_s', z_u'
        acc_s = (p["c_s"] * (v_u - v_s) - p["k_s"] * stroke + u) / p["m_s"]
        acc_u = (
            p["c_s"] * (v_s - v_u) + p["k_s"] * stroke - p["k_t"] * tyre + p["c_t"] * (w - v_u) - u
        ) / p["m_u"]
        return np.array([v_s - v_u, v_u - w, acc_s, acc_u])

    j = jacobian(motion, 4, 2)
    a, b, b1 = j[:, :4], j[:, 4:5], j[:, 5:6]
    c1, d1 = a[2:3, :], b[2:3, :]  # z1 = z_s''
    c2 = np.array([[1 / z_max, 0, 0, 0], [0, p["k_t"] / ((p["m_s"] + p["m_u"]) * G), 0, 0]])
    return a, b, b1, c1, d1, c2


def test_quarter_car_matches_the_equations_of_motion():
    ss = s.QuarterCar().state_space(stroke_limit=0.08)
    a, b, b1, c1, d1, c2 = quarter_reference(QP, 0.08)
    for got, want in zip((ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2), (a, b, b1, c1, d1, c2)):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-12)
    assert not ss.D2.any()
    for m in (ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2):
        assert m.dtype == np.float64


def test_quarter_car_with_other_parameters():
    p = dict(m_s=320.0, m_u=40.0, k_s=18000.0, k_t=200000.0, c_s=1000.0, c_t=10.0)
    ss = s.QuarterCar(**p).state_space(stroke_limit=0.1)
    for got, want in zip((ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2), quarter_reference(p, 0.1)):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-12)


def test_quarter_car_modes():
    """Passive body mode near 1 Hz, wheel hop between 5 and 15 Hz."""
    eig = np.linalg.eigvals(s.QuarterCar().state_space().A)
    assert np.all(eig.real < 0)
    f = np.sort(np.abs(eig.imag) / (2 * math.pi))
    assert 0.7 < f[0] < 1.3
    assert 5 < f[-1] < 15


# ------------------------------------------------------------ half car, eqs (2.6)-(2.17)

HP = dict(
    m_s=690.0,
    I_phi=1222.0,
    m_uf=40.0,
    m_ur=45.0,
    k_sf=18000.0,
    k_sr=22000.0,
    k_tf=200000.0,
    k_tr=200000.0,
    c_sf=1000.0,
    c_sr=1000.0,
    l1=1.3,
    l2=1.5,
)


def half_loads(p):
    # (2.14)-(2.15)
    f_r = (p["m_s"] * G * p["l1"] + p["m_ur"] * G * (p["l1"] + p["l2"])) / (p["l1"] + p["l2"])
    f_f = (p["m_s"] + p["m_uf"] + p["m_ur"]) * G - f_r
    return f_f, f_r


def half_reference(p, z_max, tyre_rows="physical"):
    def motion(x, inputs):
        u_f, u_r, w_f, w_r = inputs
        s_f, s_r, t_f, t_r, v_sf, v_sr, v_uf, v_ur = x
        # suspension forces on the body (2.8)
        f_f = u_f - p["k_sf"] * s_f - p["c_sf"] * (v_sf - v_uf)
        f_r = u_r - p["k_sr"] * s_r - p["c_sr"] * (v_sr - v_ur)
        heave = (f_f + f_r) / p["m_s"]
        pitch = (-p["l1"] * f_f + p["l2"] * f_r) / p["I_phi"]
        acc_sf = heave - p["l1"] * pitch  # (2.6)
        acc_sr = heave + p["l2"] * pitch  # (2.7)
        acc_uf = (-f_f - p["k_tf"] * t_f) / p["m_uf"]
        acc_ur = (-f_r - p["k_tr"] * t_r) / p["m_ur"]
        xdot = [v_sf - v_uf, v_sr - v_ur, v_uf - w_f, v_ur - w_r, acc_sf, acc_sr, acc_uf, acc_ur]
        return np.array([*xdot, heave, pitch])

    j = jacobian(motion, 8, 4)
    a, b, b1 = j[:8, :8], j[:8, 8:10], j[:8, 10:12]
    c1, d1 = j[8:, :8], j[8:, 8:10]
    f_f, f_r = half_loads(p)
    k_front, k_rear = (p["k_tf"], p["k_tr"]) if tyre_rows == "physical" else (p["k_sf"], p["k_sr"])
    c2 = np.zeros((4, 8))
    c2[0, 0], c2[1, 1] = 1 / z_max[0], 1 / z_max[1]
    c2[2, 2], c2[3, 3] = k_front / f_f, k_rear / f_r
    return a, b, b1, c1, d1, c2


@pytest.mark.parametrize("tyre_rows", ["physical", "printed"])
def test_half_car_matches_the_equations_of_motion(tyre_rows):
    ss = s.HalfCar().state_space(stroke_limit=(0.08, 0.07), tyre_rows=tyre_rows)
    ref = half_reference(HP, (0.08, 0.07), tyre_rows)
    for got, want in zip((ss.A, ss.B, ss.B1, ss.C1, ss.D1, ss.C2), ref):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-10)


def test_half_car_static_tyre_loads_of_section_3_2_3():
    f_f, f_r = s.HalfCar().static_tyre_loads()
    assert f_f == pytest.approx(4014.5, abs=1e-9)
    assert f_r == pytest.approx(3580.5, abs=1e-9)


def test_half_car_prints_match_the_equations():
    """(2.11)'s printed A: rows 5-6 with a1, a2, a3 of (2.9)."""
    a = s.HalfCar().state_space().A
    a1 = 1 / 690 + 1.3**2 / 1222
    a2 = 1 / 690 - 1.3 * 1.5 / 1222
    a3 = 1 / 690 + 1.5**2 / 1222
    assert a[4, 0] == pytest.approx(-a1 * 18000)
    assert a[4, 1] == pytest.approx(-a2 * 22000)
    assert a[5, 1] == pytest.approx(-a3 * 22000)


# ------------------------------------------------------------- full car, eqs (2.18)-(2.21)

FP = dict(
    m_s=1400.0,
    I_theta=2100.0,
    I_phi=460.0,
    m_uf=40.0,
    m_ur=40.0,
    k_sf=23500.0,
    k_sr=25500.0,
    k_tf=190000.0,
    k_tr=190000.0,
    c_sf=1000.0,
    c_sr=1100.0,
    l_f=0.96,
    l_r=1.44,
    t_f=0.71,
    t_r=1.44,
)


def full_reference(p, z_max):
    lf, lr, tf, tr = p["l_f"], p["l_r"], p["t_f"], p["t_r"]
    L = np.array([[1, 1, 1, 1], [lf, lf, -lr, -lr], [tf, -tf, tr, -tr]], float)
    Ms = np.diag([p["m_s"], p["I_theta"], p["I_phi"]])
    Mu = np.diag([p["m_uf"], p["m_uf"], p["m_ur"], p["m_ur"]])
    Bs = np.diag([p["c_sf"], p["c_sf"], p["c_sr"], p["c_sr"]])
    Ks = np.diag([p["k_sf"], p["k_sf"], p["k_sr"], p["k_sr"]])
    Kt = np.diag([p["k_tf"], p["k_tf"], p["k_tr"], p["k_tr"]])
    Mm = np.block([[Ms, np.zeros((3, 4))], [np.zeros((4, 3)), Mu]])
    Bm = np.block([[L @ Bs @ L.T, -L @ Bs], [-Bs @ L.T, Bs]])
    Km = np.block([[L @ Ks @ L.T, -L @ Ks], [-Ks @ L.T, Ks + Kt]])
    Kmt = np.vstack([np.zeros((3, 4)), Kt])
    Lm = np.vstack([-L, np.eye(4)])
    Mi = np.linalg.inv(Mm)
    a = np.block([[np.zeros((7, 7)), np.eye(7)], [-Mi @ Km, -Mi @ Bm]])
    b = np.vstack([np.zeros((7, 4)), -Mi @ Lm])  # printed B: u lifts the body
    b1 = np.vstack([np.zeros((7, 4)), Mi @ Kmt])  # sign settled by (2.21)
    return a, b, b1


def test_full_car_matches_the_block_formulas_of_2_21():
    ss = s.FullCar().state_space(stroke_limit=0.1)
    a, b, b1 = full_reference(FP, 0.1)
    np.testing.assert_allclose(ss.A, a, rtol=1e-13, atol=1e-10)
    np.testing.assert_allclose(ss.B, b, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(ss.B1, b1, rtol=1e-13, atol=1e-10)
    # z1 = body accelerations q'' = rows 7..9 of x'
    np.testing.assert_allclose(ss.C1, a[7:10], rtol=1e-13, atol=1e-10)
    np.testing.assert_allclose(ss.D1, b[7:10], rtol=1e-13, atol=1e-14)


def test_full_car_constraint_outputs():
    car = s.FullCar()
    ss = car.state_space(stroke_limit=(0.1, 0.12))
    x = np.random.default_rng(0).normal(size=14)
    w = np.random.default_rng(1).normal(size=4)
    q, xu = x[:3], x[3:7]
    lf, lr, tf, tr = 0.96, 1.44, 0.71, 1.44
    corners = np.array(
        [
            q[0] + lf * q[1] + tf * q[2],
            q[0] + lf * q[1] - tf * q[2],
            q[0] - lr * q[1] + tr * q[2],
            q[0] - lr * q[1] - tr * q[2],
        ]
    )  # (2.18)
    stroke = (corners - xu) / np.array([0.1, 0.1, 0.12, 0.12])
    loads = np.array(car.static_tyre_loads())
    assert loads[0] == pytest.approx(0.5 * 1400 * G * 1.44 / 2.4 + 40 * G)
    assert sum(loads) == pytest.approx((1400 + 160) * G)
    tyre = 190000.0 * (xu - w) / loads
    np.testing.assert_allclose(ss.C2 @ x + ss.D2 @ w, np.concatenate([stroke, tyre]), rtol=1e-12)


def test_full_car_has_14_states_and_7_stable_modes():
    eig = np.linalg.eigvals(s.FullCar().state_space().A)
    assert eig.shape == (14,)
    assert np.all(eig.real < 0)
    assert np.sum(eig.imag > 0) == 7


# ------------------------------------------------------------------ shared behaviour


def test_to_control_keeps_the_matrices():
    car = s.HalfCar()
    ss = car.state_space()
    sys = ss.to_control()
    assert sys.ninputs == 4 and sys.noutputs == 6 and sys.nstates == 8
    w = 2 * math.pi * 1.5
    g = sys(1j * w)  # frequency response [z1; z2] / [u; w]
    ref = np.vstack([ss.C1, ss.C2]) @ np.linalg.solve(1j * w * np.eye(8) - ss.A, ss.B1)
    np.testing.assert_allclose(g[:, 2:], ref, rtol=1e-10)
    assert sys.input_labels[:2] == ["front_force", "rear_force"]


def test_time_varying_masses_are_evaluated_at_t():
    car = s.QuarterCar(m_s=s.SinusoidalMass(973, 100), m_u=s.SinusoidalMass.cosine(114, 10))
    assert car.time_varying
    at = car.state_space(t=math.pi / 2)
    fixed = s.QuarterCar(m_s=1073, m_u=114 + 10 * math.cos(math.pi / 2)).state_space()
    np.testing.assert_allclose(at.A, fixed.A, rtol=1e-14)
    np.testing.assert_allclose(at.C2, fixed.C2, rtol=1e-14)  # (m_s(t) + m_u(t)) g of Ch. 5
    samples = s.SampledMass([0.0, 10.0], [900.0, 1000.0])
    np.testing.assert_allclose(
        s.QuarterCar(m_s=samples).state_space(t=5.0).A,
        s.QuarterCar(m_s=950).state_space().A,
        rtol=1e-14,
    )


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(m_s=-973), "m_s"),
        (dict(m_u=0), "m_u"),
        (dict(k_t=float("nan")), "k_t"),
        (dict(k_s=float("inf")), "k_s"),
        (dict(c_s=-1), "c_s"),
        (dict(m_s="heavy"), "m_s"),
    ],
)
def test_bad_parameters_raise_model_error_naming_them(kwargs, name):
    with pytest.raises(s.ModelError, match=rf"^{name}"):
        s.QuarterCar(**kwargs)


def test_a_schedule_is_checked_when_built():
    with pytest.raises(s.ModelError, match="^SinusoidalMass: the sinusoid 50 \\+ 100"):
        s.SinusoidalMass(50, 100)
    with pytest.raises(s.ModelError, match="^SampledMass: expected at least two samples"):
        s.SampledMass([], [])
    with pytest.raises(s.ModelError, match="same length"):
        s.SampledMass([0.0, 1.0], [900.0])
    with pytest.raises(s.ModelError, match="positive mass samples"):
        s.SampledMass([0.0, 1.0], [900.0, -1.0])
    with pytest.raises(s.ModelError, match="^offset: expected a number, got str"):
        s.SinusoidalMass("973", 100)


def test_bad_half_and_full_car_parameters():
    with pytest.raises(s.ModelError, match="^I_phi"):
        s.HalfCar(I_phi=-1)
    with pytest.raises(s.ModelError, match="^t_r"):
        s.FullCar(t_r=float("nan"))
    with pytest.raises(s.ModelError, match="stroke_limit"):
        s.QuarterCar().state_space(stroke_limit=-0.1)
    with pytest.raises(s.ModelError, match="tyre_rows"):
        s.HalfCar().state_space(tyre_rows="kt")
    assert issubclass(s.ModelError, ValueError)
