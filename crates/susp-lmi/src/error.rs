use thiserror::Error;

/// Why an analysis gives no bound; `argument` names the input at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LmiError {
    #[error("{argument}: expected {expected}")]
    Input {
        argument: &'static str,
        expected: String,
    },
    /// Clarabel ended without a solution (for example 'PrimalInfeasible': the gain cannot be
    /// certified on this plant, or 'MaxIterations').
    #[error("no certificate: solver status {status}")]
    NotCertified { status: String },
}
