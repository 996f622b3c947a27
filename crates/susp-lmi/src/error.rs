//! Why an analysis gives no bound.

use thiserror::Error;

/// Why an analysis gives no bound; `argument` names the input at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LmiError {
    /// An input of the wrong shape or with non-finite entries.
    #[error("{argument}: expected {expected}")]
    Input {
        /// The matrix at fault ("A", "K").
        argument: &'static str,
        /// What it should have been.
        expected: String,
    },
    /// Clarabel ended without a solution (for example 'PrimalInfeasible': the gain cannot be
    /// certified on this plant, or 'MaxIterations').
    #[error("no certificate: solver status {status}")]
    NotCertified {
        /// Clarabel's status.
        status: String,
    },
}
