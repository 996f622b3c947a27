//! Half car, eqs (2.6)-(2.17); parameters of Table 2.2.

use super::parameters::car_parameters;
use super::{ConstraintLimits, Dims, StateSpace, TyreRows, GRAVITY};

car_parameters! {
    /// Half-car parameters (SI units).
    ///
    /// x = [z_sf - z_uf, z_sr - z_ur, z_uf - z_rf, z_ur - z_rr, z_sf', z_sr', z_uf', z_ur'],
    /// w = [z_rf', z_rr'], u = [u_f, u_r].
    pub struct HalfCar {
        m_s: "m_s", 690.0, "kg", Positive, true, "Sprung (body) mass";
        i_phi: "I_phi", 1222.0, "kg m^2", Positive, false, "Pitch moment of inertia";
        m_uf: "m_uf", 40.0, "kg", Positive, true, "Front unsprung mass";
        m_ur: "m_ur", 45.0, "kg", Positive, true, "Rear unsprung mass";
        k_sf: "k_sf", 18000.0, "N/m", Positive, false, "Front suspension stiffness";
        k_sr: "k_sr", 22000.0, "N/m", Positive, false, "Rear suspension stiffness";
        k_tf: "k_tf", 200000.0, "N/m", Positive, false, "Front tyre stiffness";
        k_tr: "k_tr", 200000.0, "N/m", Positive, false, "Rear tyre stiffness";
        c_sf: "c_sf", 1000.0, "N s/m", NonNegative, false, "Front suspension damping";
        c_sr: "c_sr", 1000.0, "N s/m", NonNegative, false, "Rear suspension damping";
        l1: "l1", 1.3, "m", Positive, false, "Distance from the centre of mass to the front axle";
        l2: "l2", 1.5, "m", Positive, false, "Distance from the centre of mass to the rear axle";
        g: "g", GRAVITY, "m/s^2", Positive, false, "Gravitational acceleration";
    }
}

impl HalfCar {
    /// The sizes of the model's signals.
    pub const DIMS: Dims = Dims {
        states: 8,
        inputs: 2,
        disturbances: 2,
        performance: 2,
        constraints: 4,
    };
    /// The states' names, in the thesis's order.
    pub const STATES: &'static [&'static str] = &[
        "front_stroke",
        "rear_stroke",
        "front_tyre_deflection",
        "rear_tyre_deflection",
        "front_body_velocity",
        "rear_body_velocity",
        "front_wheel_velocity",
        "rear_wheel_velocity",
    ];

    /// Static tyre loads (F_f, F_r) of (2.14)-(2.15), N.
    pub fn static_tyre_loads(&self) -> (f64, f64) {
        let wheelbase = self.l1 + self.l2;
        let f_r = (self.m_s * self.g * self.l1 + self.m_ur * self.g * wheelbase) / wheelbase;
        let f_f = (self.m_s + self.m_uf + self.m_ur) * self.g - f_r;
        (f_f, f_r)
    }

    /// Writes the matrices of (2.9)-(2.11) and (2.17) into `ss` (zeroed, of this car's size).
    pub(super) fn fill(&self, limits: &ConstraintLimits, ss: &mut StateSpace) {
        let HalfCar {
            m_s,
            i_phi,
            m_uf,
            m_ur,
            k_sf,
            k_sr,
            k_tf,
            k_tr,
            c_sf,
            c_sr,
            l1,
            l2,
            ..
        } = *self;
        // eq. (2.9)
        let a1 = 1.0 / m_s + l1 * l1 / i_phi;
        let a2 = 1.0 / m_s - l1 * l2 / i_phi;
        let a3 = 1.0 / m_s + l2 * l2 / i_phi;
        // eq. (2.11)
        let a = &mut ss.a;
        a[(0, 4)] = 1.0;
        a[(0, 6)] = -1.0;
        a[(1, 5)] = 1.0;
        a[(1, 7)] = -1.0;
        a[(2, 6)] = 1.0;
        a[(3, 7)] = 1.0;
        for (row, (front, rear)) in [(4, (a1, a2)), (5, (a2, a3))] {
            a[(row, 0)] = -front * k_sf;
            a[(row, 1)] = -rear * k_sr;
            a[(row, 4)] = -front * c_sf;
            a[(row, 5)] = -rear * c_sr;
            a[(row, 6)] = front * c_sf;
            a[(row, 7)] = rear * c_sr;
        }
        a[(6, 0)] = k_sf / m_uf;
        a[(6, 2)] = -k_tf / m_uf;
        a[(6, 4)] = c_sf / m_uf;
        a[(6, 6)] = -c_sf / m_uf;
        a[(7, 1)] = k_sr / m_ur;
        a[(7, 3)] = -k_tr / m_ur;
        a[(7, 5)] = c_sr / m_ur;
        a[(7, 7)] = -c_sr / m_ur;
        let b = &mut ss.b;
        b[(4, 0)] = a1;
        b[(5, 0)] = a2;
        b[(6, 0)] = -1.0 / m_uf;
        b[(4, 1)] = a2;
        b[(5, 1)] = a3;
        b[(7, 1)] = -1.0 / m_ur;
        ss.b1[(2, 0)] = -1.0;
        ss.b1[(3, 1)] = -1.0;
        self.fill_outputs(limits, ss);
    }

    /// The outputs of (2.17): z1 = [heave, pitch accelerations], z2 = [strokes / z_max,
    /// dynamic tyre loads / static tyre loads].
    fn fill_outputs(&self, limits: &ConstraintLimits, ss: &mut StateSpace) {
        let HalfCar {
            m_s,
            i_phi,
            k_sf,
            k_sr,
            k_tf,
            k_tr,
            c_sf,
            c_sr,
            l1,
            l2,
            ..
        } = *self;
        let c1 = &mut ss.c1;
        c1[(0, 0)] = -k_sf / m_s;
        c1[(0, 1)] = -k_sr / m_s;
        c1[(0, 4)] = -c_sf / m_s;
        c1[(0, 5)] = -c_sr / m_s;
        c1[(0, 6)] = c_sf / m_s;
        c1[(0, 7)] = c_sr / m_s;
        c1[(1, 0)] = l1 * k_sf / i_phi;
        c1[(1, 1)] = -l2 * k_sr / i_phi;
        c1[(1, 4)] = l1 * c_sf / i_phi;
        c1[(1, 5)] = -l2 * c_sr / i_phi;
        c1[(1, 6)] = -l1 * c_sf / i_phi;
        c1[(1, 7)] = l2 * c_sr / i_phi;
        ss.d1[(0, 0)] = 1.0 / m_s;
        ss.d1[(0, 1)] = 1.0 / m_s;
        ss.d1[(1, 0)] = -l1 / i_phi;
        ss.d1[(1, 1)] = l2 / i_phi;
        let (f_f, f_r) = self.static_tyre_loads();
        let (k_front, k_rear) = match limits.tyre_rows {
            TyreRows::Physical => (k_tf, k_tr),
            TyreRows::Printed => (k_sf, k_sr),
        };
        ss.c2[(0, 0)] = 1.0 / limits.stroke[0];
        ss.c2[(1, 1)] = 1.0 / limits.stroke[1];
        ss.c2[(2, 2)] = k_front / f_f;
        ss.c2[(3, 3)] = k_rear / f_r;
    }
}
