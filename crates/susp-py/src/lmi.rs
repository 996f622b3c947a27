//! Bindings of susp-lmi: the Corollary 4.1 analysis of sampled plants.

use nalgebra::DMatrix;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use susp_lmi::{analyze_batch, Limits, LmiError, Plant};

use crate::errors::{guarded, SettingsError};
use crate::matrix;

fn sample(d: &Bound<'_, PyDict>) -> PyResult<(Plant, DMatrix<f64>)> {
    let m = |key: &str| crate::convert::matrix(d, key);
    let c2 = m("C2")?;
    let b1 = m("B1")?;
    Ok((
        Plant {
            a: m("A")?,
            b: m("B")?,
            d2: DMatrix::zeros(c2.nrows(), b1.ncols()), // Corollary 4.1 reads no D2
            b1,
            c1: m("C1")?,
            d1: m("D1")?,
            c2,
        },
        m("K")?,
    ))
}

/// Corollary 4.1 on every sample (a dict of the scaled A, B, B1, C1, D1, C2 and K), solved in
/// parallel on `threads` threads (all cores when 0). Per sample: a dict with gamma_squared,
/// pbar, status, iterations, solve_time, or with status only when there is no certificate.
#[pyfunction]
#[pyo3(signature = (samples, u_max, rho, margin, threads = 0))]
pub(crate) fn analyze_state_feedback_samples<'py>(
    py: Python<'py>,
    samples: &Bound<'py, PyList>,
    u_max: Option<f64>,
    rho: f64,
    margin: f64,
    threads: usize,
) -> PyResult<Bound<'py, PyList>> {
    let samples = samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let d = s.cast::<PyDict>().map_err(|_| {
                SettingsError::new_err(format!("samples[{i}]: expected a dict of matrices"))
            })?;
            sample(d)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let limits = Limits { u_max, rho, margin };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SettingsError::new_err(format!("threads: cannot start {threads}: {e}")))?;
    let results = py.detach(|| guarded(|| pool.install(|| analyze_batch(&samples, limits))))?;
    let out = PyList::empty(py);
    for (i, r) in results.into_iter().enumerate() {
        let d = PyDict::new(py);
        match r {
            Ok(a) => {
                d.set_item("gamma_squared", a.gamma_squared)?;
                d.set_item("pbar", matrix(py, &a.pbar)?)?;
                d.set_item("status", a.status)?;
                d.set_item("iterations", a.iterations)?;
                d.set_item("solve_time", a.solve_time)?;
            }
            Err(LmiError::NotCertified { status }) => d.set_item("status", status)?,
            Err(e @ LmiError::Input { .. }) => {
                return Err(SettingsError::new_err(format!("samples[{i}]: {e}")))
            }
        }
        out.append(d)?;
    }
    Ok(out)
}
