//! The closed-loop simulator: fixed-step RK4 of plant + road + actuator delay + controller,
//! decimated traces, streaming statistics and parallel batches.
//!
//! Per internal step h the loop evaluates the road at t, t + h/2, t + h, the commanded force
//! u = law(x) at every RK4 stage, and the applied force u(t - d(t)) from the history of past
//! commands (linear interpolation). Without delay the applied force is the stage command, so the
//! scheme is RK4 of the continuous closed loop.

use crate::control::{mul_add, Controller};
use crate::delay::{ControlHistory, Delay, DelayProfile};
use crate::error::{all_finite, positive, Error, Kind, Result};
use crate::model::{ConstraintLimits, Disturbance, StateSpace, Vehicle};
use crate::road::{RoadProfile, RoadState};
use crate::schedule::Schedule;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A vehicle with optional mass schedules and the limits that normalise z2.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSpec {
    pub vehicle: Vehicle,
    /// One schedule per `vehicle.mass_names()`, or empty for constant masses.
    pub masses: Vec<Schedule>,
    pub limits: ConstraintLimits,
}

impl PlantSpec {
    pub fn new(vehicle: Vehicle, limits: ConstraintLimits) -> Self {
        PlantSpec {
            vehicle,
            masses: Vec::new(),
            limits,
        }
    }
}

/// Integration and recording settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Simulated time, s.
    pub duration: f64,
    /// Output step, s: traces and statistics are taken on this grid.
    pub dt: f64,
    /// RK4 steps per output step (internal step h = dt / substeps).
    pub substeps: usize,
    /// Store every `record_every`-th output sample; 0 stores no trace (statistics only).
    pub record_every: usize,
    /// Initial state (zero when None).
    pub x0: Option<Vec<f64>>,
    /// A state whose magnitude exceeds this ends the run with `Error::Diverged`.
    pub divergence_limit: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            duration: 10.0,
            dt: 1e-3,
            substeps: 1,
            record_every: 1,
            x0: None,
            divergence_limit: 1e6,
        }
    }
}

/// Everything one run needs, as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    pub plant: PlantSpec,
    pub controller: Controller,
    pub road: RoadProfile,
    pub delay: DelayProfile,
    /// Bound of the delay buffer, s (the delay's own maximum when None).
    pub delay_bound: Option<f64>,
    pub settings: Settings,
}

/// Recorded samples, row-major (one row per stored time).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub z1: Vec<f64>,
    pub z2: Vec<f64>,
    /// Commanded force.
    pub u: Vec<f64>,
    /// Force the actuator applies, u(t - d(t)).
    pub u_applied: Vec<f64>,
    /// Disturbance w as the model takes it (road velocity, or displacement for the full car).
    pub w: Vec<f64>,
}

/// Streaming statistics of one channel over the output grid.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChannelStats {
    /// Trapezoidal integral of the square, so RMS = sqrt(integral / duration).
    pub integral_sq: f64,
    /// Trapezoidal integral, so mean = integral / duration.
    pub integral: f64,
    /// Largest magnitude and the time it occurred.
    pub peak: f64,
    pub peak_time: f64,
}

/// Statistics of every output channel, in the order x, z1, z2, u, u_applied, w.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    pub channels: Vec<ChannelStats>,
    pub duration: f64,
}

impl Stats {
    pub fn rms(&self, channel: usize) -> f64 {
        (self.channels[channel].integral_sq / self.duration).sqrt()
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SimOutput {
    pub trace: Trace,
    pub stats: Stats,
    /// Sizes of x, z1, z2, u, w (to split the flat rows and the channels).
    pub sizes: [usize; 5],
}

/// Plant matrices, re-evaluated at each stage when a mass follows a schedule.
#[derive(Debug, Clone)]
struct Plant {
    vehicle: Vehicle,
    schedules: Vec<Schedule>,
    limits: ConstraintLimits,
    ss: StateSpace,
}

impl Plant {
    fn new(spec: &PlantSpec, settings: &Settings) -> Result<Self> {
        let vehicle = spec.vehicle;
        let names = vehicle.mass_names();
        let ss = vehicle.state_space(&spec.limits)?;
        let mut schedules = Vec::new();
        if !spec.masses.is_empty() {
            if spec.masses.len() != names.len() {
                return Err(Error::invalid(
                    Kind::Model,
                    "masses",
                    format!(
                        "expected {} schedules ({}), got {}",
                        names.len(),
                        names.join(", "),
                        spec.masses.len()
                    ),
                ));
            }
            for (s, name) in spec.masses.iter().zip(names) {
                s.validate(name, settings.duration, 0.5 * settings.dt)?;
            }
            if spec.masses.iter().any(|s| !s.is_constant()) {
                schedules = spec.masses.clone();
            }
        }
        let mut plant = Plant {
            vehicle,
            schedules,
            limits: spec.limits,
            ss,
        };
        if !spec.masses.is_empty() {
            plant.vehicle =
                vehicle.with_masses(&spec.masses.iter().map(|s| s.value(0.0)).collect::<Vec<_>>());
            plant.vehicle.fill(&plant.limits, &mut plant.ss);
        }
        Ok(plant)
    }

    fn at(&mut self, t: f64) {
        if self.schedules.is_empty() {
            return;
        }
        let mut masses = [0.0; 3];
        for (m, s) in masses.iter_mut().zip(&self.schedules) {
            *m = s.value(t);
        }
        self.vehicle = self.vehicle.with_masses(&masses[..self.schedules.len()]);
        self.vehicle.fill(&self.limits, &mut self.ss);
    }
}

/// One closed-loop run, advanced in chunks (so callers can report progress or stop it).
pub struct Simulation {
    plant: Plant,
    controller: Controller,
    road: RoadState,
    delay: Delay,
    history: ControlHistory,
    settings: Settings,
    state_names: &'static [&'static str],
    disturbance: Disturbance,
    h: f64,
    /// Output steps to take, and taken so far.
    total: u64,
    done: u64,
    sizes: [usize; 5],
    x: Vec<f64>,
    stage_x: Vec<f64>,
    k: [Vec<f64>; 4],
    u_stage: Vec<f64>,
    u_applied: Vec<f64>,
    /// Output sample at the current step start: [x, z1, z2, u, u_applied, w].
    sample: Vec<f64>,
    first_sample: Vec<f64>,
    stats: Vec<ChannelStats>,
    trace: Trace,
}

impl Simulation {
    pub fn new(spec: &RunSpec) -> Result<Self> {
        let s = &spec.settings;
        positive(Kind::Settings, "duration", s.duration)?;
        positive(Kind::Settings, "dt", s.dt)?;
        positive(Kind::Settings, "divergence_limit", s.divergence_limit)?;
        if s.substeps == 0 {
            return Err(Error::invalid(
                Kind::Settings,
                "substeps",
                "expected at least one RK4 step per output step",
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
        let total = total as u64;
        let plant = Plant::new(&spec.plant, s)?;
        let vehicle = spec.plant.vehicle;
        let dims = vehicle.dims();
        spec.controller.validate(dims)?;
        let h = s.dt / s.substeps as f64;
        let road = RoadState::new(&spec.road, &vehicle.wheels(), h)?;
        let delay = Delay::new(spec.delay.clone(), spec.delay_bound, s.duration, s.dt)?;
        // a delay beyond the run only ever reads the zero history before t = 0
        let history = ControlHistory::new(dims.inputs, h, delay.bound.min(s.duration + h));
        let n = dims.states;
        let x = match &s.x0 {
            None => vec![0.0; n],
            Some(x0) => {
                if x0.len() != n {
                    return Err(Error::invalid(
                        Kind::Settings,
                        "x0",
                        format!("expected {n} initial states, got {}", x0.len()),
                    ));
                }
                all_finite(Kind::Settings, "x0", x0)?;
                x0.clone()
            }
        };
        let sizes = [
            n,
            dims.performance,
            dims.constraints,
            dims.inputs,
            dims.disturbances,
        ];
        let width = n + dims.performance + dims.constraints + 2 * dims.inputs + dims.disturbances;
        let mut trace = Trace::default();
        if s.record_every > 0 {
            let rows = (total / s.record_every as u64 + 1) as usize;
            trace.t.reserve_exact(rows);
            trace.x.reserve_exact(rows * n);
            trace.z1.reserve_exact(rows * dims.performance);
            trace.z2.reserve_exact(rows * dims.constraints);
            trace.u.reserve_exact(rows * dims.inputs);
            trace.u_applied.reserve_exact(rows * dims.inputs);
            trace.w.reserve_exact(rows * dims.disturbances);
        }
        Ok(Simulation {
            plant,
            controller: spec.controller.clone(),
            road,
            delay,
            history,
            settings: s.clone(),
            state_names: vehicle.state_names(),
            disturbance: vehicle.disturbance(),
            h,
            total,
            done: 0,
            sizes,
            stage_x: vec![0.0; n],
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            x,
            u_stage: vec![0.0; dims.inputs],
            u_applied: vec![0.0; dims.inputs],
            sample: vec![0.0; width],
            first_sample: vec![0.0; width],
            stats: vec![ChannelStats::default(); width],
            trace,
        })
    }

    /// Output steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        self.total
    }

    pub fn steps_done(&self) -> u64 {
        self.done
    }

    pub fn is_finished(&self) -> bool {
        self.done == self.total
    }

    /// x' at stage time t (stage 0, 1, 2 = t_k, t_k + h/2, t_k + h) for state `x`; leaves the
    /// stage's commanded and applied forces in `u_stage` and `u_applied`.
    fn derivative(&mut self, t: f64, stage: usize, use_stage_x: bool, slot: usize) {
        self.plant.at(t);
        let x = if use_stage_x { &self.stage_x } else { &self.x };
        self.controller.command(x, &mut self.u_stage);
        let tau = t - self.delay.profile.at(t);
        self.history
            .read(tau, t, &self.u_stage, &mut self.u_applied);
        let w = match self.disturbance {
            Disturbance::RoadVelocity => self.road.velocity(stage),
            Disturbance::RoadDisplacement => self.road.displacement(stage),
        };
        let ss = &self.plant.ss;
        let out = &mut self.k[slot];
        out.fill(0.0);
        mul_add(&ss.a, x, out);
        mul_add(&ss.b, &self.u_applied, out);
        mul_add(&ss.b1, w, out);
    }

    /// Fills `sample` with the outputs at the step start (after stage 0 was evaluated).
    fn take_sample(&mut self) {
        let [n, nz1, nz2, nu, nw] = self.sizes;
        let ss = &self.plant.ss;
        let w = match self.disturbance {
            Disturbance::RoadVelocity => self.road.velocity(0),
            Disturbance::RoadDisplacement => self.road.displacement(0),
        };
        let (xs, rest) = self.sample.split_at_mut(n);
        let (z1, rest) = rest.split_at_mut(nz1);
        let (z2, rest) = rest.split_at_mut(nz2);
        let (u, rest) = rest.split_at_mut(nu);
        let (ua, ws) = rest.split_at_mut(nu);
        debug_assert_eq!(ws.len(), nw);
        xs.copy_from_slice(&self.x);
        z1.fill(0.0);
        mul_add(&ss.c1, &self.x, z1);
        mul_add(&ss.d1, &self.u_applied, z1);
        z2.fill(0.0);
        mul_add(&ss.c2, &self.x, z2);
        mul_add(&ss.d2, w, z2);
        u.copy_from_slice(&self.u_stage);
        ua.copy_from_slice(&self.u_applied);
        ws.copy_from_slice(w);
    }

    /// Accumulates the current sample into the statistics and the trace (output index j).
    fn record(&mut self, j: u64) {
        let t = j as f64 * self.settings.dt;
        let dt = self.settings.dt;
        if j == 0 {
            self.first_sample.copy_from_slice(&self.sample);
        }
        for (c, v) in self.stats.iter_mut().zip(&self.sample) {
            c.integral_sq += v * v * dt;
            c.integral += v * dt;
            if v.abs() > c.peak {
                c.peak = v.abs();
                c.peak_time = t;
            }
        }
        let every = self.settings.record_every as u64;
        if every > 0 && j.is_multiple_of(every) {
            let [n, nz1, nz2, nu, _] = self.sizes;
            let s = &self.sample;
            let tr = &mut self.trace;
            tr.t.push(t);
            tr.x.extend_from_slice(&s[..n]);
            tr.z1.extend_from_slice(&s[n..n + nz1]);
            tr.z2.extend_from_slice(&s[n + nz1..n + nz1 + nz2]);
            let o = n + nz1 + nz2;
            tr.u.extend_from_slice(&s[o..o + nu]);
            tr.u_applied.extend_from_slice(&s[o + nu..o + 2 * nu]);
            tr.w.extend_from_slice(&s[o + 2 * nu..]);
        }
    }

    /// One RK4 step from internal step index `i`.
    fn rk4_step(&mut self, i: u64, record_at: Option<u64>) -> Result<()> {
        let h = self.h;
        let t = i as f64 * h;
        self.road.prepare_step(t, h);
        self.derivative(t, 0, false, 0);
        if let Some(j) = record_at {
            self.take_sample();
            self.record(j);
        }
        self.history.push(&self.u_stage);
        for (slot, (stage, c)) in [(1usize, (1usize, 0.5)), (2, (1, 0.5)), (3, (2, 1.0))] {
            for ((sx, x), k) in self.stage_x.iter_mut().zip(&self.x).zip(&self.k[slot - 1]) {
                *sx = x + c * h * k;
            }
            self.derivative(t + c * h, stage, true, slot);
        }
        let [k1, k2, k3, k4] = &self.k;
        let limit = self.settings.divergence_limit;
        for (i_state, x) in self.x.iter_mut().enumerate() {
            *x += h / 6.0 * (k1[i_state] + 2.0 * k2[i_state] + 2.0 * k3[i_state] + k4[i_state]);
            if x.is_nan() || x.abs() > limit {
                return Err(Error::Diverged {
                    time: t + h,
                    state: i_state,
                    state_name: self.state_names[i_state].to_string(),
                    value: *x,
                    limit,
                });
            }
        }
        Ok(())
    }

    /// Advances at most `max_steps` output steps; returns the number taken.
    pub fn advance(&mut self, max_steps: u64) -> Result<u64> {
        let end = (self.done + max_steps).min(self.total);
        let sub = self.settings.substeps as u64;
        let start = self.done;
        for j in start..end {
            for s in 0..sub {
                let record = if s == 0 { Some(j) } else { None };
                self.rk4_step(j * sub + s, record)?;
            }
            self.done = j + 1;
        }
        Ok(end - start)
    }

    /// Takes the final sample at t = duration and returns the result.
    pub fn finish(mut self) -> SimOutput {
        debug_assert!(self.is_finished());
        let i = self.done * self.settings.substeps as u64;
        let t = i as f64 * self.h;
        self.road.prepare_step(t, self.h);
        self.derivative(t, 0, false, 0);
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
            c.integral_sq -= 0.5 * dt * (first * first + last * last);
            c.integral -= 0.5 * dt * (first + last);
        }
        SimOutput {
            trace: self.trace,
            stats: Stats {
                channels: self.stats,
                duration: self.settings.duration,
            },
            sizes: self.sizes,
        }
    }
}

/// Runs one simulation to the end.
pub fn run(spec: &RunSpec) -> Result<SimOutput> {
    let mut sim = Simulation::new(spec)?;
    sim.advance(u64::MAX)?;
    Ok(sim.finish())
}

/// Output steps per chunk between progress reports and cancellation checks.
const CHUNK: u64 = 1 << 16;

/// Runs independent simulations in parallel on `threads` threads (all cores when 0). Every
/// run is deterministic on its own, so results do not depend on the thread count; `finished`
/// counts completed runs and `cancel` stops the batch between chunks.
pub fn run_batch(
    specs: &[RunSpec],
    threads: usize,
    finished: &AtomicUsize,
    cancel: &AtomicBool,
) -> Vec<Result<SimOutput>> {
    let job = || {
        specs
            .par_iter()
            .map(|spec| {
                let mut sim = Simulation::new(spec)?;
                while !sim.is_finished() {
                    if cancel.load(Ordering::Relaxed) {
                        return Err(Error::Cancelled);
                    }
                    sim.advance(CHUNK)?;
                }
                let out = sim.finish();
                finished.fetch_add(1, Ordering::Relaxed);
                Ok(out)
            })
            .collect()
    };
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(job),
        Err(e) => vec![
            Err(Error::invalid(
                Kind::Settings,
                "threads",
                format!("could not start the thread pool: {e}"),
            ));
            specs.len()
        ],
    }
}
