//! Python bindings of susp-core: convert plain Python specs (dicts of numbers and numpy
//! arrays, in SI units) to the core's types, run, and convert the results back. Nothing else.

mod convert;
#[cfg(feature = "native-lmi")]
mod lmi;

use convert::{delay, limits, plant, road, run_spec, schedule, vehicle};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::time::Duration;
use susp_core::model::{Model, Vehicle};
use susp_core::sim::{run_batch, Run, SimOutput};
use susp_core::{Error, Kind};

pyo3::import_exception!(suspension.errors, SuspensionError);
pyo3::import_exception!(suspension.errors, ModelError);
pyo3::import_exception!(suspension.errors, RoadError);
pyo3::import_exception!(suspension.errors, DelayError);
pyo3::import_exception!(suspension.errors, ControllerError);
pyo3::import_exception!(suspension.errors, SettingsError);
pyo3::import_exception!(suspension.errors, SimulationError);

/// Maps a core error to the Python exception of its kind.
pub(crate) fn to_py(py: Python<'_>, e: Error) -> PyErr {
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
fn guarded<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        SuspensionError::new_err(format!("internal error in the native core: {what}"))
    })
}

fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    // nalgebra is column-major; numpy rows are the matrix rows
    let rows = m.nrows();
    let cols = m.ncols();
    let data: Vec<f64> = (0..rows)
        .flat_map(|i| (0..cols).map(move |j| (i, j)))
        .map(|(i, j)| m[(i, j)])
        .collect();
    Ok(PyArray1::from_vec(py, data)
        .reshape([rows, cols])?
        .into_any())
}

/// State-space matrices of a model spec at time `t` (mass schedules evaluated there).
#[pyfunction]
#[pyo3(signature = (model, limits_spec, t = 0.0))]
fn state_space<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyDict>,
    limits_spec: &Bound<'py, PyDict>,
    t: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = plant(model, Some(limits_spec))?;
    let masses: Vec<f64> = spec.masses.iter().map(|s| s.value(t)).collect();
    let m = match &spec.model {
        Model::Vehicle(v) if !masses.is_empty() => {
            for (s, name) in spec.masses.iter().zip(v.mass_names()) {
                s.validate(name, t.max(0.0), f64::INFINITY)
                    .map_err(|e| to_py(py, e))?;
            }
            Model::Vehicle(v.with_masses(&masses))
        }
        other => other.clone(),
    };
    let ss = guarded(|| m.state_space(&spec.limits))?.map_err(|e| to_py(py, e))?;
    let out = PyDict::new(py);
    for (name, m) in [
        ("A", &ss.a),
        ("B", &ss.b),
        ("B1", &ss.b1),
        ("C1", &ss.c1),
        ("D1", &ss.d1),
        ("C2", &ss.c2),
        ("D2", &ss.d2),
    ] {
        out.set_item(name, matrix(py, m)?)?;
    }
    Ok(out)
}

/// Names, sizes, wheels and static tyre loads of a model spec.
#[pyfunction]
fn model_info<'py>(py: Python<'py>, model: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
    let v = vehicle(model)?;
    v.validate().map_err(|e| to_py(py, e))?;
    let out = PyDict::new(py);
    let d = v.dims();
    out.set_item("states", v.state_names().to_vec())?;
    out.set_item("performance", v.performance_names().to_vec())?;
    out.set_item("constraints", v.constraint_names().to_vec())?;
    out.set_item("inputs", v.input_names().to_vec())?;
    out.set_item("masses", v.mass_names().to_vec())?;
    out.set_item("disturbances", d.disturbances)?;
    out.set_item(
        "disturbance",
        match v.disturbance() {
            susp_core::model::Disturbance::RoadVelocity => "road_velocity",
            susp_core::model::Disturbance::RoadDisplacement => "road_displacement",
        },
    )?;
    let wheels: Vec<(String, f64, &str)> = v
        .wheels()
        .into_iter()
        .map(|w| {
            let track = match w.track {
                susp_core::model::Track::Left => "left",
                susp_core::model::Track::Right => "right",
            };
            (w.name, w.offset, track)
        })
        .collect();
    out.set_item("wheels", wheels)?;
    let loads: Vec<f64> = match v {
        Vehicle::Quarter(q) => vec![q.static_tyre_load()],
        Vehicle::Half(h) => {
            let (f, r) = h.static_tyre_loads();
            vec![f, r]
        }
        Vehicle::Full(f) => f.static_tyre_loads().to_vec(),
    };
    out.set_item("static_tyre_loads", loads)?;
    Ok(out)
}

/// Checks a limits spec (raises on bad stroke limits).
#[pyfunction]
fn check_limits(spec: &Bound<'_, PyDict>) -> PyResult<()> {
    limits(spec).map(|_| ())
}

fn output_dict<'py>(py: Python<'py>, out: SimOutput) -> PyResult<Bound<'py, PyDict>> {
    let [n, nz1, nz2, nu, nw, nc] = out.sizes;
    let tr = out.trace;
    let rows = tr.t.len();
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, tr.t))?;
    for (name, data, width) in [
        ("x", tr.x, n),
        ("z1", tr.z1, nz1),
        ("z2", tr.z2, nz2),
        ("u", tr.u, nu),
        ("u_applied", tr.u_applied, nu),
        ("w", tr.w, nw),
        ("xc", tr.xc, nc),
    ] {
        d.set_item(name, PyArray1::from_vec(py, data).reshape([rows, width])?)?;
    }
    d.set_item("mode", PyArray1::from_vec(py, tr.mode))?;
    d.set_item("effectiveness", PyArray1::from_vec(py, tr.effectiveness))?;
    let ch = &out.stats.channels;
    let stats = PyDict::new(py);
    stats.set_item(
        "integral_sq",
        PyArray1::from_vec(py, ch.iter().map(|c| c.integral_sq).collect()),
    )?;
    stats.set_item(
        "integral",
        PyArray1::from_vec(py, ch.iter().map(|c| c.integral).collect()),
    )?;
    stats.set_item(
        "peak",
        PyArray1::from_vec(py, ch.iter().map(|c| c.peak).collect()),
    )?;
    stats.set_item(
        "peak_time",
        PyArray1::from_vec(py, ch.iter().map(|c| c.peak_time).collect()),
    )?;
    d.set_item("stats", stats)?;
    d.set_item("duration", out.stats.duration)?;
    d.set_item("sizes", out.sizes.to_vec())?;
    Ok(d)
}

/// Runs one simulation with the GIL released; `progress(done, total)` after each chunk.
#[pyfunction]
#[pyo3(signature = (spec, progress = None))]
fn simulate<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyDict>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = run_spec(spec)?;
    let mut sim = guarded(|| Run::new(&spec))?.map_err(|e| to_py(py, e))?;
    let total = sim.total_steps();
    // a few milliseconds of steps between looks at Ctrl-C, whatever the substeps
    let chunk = susp_core::sim::chunk(spec.settings.substeps);
    while !sim.is_finished() {
        let step = py
            .detach(|| guarded(|| sim.advance(chunk)))?
            .map_err(|e| to_py(py, e));
        step?;
        if let Some(cb) = &progress {
            cb.call1((sim.steps_done(), total))?;
        }
        py.check_signals()?;
    }
    let out = guarded(|| sim.finish())?;
    output_dict(py, out)
}

/// Runs independent simulations in parallel (rayon, GIL released). Returns one dict or one
/// exception instance per run, in order. `progress(done, total)` is called as runs finish.
/// With `lanes`, compatible exact-method runs advance together (bitwise the same results).
#[pyfunction]
#[pyo3(signature = (specs, threads = 0, progress = None, lanes = true))]
fn simulate_batch<'py>(
    py: Python<'py>,
    specs: &Bound<'py, PyList>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
    lanes: bool,
) -> PyResult<Bound<'py, PyList>> {
    let specs = specs
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let d = s.cast::<PyDict>().map_err(|_| {
                PyValueError::new_err(format!("specs[{i}]: expected a dict run spec"))
            })?;
            run_spec(d)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let total = specs.len();
    let finished = AtomicUsize::new(0);
    let cancel = AtomicBool::new(false);
    let progress = progress.map(|p| p.unbind());
    let mut interrupt: Option<PyErr> = None;
    let results = py.detach(|| {
        std::thread::scope(|scope| {
            // the worker says when it ends, so a short batch returns at once rather than at
            // the next 20 ms look at signals and progress
            let (ended, end) = std::sync::mpsc::channel::<()>();
            let (specs, finished, cancel) = (&specs, &finished, &cancel);
            let worker = scope.spawn(move || {
                let out = catch_unwind(AssertUnwindSafe(|| {
                    run_batch(specs, threads, lanes, finished, cancel)
                }));
                drop(ended);
                out
            });
            let mut reported = usize::MAX;
            while end.recv_timeout(Duration::from_millis(20)) == Err(RecvTimeoutError::Timeout) {
                let done = finished.load(Ordering::Relaxed);
                Python::attach(|py| {
                    if let Err(e) = py.check_signals() {
                        cancel.store(true, Ordering::Relaxed);
                        interrupt.get_or_insert(e);
                    }
                    if let Some(cb) = &progress {
                        if done != reported {
                            if let Err(e) = cb.call1(py, (done, total)) {
                                cancel.store(true, Ordering::Relaxed);
                                interrupt.get_or_insert(e);
                            }
                        }
                    }
                });
                reported = done;
            }
            worker.join()
        })
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    let results = match results {
        Ok(Ok(r)) => r,
        _ => {
            return Err(SuspensionError::new_err(
                "internal error in the native core: a batch worker panicked",
            ))
        }
    };
    if let Some(cb) = &progress {
        cb.call1(py, (total, total))?;
    }
    let out = PyList::empty(py);
    for r in results {
        match r {
            Ok(o) => out.append(output_dict(py, o)?)?,
            Err(e) => out.append(to_py(py, e).value(py))?,
        }
    }
    Ok(out)
}

/// Jump times and modes of a Markov fault path over [0, duration] (first entry: t = 0).
#[pyfunction]
fn sample_markov_path<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyDict>,
    duration: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let f = convert::faults(spec)?;
    let path = guarded(|| {
        susp_core::fault::sample_path(f.generator.clone(), f.initial_mode, f.seed, duration)
    })?
    .map_err(|e| to_py(py, e))?;
    let times: Vec<f64> = path.iter().map(|p| p.0).collect();
    let modes: Vec<u32> = path.iter().map(|p| p.1 as u32).collect();
    Ok((
        PyArray1::from_vec(py, times).into_any(),
        PyArray1::from_vec(py, modes).into_any(),
    ))
}

/// The disturbance w a road applies to a model at the times `t` (s, non-decreasing): an array
/// of shape (len(t), disturbances).
#[pyfunction]
#[pyo3(signature = (road_spec, model, t, limits_spec = None))]
fn road_signal<'py>(
    py: Python<'py>,
    road_spec: &Bound<'py, PyDict>,
    model: &Bound<'py, PyDict>,
    t: numpy::PyReadonlyArray1<'py, f64>,
    limits_spec: Option<Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let spec = plant(model, limits_spec.as_ref())?;
    spec.model.validate().map_err(|e| to_py(py, e))?;
    let profile = road(road_spec)?;
    let times = t.as_array().to_vec();
    let (wheels, reads) = (spec.model.wheels(), spec.model.disturbance());
    let values = py
        .detach(|| guarded(|| susp_core::road::signal(&profile, &wheels, reads, &times)))?
        .map_err(|e| to_py(py, e))?;
    Ok(PyArray1::from_vec(py, values)
        .reshape([times.len(), wheels.len()])?
        .into_any())
}

/// Checks a road spec by the core's rules (raises RoadError), whatever the run.
#[pyfunction]
fn check_road(py: Python<'_>, spec: &Bound<'_, PyDict>) -> PyResult<()> {
    let profile = road(spec)?;
    profile.footprint(&[], 0.0).map_err(|e| to_py(py, e))?;
    Ok(())
}

/// Checks a delay spec by the core's rules (raises DelayError), whatever the run.
#[pyfunction]
fn check_delay(py: Python<'_>, spec: &Bound<'_, PyDict>) -> PyResult<()> {
    let profile = delay(py, spec)?;
    let bound: Option<f64> = match spec.get_item("bound")? {
        Some(b) if !b.is_none() => Some(b.extract()?),
        _ => None,
    };
    susp_core::delay::Delay::check(&profile, bound).map_err(|e| to_py(py, e))?;
    Ok(())
}

/// Checks a mass schedule spec (a positive mass throughout; raises ModelError).
#[pyfunction]
fn check_schedule(py: Python<'_>, spec: &Bound<'_, PyDict>, name: &str) -> PyResult<()> {
    let s = schedule(py, spec, name)?;
    s.validate(name, 0.0, f64::INFINITY)
        .map_err(|e| to_py(py, e))
}

/// Checks a fault process spec (a generator, one interval per mode; raises ControllerError).
#[pyfunction]
fn check_faults(py: Python<'_>, spec: &Bound<'_, PyDict>) -> PyResult<()> {
    let f = convert::faults(spec)?;
    guarded(|| susp_core::fault::FaultProcess::new(&f))?
        .map(|_| ())
        .map_err(|e| to_py(py, e))
}

/// The seed of run `index` of a batch whose road has seed `seed`.
#[pyfunction]
fn derive_seed(seed: u64, index: u64) -> u64 {
    susp_core::road::derive_seed(seed, index)
}

/// G_q(n0) of ISO 8608 class index 0..7 (A..H), m^3.
#[pyfunction]
fn iso8608_roughness(class_index: u32) -> f64 {
    susp_core::road::iso8608_roughness(class_index)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(state_space, m)?)?;
    m.add_function(wrap_pyfunction!(model_info, m)?)?;
    m.add_function(wrap_pyfunction!(check_limits, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    m.add_function(wrap_pyfunction!(sample_markov_path, m)?)?;
    m.add_function(wrap_pyfunction!(iso8608_roughness, m)?)?;
    m.add_function(wrap_pyfunction!(road_signal, m)?)?;
    m.add_function(wrap_pyfunction!(check_road, m)?)?;
    m.add_function(wrap_pyfunction!(check_delay, m)?)?;
    m.add_function(wrap_pyfunction!(check_schedule, m)?)?;
    m.add_function(wrap_pyfunction!(check_faults, m)?)?;
    m.add("MEMORY_BUDGET", susp_core::budget::DEFAULT_BUDGET)?;
    #[cfg(feature = "native-lmi")]
    m.add_function(wrap_pyfunction!(lmi::analyze_state_feedback_samples, m)?)?;
    m.add("NATIVE_LMI", cfg!(feature = "native-lmi"))?;
    m.add("N0", susp_core::road::N0)?;
    m.add("GRAVITY", susp_core::model::GRAVITY)?;
    Ok(())
}
