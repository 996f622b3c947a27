//! Any linear plant a user writes down: the matrices of
//!   x' = A x + B u + B1 w,   z1 = C1 x + D1 u,   z2 = C2 x + D2 w,
//! with the names of its signals and the wheels through which a road drives w.
//!
//! The built-in cars build their matrices from physical parameters; a linear plant carries
//! them as given (a quarter car with a seat, a cab on its mounts, any plant of the form above).
//! It has no masses, so laws whose premises are masses (fuzzy PDC, sliding mode) cannot run on
//! it, and its z2 is already normalised (|z2_q| <= 1 is the limit).

use super::{Dims, Disturbance, StateSpace, Wheel};
use crate::error::{all_finite, non_negative, Error, Kind, Result};

/// The names of a plant's signals, one per state, input, performance and constraint output.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SignalNames {
    /// The states' names.
    pub states: Vec<String>,
    /// The inputs' names.
    pub inputs: Vec<String>,
    /// The names of the performance outputs z1.
    pub performance: Vec<String>,
    /// The names of the constraint outputs z2.
    pub constraints: Vec<String>,
}

/// A linear plant given by its matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPlant {
    /// The matrices.
    pub ss: StateSpace,
    /// The signals' names.
    pub names: SignalNames,
    /// What a road's value under each wheel is, as w takes it.
    pub disturbance: Disturbance,
    /// One wheel per disturbance channel (column of B1), in order.
    pub wheels: Vec<Wheel>,
}

impl LinearPlant {
    /// Sizes of the signals, read from the matrices.
    pub fn dims(&self) -> Dims {
        Dims {
            states: self.ss.a.nrows(),
            inputs: self.ss.b.ncols(),
            disturbances: self.ss.b1.ncols(),
            performance: self.ss.c1.nrows(),
            constraints: self.ss.c2.nrows(),
        }
    }

    /// Checks that the matrices fit together and are finite, that there is a name per signal
    /// and a wheel per disturbance channel.
    pub fn validate(&self) -> Result<()> {
        let d = self.dims();
        if d.states == 0 || d.inputs == 0 || d.disturbances == 0 {
            return Err(Error::invalid(
                Kind::Model,
                "A, B, B1",
                format!(
                    "expected at least one state, one input and one disturbance, got {} x {} \
                     A, {} columns of B, {} of B1",
                    d.states,
                    self.ss.a.ncols(),
                    d.inputs,
                    d.disturbances
                ),
            ));
        }
        let ss = &self.ss;
        for (name, m, want) in [
            ("A", &ss.a, (d.states, d.states)),
            ("B", &ss.b, (d.states, d.inputs)),
            ("B1", &ss.b1, (d.states, d.disturbances)),
            ("C1", &ss.c1, (d.performance, d.states)),
            ("D1", &ss.d1, (d.performance, d.inputs)),
            ("C2", &ss.c2, (d.constraints, d.states)),
            ("D2", &ss.d2, (d.constraints, d.disturbances)),
        ] {
            if m.shape() != want {
                return Err(Error::invalid(
                    Kind::Model,
                    name,
                    format!(
                        "expected shape ({}, {}) for {} states, {} inputs, {} disturbances, {} \
                         performance and {} constraint outputs, got ({}, {})",
                        want.0,
                        want.1,
                        d.states,
                        d.inputs,
                        d.disturbances,
                        d.performance,
                        d.constraints,
                        m.nrows(),
                        m.ncols()
                    ),
                ));
            }
            all_finite(Kind::Model, name, m.as_slice())?;
        }
        let n = &self.names;
        for (name, list, count) in [
            ("state_names", &n.states, d.states),
            ("input_names", &n.inputs, d.inputs),
            ("performance_names", &n.performance, d.performance),
            ("constraint_names", &n.constraints, d.constraints),
        ] {
            if list.len() != count {
                return Err(Error::invalid(
                    Kind::Model,
                    name,
                    format!("expected {count} names, got {}", list.len()),
                ));
            }
        }
        if self.wheels.len() != d.disturbances {
            return Err(Error::invalid(
                Kind::Model,
                "wheel_offsets",
                format!(
                    "expected one wheel per disturbance channel ({}), got {}",
                    d.disturbances,
                    self.wheels.len()
                ),
            ));
        }
        for w in &self.wheels {
            non_negative(Kind::Model, "wheel_offsets", w.offset)?;
        }
        Ok(())
    }
}
