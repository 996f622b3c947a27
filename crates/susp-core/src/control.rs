//! Controller laws handed to the simulator as plain numbers:
//! passive (u = 0), state feedback u = K x (3.3), mode-dependent state feedback u = K_{r_t} x
//! (4.3), fuzzy PDC state feedback u = sum_j h_j K_j x (5.5), dynamic output feedback (3.46) and
//! the adaptive sliding-mode law (6.4), (6.17). Every law may be saturated at |u_i| <= u_max.

use crate::error::{all_finite, finite, positive, Error, Kind, Result};
use crate::fuzzy::RuleBase;
use crate::model::{ConstraintLimits, Dims, Model};
use nalgebra::DMatrix;

/// A control law of Chapters 3-6, as the simulator runs it.
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// u = 0.
    Passive,
    /// u = K x.
    StateFeedback {
        /// K, of shape (inputs, states).
        gain: DMatrix<f64>,
    },
    /// u = K_{r_t} x: one gain per fault mode of the simulation's fault process.
    ModeFeedback {
        /// K_i of each mode i, of shape (inputs, states).
        gains: Vec<DMatrix<f64>>,
    },
    /// u = sum_j h_j(xi(t)) K_j x, one gain per rule (5.5). The actuator delay applies the
    /// past command, so the applied force carries the delayed premise h_j(xi(t - d(t))).
    FuzzyStateFeedback {
        /// K_j of each rule j, of shape (inputs, states).
        gains: Vec<DMatrix<f64>>,
        /// The premises and rules that give the memberships h_j.
        rules: RuleBase,
    },
    /// x_c' = A_c x_c + A_cd x_c(t - d(t)) + B_c y, y = C x, u = C_c x_c (3.46); A_cd = 0 is
    /// the delay-free controller (3.58).
    OutputFeedback {
        /// A_c, the controller's own dynamics.
        ac: DMatrix<f64>,
        /// A_cd, on the controller state delayed by d(t).
        acd: DMatrix<f64>,
        /// B_c, from the measurement y.
        bc: DMatrix<f64>,
        /// C_c, to the command u.
        cc: DMatrix<f64>,
        /// C, the measurement y = C x of the plant's state.
        c: DMatrix<f64>,
    },
    /// Adaptive sliding mode (6.4), (6.17): s = G x - sigma with
    /// sigma' = G sum_i sum_j h_i h_j (A_i + B_i K_j) x, u = sum_j h_j K_j x - rho sgn(s),
    /// rho = lambda + delta_hat ||x||, delta_hat' = eta ||s|| ||x||. With a boundary layer phi,
    /// sat(s / phi) replaces sgn(s).
    SlidingMode(Box<SlidingMode>),
}

/// The adaptive sliding-mode law of Chapter 6 and what it was prepared with.
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingMode {
    /// K_j of each rule j, of shape (inputs, states).
    pub gains: Vec<DMatrix<f64>>,
    /// The premises and rules that give the memberships h_j.
    pub rules: RuleBase,
    /// G of (6.4), shape (inputs, states).
    pub surface: DMatrix<f64>,
    /// The constant part lambda of the switching gain rho (6.17), N.
    pub lambda: f64,
    /// Adaptation gain of delta_hat (6.17); None keeps delta_hat = delta0 fixed, the
    /// non-adaptive law (6.16) with a known bound delta.
    pub eta: Option<f64>,
    /// delta_hat(0), the initial estimate of the uncertainty bound.
    pub delta0: f64,
    /// The width phi of the boundary layer: sat(s / phi) in place of sgn(s); None for sgn.
    pub boundary_layer: Option<f64>,
    /// A known actuator nonlinearity g(x) = Gamma x subtracted from the command, as the
    /// equivalent control (6.5) does; None for the laws (6.16)/(6.17), which do not know g.
    pub compensation: Option<DMatrix<f64>>,
    /// (G A_i, G B_i) at each rule vertex, filled by `Controller::prepare`.
    pub vertices: Vec<(DMatrix<f64>, DMatrix<f64>)>,
}

impl SlidingMode {
    /// sgn(s_i) of (6.17), or sat(s_i / phi) within a boundary layer phi.
    #[inline(always)]
    pub(crate) fn switching(&self, s: f64) -> f64 {
        match self.boundary_layer {
            None => signum(s),
            Some(phi) => (s / phi).clamp(-1.0, 1.0),
        }
    }
}

/// A law and the force limit it is clipped to.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The control law.
    pub law: Law,
    /// Actuator force limit, N: each commanded force is clipped to [-u_max, u_max].
    pub u_max: Option<f64>,
}

/// What a law may read besides the state: the time, the plant's masses, the fault mode.
#[derive(Debug, Clone, Copy)]
pub struct Context<'a> {
    /// The plant's schedulable masses now, kg (the fuzzy premises).
    pub masses: &'a [f64],
    /// The fault mode r_t now (0 without faults).
    pub mode: usize,
}

/// The sliding-mode law's matrices blended at the current masses (`Controller::sliding_blend`).
#[derive(Debug, Clone, Copy)]
pub struct SurfaceBlend<'a> {
    /// K(h) = sum_j h_j K_j.
    pub gain: &'a DMatrix<f64>,
    /// G A(h) = sum_i h_i G A_i.
    pub ga: &'a DMatrix<f64>,
    /// G B(h) = sum_i h_i G B_i.
    pub gb: &'a DMatrix<f64>,
}

/// Preallocated work space of a law (the step loop allocates nothing).
#[derive(Debug, Clone)]
pub struct Scratch {
    h: Vec<f64>,
    gain: DMatrix<f64>,
    /// The masses `h` and `gain` were last blended for (RK4's two midpoint stages share
    /// them, and a step's end is the next step's start).
    blended_for: Option<([f64; 3], usize)>,
    ga: DMatrix<f64>,
    gb: DMatrix<f64>,
    s: Vec<f64>,
    tmp: Vec<f64>,
}

fn shape_error(argument: &str, want: (usize, usize), got: &DMatrix<f64>) -> Error {
    Error::invalid(
        Kind::Controller,
        argument,
        format!(
            "expected shape ({}, {}), got ({}, {})",
            want.0,
            want.1,
            got.nrows(),
            got.ncols()
        ),
    )
}

fn check_matrix(argument: &str, m: &DMatrix<f64>, want: (usize, usize)) -> Result<()> {
    if m.shape() != want {
        return Err(shape_error(argument, want, m));
    }
    all_finite(Kind::Controller, argument, m.as_slice())
}

fn check_gain_list(
    argument: &str,
    gains: &[DMatrix<f64>],
    count: Option<usize>,
    dims: Dims,
) -> Result<()> {
    if gains.is_empty() {
        return Err(Error::invalid(
            Kind::Controller,
            argument,
            "expected at least one gain",
        ));
    }
    if let Some(n) = count {
        if gains.len() != n {
            return Err(Error::invalid(
                Kind::Controller,
                argument,
                format!("expected {n} gains (one per rule), got {}", gains.len()),
            ));
        }
    }
    for (i, k) in gains.iter().enumerate() {
        check_matrix(&format!("{argument}[{i}]"), k, (dims.inputs, dims.states))?;
    }
    Ok(())
}

impl Controller {
    /// u = 0, unlimited.
    pub fn passive() -> Self {
        Controller {
            law: Law::Passive,
            u_max: None,
        }
    }

    /// u = K x, clipped to `u_max` when given.
    pub fn state_feedback(gain: DMatrix<f64>, u_max: Option<f64>) -> Self {
        Controller {
            law: Law::StateFeedback { gain },
            u_max,
        }
    }

    /// Number of controller states integrated with the plant.
    pub fn states(&self) -> usize {
        match &self.law {
            Law::OutputFeedback { ac, .. } => ac.nrows(),
            Law::SlidingMode(sm) => sm.surface.nrows() + 1,
            _ => 0,
        }
    }

    /// Controller states whose delayed values the law reads (kept in the delay line).
    pub fn delayed_states(&self) -> usize {
        match &self.law {
            Law::OutputFeedback { ac, .. } => ac.nrows(),
            _ => 0,
        }
    }

    /// Initial controller state.
    pub fn initial_state(&self, out: &mut [f64]) {
        out.fill(0.0);
        if let Law::SlidingMode(sm) = &self.law {
            out[sm.surface.nrows()] = sm.delta0;
        }
    }

    /// Number of fault modes a mode-dependent law needs.
    pub fn modes(&self) -> Option<usize> {
        match &self.law {
            Law::ModeFeedback { gains } => Some(gains.len()),
            _ => None,
        }
    }

    /// The law's name in the Python API, for messages.
    fn name(&self) -> &'static str {
        match &self.law {
            Law::Passive => "Passive",
            Law::StateFeedback { .. } => "StateFeedback",
            Law::ModeFeedback { .. } => "ModeFeedback",
            Law::FuzzyStateFeedback { .. } => "FuzzyStateFeedback",
            Law::OutputFeedback { .. } => "OutputFeedback",
            Law::SlidingMode(_) => "SlidingMode",
        }
    }

    /// The error of a law whose premises are masses, on a plant without masses.
    fn needs_masses(&self) -> Error {
        Error::invalid(
            Kind::Controller,
            "controller",
            format!(
                "{}'s rule premises are masses, and this plant (a StateSpace) has none; \
                 simulate it on a QuarterCar, HalfCar or FullCar",
                self.name()
            ),
        )
    }

    /// Checks shapes and numbers against the model (`mass_count` schedulable masses: none for
    /// a linear plant, on which laws whose premises are masses cannot run).
    pub fn validate(&self, dims: Dims, mass_count: usize) -> Result<()> {
        if let Some(u_max) = self.u_max {
            positive(Kind::Controller, "u_max", u_max)?;
        }
        let premised = matches!(
            self.law,
            Law::FuzzyStateFeedback { .. } | Law::SlidingMode(_)
        );
        if premised && mass_count == 0 {
            return Err(self.needs_masses());
        }
        match &self.law {
            Law::Passive => {}
            Law::StateFeedback { gain } => {
                if gain.shape() != (dims.inputs, dims.states) {
                    return Err(Error::invalid(
                        Kind::Controller,
                        "K",
                        format!(
                            "expected a gain of shape ({}, {}) (inputs x states) for this \
                             model, got ({}, {})",
                            dims.inputs,
                            dims.states,
                            gain.nrows(),
                            gain.ncols()
                        ),
                    ));
                }
                all_finite(Kind::Controller, "K", gain.as_slice())?;
            }
            Law::ModeFeedback { gains } => check_gain_list("gains", gains, None, dims)?,
            Law::FuzzyStateFeedback { gains, rules } => {
                rules.validate(mass_count)?;
                check_gain_list("gains", gains, Some(rules.rule_count()), dims)?;
            }
            Law::OutputFeedback { ac, acd, bc, cc, c } => {
                let nc = ac.nrows();
                let ny = c.nrows();
                if nc == 0 || ny == 0 {
                    return Err(Error::invalid(
                        Kind::Controller,
                        "Ac",
                        "expected at least one controller state and one measurement",
                    ));
                }
                check_matrix("Ac", ac, (nc, nc))?;
                check_matrix("Acd", acd, (nc, nc))?;
                check_matrix("Bc", bc, (nc, ny))?;
                check_matrix("Cc", cc, (dims.inputs, nc))?;
                check_matrix("C", c, (ny, dims.states))?;
            }
            Law::SlidingMode(sm) => {
                sm.rules.validate(mass_count)?;
                check_gain_list("gains", &sm.gains, Some(sm.rules.rule_count()), dims)?;
                check_matrix("G", &sm.surface, (dims.inputs, dims.states))?;
                positive(Kind::Controller, "lambda", sm.lambda)?;
                if let Some(eta) = sm.eta {
                    positive(Kind::Controller, "eta", eta)?;
                }
                if let Some(gamma) = &sm.compensation {
                    check_matrix("compensation", gamma, (dims.inputs, dims.states))?;
                }
                finite(Kind::Controller, "delta0", sm.delta0)?;
                if sm.delta0 < 0.0 {
                    return Err(Error::invalid(
                        Kind::Controller,
                        "delta0",
                        format!(
                            "expected a non-negative initial estimate, got {}",
                            sm.delta0
                        ),
                    ));
                }
                if let Some(phi) = sm.boundary_layer {
                    positive(Kind::Controller, "boundary_layer", phi)?;
                }
            }
        }
        Ok(())
    }

    /// Builds what a law needs from the plant: the sliding surface's vertex matrices
    /// (G A_i, G B_i), with G B_i checked nonsingular (6.18).
    pub fn prepare(&mut self, model: &Model, limits: &ConstraintLimits) -> Result<()> {
        let vehicle = match model {
            Model::Vehicle(v) => *v,
            Model::Linear(_) if matches!(self.law, Law::SlidingMode(_)) => {
                return Err(self.needs_masses())
            }
            Model::Linear(_) => return Ok(()),
        };
        if let Law::SlidingMode(sm) = &mut self.law {
            let nominal = vehicle.masses();
            sm.vertices.clear();
            for r in 0..sm.rules.rule_count() {
                let v = vehicle.with_masses(&sm.rules.vertex_masses(r, &nominal));
                let ss = v.state_space(limits).map_err(|e| {
                    Error::invalid(
                        Kind::Controller,
                        "mass_ranges",
                        format!("the vertex plant of rule {} is unusable: {e}", r + 1),
                    )
                })?;
                let ga = &sm.surface * &ss.a;
                let gb = &sm.surface * &ss.b;
                let det = gb.determinant();
                let scale: f64 = gb.iter().map(|v| v.abs()).fold(0.0, f64::max);
                if det.abs() <= 1e-12 * scale.powi(gb.nrows() as i32) {
                    return Err(Error::invalid(
                        Kind::Controller,
                        "G",
                        format!("G B_{} is singular; (6.18) needs G B_i nonsingular", r + 1),
                    ));
                }
                sm.vertices.push((ga, gb));
            }
        }
        Ok(())
    }

    /// The work space this law needs on a plant of `dims`.
    pub fn scratch(&self, dims: Dims) -> Scratch {
        let rules = match &self.law {
            Law::FuzzyStateFeedback { rules, .. } => rules.rule_count(),
            Law::SlidingMode(sm) => sm.rules.rule_count(),
            _ => 0,
        };
        Scratch {
            h: vec![0.0; rules],
            gain: DMatrix::zeros(dims.inputs, dims.states),
            blended_for: None,
            ga: DMatrix::zeros(dims.inputs, dims.states),
            gb: DMatrix::zeros(dims.inputs, dims.inputs),
            s: vec![0.0; dims.inputs],
            tmp: vec![0.0; dims.inputs],
        }
    }

    /// The gain of a law linear in the plant state at these masses: K for state feedback,
    /// the fuzzy PDC blend sum_j h_j K_j of (5.5) (kept in `scratch`, as `command` blends it),
    /// None for the other laws (mode feedback reads the fault mode, output feedback its own
    /// state, sliding mode is nonlinear).
    pub fn state_gain<'a>(
        &'a self,
        masses: &[f64],
        scratch: &'a mut Scratch,
    ) -> Option<&'a DMatrix<f64>> {
        match &self.law {
            Law::StateFeedback { gain } => Some(gain),
            Law::FuzzyStateFeedback { gains, rules } => {
                scratch.blend(rules, gains, masses);
                Some(&scratch.gain)
            }
            _ => None,
        }
    }

    /// The sliding-mode law's blends at these masses (kept in `scratch`): the PDC gain
    /// K(h) = sum_j h_j K_j, G A(h) and G B(h) of sigma' in (6.4); None for another law.
    pub fn sliding_blend<'a>(
        &self,
        masses: &[f64],
        scratch: &'a mut Scratch,
    ) -> Option<SurfaceBlend<'a>> {
        let Law::SlidingMode(sm) = &self.law else {
            return None;
        };
        scratch.blend_surface(sm, masses);
        Some(SurfaceBlend {
            gain: &scratch.gain,
            ga: &scratch.ga,
            gb: &scratch.gb,
        })
    }

    /// The commanded force for plant state `x` and controller state `xc`, written to `u`.
    pub fn command(
        &self,
        ctx: &Context<'_>,
        x: &[f64],
        xc: &[f64],
        scratch: &mut Scratch,
        u: &mut [f64],
    ) {
        u.fill(0.0);
        match &self.law {
            Law::Passive => {}
            Law::StateFeedback { gain } => mul_add(gain, x, u),
            Law::ModeFeedback { gains } => mul_add(&gains[ctx.mode], x, u),
            Law::FuzzyStateFeedback { gains, rules } => {
                scratch.blend(rules, gains, ctx.masses);
                mul_add(&scratch.gain, x, u);
            }
            Law::OutputFeedback { cc, .. } => mul_add(cc, xc, u),
            Law::SlidingMode(sm) => {
                scratch.blend(&sm.rules, &sm.gains, ctx.masses);
                mul_add(&scratch.gain, x, u);
                let n_u = u.len();
                sliding_variable(&sm.surface, x, &xc[..n_u], &mut scratch.s);
                let rho = sm.lambda + xc[n_u] * norm(x); // rho_hat of (6.17)
                for (ui, si) in u.iter_mut().zip(&scratch.s) {
                    *ui -= rho * sm.switching(*si);
                }
                if let Some(gamma) = &sm.compensation {
                    // u_eq of (6.5) subtracts g(x)
                    scratch.tmp.fill(0.0);
                    mul_add(gamma, x, &mut scratch.tmp);
                    for (ui, gi) in u.iter_mut().zip(&scratch.tmp) {
                        *ui -= gi;
                    }
                }
            }
        }
        if let Some(limit) = self.u_max {
            for ui in u.iter_mut() {
                *ui = ui.clamp(-limit, limit);
            }
        }
    }

    /// Controller state derivative; `xc_delayed` holds x_c(t - d(t)) for laws that read it.
    pub fn state_derivative(
        &self,
        ctx: &Context<'_>,
        x: &[f64],
        xc: &[f64],
        xc_delayed: &[f64],
        scratch: &mut Scratch,
        dxc: &mut [f64],
    ) {
        match &self.law {
            Law::OutputFeedback { ac, acd, bc, c, .. } => {
                // y = C x into the scratch of the controller derivative: dxc = Bc C x + ...
                dxc.fill(0.0);
                mul_add(ac, xc, dxc);
                mul_add(acd, xc_delayed, dxc);
                // Bc (C x) without a temporary: column j of Bc times (C x)_j
                for (j, bc_col) in bc.as_slice().chunks_exact(bc.nrows()).enumerate() {
                    let yj: f64 = (0..c.ncols()).map(|k| c[(j, k)] * x[k]).sum();
                    for (d, b) in dxc.iter_mut().zip(bc_col) {
                        *d += b * yj;
                    }
                }
            }
            Law::SlidingMode(sm) => {
                let n_u = sm.surface.nrows();
                scratch.blend_surface(sm, ctx.masses);
                // sigma' = (G A(h) + G B(h) K(h)) x
                let sigma_dot = &mut dxc[..n_u];
                sigma_dot.fill(0.0);
                mul_add(&scratch.ga, x, sigma_dot);
                scratch.tmp.fill(0.0);
                mul_add(&scratch.gain, x, &mut scratch.tmp);
                mul_add(&scratch.gb, &scratch.tmp, sigma_dot);
                sliding_variable(&sm.surface, x, &xc[..n_u], &mut scratch.s);
                dxc[n_u] = sm.eta.map_or(0.0, |eta| eta * norm(&scratch.s) * norm(x));
            }
            _ => {}
        }
    }
}

/// s = G x - sigma.
fn sliding_variable(g: &DMatrix<f64>, x: &[f64], sigma: &[f64], s: &mut [f64]) {
    for (si, sg) in s.iter_mut().zip(sigma) {
        *si = -sg;
    }
    mul_add(g, x, s);
}

fn signum(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

impl Scratch {
    /// The rule weights h_r(masses) into `h` and the PDC gain sum_r h_r K_r into `gain`,
    /// unless they already hold those of these masses. A controller has one rule base and
    /// one gain set, so the masses decide both.
    fn blend(&mut self, rules: &RuleBase, gains: &[DMatrix<f64>], masses: &[f64]) {
        let n = masses.len();
        if let Some((last, len)) = &self.blended_for {
            if *len == n && last[..n] == *masses {
                return;
            }
        }
        rules.weights(masses, &mut self.h);
        blend(&self.h, gains, &mut self.gain);
        self.blended_for = (n <= 3).then(|| {
            let mut key = [0.0; 3];
            key[..n].copy_from_slice(masses);
            (key, n)
        });
    }
}

impl Scratch {
    /// The PDC gain (as `blend`) and G A(h), G B(h) from the vertices' (G A_i, G B_i).
    fn blend_surface(&mut self, sm: &SlidingMode, masses: &[f64]) {
        self.blend(&sm.rules, &sm.gains, masses);
        self.ga.fill(0.0);
        self.gb.fill(0.0);
        for (h, (ga, gb)) in self.h.iter().zip(&sm.vertices) {
            axpy(*h, ga, &mut self.ga);
            axpy(*h, gb, &mut self.gb);
        }
    }
}

/// out = sum_j h_j K_j.
fn blend(h: &[f64], gains: &[DMatrix<f64>], out: &mut DMatrix<f64>) {
    out.fill(0.0);
    for (hj, k) in h.iter().zip(gains) {
        axpy(*hj, k, out);
    }
}

/// out += a M.
fn axpy(a: f64, m: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    for (o, v) in out.as_mut_slice().iter_mut().zip(m.as_slice()) {
        *o += a * v;
    }
}

/// out += M v, column by column (nalgebra stores column-major), allocation-free.
pub(crate) fn mul_add(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let rows = m.nrows();
    if rows == 0 {
        return;
    }
    for (col, vj) in m.as_slice().chunks_exact(rows).zip(v) {
        for (o, mij) in out.iter_mut().zip(col) {
            *o += mij * vj;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::QuarterCar;

    fn ctx() -> Context<'static> {
        Context {
            masses: &[973.0, 114.0],
            mode: 0,
        }
    }

    #[test]
    fn state_feedback_saturates() {
        let k = DMatrix::from_row_slice(1, 4, &[1000.0, 0.0, 0.0, 0.0]);
        let c = Controller::state_feedback(k, Some(1500.0));
        c.validate(QuarterCar::DIMS, 2).unwrap();
        let mut scratch = c.scratch(QuarterCar::DIMS);
        let mut u = [0.0];
        c.command(&ctx(), &[1.0, 0.0, 0.0, 0.0], &[], &mut scratch, &mut u);
        assert_eq!(u[0], 1000.0);
        c.command(&ctx(), &[-2.0, 0.0, 0.0, 0.0], &[], &mut scratch, &mut u);
        assert_eq!(u[0], -1500.0);
    }

    #[test]
    fn wrong_gain_shape_names_k() {
        let c = Controller::state_feedback(DMatrix::zeros(4, 1), None);
        let e = c.validate(QuarterCar::DIMS, 2).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("K: expected a gain of shape (1, 4)"),
            "{e}"
        );
    }

    #[test]
    fn output_feedback_shapes_are_checked() {
        let c = Controller {
            law: Law::OutputFeedback {
                ac: DMatrix::zeros(4, 4),
                acd: DMatrix::zeros(4, 4),
                bc: DMatrix::zeros(4, 1),
                cc: DMatrix::zeros(1, 4),
                c: DMatrix::zeros(1, 3),
            },
            u_max: None,
        };
        let e = c.validate(QuarterCar::DIMS, 2).unwrap_err();
        assert!(e.to_string().starts_with("C: expected shape (1, 4)"), "{e}");
    }
}
