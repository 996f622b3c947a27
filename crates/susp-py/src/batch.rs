//! A batch's specs and results: one shared run spec converted once, the parts that differ
//! between runs converted once per distinct Python object, the runs' seeds applied to the
//! converted specs; statistics-only results returned as columns (one row per run).

use crate::convert::{controller, delay, faults, plant, road, run_spec};
use crate::errors::{core_error, NativeResult};
use crate::output_dict;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::collections::HashMap;
use susp_core::road::RoadProfile;
use susp_core::sim::{RunSpec, SimOutput};
use susp_core::Result as CoreResult;

/// The spec keys a batch may vary between runs, as `run_spec` reads them.
const VARYING_KEYS: [&str; 7] = [
    "model",
    "limits",
    "controller",
    "road",
    "delay",
    "faults",
    "force_limit",
];

/// Each distinct Python object's conversion, by its address (the objects outlive the call).
struct Memo<T>(HashMap<(usize, usize), T>);

impl<T: Clone> Memo<T> {
    fn new() -> Self {
        Memo(HashMap::new())
    }

    fn get(
        &mut self,
        objects: (&Bound<'_, PyAny>, &Bound<'_, PyAny>),
        make: impl FnOnce() -> PyResult<T>,
    ) -> PyResult<T> {
        let key = (objects.0.as_ptr() as usize, objects.1.as_ptr() as usize);
        if let Some(v) = self.0.get(&key) {
            return Ok(v.clone());
        }
        let v = make()?;
        self.0.insert(key, v.clone());
        Ok(v)
    }
}

fn as_dict<'a, 'py>(v: &'a Bound<'py, PyAny>, key: &str) -> PyResult<&'a Bound<'py, PyDict>> {
    v.cast::<PyDict>()
        .map_err(|_| PyTypeError::new_err(format!("spec key '{key}': expected a dict")))
}

fn optional_dict<'a, 'py>(
    v: &'a Bound<'py, PyAny>,
    key: &str,
) -> PyResult<Option<&'a Bound<'py, PyDict>>> {
    if v.is_none() {
        Ok(None)
    } else {
        as_dict(v, key).map(Some)
    }
}

/// The per-run values of each varying key, one per run.
fn varying_columns<'py>(
    varying: Option<&Bound<'py, PyDict>>,
    n_runs: usize,
) -> PyResult<HashMap<String, Vec<Bound<'py, PyAny>>>> {
    let mut columns = HashMap::new();
    let Some(varying) = varying else {
        return Ok(columns);
    };
    for (k, v) in varying.iter() {
        let key: String = k.extract()?;
        if !VARYING_KEYS.contains(&key.as_str()) {
            return Err(PyTypeError::new_err(format!(
                "varying: '{key}' is not a key a batch varies ({VARYING_KEYS:?})"
            )));
        }
        let values: Vec<Bound<'py, PyAny>> = v.extract()?;
        if values.len() != n_runs {
            return Err(PyTypeError::new_err(format!(
                "varying['{key}']: expected {n_runs} values, got {}",
                values.len()
            )));
        }
        columns.insert(key, values);
    }
    Ok(columns)
}

/// The converters of the varying parts, each keeping its conversions.
struct Parts {
    plant: Memo<susp_core::sim::PlantSpec>,
    controller: Memo<susp_core::control::Controller>,
    road: Memo<RoadProfile>,
    delay: Memo<(susp_core::delay::DelayProfile, Option<f64>)>,
    faults: Memo<Option<susp_core::fault::FaultSpec>>,
    force_limit: Memo<Option<Vec<f64>>>,
}

impl Parts {
    fn new() -> Self {
        Parts {
            plant: Memo::new(),
            controller: Memo::new(),
            road: Memo::new(),
            delay: Memo::new(),
            faults: Memo::new(),
            force_limit: Memo::new(),
        }
    }

    /// Puts run `i`'s varying parts into `spec` (a copy of the shared one).
    fn apply<'py>(
        &mut self,
        spec: &mut RunSpec,
        shared: &Bound<'py, PyDict>,
        columns: &HashMap<String, Vec<Bound<'py, PyAny>>>,
        i: usize,
    ) -> PyResult<()> {
        let value = |key: &str| -> PyResult<Bound<'py, PyAny>> {
            match columns.get(key) {
                Some(values) => Ok(values[i].clone()),
                None => Ok(shared
                    .get_item(key)?
                    .unwrap_or_else(|| shared.py().None().into_bound(shared.py()))),
            }
        };
        let none = shared.py().None().into_bound(shared.py());
        if columns.contains_key("model") || columns.contains_key("limits") {
            let (m, l) = (value("model")?, value("limits")?);
            spec.plant = self.plant.get((&m, &l), || {
                plant(as_dict(&m, "model")?, optional_dict(&l, "limits")?)
            })?;
        }
        if let Some(values) = columns.get("controller") {
            let c = &values[i];
            spec.controller = self
                .controller
                .get((c, &none), || controller(as_dict(c, "controller")?))?;
        }
        if let Some(values) = columns.get("road") {
            let r = &values[i];
            spec.road = self.road.get((r, &none), || road(as_dict(r, "road")?))?;
        }
        if let Some(values) = columns.get("delay") {
            let d = &values[i];
            (spec.delay, spec.delay_bound) = self.delay.get((d, &none), || {
                let d = as_dict(d, "delay")?;
                let bound = match d.get_item("bound")? {
                    Some(b) if !b.is_none() => Some(b.extract()?),
                    _ => None,
                };
                Ok((delay(d)?, bound))
            })?;
        }
        if let Some(values) = columns.get("faults") {
            let f = &values[i];
            spec.faults = self.faults.get((f, &none), || {
                optional_dict(f, "faults")?.map(faults).transpose()
            })?;
        }
        if let Some(values) = columns.get("force_limit") {
            let f = &values[i];
            spec.force_limit = self.force_limit.get((f, &none), || {
                if f.is_none() {
                    return Ok(None);
                }
                let a: PyReadonlyArray1<'py, f64> = f.extract()?;
                Ok(Some(a.as_array().to_vec()))
            })?;
        }
        Ok(())
    }
}

/// Sets the seed of a random road (white noise or spatial sines).
fn reseed_road(road: &mut RoadProfile, new: u64) -> PyResult<()> {
    match road {
        RoadProfile::WhiteNoise { seed, .. } | RoadProfile::SpatialSines { seed, .. } => {
            *seed = new;
            Ok(())
        }
        _ => Err(PyTypeError::new_err(
            "road_seeds: a seed for a road without one",
        )),
    }
}

fn seeds(list: Option<&Bound<'_, PyAny>>, n_runs: usize, name: &str) -> PyResult<Vec<Option<u64>>> {
    let Some(list) = list.filter(|l| !l.is_none()) else {
        return Ok(vec![None; n_runs]);
    };
    let seeds: Vec<Option<u64>> = list.extract()?;
    if seeds.len() != n_runs {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected {n_runs} seeds, got {}",
            seeds.len()
        )));
    }
    Ok(seeds)
}

/// The specs of a batch of `n_runs`: `shared` converted once, each run's entries of
/// `varying` (key -> one value per run) converted once per distinct object, and each run's
/// road and fault seed (None keeps the spec's) set on its copy.
pub(crate) fn batch_specs(
    shared: &Bound<'_, PyDict>,
    n_runs: usize,
    varying: Option<&Bound<'_, PyDict>>,
    road_seeds: Option<&Bound<'_, PyAny>>,
    fault_seeds: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<RunSpec>> {
    let base = run_spec(shared)?;
    let columns = varying_columns(varying, n_runs)?;
    let road_seeds = seeds(road_seeds, n_runs, "road_seeds")?;
    let fault_seeds = seeds(fault_seeds, n_runs, "fault_seeds")?;
    let mut parts = Parts::new();
    (0..n_runs)
        .map(|i| {
            let mut spec = base.clone();
            if !columns.is_empty() {
                parts.apply(&mut spec, shared, &columns, i)?;
            }
            if let Some(seed) = road_seeds[i] {
                reseed_road(&mut spec.road, seed)?;
            }
            if let (Some(seed), Some(f)) = (fault_seeds[i], spec.faults.as_mut()) {
                f.seed = seed;
            }
            Ok(spec)
        })
        .collect()
}

/// Whether the results can be columns: every completed run stored no trace and has the
/// first completed run's sizes and channels.
fn columnar(results: &[CoreResult<SimOutput>]) -> bool {
    let mut done = results.iter().filter_map(|r| r.as_ref().ok());
    let Some(first) = done.next() else {
        return true;
    };
    let layout = |o: &SimOutput| (o.sizes, o.stats.channels.len(), o.trace.t.is_empty());
    let want = layout(first);
    want.2 && done.all(|o| layout(o) == want)
}

/// `data` as `rows` rows of `width` values.
fn table<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    width: usize,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data)
        .reshape([rows, width])?
        .into_any())
}

/// The statistics of a batch's runs, one row per run (NaN rows for failed runs).
struct Rows {
    channels: usize,
    inputs: usize,
    /// integral_sq, integral, peak, peak_time: `channels` values a run.
    sums: [Vec<f64>; 4],
    /// limited_samples, samples, u_max: one a run.
    limits: [Vec<f64>; 3],
    /// `inputs` values a run.
    force_limit: Vec<f64>,
    durations: Vec<f64>,
}

impl Rows {
    fn new(runs: usize, channels: usize, inputs: usize) -> Self {
        Rows {
            channels,
            inputs,
            sums: std::array::from_fn(|_| Vec::with_capacity(runs * channels)),
            limits: std::array::from_fn(|_| Vec::with_capacity(runs)),
            force_limit: Vec::with_capacity(runs * inputs),
            durations: Vec::with_capacity(runs),
        }
    }

    /// A completed run's row, its limits as `output_dict` gives them.
    fn push(&mut self, o: &SimOutput, spec: &RunSpec) {
        for c in &o.stats.channels {
            self.sums[0].push(c.integral_sq);
            self.sums[1].push(c.integral);
            self.sums[2].push(c.peak);
            self.sums[3].push(c.peak_time);
        }
        self.limits[0].push(o.stats.limited_samples as f64);
        self.limits[1].push(o.stats.samples as f64);
        self.limits[2].push(spec.controller.u_max.unwrap_or(f64::INFINITY));
        let nu = self.inputs;
        match &spec.force_limit {
            Some(l) if l.len() == nu => self.force_limit.extend_from_slice(l),
            Some(l) => self.force_limit.extend(std::iter::repeat_n(l[0], nu)),
            None => self
                .force_limit
                .extend(std::iter::repeat_n(f64::INFINITY, nu)),
        }
        self.durations.push(o.stats.duration);
    }

    /// A failed run's row.
    fn push_failed(&mut self) {
        let (channels, nu) = (self.channels, self.inputs);
        for s in &mut self.sums {
            s.extend(std::iter::repeat_n(f64::NAN, channels));
        }
        for l in &mut self.limits {
            l.push(f64::NAN);
        }
        self.force_limit.extend(std::iter::repeat_n(f64::NAN, nu));
        self.durations.push(f64::NAN);
    }

    /// {statistic: table} as `output_dict`'s "stats" names them, and the durations.
    fn into_py<'py>(self, py: Python<'py>) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>)> {
        let n = self.durations.len();
        let stats = PyDict::new(py);
        let [integral_sq, integral, peak, peak_time] = self.sums;
        let [limited, samples, u_max] = self.limits;
        for (name, data, width) in [
            ("integral_sq", integral_sq, self.channels),
            ("integral", integral, self.channels),
            ("peak", peak, self.channels),
            ("peak_time", peak_time, self.channels),
            ("limited_samples", limited, 1),
            ("samples", samples, 1),
            ("u_max", u_max, 1),
            ("force_limit", self.force_limit, self.inputs),
        ] {
            stats.set_item(name, table(py, data, n, width)?)?;
        }
        Ok((stats, PyArray1::from_vec(py, self.durations).into_any()))
    }
}

/// The batch's statistics as columns (None when a run stored a trace or the runs differ in
/// layout): {"template": the first completed run's output dict, or None; "durations": one
/// per run; "stats": each of the output dict's statistics as a table, one row per run (NaN
/// rows for failed runs); "errors": [(run, exception)]}.
pub(crate) fn columns<'py>(
    py: Python<'py>,
    results: &mut Vec<CoreResult<SimOutput>>,
    specs: &[RunSpec],
) -> NativeResult<Option<Bound<'py, PyDict>>> {
    if !columnar(results) {
        return Ok(None);
    }
    let first = results.iter().position(|r| r.is_ok());
    let (template, channels, inputs) = match first {
        Some(i) => {
            let out = results[i].as_ref().expect("completed").clone();
            let (channels, inputs) = (out.stats.channels.len(), out.sizes[3]);
            (Some(output_dict(py, out, &specs[i])?), channels, inputs)
        }
        None => (None, 0, 0),
    };
    let mut rows = Rows::new(results.len(), channels, inputs);
    let errors = PyList::empty(py);
    for (i, (r, spec)) in results.drain(..).zip(specs).enumerate() {
        match r {
            Ok(o) => rows.push(&o, spec),
            Err(e) => {
                rows.push_failed();
                errors.append((i, core_error(py, e).value(py)))?;
            }
        }
    }
    let (stats, durations) = rows.into_py(py)?;
    let out = PyDict::new(py);
    out.set_item("template", template)?;
    out.set_item("durations", durations)?;
    out.set_item("stats", stats)?;
    out.set_item("errors", errors)?;
    Ok(Some(out))
}
