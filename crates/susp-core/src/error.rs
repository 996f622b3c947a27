//! Errors of the core. Every invalid input names the argument and the expected form.

use thiserror::Error;

/// Which part of a simulation request an invalid input belongs to.
///
/// The Python bindings map each kind to its own exception class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Physical parameters of a vehicle model or a mass schedule.
    Model,
    /// Road inputs.
    Road,
    /// Actuator delay profiles and their bound.
    Delay,
    /// Controller specifications (gains, saturation).
    Controller,
    /// Integration settings: duration, step, initial state, recording.
    Settings,
}

#[derive(Debug, Clone, PartialEq, Error)]
/// An error of the core: a refused input, a diverged run or a cancelled one.
pub enum Error {
    /// An input that is out of its domain: the argument and what was expected.
    #[error("{argument}: {message}")]
    Invalid {
        /// Which kind of input.
        kind: Kind,
        /// The argument, by its name in the public API.
        argument: String,
        /// What was expected, and what was given.
        message: String,
    },
    /// The closed loop left the admissible region (a state is non-finite or above the limit).
    #[error(
        "the closed loop diverged at t = {time:.6} s: state x{} ({state_name}) = {value:e} \
         exceeds the divergence limit {limit:e}",
        state + 1
    )]
    Diverged {
        /// When, s.
        time: f64,
        /// Which state (from 0).
        state: usize,
        /// The state's name.
        state_name: String,
        /// Its value.
        value: f64,
        /// The divergence limit it exceeded.
        limit: f64,
    },
    /// The caller asked the run to stop (for example a KeyboardInterrupt in Python).
    #[error("the simulation was cancelled")]
    Cancelled,
}

/// The result of a fallible call of the core.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// The error for `argument`, of `kind`, with `message` saying what was expected.
    pub fn invalid(kind: Kind, argument: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            kind,
            argument: argument.into(),
            message: message.into(),
        }
    }
}

/// Checks that `value` is finite; names `argument` otherwise.
pub fn finite(kind: Kind, argument: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(
            kind,
            argument,
            format!("expected a finite number, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and strictly positive.
pub fn positive(kind: Kind, argument: &str, value: f64) -> Result<f64> {
    finite(kind, argument, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            kind,
            argument,
            format!("expected a positive number, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(kind: Kind, argument: &str, value: f64) -> Result<f64> {
    finite(kind, argument, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            kind,
            argument,
            format!("expected a non-negative number, got {value}"),
        ))
    }
}

/// Checks that every entry of `values` is finite.
pub fn all_finite(kind: Kind, argument: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            kind,
            argument,
            format!("expected finite numbers, entry {i} is {}", values[i]),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_argument() {
        let e = positive(Kind::Model, "m_s", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "m_s: expected a positive number, got -1");
        let e = finite(Kind::Settings, "dt", f64::NAN).unwrap_err();
        assert!(e.to_string().starts_with("dt: expected a finite number"));
        let e = all_finite(Kind::Controller, "K", &[1.0, f64::INFINITY]).unwrap_err();
        assert!(e.to_string().contains("entry 1 is inf"));
    }

    #[test]
    fn divergence_names_the_state_from_one() {
        let e = Error::Diverged {
            time: 1.5,
            state: 0,
            state_name: "suspension stroke".into(),
            value: 1e7,
            limit: 1e6,
        };
        let text = e.to_string();
        assert!(text.contains("t = 1.500000 s"), "{text}");
        assert!(text.contains("x1 (suspension stroke)"), "{text}");
    }
}
