//! Quarter car, eqs (2.1), (2.2), (2.5); parameters of Table 2.1.

use super::parameters::car_parameters;
use super::{ConstraintLimits, Dims, StateSpace, GRAVITY};

car_parameters! {
    /// Quarter-car parameters (SI units). State x = [z_s - z_u, z_u - z_r, z_s', z_u'], w = z_r'.
    pub struct QuarterCar {
        m_s: "m_s", 973.0, "kg", Positive, true, "Sprung mass";
        m_u: "m_u", 114.0, "kg", Positive, true, "Unsprung mass";
        k_s: "k_s", 42720.0, "N/m", Positive, false, "Suspension stiffness";
        k_t: "k_t", 101115.0, "N/m", Positive, false, "Tyre stiffness";
        c_s: "c_s", 1095.0, "N s/m", NonNegative, false, "Suspension damping";
        c_t: "c_t", 14.6, "N s/m", NonNegative, false, "Tyre damping";
        g: "g", GRAVITY, "m/s^2", Positive, false, "Gravitational acceleration";
    }
}

impl QuarterCar {
    /// The sizes of the model's signals.
    pub const DIMS: Dims = Dims {
        states: 4,
        inputs: 1,
        disturbances: 1,
        performance: 1,
        constraints: 2,
    };
    /// The states' names, in the thesis's order.
    pub const STATES: &'static [&'static str] = &[
        "suspension_stroke",
        "tyre_deflection",
        "sprung_velocity",
        "unsprung_velocity",
    ];

    /// Static tyre load (m_s + m_u) g of (2.4), N.
    pub fn static_tyre_load(&self) -> f64 {
        (self.m_s + self.m_u) * self.g
    }

    pub(super) fn fill(&self, limits: &ConstraintLimits, ss: &mut StateSpace) {
        let QuarterCar {
            m_s,
            m_u,
            k_s,
            k_t,
            c_s,
            c_t,
            ..
        } = *self;
        // eq. (2.2)
        let a = &mut ss.a;
        a[(0, 2)] = 1.0;
        a[(0, 3)] = -1.0;
        a[(1, 3)] = 1.0;
        a[(2, 0)] = -k_s / m_s;
        a[(2, 2)] = -c_s / m_s;
        a[(2, 3)] = c_s / m_s;
        a[(3, 0)] = k_s / m_u;
        a[(3, 1)] = -k_t / m_u;
        a[(3, 2)] = c_s / m_u;
        a[(3, 3)] = -(c_s + c_t) / m_u;
        ss.b[(2, 0)] = 1.0 / m_s;
        ss.b[(3, 0)] = -1.0 / m_u;
        ss.b1[(1, 0)] = -1.0;
        ss.b1[(3, 0)] = c_t / m_u;
        // eq. (2.5): z1 = body acceleration
        ss.c1[(0, 0)] = -k_s / m_s;
        ss.c1[(0, 2)] = -c_s / m_s;
        ss.c1[(0, 3)] = c_s / m_s;
        ss.d1[(0, 0)] = 1.0 / m_s;
        // eq. (2.5) with the stroke row divided by z_max (as Chapters 3.3 and 4 use it)
        ss.c2[(0, 0)] = 1.0 / limits.stroke[0];
        ss.c2[(1, 1)] = k_t / self.static_tyre_load();
    }
}
