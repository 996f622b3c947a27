//! One closed-loop run: RK4 of the plant state and the controller state together, or the
//! exact discretisation of a time-invariant plant under a linear state-feedback law.
//!
//! At every stage the law commands u from the stage state; the delay line (commands and, for
//! output feedback, the controller state) is read at t - d(t); the actuator applies
//! u_f = m_a(t) u(t - d(t)) (+ g(x) when an actuator nonlinearity is given), saturated at
//! +-force_limit when the actuator has one. The exact step holds u_f and w linearly between
//! the step ends (`exact.rs`).

use super::delay_grid::DelayGrid;
use super::exact::{Discretisations, Discretised, ImplicitEnd};
use super::grid::{step_end, step_time};
use super::plant::Plant;
use super::weighting::WeightedChannel;
use super::{ChannelStats, Method, RunSpec, Settings, SimOutput, Stats, Trace};
use crate::budget::MAX_SUBSTEPS;
use crate::control::{mul_add, Context, Controller, Law, Scratch};
use crate::delay::{ControlHistory, Delay, HistoryIndex};
use crate::error::{all_finite, positive, Error, Kind, Result};
use crate::fault::FaultProcess;
use crate::model::Dims;
use crate::road::RoadState;
use nalgebra::DMatrix;
use std::sync::Arc;

mod lanes;
pub(super) use lanes::{compatible, eligible, LaneGroup, LANES};

/// One closed-loop run, advanced in chunks (so callers can report progress or stop it).
pub struct Simulation {
    plant: Plant,
    controller: Controller,
    scratch: Scratch,
    road: RoadState,
    /// The delay, read at the stage times (`delay_grid.rs`).
    delays: DelayGrid,
    history: ControlHistory,
    faults: Option<FaultProcess>,
    nonlinearity: Option<DMatrix<f64>>,
    /// The actuator's force limit, one per input (`force_limit`).
    pub(super) force_limit: Option<Vec<f64>>,
    settings: Settings,
    state_names: Vec<String>,
    h: f64,
    /// Output steps to take, and taken so far.
    total: u64,
    done: u64,
    /// Sizes of x, z1, z2, u, w, xc.
    sizes: [usize; 6],
    /// Controller states kept in the delay line.
    delayed_states: usize,
    x: Vec<f64>,
    xc: Vec<f64>,
    stage_x: Vec<f64>,
    stage_xc: Vec<f64>,
    k: [Vec<f64>; 4],
    kc: [Vec<f64>; 4],
    /// [commanded u, delayed controller states] at the stage, and the same read at t - d(t).
    line_now: Vec<f64>,
    line_delayed: Vec<f64>,
    /// m_a u(t - d(t)), and what acts on the plant: that + g(x), saturated at the force limit.
    u_applied: Vec<f64>,
    plant_input: Vec<f64>,
    mode: usize,
    effectiveness: f64,
    /// Output sample at the current step start: [x, z1, z2, u, u_applied, w].
    sample: Vec<f64>,
    first_sample: Vec<f64>,
    stats: Vec<ChannelStats>,
    /// Output samples at which a limit was reached (`Stats::limited_samples`).
    pub(super) limited_samples: u64,
    /// The weighted output's filter and statistics (`weighting.rs`), when weighted.
    pub(super) weighted: Option<WeightedChannel>,
    trace: Trace,
    exact: Option<ExactStep>,
}

/// The exact step's matrices and buffers (`Method::Exact`).
#[derive(Debug)]
struct ExactStep {
    /// Shared by the runs of a batch whose plants and steps are equal (`Discretisations`).
    d: Arc<Discretised>,
    implicit: ImplicitEnd,
    next: Vec<f64>,
    line_end: Vec<f64>,
    dw: Vec<f64>,
    df: Vec<f64>,
}

impl ExactStep {
    fn new(plant: &Plant, dims: Dims, h: f64, shared: Option<&Discretisations>) -> Self {
        ExactStep {
            d: match shared {
                Some(cache) => cache.get(&plant.ss, h),
                None => Arc::new(Discretised::new(&plant.ss, h)),
            },
            implicit: ImplicitEnd::default(),
            next: vec![0.0; dims.states],
            line_end: vec![0.0; dims.inputs],
            dw: vec![0.0; dims.disturbances],
            df: vec![0.0; dims.inputs],
        }
    }
}

/// Exact discretisation needs a time-invariant linear loop: constant masses, no actuator
/// nonlinearity, and a law u = K x (passive, state or mode feedback).
fn check_exact(plant: &Plant, controller: &Controller, spec: &RunSpec) -> Result<()> {
    let linear = matches!(
        controller.law,
        Law::Passive | Law::StateFeedback { .. } | Law::ModeFeedback { .. }
    );
    let why = if !plant.is_time_invariant() {
        Some("masses that follow a schedule (the plant varies in time)")
    } else if !linear {
        Some("this controller law (only passive, state and mode feedback are linear in x)")
    } else if spec.actuator_nonlinearity.is_some() {
        Some("an actuator nonlinearity")
    } else {
        None
    };
    match why {
        Some(what) => Err(Error::invalid(
            Kind::Settings,
            "method",
            format!("method='exact' cannot discretise {what}; use method='rk4'"),
        )),
        None => Ok(()),
    }
}

fn check_settings(s: &Settings) -> Result<u64> {
    positive(Kind::Settings, "duration", s.duration)?;
    positive(Kind::Settings, "dt", s.dt)?;
    positive(Kind::Settings, "divergence_limit", s.divergence_limit)?;
    if s.substeps == 0 || s.substeps > MAX_SUBSTEPS {
        return Err(Error::invalid(
            Kind::Settings,
            "substeps",
            format!(
                "expected 1 to {MAX_SUBSTEPS} integration steps per output step, got {} (a \
                 smaller output step dt resolves a faster loop)",
                s.substeps
            ),
        ));
    }
    let steps = s.duration / s.dt;
    let total = steps.round();
    if (steps - total).abs() > 1e-6 * steps.max(1.0) || total < 1.0 {
        return Err(Error::invalid(
            Kind::Settings,
            "duration",
            format!(
                "expected a whole number (at least one) of output steps dt = {} s, got \
                 duration / dt = {steps}",
                s.dt
            ),
        ));
    }
    if total > 1e12 {
        return Err(Error::invalid(
            Kind::Settings,
            "duration",
            "more than 1e12 output steps",
        ));
    }
    Ok(total as u64)
}

/// The run's fault process, checked against its law (a mode-dependent law needs one, with one
/// gain per mode) and against the step (no more jumps per step than can be resolved).
fn fault_process(spec: &RunSpec, controller: &Controller, h: f64) -> Result<Option<FaultProcess>> {
    let faults = match &spec.faults {
        Some(f) => Some(FaultProcess::new(f)?),
        None => None,
    };
    match (controller.modes(), &faults) {
        (Some(_), None) => Err(Error::invalid(
            Kind::Controller,
            "faults",
            "a mode-dependent law needs a fault process (faults=MarkovFaults(...))",
        )),
        (Some(n), Some(f)) if n != f.modes() => Err(Error::invalid(
            Kind::Controller,
            "gains",
            format!("expected one gain per fault mode ({}), got {n}", f.modes()),
        )),
        _ => {
            if let Some(f) = &faults {
                f.check_step(h)?;
            }
            Ok(faults)
        }
    }
}

/// The actuator nonlinearity g(x) = Gamma x, checked against the plant.
fn actuator_nonlinearity(spec: &RunSpec, dims: Dims) -> Result<Option<DMatrix<f64>>> {
    let Some(g) = &spec.actuator_nonlinearity else {
        return Ok(None);
    };
    if g.shape() != (dims.inputs, dims.states) {
        return Err(Error::invalid(
            Kind::Controller,
            "actuator_nonlinearity",
            format!(
                "expected a matrix of shape ({}, {}) (g(x) = Gamma x), got ({}, {})",
                dims.inputs,
                dims.states,
                g.nrows(),
                g.ncols()
            ),
        ));
    }
    all_finite(Kind::Controller, "actuator_nonlinearity", g.as_slice())?;
    Ok(Some(g.clone()))
}

/// The actuator's force limit, one per input (a single limit given for all), each finite and
/// positive.
fn force_limit(spec: &RunSpec, dims: Dims) -> Result<Option<Vec<f64>>> {
    let Some(limit) = &spec.force_limit else {
        return Ok(None);
    };
    let n = dims.inputs;
    let limit = match limit.len() {
        1 => vec![limit[0]; n],
        len if len == n => limit.clone(),
        len => {
            return Err(Error::invalid(
                Kind::Settings,
                "force_limit",
                format!("expected one force limit (N) or one per input ({n}), got {len}"),
            ))
        }
    };
    for v in &limit {
        positive(Kind::Settings, "force_limit", *v)?;
    }
    Ok(Some(limit))
}

/// Saturates each force at +-its limit.
#[inline(always)]
pub(super) fn saturate(forces: &mut [f64], limit: &[f64]) {
    for (f, l) in forces.iter_mut().zip(limit) {
        *f = f.clamp(-l, *l);
    }
}

/// Whether a force has reached its limit: |f| >= limit.
#[inline(always)]
pub(super) fn at_limit(forces: &[f64], limit: &[f64]) -> bool {
    forces.iter().zip(limit).any(|(f, l)| f.abs() >= *l)
}

/// x(0): zero, or the given states.
fn initial_state(s: &Settings, n: usize) -> Result<Vec<f64>> {
    let Some(x0) = &s.x0 else {
        return Ok(vec![0.0; n]);
    };
    if x0.len() != n {
        return Err(Error::invalid(
            Kind::Settings,
            "x0",
            format!("expected {n} initial states, got {}", x0.len()),
        ));
    }
    all_finite(Kind::Settings, "x0", x0)?;
    Ok(x0.clone())
}

/// Refuses a run whose buffers sized by the user's input (the traces, the delay history, the
/// road's samples or sinusoids, the exact step's matrices) would take more than its memory
/// budget, naming the input that needs the most.
fn check_footprint(
    spec: &RunSpec,
    total: u64,
    nc: usize,
    line: usize,
    h: f64,
    history_bound: f64,
    wheels: &[crate::model::Wheel],
) -> Result<()> {
    let s = &spec.settings;
    let d = spec.plant.model.dims();
    let rows = if s.record_every == 0 {
        0.0
    } else {
        (total / s.record_every as u64) as f64 + 1.0
    };
    let width = 1 + d.states + d.performance + d.constraints + 2 * d.inputs + d.disturbances + nc;
    // one f64 per channel, the effectiveness, and the mode as a u32
    let trace = rows * (8.0 * (width + 1) as f64 + 4.0);
    let history = HistoryIndex::bytes(h, history_bound, line);
    let road = spec.road.footprint(wheels, h)?;
    let exact = match s.method {
        Method::Rk4 => 0.0,
        Method::Exact => Discretised::bytes(d.states, d.inputs, d.disturbances),
    };
    let parts = [
        (
            "record_every",
            "the traces, a row every record_every output steps",
            trace,
        ),
        (
            "delay",
            "the history of past forces over the delay bound",
            history,
        ),
        ("road", "the road's samples or sinusoids", road),
        ("method", "the exact step's matrices", exact),
    ];
    let total_bytes: f64 = parts.iter().map(|p| p.2).sum();
    let (argument, what, _) = parts
        .iter()
        .max_by(|a, b| a.2.total_cmp(&b.2))
        .expect("four parts");
    crate::budget::check(
        argument,
        &format!("the run ({what}, most of it)"),
        total_bytes,
        s.memory_budget,
    )
}

/// What a run is made of once its spec is checked: the plant, the law and the processes that
/// drive it, before the stepper's work buffers are sized around them.
struct Parts {
    plant: Plant,
    controller: Controller,
    road: RoadState,
    delay: Delay,
    history: ControlHistory,
    faults: Option<FaultProcess>,
    nonlinearity: Option<DMatrix<f64>>,
    force_limit: Option<Vec<f64>>,
    exact: Option<ExactStep>,
    trace: Trace,
    x: Vec<f64>,
    h: f64,
    total: u64,
    delayed_states: usize,
}

impl Parts {
    /// Checks `spec` (settings, plant, law, faults, road, delay, memory) and builds the parts,
    /// the exact step's discretisation taken from `shared` when given.
    fn new(spec: &RunSpec, shared: Option<&Discretisations>) -> Result<Self> {
        let s = &spec.settings;
        let total = check_settings(s)?;
        let plant = Plant::new(&spec.plant, s)?;
        let model = &spec.plant.model;
        let dims = model.dims();
        if let Some(w) = &s.weighting {
            w.check(dims.performance)?;
        }
        let mut controller = spec.controller.clone();
        controller.validate(dims, model.mass_names().len())?;
        check_premise_ranges(&controller, &Plant::mass_ranges(&spec.plant))?;
        controller.prepare(&plant.model, plant.limits())?;
        let h = s.dt / s.substeps as f64;
        let faults = fault_process(spec, &controller, h)?;
        let nonlinearity = actuator_nonlinearity(spec, dims)?;
        let force_limit = force_limit(spec, dims)?;
        let x = initial_state(s, dims.states)?;
        spec.road.check_covers(s.duration, s.dt)?;
        let delay = Delay::new(spec.delay.clone(), spec.delay_bound, s.duration, s.dt)?;
        let delayed_states = controller.delayed_states();
        let line = dims.inputs + delayed_states;
        let nc = controller.states();
        // a delay beyond the run only ever reads the zero history before t = 0
        let history_bound = delay.bound.min(s.duration + h);
        let wheels = model.wheels();
        check_footprint(spec, total, nc, line, h, history_bound, &wheels)?;
        let exact = match s.method {
            Method::Rk4 => None,
            Method::Exact => {
                check_exact(&plant, &controller, spec)?;
                Some(ExactStep::new(&plant, dims, h, shared))
            }
        };
        let sizes = run_sizes(spec, nc);
        Ok(Parts {
            road: RoadState::new(&spec.road, &wheels, model.disturbance(), h)?,
            history: ControlHistory::new(line, h, history_bound)?,
            trace: Trace::for_run(total, s.record_every, sizes)?,
            plant,
            controller,
            delay,
            faults,
            nonlinearity,
            force_limit,
            exact,
            x,
            h,
            total,
            delayed_states,
        })
    }
}

/// Sizes of x, z1, z2, u, w and xc for a run whose law has `nc` states.
/// The delay grid's points per internal step: RK4's stages read the delay at the step's
/// start, middle and end, the exact step at its ends.
fn points_per_step(spec: &RunSpec) -> u64 {
    match spec.settings.method {
        Method::Rk4 => 2,
        Method::Exact => 1,
    }
}

fn run_sizes(spec: &RunSpec, nc: usize) -> [usize; 6] {
    let d = spec.plant.model.dims();
    [
        d.states,
        d.performance,
        d.constraints,
        d.inputs,
        d.disturbances,
        nc,
    ]
}

impl Simulation {
    /// A run of `spec`, checked and ready to step.
    pub fn new(spec: &RunSpec) -> Result<Self> {
        Ok(Self::with_buffers(Parts::new(spec, None)?, spec))
    }

    /// A run of `spec` as [`Simulation::new`] builds it, its exact discretisation shared
    /// with the other runs of `shared` on the same plant and step (the same bits).
    pub(super) fn sharing(spec: &RunSpec, shared: &Discretisations) -> Result<Self> {
        Ok(Self::with_buffers(Parts::new(spec, Some(shared))?, spec))
    }

    /// The run of checked `parts`, with its work buffers sized for them.
    fn with_buffers(parts: Parts, spec: &RunSpec) -> Self {
        let model = &spec.plant.model;
        let dims = model.dims();
        let nc = parts.controller.states();
        let (n, line) = (dims.states, dims.inputs + parts.delayed_states);
        let mut xc = vec![0.0; nc];
        parts.controller.initial_state(&mut xc);
        let width = n + dims.performance + dims.constraints + 2 * dims.inputs + dims.disturbances;
        Simulation {
            scratch: parts.controller.scratch(dims),
            plant: parts.plant,
            controller: parts.controller,
            road: parts.road,
            delays: DelayGrid::new(parts.delay, parts.h, points_per_step(spec)),
            history: parts.history,
            faults: parts.faults,
            nonlinearity: parts.nonlinearity,
            force_limit: parts.force_limit,
            settings: spec.settings.clone(),
            state_names: model.state_names().into_iter().map(String::from).collect(),
            h: parts.h,
            total: parts.total,
            done: 0,
            sizes: run_sizes(spec, nc),
            delayed_states: parts.delayed_states,
            stage_x: vec![0.0; n],
            stage_xc: vec![0.0; nc],
            k: std::array::from_fn(|_| vec![0.0; n]),
            kc: std::array::from_fn(|_| vec![0.0; nc]),
            x: parts.x,
            xc,
            line_now: vec![0.0; line],
            line_delayed: vec![0.0; line],
            u_applied: vec![0.0; dims.inputs],
            plant_input: vec![0.0; dims.inputs],
            mode: 0,
            effectiveness: 1.0,
            sample: vec![0.0; width],
            first_sample: vec![0.0; width],
            stats: vec![ChannelStats::default(); width],
            limited_samples: 0,
            weighted: spec
                .settings
                .weighting
                .as_ref()
                .map(|w| WeightedChannel::new(w, n)),
            trace: parts.trace,
            exact: parts.exact,
        }
    }

    /// Output steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        self.total
    }

    /// Integration steps per output step.
    pub fn substeps(&self) -> usize {
        self.settings.substeps
    }

    /// Output steps taken so far.
    pub fn steps_done(&self) -> u64 {
        self.done
    }

    /// Whether every output step has been taken.
    pub fn is_finished(&self) -> bool {
        self.done == self.total
    }

    /// The law's command and the applied force at time t, the delay grid's `point`, from the
    /// current state or the stage state: line_now, line_delayed, u_applied, plant_input (the
    /// force on the plant, saturated at the force limit).
    fn inputs(&mut self, t: f64, point: u64, use_stage: bool) {
        self.plant.at(t);
        let tau = t - self.delays.at(point);
        if let Some(f) = &mut self.faults {
            (self.mode, self.effectiveness) = f.at(t);
        }
        let (x, xc) = if use_stage {
            (&self.stage_x, &self.stage_xc)
        } else {
            (&self.x, &self.xc)
        };
        let ctx = Context {
            masses: self.plant.masses(),
            mode: self.mode,
        };
        let n_u = self.u_applied.len();
        self.controller
            .command(&ctx, x, xc, &mut self.scratch, &mut self.line_now[..n_u]);
        self.line_now[n_u..].copy_from_slice(&xc[..self.delayed_states]);
        self.history
            .read(tau, t, &self.line_now, &mut self.line_delayed);
        for (ua, ud) in self.u_applied.iter_mut().zip(&self.line_delayed) {
            *ua = self.effectiveness * ud;
        }
        self.plant_input.copy_from_slice(&self.u_applied);
        if let Some(g) = &self.nonlinearity {
            mul_add(g, x, &mut self.plant_input);
        }
        if let Some(limit) = &self.force_limit {
            saturate(&mut self.plant_input, limit);
        }
    }

    /// Derivatives of the plant and controller states at stage time t (stage 0, 1, 2 = t_k,
    /// t_k + h/2, t_k + h; the delay grid's `point`), from the current state or the stage state, into slot `slot`.
    fn derivative(&mut self, t: f64, point: u64, stage: usize, use_stage: bool, slot: usize) {
        self.inputs(t, point, use_stage);
        let (x, xc) = if use_stage {
            (&self.stage_x, &self.stage_xc)
        } else {
            (&self.x, &self.xc)
        };
        let ctx = Context {
            masses: self.plant.masses(),
            mode: self.mode,
        };
        let n_u = self.u_applied.len();
        let w = self.road.w(stage);
        let ss = &self.plant.ss;
        let out = &mut self.k[slot];
        out.fill(0.0);
        mul_add(&ss.a, x, out);
        mul_add(&ss.b, &self.plant_input, out);
        mul_add(&ss.b1, w, out);
        self.controller.state_derivative(
            &ctx,
            x,
            xc,
            &self.line_delayed[n_u..],
            &mut self.scratch,
            &mut self.kc[slot],
        );
    }

    /// Fills `sample` with the outputs at the step start (after stage 0 was evaluated).
    fn take_sample(&mut self) {
        let [n, nz1, nz2, nu, nw, _] = self.sizes;
        let ss = &self.plant.ss;
        let w = self.road.w(0);
        let (xs, rest) = self.sample.split_at_mut(n);
        let (z1, rest) = rest.split_at_mut(nz1);
        let (z2, rest) = rest.split_at_mut(nz2);
        let (u, rest) = rest.split_at_mut(nu);
        let (ua, ws) = rest.split_at_mut(nu);
        debug_assert_eq!(ws.len(), nw);
        xs.copy_from_slice(&self.x);
        z1.fill(0.0);
        mul_add(&ss.c1, &self.x, z1);
        mul_add(&ss.d1, &self.plant_input, z1);
        z2.fill(0.0);
        mul_add(&ss.c2, &self.x, z2);
        mul_add(&ss.d2, w, z2);
        u.copy_from_slice(&self.line_now[..nu]);
        ua.copy_from_slice(&self.plant_input);
        ws.copy_from_slice(w);
    }

    /// Whether the current sample has a limit reached: the command at the law's clip or the
    /// applied force at the actuator's limit.
    fn limit_reached(&self) -> bool {
        let nu = self.u_applied.len();
        let clipped = self
            .controller
            .u_max
            .is_some_and(|m| self.line_now[..nu].iter().any(|u| u.abs() >= m));
        let saturated = self
            .force_limit
            .as_ref()
            .is_some_and(|l| at_limit(&self.plant_input, l));
        clipped || saturated
    }

    /// Accumulates the current sample into the statistics and the trace (output index j).
    fn record(&mut self, j: u64) {
        let t = j as f64 * self.settings.dt;
        let dt = self.settings.dt;
        if j == 0 {
            self.first_sample.copy_from_slice(&self.sample);
        }
        for (c, v) in self.stats.iter_mut().zip(&self.sample) {
            c.accumulate(*v, t, dt);
        }
        if self.limit_reached() {
            self.limited_samples += 1;
        }
        if let Some(w) = &mut self.weighted {
            w.record(self.sample[w.index], j, dt);
        }
        if self.records_trace_at(j) {
            self.push_trace(j);
        }
    }

    /// Whether output sample j goes into the trace.
    fn records_trace_at(&self, j: u64) -> bool {
        let every = self.settings.record_every as u64;
        every > 0 && j.is_multiple_of(every)
    }

    /// Appends the current sample (output index j) to the trace.
    fn push_trace(&mut self, j: u64) {
        let [n, nz1, nz2, nu, _, _] = self.sizes;
        let s = &self.sample;
        let tr = &mut self.trace;
        tr.t.push(j as f64 * self.settings.dt);
        tr.x.extend_from_slice(&s[..n]);
        tr.z1.extend_from_slice(&s[n..n + nz1]);
        tr.z2.extend_from_slice(&s[n + nz1..n + nz1 + nz2]);
        let o = n + nz1 + nz2;
        tr.u.extend_from_slice(&s[o..o + nu]);
        tr.u_applied.extend_from_slice(&s[o + nu..o + 2 * nu]);
        tr.w.extend_from_slice(&s[o + 2 * nu..]);
        tr.xc.extend_from_slice(&self.xc);
        tr.mode.push(self.mode as u32);
        tr.effectiveness.push(self.effectiveness);
    }

    fn diverged(&self, time: f64, index: usize, value: f64) -> Error {
        let n = self.x.len();
        let state_name = if index < n {
            self.state_names[index].clone()
        } else {
            format!("controller state {}", index - n + 1)
        };
        Error::Diverged {
            time,
            state: index,
            state_name,
            value,
            limit: self.settings.divergence_limit,
        }
    }

    /// One RK4 step from internal step index `i`; its last stage at the step's end.
    fn rk4_step(&mut self, i: u64, record_at: Option<u64>) -> Result<()> {
        let h = self.h;
        let t = step_time(i, h);
        self.road.prepare_step(t, h);
        let start = self.delays.start(i);
        self.derivative(t, start, 0, false, 0);
        if let Some(j) = record_at {
            self.take_sample();
            self.record(j);
        }
        self.history.push(&self.line_now);
        for (slot, (stage, c)) in [(1usize, (1usize, 0.5)), (2, (1, 0.5)), (3, (2, 1.0))] {
            for ((sx, x), k) in self.stage_x.iter_mut().zip(&self.x).zip(&self.k[slot - 1]) {
                *sx = x + c * h * k;
            }
            for ((sx, x), k) in self
                .stage_xc
                .iter_mut()
                .zip(&self.xc)
                .zip(&self.kc[slot - 1])
            {
                *sx = x + c * h * k;
            }
            let ts = if slot == 3 { step_end(i, h) } else { t + c * h };
            self.derivative(ts, start + stage as u64, stage, true, slot);
        }
        for (states, k) in [(&mut self.x, &self.k), (&mut self.xc, &self.kc)] {
            let [k1, k2, k3, k4] = k;
            for (i_state, x) in states.iter_mut().enumerate() {
                *x += h / 6.0 * (k1[i_state] + 2.0 * k2[i_state] + 2.0 * k3[i_state] + k4[i_state]);
            }
        }
        self.check_divergence(step_end(i, h))
    }

    /// One exact step from internal step index `i`: the force and the road held linearly
    /// between the step ends. The end force is the delayed command at t + h - d(t + h): from
    /// the history when d(t + h) >= h, otherwise it depends on the end state through u = K x
    /// and the step solves (I - m_a s Gamma1 K) x(t + h) = r.
    fn exact_step(&mut self, i: u64, record_at: Option<u64>) -> Result<()> {
        let h = self.h;
        let t = step_time(i, h);
        self.road.prepare_ends(t, h);
        self.inputs(t, self.delays.start(i), false);
        if let Some(j) = record_at {
            self.take_sample();
            self.record(j);
        }
        self.history.push(&self.line_now);
        let t1 = step_end(i, h);
        let (mode1, m_a1) = match &mut self.faults {
            Some(f) => f.at(t1),
            None => (self.mode, self.effectiveness),
        };
        let d1 = self.delays.at(self.delays.start(i + 1));
        let tau1 = t1 - d1;
        let n_u = self.u_applied.len();
        let (w0, w1) = (self.road.w(0), self.road.w(2));
        let ex = self
            .exact
            .as_mut()
            .expect("exact_step runs with Method::Exact");
        let d = &ex.d;
        ex.next.fill(0.0);
        d.phi.mul_add(&self.x, &mut ex.next);
        d.gamma0.mul_add(&self.plant_input, &mut ex.next);
        d.psi0.mul_add(w0, &mut ex.next);
        for ((dw, a), b) in ex.dw.iter_mut().zip(w0).zip(w1) {
            *dw = b - a;
        }
        d.psi1.mul_add(&ex.dw, &mut ex.next);
        if tau1 <= t {
            // the end force is already in the history
            self.history
                .read(tau1, t1, &self.line_now, &mut ex.line_end);
            for (f1, e) in ex.df.iter_mut().zip(&ex.line_end) {
                *f1 = m_a1 * e;
            }
            if let Some(limit) = &self.force_limit {
                saturate(&mut ex.df, limit);
            }
            for (df, f0) in ex.df.iter_mut().zip(&self.plant_input) {
                *df -= f0;
            }
            d.gamma1.mul_add(&ex.df, &mut ex.next);
        } else {
            // u(tau1) = (1 - s) u(t) + s K x(t + h), s in (0, 1]
            let s = end_share(h, d1);
            if self.controller.u_max.is_some() || self.force_limit.is_some() {
                return Err(short_delay_needs_unclipped_law(self.delays.is_zero()));
            }
            for ((df, u), f0) in ex
                .df
                .iter_mut()
                .zip(&self.line_now[..n_u])
                .zip(&self.plant_input)
            {
                *df = m_a1 * (1.0 - s) * u - f0;
            }
            d.gamma1.mul_add(&ex.df, &mut ex.next);
            let gain = match &self.controller.law {
                Law::StateFeedback { gain } => Some((0, gain)),
                Law::ModeFeedback { gains } => Some((mode1, &gains[mode1])),
                _ => None,
            };
            if let Some((index, gain)) = gain {
                if !ex.implicit.solve(d, gain, index, m_a1 * s, &mut ex.next) {
                    return Err(singular_implicit_end());
                }
            }
        }
        std::mem::swap(&mut self.x, &mut ex.next);
        self.check_divergence(t1)
    }

    /// Ends the run with `Error::Diverged` when a state is NaN or beyond the limit at time t.
    fn check_divergence(&self, t: f64) -> Result<()> {
        let limit = self.settings.divergence_limit;
        let n = self.x.len();
        let bad = self
            .x
            .iter()
            .chain(&self.xc)
            .position(|v| v.is_nan() || v.abs() > limit);
        if let Some(index) = bad {
            let value = if index < n {
                self.x[index]
            } else {
                self.xc[index - n]
            };
            return Err(self.diverged(t, index, value));
        }
        Ok(())
    }

    /// Advances at most `max_steps` output steps; returns the number taken.
    pub fn advance(&mut self, max_steps: u64) -> Result<u64> {
        let end = self.done.saturating_add(max_steps).min(self.total);
        let sub = self.settings.substeps as u64;
        let start = self.done;
        for j in start..end {
            for s in 0..sub {
                let record = if s == 0 { Some(j) } else { None };
                if self.exact.is_some() {
                    self.exact_step(j * sub + s, record)?;
                } else {
                    self.rk4_step(j * sub + s, record)?;
                }
            }
            self.done = j + 1;
        }
        Ok(end - start)
    }

    /// Takes the final sample at t = duration and returns the result.
    pub fn finish(mut self) -> SimOutput {
        debug_assert!(self.is_finished());
        let i = self.done * self.settings.substeps as u64;
        let t = step_time(i, self.h);
        self.road.prepare_step(t, self.h);
        self.derivative(t, self.delays.start(i), 0, false, 0);
        self.take_sample();
        let j = self.done;
        self.record(j);
        // trapezoid: half weight at both ends
        let dt = self.settings.dt;
        for ((c, first), last) in self
            .stats
            .iter_mut()
            .zip(&self.first_sample)
            .zip(&self.sample)
        {
            c.halve_ends(*first, *last, dt);
        }
        let mut channels = self.stats;
        if let Some(w) = &self.weighted {
            channels.push(w.finish(dt));
        }
        SimOutput {
            trace: self.trace,
            stats: Stats {
                channels,
                duration: self.settings.duration,
                limited_samples: self.limited_samples,
                samples: self.total + 1,
            },
            sizes: self.sizes,
        }
    }
}

/// s in u(t + h - d) = (1 - s) u(t) + s u(t + h), the end command's share in the force at
/// the end of a step longer than the delay d = d(t + h): (h - d) / h, exactly 1 without a
/// delay and the same every step for a constant one (as (t + h - d - t) / h it followed the
/// rounding of t + h - t, and the implicit end's inverse, kept for the last s, was computed
/// again on most steps).
#[inline(always)]
fn end_share(h: f64, d: f64) -> f64 {
    ((h - d) / h).clamp(0.0, 1.0)
}

/// The exact step's end force depends on the end state through u = K x when the delay is
/// shorter than the step (or absent); a clipped law or a saturating actuator is not linear
/// in it.
fn short_delay_needs_unclipped_law(no_delay: bool) -> Error {
    let why = if no_delay {
        "without a delay"
    } else {
        "with a delay shorter than the step"
    };
    Error::invalid(
        Kind::Settings,
        "method",
        format!(
            "method='exact' {why}, the force at a step's end depends on the state there, which \
             a clipped law (u_max) or a saturating actuator (force_limit) is not linear in; use \
             method='rk4', an unclipped law (u_max=None) without a force_limit, or a step no \
             longer than the delay"
        ),
    )
}

fn singular_implicit_end() -> Error {
    Error::invalid(
        Kind::Settings,
        "method",
        "the exact step's implicit end-force equation is singular",
    )
}

/// A fuzzy law's premise masses must stay inside their ranges over the run (unless clamped).
fn check_premise_ranges(controller: &Controller, ranges: &[(f64, f64)]) -> Result<()> {
    use crate::control::Law;
    let rules = match &controller.law {
        Law::FuzzyStateFeedback { rules, .. } => rules,
        Law::SlidingMode(sm) => &sm.rules,
        _ => return Ok(()),
    };
    for (p, prem) in rules.premises.iter().enumerate() {
        let (lo, hi) = ranges[prem.mass];
        rules.check_range(p, lo, hi)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{end_share, step_end};

    #[test]
    fn the_end_share_is_one_without_a_delay() {
        // the share as (t + h - d - t) / h: not 1 on about half of the steps at h = 1 ms, and
        // the implicit end inverted its matrix again at each change
        let h = 1e-3;
        let off = (0..20_000)
            .filter(|&i| (step_end(i, h) - i as f64 * h) / h != 1.0)
            .count();
        assert!(off > 5_000, "{off}");
        for h in [1e-3, 2e-4, 1.0 / 3.0, 0.01] {
            assert_eq!(end_share(h, 0.0), 1.0);
            assert!((end_share(h, 0.4 * h) - 0.6).abs() < 1e-15);
            assert_eq!(end_share(h, 2.0 * h), 0.0);
        }
    }
}
