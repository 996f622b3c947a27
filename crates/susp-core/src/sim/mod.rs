//! The closed-loop simulator: fixed-step RK4 of plant + road + actuator delay + controller,
//! decimated traces, streaming statistics and parallel batches.
//!
//! Per internal step h the loop evaluates the road at t, t + h/2, t + h, the commanded force
//! u = law(x) at every RK4 stage, and the applied force u(t - d(t)) from the history of past
//! commands (linear interpolation). Without delay the applied force is the stage command, so the
//! scheme is RK4 of the continuous closed loop. An actuator with a force limit saturates the
//! force that acts on the plant, m_a u(t - d(t)) + g(x), at +-force_limit.

mod delay_grid;
mod exact;
mod grid;
mod plant;
mod stepper;
mod weighting;

use exact::Discretisations;
pub use stepper::Simulation;
pub use weighting::{Weighting, MAX_SECTIONS};

use crate::control::Controller;
use crate::delay::DelayProfile;
use crate::error::{Error, Kind, Result};
use crate::fault::FaultSpec;
use crate::model::{ConstraintLimits, Model, StateSpace};
use crate::road::RoadProfile;
use crate::schedule::Schedule;
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A car with optional mass schedules and the limits that normalise its z2, or a linear plant
/// (no masses; its z2 normalised already, so the limits are not read).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSpec {
    /// The car or the linear plant.
    pub model: Model,
    /// One schedule per `model.mass_names()`, or empty for constant masses.
    pub masses: Vec<Schedule>,
    /// The limits that normalise a car's z2.
    pub limits: ConstraintLimits,
}

impl PlantSpec {
    /// `model` with constant masses and `limits`.
    pub fn new(model: impl Into<Model>, limits: ConstraintLimits) -> Self {
        PlantSpec {
            model: model.into(),
            masses: Vec::new(),
            limits,
        }
    }

    /// The plant's matrices at time `t` (s): a car's with its mass schedules evaluated there
    /// (each checked to stay a positive mass up to `t`, to give usable matrices over its
    /// whole range, and, when sampled, to have a sample at or after `t`: a schedule is not
    /// extrapolated), a linear plant's as given.
    pub fn state_space_at(&self, t: f64) -> Result<StateSpace> {
        let model = match &self.model {
            Model::Vehicle(v) if !self.masses.is_empty() => {
                for (s, name) in self.masses.iter().zip(v.mass_names()) {
                    s.validate(name, t.max(0.0), f64::INFINITY)?;
                    s.check_spans(name, t)?;
                }
                self.check_masses()?;
                let masses: Vec<f64> = self.masses.iter().map(|s| s.value(t)).collect();
                Model::Vehicle(v.with_masses(&masses))
            }
            other => other.clone(),
        };
        model.state_space(&self.limits)
    }

    /// Checks that a car's mass schedules give usable matrices over their whole range
    /// (`Vehicle::check_mass_ranges`); nothing to check without schedules.
    pub fn check_masses(&self) -> Result<()> {
        match &self.model {
            Model::Vehicle(v) if !self.masses.is_empty() => {
                let ranges: Vec<(f64, f64)> = self.masses.iter().map(Schedule::range).collect();
                v.check_mass_ranges(&ranges)
            }
            _ => Ok(()),
        }
    }
}

/// How a step advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Classical Runge-Kutta of the continuous closed loop (any plant and law).
    #[default]
    Rk4,
    /// The exact discretisation of a time-invariant plant under u = K x, with the applied
    /// force and the road held linearly over each step (`exact.rs`).
    Exact,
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
    /// How a step advances the state.
    pub method: Method,
    /// The bytes the run's buffers (traces, delay history, road) may take (`budget.rs`).
    pub memory_budget: u64,
    /// A weighting streamed over one performance output (ISO 2631-1 W_k), its statistics
    /// appended after the other channels'; none when None.
    pub weighting: Option<Weighting>,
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
            method: Method::Rk4,
            memory_budget: crate::budget::DEFAULT_BUDGET,
            weighting: None,
        }
    }
}

/// Everything one run needs, as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// The plant.
    pub plant: PlantSpec,
    /// The law and its force limit.
    pub controller: Controller,
    /// The road.
    pub road: RoadProfile,
    /// The actuator delay d(t).
    pub delay: DelayProfile,
    /// Bound of the delay buffer, s (the delay's own maximum when None).
    pub delay_bound: Option<f64>,
    /// Actuator faults u_f = m_a(t) u (Chapters 4, 5); none when None.
    pub faults: Option<FaultSpec>,
    /// A linear actuator nonlinearity g(x) = Gamma x added to the applied force (Chapter 6's
    /// g(x) = [0.5 x1, 0.5 x2]), shape (inputs, states).
    pub actuator_nonlinearity: Option<DMatrix<f64>>,
    /// The actuator's force limit, N: the force that acts on the plant (after the fault
    /// scaling and the actuator nonlinearity) saturates at +-limit, one limit per input (or
    /// one for all); no saturation when None. Theorem 4.2 certifies |m_a u| <= u_max.
    pub force_limit: Option<Vec<f64>>,
    /// Integration and recording.
    pub settings: Settings,
}

/// Recorded samples, row-major (one row per stored time).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The stored times, s.
    pub t: Vec<f64>,
    /// The plant's state.
    pub x: Vec<f64>,
    /// The performance outputs.
    pub z1: Vec<f64>,
    /// The constraint outputs.
    pub z2: Vec<f64>,
    /// Commanded force (the law's output, after its own clip to u_max).
    pub u: Vec<f64>,
    /// Force the actuator applies to the plant: m_a(t) u(t - d(t)) + g(x), saturated at the
    /// force limit.
    pub u_applied: Vec<f64>,
    /// Disturbance w as the model takes it (road velocity, or displacement for the full car).
    pub w: Vec<f64>,
    /// Controller states (output feedback: x_c; sliding mode: [sigma, delta_hat]).
    pub xc: Vec<f64>,
    /// Fault mode index and actuator effectiveness m_a (mode 0, m_a = 1 without faults).
    pub mode: Vec<u32>,
    /// m_a at each stored time.
    pub effectiveness: Vec<f64>,
}

impl Trace {
    /// Room for the rows a run of `total` output steps records every `record_every` steps
    /// (none when 0), allocated fallibly; `sizes` are those of x, z1, z2, u, w, xc.
    pub(crate) fn for_run(total: u64, record_every: usize, sizes: [usize; 6]) -> Result<Self> {
        let mut trace = Trace::default();
        if record_every == 0 {
            return Ok(trace);
        }
        let rows = (total / record_every as u64 + 1) as usize;
        let [n, nz1, nz2, nu, nw, nc] = sizes;
        let arg = "record_every";
        let reserve = crate::budget::reserve::<f64>;
        reserve(&mut trace.t, rows, arg)?;
        reserve(&mut trace.x, rows * n, arg)?;
        reserve(&mut trace.z1, rows * nz1, arg)?;
        reserve(&mut trace.z2, rows * nz2, arg)?;
        reserve(&mut trace.u, rows * nu, arg)?;
        reserve(&mut trace.u_applied, rows * nu, arg)?;
        reserve(&mut trace.w, rows * nw, arg)?;
        reserve(&mut trace.xc, rows * nc, arg)?;
        crate::budget::reserve(&mut trace.mode, rows, arg)?;
        reserve(&mut trace.effectiveness, rows, arg)?;
        Ok(trace)
    }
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
    /// The time of the peak, s.
    pub peak_time: f64,
}

impl ChannelStats {
    /// Accumulates the sample `v` taken at `t` over an output step `dt` (the trapezoid's ends
    /// are halved by [`ChannelStats::halve_ends`] once the run is over).
    #[inline(always)]
    pub(crate) fn accumulate(&mut self, v: f64, t: f64, dt: f64) {
        self.integral_sq += v * v * dt;
        self.integral += v * dt;
        if v.abs() > self.peak {
            self.peak = v.abs();
            self.peak_time = t;
        }
    }

    /// The trapezoid rule's half weight at both ends: the first and the last sample.
    pub(crate) fn halve_ends(&mut self, first: f64, last: f64, dt: f64) {
        self.integral_sq -= 0.5 * dt * (first * first + last * last);
        self.integral -= 0.5 * dt * (first + last);
    }
}

/// Statistics of every output channel, in the order x, z1, z2, u, u_applied, w, then the
/// weighted output when the run has a [`Weighting`].
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    /// One per channel.
    pub channels: Vec<ChannelStats>,
    /// The run's length, s.
    pub duration: f64,
    /// Output samples (t = 0, dt, ..., duration) at which a limit was reached: a commanded
    /// force at the law's clip (|u| >= u_max) or an applied force at the actuator's force
    /// limit (|f| >= force_limit). Zero when the run has neither limit.
    pub limited_samples: u64,
    /// Output samples of the run (duration / dt + 1).
    pub samples: u64,
}

impl Stats {
    /// The RMS of `channel` over the run.
    pub fn rms(&self, channel: usize) -> f64 {
        (self.channels[channel].integral_sq / self.duration).sqrt()
    }

    /// The fraction of the output samples at which a limit was reached.
    pub fn limited_fraction(&self) -> f64 {
        self.limited_samples as f64 / self.samples as f64
    }
}

#[derive(Debug, Clone, PartialEq)]
/// What a finished run gives: its trace, statistics and signal sizes.
pub struct SimOutput {
    /// The recorded samples (empty with `record_every` 0).
    pub trace: Trace,
    /// The streaming statistics of every channel.
    pub stats: Stats,
    /// Sizes of x, z1, z2, u, w, xc (to split the flat rows and the channels).
    pub sizes: [usize; 6],
}

/// One run, advanced in chunks (so callers can report progress or stop it): the exact
/// step's fixed-size kernel (`stepper/lanes.rs` with one lane) when the run qualifies for
/// lanes, the general `Simulation` otherwise. Both give the same bits.
pub struct Run(Stepper);

enum Stepper {
    General(Box<Simulation>),
    Kernel(stepper::LaneGroup<1>),
}

impl Run {
    /// A run of `spec`, checked and ready to step.
    pub fn new(spec: &RunSpec) -> Result<Self> {
        Ok(Self::of(Simulation::new(spec)?, spec))
    }

    fn of(sim: Simulation, spec: &RunSpec) -> Self {
        Run(if stepper::eligible(spec) {
            Stepper::Kernel(stepper::LaneGroup::new(vec![sim]))
        } else {
            Stepper::General(Box::new(sim))
        })
    }

    /// Whether the run takes a fixed-size kernel (`stepper/lanes.rs`), not the general
    /// stepper: the same bits, in less time.
    pub fn takes_kernel(&self) -> bool {
        matches!(self.0, Stepper::Kernel(_))
    }

    /// Output steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        match &self.0 {
            Stepper::General(sim) => sim.total_steps(),
            Stepper::Kernel(k) => k.total_steps(),
        }
    }

    /// Output steps taken so far.
    pub fn steps_done(&self) -> u64 {
        match &self.0 {
            Stepper::General(sim) => sim.steps_done(),
            Stepper::Kernel(k) => k.steps_done(),
        }
    }

    /// Whether every output step has been taken.
    pub fn is_finished(&self) -> bool {
        self.steps_done() == self.total_steps()
    }

    /// Advances at most `max_steps` output steps; returns the number taken.
    pub fn advance(&mut self, max_steps: u64) -> Result<u64> {
        match &mut self.0 {
            Stepper::General(sim) => sim.advance(max_steps),
            Stepper::Kernel(k) => {
                let before = k.steps_done();
                k.advance(max_steps);
                match k.take_error(0) {
                    Some(e) => Err(e),
                    None => Ok(k.steps_done() - before),
                }
            }
        }
    }

    /// Takes the final sample at t = duration and returns the result.
    pub fn finish(self) -> SimOutput {
        match self.0 {
            Stepper::General(sim) => (*sim).finish(),
            Stepper::Kernel(k) => k
                .finish()
                .pop()
                .expect("one lane")
                .expect("the error was taken by advance"),
        }
    }
}

/// Runs one simulation to the end.
pub fn run(spec: &RunSpec) -> Result<SimOutput> {
    let mut r = Run::new(spec)?;
    r.advance(u64::MAX)?;
    Ok(r.finish())
}

/// Integration steps per chunk between progress reports and cancellation checks: a few
/// milliseconds of any law, so that a run stops soon after it is asked to.
pub const CHUNK_STEPS: u64 = 1 << 14;

/// Output steps per chunk for runs of `substeps` integration steps per output step.
pub fn chunk(substeps: usize) -> u64 {
    (CHUNK_STEPS / substeps.max(1) as u64).max(1)
}

/// Runs independent simulations in parallel on `threads` threads (all cores when 0). Every
/// run is deterministic on its own, so results do not depend on the thread count; `finished`
/// counts completed runs and `cancel` stops the batch between chunks.
///
/// With `lanes`, runs that qualify (the exact method under a passive or state-feedback law,
/// without faults) and differ only in their road and initial state are advanced up to
/// `LANES` at a time in structure of arrays (`stepper/lanes.rs`); each result is bitwise the
/// result of its run alone, so the grouping changes the speed only.
pub fn run_batch(
    specs: &[RunSpec],
    threads: usize,
    lanes: bool,
    finished: &AtomicUsize,
    cancel: &AtomicBool,
) -> Vec<Result<SimOutput>> {
    // one exact discretisation per distinct plant and step, whatever the runs' order
    let shared = Discretisations::default();
    let work = if lanes {
        lane_groups(specs)
    } else {
        (0..specs.len()).map(|i| vec![i]).collect()
    };
    let job = || {
        work.par_iter()
            .map(|group| match group.as_slice() {
                [i] => vec![run_one(&specs[*i], &shared, finished, cancel)],
                _ => run_lanes(group.iter().map(|&i| &specs[i]), &shared, finished, cancel),
            })
            .collect::<Vec<_>>()
    };
    let outputs = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(job),
        Err(e) => {
            return vec![
                Err(Error::invalid(
                    Kind::Settings,
                    "threads",
                    format!("could not start the thread pool: {e}"),
                ));
                specs.len()
            ]
        }
    };
    let mut results: Vec<Option<Result<SimOutput>>> = (0..specs.len()).map(|_| None).collect();
    for (group, outs) in work.iter().zip(outputs) {
        for (&i, out) in group.iter().zip(outs) {
            results[i] = Some(out);
        }
    }
    results
        .into_iter()
        .map(|r| r.expect("every run belongs to one group"))
        .collect()
}

/// The batch's work: groups of up to `LANES` compatible runs (in order of appearance), and
/// every other run alone.
fn lane_groups(specs: &[RunSpec]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut open: Vec<usize> = Vec::new(); // groups that still have room
    for (i, spec) in specs.iter().enumerate() {
        if !stepper::eligible(spec) {
            groups.push(vec![i]);
            continue;
        }
        let room = open
            .iter()
            .position(|&g| stepper::compatible(&specs[groups[g][0]], spec));
        match room {
            Some(k) => {
                let g = open[k];
                groups[g].push(i);
                if groups[g].len() == stepper::LANES {
                    open.swap_remove(k);
                }
            }
            None => {
                open.push(groups.len());
                groups.push(vec![i]);
            }
        }
    }
    groups
}

fn run_one(
    spec: &RunSpec,
    shared: &Discretisations,
    finished: &AtomicUsize,
    cancel: &AtomicBool,
) -> Result<SimOutput> {
    let mut sim = Run::of(Simulation::sharing(spec, shared)?, spec);
    while !sim.is_finished() {
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        sim.advance(chunk(spec.settings.substeps))?;
    }
    let out = sim.finish();
    finished.fetch_add(1, Ordering::Relaxed);
    Ok(out)
}

/// Runs a group in lanes; a run that fails its validation is left out with its error.
fn run_lanes<'a>(
    specs: impl Iterator<Item = &'a RunSpec>,
    shared: &Discretisations,
    finished: &AtomicUsize,
    cancel: &AtomicBool,
) -> Vec<Result<SimOutput>> {
    let built: Vec<Result<Simulation>> = specs.map(|s| Simulation::sharing(s, shared)).collect();
    let mut results: Vec<Option<Result<SimOutput>>> = Vec::with_capacity(built.len());
    let mut sims = Vec::new();
    for b in built {
        match b {
            Ok(sim) => {
                results.push(None);
                sims.push(sim);
            }
            Err(e) => results.push(Some(Err(e))),
        }
    }
    let mut outputs = if sims.is_empty() {
        Vec::new()
    } else {
        let substeps = sims[0].substeps();
        let mut group = stepper::LaneGroup::<{ stepper::LANES }>::new(sims);
        while !group.is_finished() {
            if cancel.load(Ordering::Relaxed) {
                group.fail_all(Error::Cancelled);
                break;
            }
            group.advance(chunk(substeps));
        }
        group.finish()
    }
    .into_iter();
    results
        .into_iter()
        .map(|r| {
            let out = r.unwrap_or_else(|| outputs.next().expect("one output per lane"));
            if out.is_ok() {
                finished.fetch_add(1, Ordering::Relaxed);
            }
            out
        })
        .collect()
}
