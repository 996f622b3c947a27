//! Errors crossing into Python: the core's, mapped to the package's exception classes
//! (`suspension.errors`), and Python's own, in one type so that `?` converts both (the
//! newtype-with-`From` pattern of polars' `PyPolarsErr`).

use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use susp_core::{Error, Kind};

pyo3::import_exception!(suspension.errors, SuspensionError);
pyo3::import_exception!(suspension.errors, ModelError);
pyo3::import_exception!(suspension.errors, RoadError);
pyo3::import_exception!(suspension.errors, DelayError);
pyo3::import_exception!(suspension.errors, ControllerError);
pyo3::import_exception!(suspension.errors, SettingsError);
pyo3::import_exception!(suspension.errors, SimulationError);

/// An error of a binding: the core's or Python's.
#[derive(Debug)]
pub(crate) enum NativeError {
    /// Refused or failed in the core.
    Core(Error),
    /// Raised in Python (a conversion, a callback, a signal).
    Python(PyErr),
}

/// The result of a binding.
pub(crate) type NativeResult<T> = Result<T, NativeError>;

impl From<Error> for NativeError {
    fn from(e: Error) -> Self {
        NativeError::Core(e)
    }
}

impl From<PyErr> for NativeError {
    fn from(e: PyErr) -> Self {
        NativeError::Python(e)
    }
}

impl From<NativeError> for PyErr {
    fn from(e: NativeError) -> Self {
        match e {
            NativeError::Core(e) => Python::attach(|py| core_error(py, e)),
            NativeError::Python(e) => e,
        }
    }
}

/// The Python exception of a core error's kind; a divergence carries its time, state and value
/// as attributes.
pub(crate) fn core_error(py: Python<'_>, e: Error) -> PyErr {
    let text = e.to_string();
    match e {
        Error::Invalid { kind, .. } => match kind {
            Kind::Model => ModelError::new_err(text),
            Kind::Road => RoadError::new_err(text),
            Kind::Delay => DelayError::new_err(text),
            Kind::Controller => ControllerError::new_err(text),
            Kind::Settings => SettingsError::new_err(text),
        },
        Error::Diverged {
            time,
            state,
            state_name,
            value,
            ..
        } => {
            let err = SimulationError::new_err(text);
            let value_obj = err.value(py);
            // attributes for programmatic use; a failure to set them keeps the message
            let _ = value_obj.setattr("time", time);
            let _ = value_obj.setattr("state", state);
            let _ = value_obj.setattr("state_name", state_name);
            let _ = value_obj.setattr("value", value);
            err
        }
        Error::Cancelled => SimulationError::new_err(text),
    }
}

/// Runs `f`, turning a Rust panic into a Python exception instead of unwinding further.
pub(crate) fn guarded<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        SuspensionError::new_err(format!("internal error in the native core: {what}"))
    })
}
