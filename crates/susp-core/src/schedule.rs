//! Time-varying masses: m(t) as a constant, a sinusoid (m_s(t) = 973 + 100 sin t of
//! Section 5.5) or samples.

use crate::error::{finite, positive, Error, Kind, Result};
use crate::tabulated::Tabulated;

#[derive(Debug, Clone, PartialEq)]
pub enum Schedule {
    Constant(f64),
    /// offset + amplitude sin(omega t + phase); omega in rad/s.
    Sinusoid {
        offset: f64,
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
    Samples(Tabulated),
}

impl Schedule {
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

    pub fn is_constant(&self) -> bool {
        matches!(self, Schedule::Constant(_))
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
