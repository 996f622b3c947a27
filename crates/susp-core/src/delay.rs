//! Actuator delay d(t) (Sections 3.2.3, 3.3.3, 5.5) and the ring buffer that reads the delayed
//! control u(t - d(t)) from past commands by linear interpolation.

use crate::error::{finite, non_negative, Error, Kind, Result};
use crate::tabulated::Tabulated;

/// A delay profile, in seconds.
#[derive(Debug, Clone, PartialEq)]
pub enum DelayProfile {
    /// No delay.
    None,
    /// A constant delay, s.
    Constant(f64),
    /// offset + amplitude sin(omega t), or offset + amplitude |sin(omega t)| when `absolute`
    /// (the thesis's 1 + 4|sin t| ms); omega in rad/s.
    Sinusoidal {
        /// The offset, s.
        offset: f64,
        /// The amplitude, s.
        amplitude: f64,
        /// The angular frequency, rad/s.
        omega: f64,
        /// Whether the sine enters by its absolute value.
        absolute: bool,
    },
    /// d(t) by linear interpolation of samples (s against s).
    Samples(Tabulated),
}

impl DelayProfile {
    /// d(t), s.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            DelayProfile::None => 0.0,
            DelayProfile::Constant(d) => *d,
            DelayProfile::Sinusoidal {
                offset,
                amplitude,
                omega,
                absolute,
            } => sinusoid(*offset, *amplitude, *omega, *absolute, t),
            DelayProfile::Samples(s) => s.value(t),
        }
    }

    /// The smallest and largest value the profile can take.
    fn range(&self) -> (f64, f64) {
        match self {
            DelayProfile::None => (0.0, 0.0),
            DelayProfile::Constant(d) => (*d, *d),
            DelayProfile::Sinusoidal {
                offset,
                amplitude,
                absolute,
                ..
            } => {
                if *absolute {
                    (offset + amplitude.min(0.0), offset + amplitude.max(0.0))
                } else {
                    (offset - amplitude.abs(), offset + amplitude.abs())
                }
            }
            DelayProfile::Samples(s) => s
                .values()
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                }),
        }
    }
}

/// offset + amplitude sin(omega t), or with |sin(omega t)| when `absolute`.
#[inline(always)]
fn sinusoid(offset: f64, amplitude: f64, omega: f64, absolute: bool, t: f64) -> f64 {
    let s = (omega * t).sin();
    offset + amplitude * if absolute { s.abs() } else { s }
}

/// A validated delay: a profile and the bound the history buffer is sized for (eta_M).
#[derive(Debug, Clone, PartialEq)]
pub struct Delay {
    /// d(t).
    pub profile: DelayProfile,
    /// The largest delay the history keeps, s.
    pub bound: f64,
}

impl Delay {
    /// Checks the profile is non-negative, at most `bound` (default: its own maximum) and, for
    /// samples, spans exactly the run [0, duration].
    pub fn new(profile: DelayProfile, bound: Option<f64>, duration: f64, dt: f64) -> Result<Self> {
        if let DelayProfile::Samples(s) = &profile {
            s.check_covers(Kind::Delay, "delay samples", duration, 0.5 * dt)?;
        }
        let bound = Delay::check(&profile, bound)?;
        Ok(Delay { profile, bound })
    }

    /// Checks the profile is finite, non-negative and at most `bound` (default: its own
    /// maximum), whatever the run; returns the bound.
    pub fn check(profile: &DelayProfile, bound: Option<f64>) -> Result<f64> {
        if let DelayProfile::Sinusoidal {
            offset,
            amplitude,
            omega,
            ..
        } = profile
        {
            finite(Kind::Delay, "offset", *offset)?;
            finite(Kind::Delay, "amplitude", *amplitude)?;
            finite(Kind::Delay, "omega", *omega)?;
        }
        if let DelayProfile::Constant(d) = profile {
            finite(Kind::Delay, "delay", *d)?;
        }
        let (lo, hi) = profile.range();
        if lo < 0.0 {
            return Err(Error::invalid(
                Kind::Delay,
                "delay",
                format!("the delay reaches {lo:e} s; expected a non-negative delay"),
            ));
        }
        let bound = match bound {
            Some(b) => non_negative(Kind::Delay, "delay_max", b)?,
            None => hi,
        };
        if hi > bound * (1.0 + 1e-12) {
            return Err(Error::invalid(
                Kind::Delay,
                "delay",
                format!("the delay reaches {hi:e} s, above its delay_max {bound:e} s"),
            ));
        }
        Ok(bound)
    }

    /// Whether there is no delay at all.
    pub fn is_zero(&self) -> bool {
        self.bound == 0.0
    }
}

/// Where u(tau) lies among the past commands: the two points to blend, b weighted by s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Reading {
    /// Before t = 0: nothing applied yet.
    Zero,
    /// The very first stage without delay: the stage command itself.
    Stage,
    /// Between the newest grid point and the stage command.
    NewestToStage { newest: i64, s: f64 },
    /// Between grid points j and j + 1.
    Between { j: i64, s: f64 },
}

/// The index side of the ring of past commands on the grid t_j = j h: which slot holds j and
/// where a delayed time falls. Shared by the scalar history and the lanes' history.
#[derive(Debug, Clone)]
pub(crate) struct HistoryIndex {
    step: f64,
    /// Slots, a power of two, so that an index wraps with a mask.
    pub capacity: usize,
    /// Index j of the newest entry; -1 before the first push.
    pub newest: i64,
}

impl HistoryIndex {
    /// The bytes a ring of `line` values per slot takes for a delay `bound` at step `step`
    /// (computed in floating point: no bound overflows it).
    pub fn bytes(step: f64, bound: f64, line: usize) -> f64 {
        let slots = (bound / step).ceil() + 3.0;
        let capacity = 2f64.powf(slots.log2().ceil());
        8.0 * capacity * line as f64
    }

    pub fn new(step: f64, bound: f64) -> Self {
        HistoryIndex {
            step,
            capacity: ((bound / step).ceil() as usize + 3).next_power_of_two(),
            newest: -1,
        }
    }

    /// The grid's step h (t_j = j h).
    #[inline]
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Advances to the next grid point; returns its slot.
    #[inline]
    pub fn push(&mut self) -> usize {
        self.newest += 1;
        self.slot(self.newest)
    }

    #[inline]
    pub fn slot(&self, j: i64) -> usize {
        j as usize & (self.capacity - 1)
    }

    /// Locates tau <= t_stage: linear interpolation between grid points, and between the
    /// newest grid point and the stage command at `t_stage` beyond it.
    pub fn locate(&self, tau: f64, t_stage: f64) -> Reading {
        if tau < 0.0 {
            return Reading::Zero;
        }
        if self.newest < 0 {
            return Reading::Stage;
        }
        let t_newest = self.newest as f64 * self.step;
        if tau >= t_newest {
            let span = t_stage - t_newest;
            let s = if span > 0.0 {
                ((tau - t_newest) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return Reading::NewestToStage {
                newest: self.newest,
                s,
            };
        }
        let x = tau / self.step;
        let oldest = (self.newest - self.capacity as i64 + 1).max(0);
        let j = (x.floor() as i64).clamp(oldest, self.newest - 1);
        let s = (x - j as f64).clamp(0.0, 1.0);
        Reading::Between { j, s }
    }
}

/// Past commanded controls on the integration grid t_j = j h, newest last.
///
/// Before t = 0 the actuator has produced nothing: u(t) = 0 for t < 0.
#[derive(Debug, Clone)]
pub struct ControlHistory {
    inputs: usize,
    index: HistoryIndex,
    data: Vec<f64>,
}

impl ControlHistory {
    /// A ring for a delay up to `bound` (its size checked against the budget beforehand,
    /// `HistoryIndex::bytes`, and allocated fallibly).
    pub fn new(inputs: usize, step: f64, bound: f64) -> Result<Self> {
        let index = HistoryIndex::new(step, bound);
        Ok(ControlHistory {
            inputs,
            data: crate::budget::filled(index.capacity * inputs, 0.0, "delay")?,
            index,
        })
    }

    /// The ring's index (runs advanced in lanes start from a copy of it).
    pub(crate) fn index(&self) -> &HistoryIndex {
        &self.index
    }

    /// Replaces the whole ring: `index` as the lanes left it and `data` the `capacity *
    /// inputs` values laid out as `push` writes them (runs advanced in lanes hand their
    /// history back this way).
    pub(crate) fn restore(&mut self, index: &HistoryIndex, data: impl Iterator<Item = f64>) {
        self.index = index.clone();
        for (slot, v) in self.data.iter_mut().zip(data) {
            *slot = v;
        }
    }

    /// Appends the command of the next grid point.
    pub fn push(&mut self, u: &[f64]) {
        let slot = self.index.push() * self.inputs;
        self.data[slot..slot + self.inputs].copy_from_slice(u);
    }

    fn entry(&self, j: i64) -> &[f64] {
        let slot = self.index.slot(j) * self.inputs;
        &self.data[slot..slot + self.inputs]
    }

    /// u(tau) for tau <= t_stage: linear interpolation between grid points, and between the
    /// newest grid point and the current stage command `u_stage` at `t_stage` beyond it.
    pub fn read(&self, tau: f64, t_stage: f64, u_stage: &[f64], out: &mut [f64]) {
        let (a, b, s) = match self.index.locate(tau, t_stage) {
            Reading::Zero => {
                out.fill(0.0);
                return;
            }
            Reading::Stage => {
                out.copy_from_slice(u_stage);
                return;
            }
            Reading::NewestToStage { newest, s } => (self.entry(newest), u_stage, s),
            Reading::Between { j, s } => (self.entry(j), self.entry(j + 1), s),
        };
        for ((o, a), b) in out.iter_mut().zip(a).zip(b) {
            *o = a + s * (b - a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_profiles() {
        // 1 + 4|sin t| ms of Section 3.2.3
        let d = DelayProfile::Sinusoidal {
            offset: 1e-3,
            amplitude: 4e-3,
            omega: 1.0,
            absolute: true,
        };
        assert!((d.at(std::f64::consts::FRAC_PI_2) - 5e-3).abs() < 1e-15);
        assert!((d.at(-std::f64::consts::FRAC_PI_2) - 5e-3).abs() < 1e-15);
        let delay = Delay::new(d.clone(), None, 10.0, 1e-3).unwrap();
        assert!((delay.bound - 5e-3).abs() < 1e-15);
        let above = Delay::new(d, Some(4e-3), 10.0, 1e-3).unwrap_err();
        assert!(above.to_string().contains("above its delay_max"), "{above}");
    }

    #[test]
    fn negative_delays_are_rejected() {
        let d = DelayProfile::Sinusoidal {
            offset: 1e-3,
            amplitude: 4e-3,
            omega: 1.0,
            absolute: false,
        };
        assert!(Delay::new(d, None, 1.0, 1e-3).is_err());
        assert!(Delay::new(DelayProfile::Constant(-1e-3), None, 1.0, 1e-3).is_err());
    }

    #[test]
    fn samples_must_span_the_run() {
        let s = Tabulated::new(Kind::Delay, "d", vec![0.0, 0.5], vec![1e-3, 2e-3]).unwrap();
        let e = Delay::new(DelayProfile::Samples(s), None, 1.0, 1e-3).unwrap_err();
        assert!(e.to_string().contains("spans [0, 1] s"), "{e}");
    }

    #[test]
    fn the_first_stage_without_delay_reads_its_own_command() {
        let hist = ControlHistory::new(1, 1e-3, 0.0).unwrap();
        let mut out = [0.0];
        hist.read(0.0, 0.0, &[3.5], &mut out);
        assert_eq!(out[0], 3.5);
    }

    #[test]
    fn history_reads_whole_steps_exactly_and_interpolates_between() {
        let h = 1e-3;
        let mut hist = ControlHistory::new(1, h, 5e-3).unwrap();
        for j in 0..20 {
            hist.push(&[j as f64]);
        }
        let t_new = 19.0 * h;
        let mut out = [0.0];
        hist.read(t_new - 3.0 * h, t_new, &[19.0], &mut out);
        assert!((out[0] - 16.0).abs() < 1e-9);
        hist.read(t_new - 2.5 * h, t_new, &[19.0], &mut out);
        assert!((out[0] - 16.5).abs() < 1e-9);
        // beyond the newest grid point: toward the stage command
        hist.read(t_new + 0.25 * h, t_new + 0.5 * h, &[21.0], &mut out);
        assert!((out[0] - 20.0).abs() < 1e-9);
        // no delay: the stage command itself
        hist.read(t_new + h, t_new + h, &[42.0], &mut out);
        assert_eq!(out[0], 42.0);
        // before the start: nothing
        hist.read(-1e-4, t_new, &[19.0], &mut out);
        assert_eq!(out[0], 0.0);
    }
}
