//! Python bindings of susp-core: convert plain Python specs (dicts of numbers and numpy
//! arrays, in SI units) to the core's types, run, and convert the results back. Nothing else.

#![warn(missing_docs)]

mod batch;
mod convert;
mod errors;
#[cfg(feature = "native-lmi")]
mod lmi;
mod watch;

use convert::{delay, limits, plant, road, run_spec, schedule, vehicle};
use errors::{core_error, guarded, NativeResult};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use susp_core::model::Vehicle;
use susp_core::sim::{run_batch, Run, RunSpec, SimOutput};
use watch::{watched, Interrupts};

fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> NativeResult<Bound<'py, PyAny>> {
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
) -> NativeResult<Bound<'py, PyDict>> {
    let spec = plant(model, Some(limits_spec))?;
    let ss = guarded(|| spec.state_space_at(t))??;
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

/// The parameter table of a built-in car (`kind` "quarter", "half" or "full"): for each
/// parameter its symbol, the thesis's value, unit, description, range and whether it may follow
/// a schedule.
#[pyfunction]
fn car_parameters<'py>(py: Python<'py>, kind: &str) -> NativeResult<Vec<Bound<'py, PyDict>>> {
    let table = Vehicle::parameters_of(kind)
        .ok_or_else(|| PyTypeError::new_err(format!("unknown model kind '{kind}'")))?;
    table
        .iter()
        .map(|p| {
            let d = PyDict::new(py);
            d.set_item("name", p.name)?;
            d.set_item("default", p.default)?;
            d.set_item("unit", p.unit)?;
            d.set_item("description", p.description)?;
            let range = match p.range {
                susp_core::model::Range::Positive => "positive",
                susp_core::model::Range::NonNegative => "non-negative",
            };
            d.set_item("range", range)?;
            d.set_item("schedulable", p.schedulable)?;
            Ok(d)
        })
        .collect()
}

/// Names, sizes, wheels and static tyre loads of a model spec.
#[pyfunction]
fn model_info<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyDict>,
) -> NativeResult<Bound<'py, PyDict>> {
    let v = vehicle(model)?;
    v.validate()?;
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
    out.set_item("static_tyre_loads", v.static_tyre_loads())?;
    Ok(out)
}

/// Checks a limits spec (raises on bad stroke limits).
#[pyfunction]
fn check_limits(spec: &Bound<'_, PyDict>) -> NativeResult<()> {
    limits(spec).map(|_| ())
}

/// A run's output as a dict: its traces, and under "stats" the streamed statistics of every
/// channel, the output samples and those with a limit reached ("limited_samples", "samples")
/// and the limits the run had ("u_max", the law's clip, and "force_limit", one per input;
/// infinite where none), each a vector.
pub(crate) fn output_dict<'py>(
    py: Python<'py>,
    out: SimOutput,
    spec: &RunSpec,
) -> NativeResult<Bound<'py, PyDict>> {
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
    let counts = [out.stats.limited_samples, out.stats.samples];
    for (name, count) in ["limited_samples", "samples"].into_iter().zip(counts) {
        stats.set_item(name, PyArray1::from_vec(py, vec![count as f64]))?;
    }
    let u_max = spec.controller.u_max.unwrap_or(f64::INFINITY);
    let force_limit: Vec<f64> = match &spec.force_limit {
        Some(l) if l.len() == nu => l.clone(),
        Some(l) => vec![l[0]; nu],
        None => vec![f64::INFINITY; nu],
    };
    stats.set_item("u_max", PyArray1::from_vec(py, vec![u_max]))?;
    stats.set_item("force_limit", PyArray1::from_vec(py, force_limit))?;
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
) -> NativeResult<Bound<'py, PyDict>> {
    let interrupts = Interrupts::now();
    let spec = run_spec(spec)?;
    let mut sim = guarded(|| Run::new(&spec))??;
    let total = sim.total_steps();
    // a few milliseconds of steps between looks at Ctrl-C, whatever the substeps
    let chunk = susp_core::sim::chunk(spec.settings.substeps);
    while !sim.is_finished() {
        let step = py.detach(|| guarded(|| sim.advance(chunk)))?;
        step?;
        if let Some(cb) = &progress {
            cb.call1((sim.steps_done(), total))?;
        }
        py.check_signals()?;
        interrupts.check()?;
    }
    let out = guarded(|| sim.finish())?;
    output_dict(py, out, &spec)
}

/// Runs `n_runs` independent simulations in parallel (rayon, GIL released): each the run
/// spec `shared` but for its entries of `varying` (spec key -> one value per run) and its
/// road and fault seeds (`road_seeds`, `fault_seeds`: one int or None per run; None keeps
/// the spec's), the shared parts converted once. Returns one dict or one exception instance
/// per run, in order, or with `columns` the statistics of statistics-only runs as columns
/// (`batch::columns`) when they can be. `progress(done, total)` is called as runs finish.
/// With `lanes`, compatible runs advance together (bitwise the same results).
#[pyfunction]
#[pyo3(signature = (
    shared, n_runs, varying = None, road_seeds = None, fault_seeds = None, threads = 0,
    progress = None, lanes = true, columns = false
))]
#[allow(clippy::too_many_arguments)]
fn simulate_batch<'py>(
    py: Python<'py>,
    shared: &Bound<'py, PyDict>,
    n_runs: usize,
    varying: Option<Bound<'py, PyDict>>,
    road_seeds: Option<Bound<'py, PyAny>>,
    fault_seeds: Option<Bound<'py, PyAny>>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
    lanes: bool,
    columns: bool,
) -> NativeResult<Bound<'py, PyAny>> {
    let specs = batch::batch_specs(
        shared,
        n_runs,
        varying.as_ref(),
        road_seeds.as_ref(),
        fault_seeds.as_ref(),
    )?;
    let mut results = watched(py, specs.len(), progress.as_ref(), |p| {
        run_batch(&specs, threads, lanes, &p.finished, &p.cancel)
    })?;
    if columns {
        if let Some(table) = batch::columns(py, &mut results, &specs)? {
            return Ok(table.into_any());
        }
    }
    let out = PyList::empty(py);
    for (r, spec) in results.into_iter().zip(&specs) {
        match r {
            Ok(o) => out.append(output_dict(py, o, spec)?)?,
            Err(e) => out.append(core_error(py, e).value(py))?,
        }
    }
    Ok(out.into_any())
}

/// Jump times and modes of a Markov fault path over [0, duration] (first entry: t = 0).
#[pyfunction]
fn sample_markov_path<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyDict>,
    duration: f64,
) -> NativeResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let f = convert::faults(spec)?;
    let path = guarded(|| {
        susp_core::fault::sample_path(f.generator.clone(), f.initial_mode, f.seed, duration)
    })??;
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
) -> NativeResult<Bound<'py, PyAny>> {
    let spec = plant(model, limits_spec.as_ref())?;
    spec.model.validate()?;
    let profile = road(road_spec)?;
    let times = t.as_array().to_vec();
    let (wheels, reads) = (spec.model.wheels(), spec.model.disturbance());
    let values =
        py.detach(|| guarded(|| susp_core::road::signal(&profile, &wheels, reads, &times)))??;
    Ok(PyArray1::from_vec(py, values)
        .reshape([times.len(), wheels.len()])?
        .into_any())
}

/// Checks a road spec by the core's rules (raises RoadError), whatever the run.
#[pyfunction]
fn check_road(spec: &Bound<'_, PyDict>) -> NativeResult<()> {
    let profile = road(spec)?;
    profile.footprint(&[], 0.0)?;
    Ok(())
}

/// Checks a delay spec by the core's rules (raises DelayError), whatever the run.
#[pyfunction]
fn check_delay(spec: &Bound<'_, PyDict>) -> NativeResult<()> {
    let profile = delay(spec)?;
    let bound: Option<f64> = match spec.get_item("bound")? {
        Some(b) if !b.is_none() => Some(b.extract()?),
        _ => None,
    };
    susp_core::delay::Delay::check(&profile, bound)?;
    Ok(())
}

/// Checks a mass schedule spec (a positive mass throughout; raises ModelError).
#[pyfunction]
fn check_schedule(spec: &Bound<'_, PyDict>, name: &str) -> NativeResult<()> {
    let s = schedule(spec, name)?;
    Ok(s.validate(name, 0.0, f64::INFINITY)?)
}

/// Checks a fault process spec (a generator, one interval per mode; raises ControllerError).
#[pyfunction]
fn check_faults(spec: &Bound<'_, PyDict>) -> NativeResult<()> {
    let f = convert::faults(spec)?;
    guarded(|| susp_core::fault::FaultProcess::new(&f))??;
    Ok(())
}

/// The seeds of runs `first`, `first + 1`, ... of a batch whose road has seed `seed`, one
/// per entry of `seeds` (each run's own road seed).
#[pyfunction]
fn derive_seeds(seeds: Vec<u64>, first: u64) -> NativeResult<Vec<u64>> {
    seeds
        .into_iter()
        .enumerate()
        .map(|(i, seed)| {
            let index = first
                .checked_add(i as u64)
                .ok_or_else(|| PyValueError::new_err("first: run indices beyond 2**64 - 1"))?;
            Ok(susp_core::road::derive_seed(seed, index))
        })
        .collect()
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
    m.add_function(wrap_pyfunction!(car_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(check_limits, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(watch::interrupt, m)?)?;
    m.add_function(wrap_pyfunction!(watch::begin_call, m)?)?;
    m.add_function(wrap_pyfunction!(watch::end_call, m)?)?;
    m.add_function(wrap_pyfunction!(watch::check_interrupted, m)?)?;
    m.add_function(wrap_pyfunction!(watch::install_in_main_thread, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seeds, m)?)?;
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
    m.add("VERSION", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
