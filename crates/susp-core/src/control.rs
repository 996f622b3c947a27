//! Controller laws handed to the simulator as plain numbers: passive (u = 0) and static state
//! feedback u = K x (3.3), optionally saturated at |u_i| <= u_max.

use crate::error::{all_finite, positive, Error, Kind, Result};
use crate::model::Dims;
use nalgebra::DMatrix;

#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// u = 0.
    Passive,
    /// u = K x with K of shape (inputs, states).
    StateFeedback { gain: DMatrix<f64> },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    pub law: Law,
    /// Actuator force limit, N: each commanded force is clipped to [-u_max, u_max].
    pub u_max: Option<f64>,
}

impl Controller {
    pub fn passive() -> Self {
        Controller {
            law: Law::Passive,
            u_max: None,
        }
    }

    pub fn state_feedback(gain: DMatrix<f64>, u_max: Option<f64>) -> Self {
        Controller {
            law: Law::StateFeedback { gain },
            u_max,
        }
    }

    /// Checks the gain's shape against the model and every number for finiteness.
    pub fn validate(&self, dims: Dims) -> Result<()> {
        if let Some(u_max) = self.u_max {
            positive(Kind::Controller, "u_max", u_max)?;
        }
        if let Law::StateFeedback { gain } = &self.law {
            if gain.shape() != (dims.inputs, dims.states) {
                return Err(Error::invalid(
                    Kind::Controller,
                    "K",
                    format!(
                        "expected a gain of shape ({}, {}) (inputs x states) for this model, \
                         got ({}, {})",
                        dims.inputs,
                        dims.states,
                        gain.nrows(),
                        gain.ncols()
                    ),
                ));
            }
            all_finite(Kind::Controller, "K", gain.as_slice())?;
        }
        Ok(())
    }

    /// The commanded force for state `x`, written to `u`.
    pub fn command(&self, x: &[f64], u: &mut [f64]) {
        match &self.law {
            Law::Passive => u.fill(0.0),
            Law::StateFeedback { gain } => {
                u.fill(0.0);
                mul_add(gain, x, u);
            }
        }
        if let Some(limit) = self.u_max {
            for ui in u.iter_mut() {
                *ui = ui.clamp(-limit, limit);
            }
        }
    }
}

/// out += M v, column by column (nalgebra stores column-major), allocation-free.
pub(crate) fn mul_add(m: &DMatrix<f64>, v: &[f64], out: &mut [f64]) {
    let rows = m.nrows();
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

    #[test]
    fn state_feedback_saturates() {
        let k = DMatrix::from_row_slice(1, 4, &[1000.0, 0.0, 0.0, 0.0]);
        let c = Controller::state_feedback(k, Some(1500.0));
        c.validate(QuarterCar::DIMS).unwrap();
        let mut u = [0.0];
        c.command(&[1.0, 0.0, 0.0, 0.0], &mut u);
        assert_eq!(u[0], 1000.0);
        c.command(&[-2.0, 0.0, 0.0, 0.0], &mut u);
        assert_eq!(u[0], -1500.0);
    }

    #[test]
    fn wrong_gain_shape_names_k() {
        let c = Controller::state_feedback(DMatrix::zeros(4, 1), None);
        let e = c.validate(QuarterCar::DIMS).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("K: expected a gain of shape (1, 4)"),
            "{e}"
        );
    }
}
