//! Quarter car, eqs (2.1), (2.2), (2.5); parameters of Table 2.1.

use super::{check_non_negative, check_positive, ConstraintLimits, Dims, StateSpace, GRAVITY};
use crate::error::Result;

/// Quarter-car parameters (SI units). State x = [z_s - z_u, z_u - z_r, z_s', z_u'], w = z_r'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarterCar {
    /// Sprung mass, kg.
    pub m_s: f64,
    /// Unsprung mass, kg.
    pub m_u: f64,
    /// Suspension stiffness, N/m.
    pub k_s: f64,
    /// Tyre stiffness, N/m.
    pub k_t: f64,
    /// Suspension damping, N s/m.
    pub c_s: f64,
    /// Tyre damping, N s/m.
    pub c_t: f64,
    /// Gravitational acceleration, m/s^2.
    pub g: f64,
}

impl Default for QuarterCar {
    /// Table 2.1.
    fn default() -> Self {
        QuarterCar {
            m_s: 973.0,
            m_u: 114.0,
            k_s: 42720.0,
            k_t: 101115.0,
            c_s: 1095.0,
            c_t: 14.6,
            g: GRAVITY,
        }
    }
}

impl QuarterCar {
    pub const DIMS: Dims = Dims {
        states: 4,
        inputs: 1,
        disturbances: 1,
        performance: 1,
        constraints: 2,
    };
    pub const STATES: &'static [&'static str] = &[
        "suspension_stroke",
        "tyre_deflection",
        "sprung_velocity",
        "unsprung_velocity",
    ];

    pub fn validate(&self) -> Result<()> {
        check_positive(&[
            ("m_s", self.m_s),
            ("m_u", self.m_u),
            ("k_s", self.k_s),
            ("k_t", self.k_t),
            ("g", self.g),
        ])?;
        check_non_negative(&[("c_s", self.c_s), ("c_t", self.c_t)])
    }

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
