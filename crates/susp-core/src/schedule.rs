//! Time-varying masses: m(t) as a constant, a sinusoid (m_s(t) = 973 + 100 sin t of
//! Section 5.5) or samples.

use crate::error::{finite, positive, Error, Kind, Result};
use crate::tabulated::Tabulated;

/// A mass as a function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    /// A constant mass, kg.
    Constant(f64),
    /// offset + amplitude sin(omega t + phase); omega in rad/s.
    Sinusoid {
        /// kg.
        offset: f64,
        /// kg.
        amplitude: f64,
        /// rad/s.
        omega: f64,
        /// rad.
        phase: f64,
    },
    /// m(t) by linear interpolation of samples (kg against s).
    Samples(Tabulated),
}

impl Schedule {
    /// m(t), kg.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Schedule::Constant(m) => *m,
            Schedule::Sinusoid {
                offset,
                amplitude,
                omega,
                phase,
            } => offset + amplitude * (omega * t + phase).sin(),
            Schedule::Samples(s) => s.value(t),
        }
    }

    /// The smallest and largest value the schedule takes.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Schedule::Constant(m) => (*m, *m),
            Schedule::Sinusoid {
                offset, amplitude, ..
            } => (offset - amplitude.abs(), offset + amplitude.abs()),
            Schedule::Samples(s) => s
                .values()
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                }),
        }
    }

    /// Whether the mass stays constant.
    pub fn is_constant(&self) -> bool {
        matches!(self, Schedule::Constant(_))
    }

    /// Checks that a sampled schedule is read at `t` (s) within its samples, not
    /// extrapolated (any other schedule is defined at every time).
    pub fn check_spans(&self, name: &str, t: f64) -> Result<()> {
        match self {
            Schedule::Samples(s) if !(s.start() <= t && t <= s.end()) => Err(Error::invalid(
                Kind::Model,
                name,
                format!(
                    "t = {t} s lies outside the mass samples, which span [{}, {}] s; a \
                     sampled mass is not extrapolated",
                    s.start(),
                    s.end()
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Checks the schedule stays a positive mass over [0, duration].
    pub fn validate(&self, name: &str, duration: f64, tolerance: f64) -> Result<()> {
        match self {
            Schedule::Constant(m) => positive(Kind::Model, name, *m).map(|_| ()),
            Schedule::Sinusoid {
                offset,
                amplitude,
                omega,
                phase,
            } => {
                for (what, v) in [
                    ("offset", offset),
                    ("amplitude", amplitude),
                    ("omega", omega),
                    ("phase", phase),
                ] {
                    finite(Kind::Model, &format!("{name} {what}"), *v)?;
                }
                if offset - amplitude.abs() <= 0.0 {
                    return Err(Error::invalid(
                        Kind::Model,
                        name,
                        format!(
                            "the sinusoid {offset} + {amplitude} sin(...) reaches a non-positive \
                             mass; expected offset > |amplitude|"
                        ),
                    ));
                }
                Ok(())
            }
            Schedule::Samples(s) => {
                if let Some(m) = s.values().iter().find(|m| **m <= 0.0) {
                    return Err(Error::invalid(
                        Kind::Model,
                        name,
                        format!("expected positive mass samples, got {m}"),
                    ));
                }
                s.check_covers(Kind::Model, name, duration, tolerance)
            }
        }
    }
}
