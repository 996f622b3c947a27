//! susp-core: the physics and the native time stepping of the `suspension` library.
//!
//! Vehicle models of Chapter 2 of "Robust Control Design for Vehicle Active Suspension Systems
//! with Uncertainty", road inputs, actuator delays, controller laws and a fixed-step RK4
//! closed-loop simulator with streaming statistics and parallel batches. Pure Rust: the Python
//! bindings live in `susp-py`.

#![warn(missing_docs)]

pub mod budget;
pub mod control;
pub mod delay;
pub mod error;
pub mod fault;
pub mod fuzzy;
pub mod model;
pub mod road;
pub mod schedule;
pub mod sim;
pub mod tabulated;

pub use error::{Error, Kind, Result};
