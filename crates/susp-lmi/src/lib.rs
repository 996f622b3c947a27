//! Native LMI analysis of a fixed suspension controller across many sampled plants.
//!
//! The Python synthesis package (cvxpy + Clarabel) designs controllers and analyses one plant
//! at a time. A Monte Carlo question — "what bound does this gain certify over 10 000 sampled
//! masses?" — pays cvxpy's per-solve overhead on every sample. Here the analysis LMI of
//! Corollary 4.1 is assembled directly in Clarabel's conic form (PSD cones in the scaled
//! triangle vectorisation) and the samples are solved in parallel with rayon.
//!
//! Every result is verified again in Python (numpy) from the solved matrices: this crate only
//! solves, it certifies nothing on its own.

#![warn(missing_docs)]

pub mod conic;
pub mod corollary_4_1;
pub mod error;

pub use corollary_4_1::{analyze, analyze_batch, Analysis, Limits, Plant};
pub use error::LmiError;
