//! Full car, eqs (2.18)-(2.21); parameters of Table 2.3.
//!
//! The thesis gives the full car's A, B, B1 only. Two printed signs are settled here
//! (docs/reproduction.md): (2.20)'s stiffness term acts on displacements, not velocities, and
//! B1 = [0; M_m^-1 K_mt] (the road pushes the wheel up), as (2.21) implies. B keeps its printed
//! form [0; -M_m^-1 L_m], so a positive u pushes the body up and the wheel down as in the
//! quarter and half cars (u = -F of (2.20)). z1 = [heave, pitch, roll accelerations] and z2 =
//! [four strokes / z_max, four dynamic tyre loads / static wheel loads] are this library's
//! choice, built as for the half car.

use super::parameters::car_parameters;
use super::{ConstraintLimits, Dims, StateSpace, GRAVITY};

car_parameters! {
    /// Full-car parameters (SI units).
    ///
    /// x = [z_s, theta, phi, z_2fl, z_2fr, z_2rl, z_2rr, and their velocities] (the thesis's
    /// z_m and z_m'), w = road displacement under the wheels fl, fr, rl, rr, u = actuator forces.
    pub struct FullCar {
        m_s: "m_s", 1400.0, "kg", Positive, true, "Sprung mass";
        i_theta: "I_theta", 2100.0, "kg m^2", Positive, false, "Pitch moment of inertia";
        i_phi: "I_phi", 460.0, "kg m^2", Positive, false, "Roll moment of inertia";
        m_uf: "m_uf", 40.0, "kg", Positive, true, "Unsprung mass of each front wheel";
        m_ur: "m_ur", 40.0, "kg", Positive, true, "Unsprung mass of each rear wheel";
        k_sf: "k_sf", 23500.0, "N/m", Positive, false, "Front suspension stiffness";
        k_sr: "k_sr", 25500.0, "N/m", Positive, false, "Rear suspension stiffness";
        k_tf: "k_tf", 190000.0, "N/m", Positive, false, "Front tyre stiffness";
        k_tr: "k_tr", 190000.0, "N/m", Positive, false, "Rear tyre stiffness";
        c_sf: "c_sf", 1000.0, "N s/m", NonNegative, false, "Front suspension damping";
        c_sr: "c_sr", 1100.0, "N s/m", NonNegative, false, "Rear suspension damping";
        l_f: "l_f", 0.96, "m", Positive, false, "Distance from the centre of gravity to the front axle";
        l_r: "l_r", 1.44, "m", Positive, false, "Distance from the centre of gravity to the rear axle";
        t_f: "t_f", 0.71, "m", Positive, false, "Front half track";
        t_r: "t_r", 1.44, "m", Positive, false, "Rear half track";
        g: "g", GRAVITY, "m/s^2", Positive, false, "Gravitational acceleration";
    }
}

impl FullCar {
    /// The sizes of the model's signals.
    pub const DIMS: Dims = Dims {
        states: 14,
        inputs: 4,
        disturbances: 4,
        performance: 3,
        constraints: 8,
    };
    /// The states' names, in the thesis's order.
    pub const STATES: &'static [&'static str] = &[
        "heave",
        "pitch",
        "roll",
        "front_left_wheel",
        "front_right_wheel",
        "rear_left_wheel",
        "rear_right_wheel",
        "heave_velocity",
        "pitch_velocity",
        "roll_velocity",
        "front_left_wheel_velocity",
        "front_right_wheel_velocity",
        "rear_left_wheel_velocity",
        "rear_right_wheel_velocity",
    ];

    /// Static load of each tyre [fl, fr, rl, rr], N: the body weight shared by the axles
    /// in proportion to the lever arms, plus the wheel's own weight.
    pub fn static_tyre_loads(&self) -> [f64; 4] {
        let wheelbase = self.l_f + self.l_r;
        let front = 0.5 * self.m_s * self.g * self.l_r / wheelbase + self.m_uf * self.g;
        let rear = 0.5 * self.m_s * self.g * self.l_f / wheelbase + self.m_ur * self.g;
        [front, front, rear, rear]
    }

    /// L of (2.19): body displacement at the corners x_s = L^T q, q = [z_s, theta, phi].
    fn lever(&self) -> [[f64; 4]; 3] {
        let (l_f, l_r, t_f, t_r) = (self.l_f, self.l_r, self.t_f, self.t_r);
        [
            [1.0, 1.0, 1.0, 1.0],
            [l_f, l_f, -l_r, -l_r],
            [t_f, -t_f, t_r, -t_r],
        ]
    }

    pub(super) fn fill(&self, limits: &ConstraintLimits, ss: &mut StateSpace) {
        let l = self.lever();
        let k_s = [self.k_sf, self.k_sf, self.k_sr, self.k_sr];
        let c_s = [self.c_sf, self.c_sf, self.c_sr, self.c_sr];
        let k_t = [self.k_tf, self.k_tf, self.k_tr, self.k_tr];
        // M_m of (2.21), diagonal
        let mass = [
            self.m_s,
            self.i_theta,
            self.i_phi,
            self.m_uf,
            self.m_uf,
            self.m_ur,
            self.m_ur,
        ];
        // K_m and B_m of (2.21), entry by entry: body-body L S L^T, body-wheel -L S,
        // wheel-wheel S (+ K_t for the stiffness).
        let coupling = |s: &[f64; 4], r: usize, c: usize| -> f64 {
            match (r < 3, c < 3) {
                (true, true) => (0..4).map(|i| l[r][i] * s[i] * l[c][i]).sum(),
                (true, false) => -l[r][c - 3] * s[c - 3],
                (false, true) => -s[r - 3] * l[c][r - 3],
                (false, false) if r == c => s[r - 3],
                (false, false) => 0.0,
            }
        };
        for r in 0..7 {
            ss.a[(r, 7 + r)] = 1.0;
            for c in 0..7 {
                let stiffness =
                    coupling(&k_s, r, c) + if r == c && r >= 3 { k_t[r - 3] } else { 0.0 };
                ss.a[(7 + r, c)] = -stiffness / mass[r];
                ss.a[(7 + r, 7 + c)] = -coupling(&c_s, r, c) / mass[r];
            }
        }
        // B = [0; -M_m^-1 L_m], L_m = [-L; I]; B1 = [0; M_m^-1 K_mt], K_mt = [0; K_t]
        for i in 0..4 {
            for r in 0..3 {
                ss.b[(7 + r, i)] = l[r][i] / mass[r];
            }
            ss.b[(10 + i, i)] = -1.0 / mass[3 + i];
            ss.b1[(10 + i, i)] = k_t[i] / mass[3 + i];
        }
        // z1 = q'' = the body rows of x'
        for r in 0..3 {
            for c in 0..14 {
                ss.c1[(r, c)] = ss.a[(7 + r, c)];
            }
            for i in 0..4 {
                ss.d1[(r, i)] = ss.b[(7 + r, i)];
            }
        }
        // z2: strokes (L^T q - x_u) / z_max and tyre loads k_t (x_u - w) / F_static
        let loads = self.static_tyre_loads();
        for i in 0..4 {
            let z_max = if i < 2 {
                limits.stroke[0]
            } else {
                limits.stroke[1]
            };
            for (r, lever_row) in l.iter().enumerate() {
                ss.c2[(i, r)] = lever_row[i] / z_max;
            }
            ss.c2[(i, 3 + i)] = -1.0 / z_max;
            ss.c2[(4 + i, 3 + i)] = k_t[i] / loads[i];
            ss.d2[(4 + i, i)] = -k_t[i] / loads[i];
        }
    }
}
