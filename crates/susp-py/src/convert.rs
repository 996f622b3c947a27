//! Python spec dicts (built by the `suspension` package, SI units) -> susp-core types.
//!
//! The package builds these dicts; a missing or mistyped key is a bug there and raises
//! TypeError. Out-of-domain values are checked by the core and raise the typed errors.

use crate::errors::NativeResult;
use nalgebra::DMatrix;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use susp_core::control::{Controller, Law, SlidingMode};
use susp_core::delay::DelayProfile;
use susp_core::fault::{FaultSpec, Realisation};
use susp_core::fuzzy::{Premise, RuleBase};
use susp_core::model::{
    ConstraintLimits, Disturbance, LinearPlant, SignalNames, StateSpace, Track, TyreRows, Vehicle,
    Wheel,
};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::schedule::Schedule;
use susp_core::sim::{Method, PlantSpec, RunSpec, Settings, Weighting};
use susp_core::tabulated::Tabulated;
use susp_core::Kind;

fn item<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| PyTypeError::new_err(format!("spec is missing the key '{key}'")))
}

fn key_error(key: &str, e: impl Into<PyErr>) -> PyErr {
    let e: PyErr = e.into();
    PyTypeError::new_err(format!("spec key '{key}': {e}"))
}

fn get<'py, T>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    item(d, key)?.extract::<T>().map_err(|e| key_error(key, e))
}

fn opt<'py, T>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => v.extract::<T>().map(Some).map_err(|e| key_error(key, e)),
    }
}

fn dict<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyDict>> {
    item(d, key)?
        .cast_into::<PyDict>()
        .map_err(|_| PyTypeError::new_err(format!("spec key '{key}': expected a dict")))
}

fn optional_dict<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyDict>>> {
    match d.get_item(key)? {
        Some(v) if !v.is_none() => Ok(Some(dict(d, key)?)),
        _ => Ok(None),
    }
}

fn vector<'py>(d: &Bound<'py, PyDict>, key: &str) -> NativeResult<Vec<f64>> {
    let a: PyReadonlyArray1<'py, f64> = get(d, key)?;
    copied(a.as_array().iter(), key)
}

/// The values of `items` in a vector allocated fallibly: a typed error naming `key` when the
/// memory is not there, not an abort of the interpreter.
fn copied<'a>(items: impl ExactSizeIterator<Item = &'a f64>, key: &str) -> NativeResult<Vec<f64>> {
    let mut v = Vec::new();
    susp_core::budget::reserve(&mut v, items.len(), key)?;
    v.extend(items);
    Ok(v)
}

pub(crate) fn matrix<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<DMatrix<f64>> {
    let a: PyReadonlyArray2<'py, f64> = get(d, key)?;
    let shape = a.shape();
    let view = a.as_array();
    Ok(DMatrix::from_fn(shape[0], shape[1], |i, j| view[[i, j]]))
}

fn tabulated(d: &Bound<'_, PyDict>, kind: Kind, argument: &str) -> NativeResult<Tabulated> {
    Ok(Tabulated::new(
        kind,
        argument,
        vector(d, "t")?,
        vector(d, "values")?,
    )?)
}

pub(crate) fn vehicle(d: &Bound<'_, PyDict>) -> PyResult<Vehicle> {
    let kind: String = get(d, "kind")?;
    let p = dict(d, "params")?;
    Vehicle::from_named(&kind, |name| get::<f64>(&p, name))
        .unwrap_or_else(|| Err(PyTypeError::new_err(format!("unknown model kind '{kind}'"))))
}

pub(crate) fn schedule(d: &Bound<'_, PyDict>, name: &str) -> PyResult<Schedule> {
    let kind: String = get(d, "kind")?;
    Ok(match kind.as_str() {
        "constant" => Schedule::Constant(get(d, "value")?),
        "sinusoid" => Schedule::Sinusoid {
            offset: get(d, "offset")?,
            amplitude: get(d, "amplitude")?,
            omega: get(d, "omega")?,
            phase: get(d, "phase")?,
        },
        "samples" => Schedule::Samples(tabulated(d, Kind::Model, name)?),
        other => {
            return Err(PyTypeError::new_err(format!(
                "unknown schedule kind '{other}'"
            )))
        }
    })
}

pub(crate) fn limits(d: &Bound<'_, PyDict>) -> NativeResult<ConstraintLimits> {
    let stroke: (f64, f64) = get(d, "stroke")?;
    let rows: String = get(d, "tyre_rows")?;
    let rows = match rows.as_str() {
        "physical" => TyreRows::Physical,
        "printed" => TyreRows::Printed,
        other => {
            return Err(PyTypeError::new_err(format!(
                "tyre_rows: expected 'physical' or 'printed', got '{other}'"
            ))
            .into())
        }
    };
    Ok(ConstraintLimits::new(stroke.0, stroke.1, rows)?)
}

fn disturbance(d: &Bound<'_, PyDict>) -> PyResult<Disturbance> {
    match get::<String>(d, "disturbance")?.as_str() {
        "road_velocity" => Ok(Disturbance::RoadVelocity),
        "road_displacement" => Ok(Disturbance::RoadDisplacement),
        other => Err(PyTypeError::new_err(format!(
            "disturbance: expected 'road_velocity' or 'road_displacement', got '{other}'"
        ))),
    }
}

fn wheels(d: &Bound<'_, PyDict>) -> PyResult<Vec<Wheel>> {
    let list: Vec<(String, f64, String)> = get(d, "wheels")?;
    list.into_iter()
        .map(|(name, offset, track)| {
            let track = match track.as_str() {
                "left" => Track::Left,
                "right" => Track::Right,
                other => {
                    return Err(PyTypeError::new_err(format!(
                        "wheel track: expected 'left' or 'right', got '{other}'"
                    )))
                }
            };
            Ok(Wheel {
                name,
                offset,
                track,
            })
        })
        .collect()
}

/// A linear plant spec: its seven matrices, signal names, disturbance kind and wheels.
fn linear(d: &Bound<'_, PyDict>) -> PyResult<LinearPlant> {
    let names = dict(d, "names")?;
    Ok(LinearPlant {
        ss: StateSpace {
            a: matrix(d, "A")?,
            b: matrix(d, "B")?,
            b1: matrix(d, "B1")?,
            c1: matrix(d, "C1")?,
            d1: matrix(d, "D1")?,
            c2: matrix(d, "C2")?,
            d2: matrix(d, "D2")?,
        },
        names: SignalNames {
            states: get(&names, "states")?,
            inputs: get(&names, "inputs")?,
            performance: get(&names, "performance")?,
            constraints: get(&names, "constraints")?,
        },
        disturbance: disturbance(d)?,
        wheels: wheels(d)?,
    })
}

/// A model spec and the limits that normalise a car's z2 (None for a linear plant, whose z2
/// is normalised already).
pub(crate) fn plant<'py>(
    model: &Bound<'py, PyDict>,
    limits_spec: Option<&Bound<'py, PyDict>>,
) -> PyResult<PlantSpec> {
    let limits = match limits_spec {
        Some(l) => limits(l)?,
        None => ConstraintLimits::default(),
    };
    if get::<String>(model, "kind")? == "linear" {
        return Ok(PlantSpec::new(linear(model)?, limits));
    }
    let vehicle = vehicle(model)?;
    let mut spec = PlantSpec::new(vehicle, limits);
    if let Some(list) = opt::<Vec<Bound<'py, PyAny>>>(model, "masses")? {
        for (s, name) in list.iter().zip(vehicle.mass_names()) {
            let d = s
                .cast::<PyDict>()
                .map_err(|_| PyTypeError::new_err("masses: expected schedule dicts"))?;
            spec.masses.push(schedule(d, name)?);
        }
    }
    Ok(spec)
}

fn matrices<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Vec<DMatrix<f64>>> {
    let list: Vec<PyReadonlyArray2<'py, f64>> = get(d, key)?;
    Ok(list
        .iter()
        .map(|a| {
            let v = a.as_array();
            DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[[i, j]])
        })
        .collect())
}

fn rule_base(d: &Bound<'_, PyDict>) -> PyResult<RuleBase> {
    let premises: Vec<(usize, f64, f64)> = get(d, "premises")?;
    Ok(RuleBase {
        premises: premises
            .into_iter()
            .map(|(mass, min, max)| Premise { mass, min, max })
            .collect(),
        rules: get(d, "rules")?,
        clamp: get(d, "clamp")?,
    })
}

pub(crate) fn controller(d: &Bound<'_, PyDict>) -> PyResult<Controller> {
    let kind: String = get(d, "kind")?;
    let law = match kind.as_str() {
        "passive" => Law::Passive,
        "state_feedback" => Law::StateFeedback {
            gain: matrix(d, "K")?,
        },
        "mode_feedback" => Law::ModeFeedback {
            gains: matrices(d, "gains")?,
        },
        "fuzzy_state_feedback" => Law::FuzzyStateFeedback {
            gains: matrices(d, "gains")?,
            rules: rule_base(d)?,
        },
        "output_feedback" => Law::OutputFeedback {
            ac: matrix(d, "Ac")?,
            acd: matrix(d, "Acd")?,
            bc: matrix(d, "Bc")?,
            cc: matrix(d, "Cc")?,
            c: matrix(d, "C")?,
        },
        "sliding_mode" => Law::SlidingMode(Box::new(SlidingMode {
            gains: matrices(d, "gains")?,
            rules: rule_base(d)?,
            surface: matrix(d, "G")?,
            lambda: get(d, "lambda")?,
            eta: opt(d, "eta")?,
            delta0: get(d, "delta0")?,
            boundary_layer: opt(d, "boundary_layer")?,
            compensation: match d.get_item("compensation")? {
                Some(g) if !g.is_none() => Some(matrix(d, "compensation")?),
                _ => None,
            },
            vertices: Vec::new(),
        })),
        other => {
            return Err(PyTypeError::new_err(format!(
                "unknown controller kind '{other}'"
            )))
        }
    };
    Ok(Controller {
        law,
        u_max: opt(d, "u_max")?,
    })
}

pub(crate) fn faults(d: &Bound<'_, PyDict>) -> PyResult<FaultSpec> {
    let kind: String = get(d, "realisation")?;
    let realisation = match kind.as_str() {
        "constant" => Realisation::Constant {
            fraction: get(d, "fraction")?,
        },
        "uniform" => Realisation::UniformPerSojourn,
        "sinusoid" => Realisation::Sinusoid {
            omega: get(d, "omega")?,
        },
        other => {
            return Err(PyTypeError::new_err(format!(
                "unknown effectiveness realisation '{other}'"
            )))
        }
    };
    Ok(FaultSpec {
        generator: matrix(d, "generator")?,
        bounds: get(d, "modes")?,
        initial_mode: get(d, "initial_mode")?,
        seed: get(d, "seed")?,
        realisation,
    })
}

pub(crate) fn road(d: &Bound<'_, PyDict>) -> PyResult<RoadProfile> {
    let kind: String = get(d, "kind")?;
    Ok(match kind.as_str() {
        "flat" => RoadProfile::Flat,
        "bump" => RoadProfile::Bump {
            height: get(d, "height")?,
            length: get(d, "length")?,
            speed: get(d, "speed")?,
        },
        "sine_sum" => RoadProfile::SineSum {
            components: get(d, "components")?,
            speed: opt(d, "speed")?,
        },
        "white_noise" => RoadProfile::WhiteNoise {
            g_q: get(d, "g_q")?,
            speed: get(d, "speed")?,
            sample_dt: get(d, "sample_dt")?,
            scaling: match get::<String>(d, "scaling")?.as_str() {
                "psd" => NoiseScaling::Psd,
                "thesis" => NoiseScaling::Thesis,
                other => {
                    return Err(PyTypeError::new_err(format!(
                        "scaling: expected 'psd' or 'thesis', got '{other}'"
                    )))
                }
            },
            seed: get(d, "seed")?,
            independent_tracks: get(d, "independent_tracks")?,
        },
        "spatial_sines" => RoadProfile::SpatialSines {
            g_q: get(d, "g_q")?,
            speed: get(d, "speed")?,
            n_min: get(d, "n_min")?,
            n_max: get(d, "n_max")?,
            count: get(d, "count")?,
            waviness: get(d, "waviness")?,
            seed: get(d, "seed")?,
            independent_tracks: get(d, "independent_tracks")?,
        },
        "samples" => {
            let values: PyReadonlyArray2<'_, f64> = get(d, "values")?;
            let view = values.as_array();
            RoadProfile::Samples {
                t: vector(d, "t")?,
                values: view
                    .columns()
                    .into_iter()
                    .map(|c| copied(c.iter(), "w"))
                    .collect::<NativeResult<_>>()?,
            }
        }
        other => return Err(PyTypeError::new_err(format!("unknown road kind '{other}'"))),
    })
}

pub(crate) fn delay(d: &Bound<'_, PyDict>) -> PyResult<DelayProfile> {
    let kind: String = get(d, "kind")?;
    Ok(match kind.as_str() {
        "none" => DelayProfile::None,
        "constant" => DelayProfile::Constant(get(d, "value")?),
        "sinusoidal" => DelayProfile::Sinusoidal {
            offset: get(d, "offset")?,
            amplitude: get(d, "amplitude")?,
            omega: get(d, "omega")?,
            absolute: get(d, "absolute")?,
        },
        "samples" => DelayProfile::Samples(tabulated(d, Kind::Delay, "delay samples")?),
        other => {
            return Err(PyTypeError::new_err(format!(
                "unknown delay kind '{other}'"
            )))
        }
    })
}

/// A streamed output weighting: {"output": z1 channel, "sections": (k, 6) array}.
fn weighting(d: &Bound<'_, PyDict>) -> PyResult<Weighting> {
    let m = matrix(d, "sections")?;
    if m.ncols() != 6 {
        return Err(PyTypeError::new_err(format!(
            "spec key 'sections': expected 6 columns, got {}",
            m.ncols()
        )));
    }
    Ok(Weighting {
        output: get(d, "output")?,
        sections: (0..m.nrows())
            .map(|i| std::array::from_fn(|j| m[(i, j)]))
            .collect(),
    })
}

fn settings(d: &Bound<'_, PyDict>) -> PyResult<Settings> {
    Ok(Settings {
        duration: get(d, "duration")?,
        dt: get(d, "dt")?,
        substeps: get(d, "substeps")?,
        record_every: get(d, "record_every")?,
        x0: match d.get_item("x0")? {
            Some(v) if !v.is_none() => Some(vector(d, "x0")?),
            _ => None,
        },
        divergence_limit: get(d, "divergence_limit")?,
        memory_budget: opt(d, "memory_budget")?.unwrap_or(susp_core::budget::DEFAULT_BUDGET),
        weighting: optional_dict(d, "weighting")?
            .map(|w| weighting(&w))
            .transpose()?,
        method: match opt::<String>(d, "method")?.as_deref() {
            None | Some("rk4") => Method::Rk4,
            Some("exact") => Method::Exact,
            Some(other) => {
                return Err(PyTypeError::new_err(format!(
                    "method: expected 'rk4' or 'exact', got '{other}'"
                )))
            }
        },
    })
}

/// A full run spec: {model, limits, controller, road, delay, settings}.
pub(crate) fn run_spec(d: &Bound<'_, PyDict>) -> PyResult<RunSpec> {
    let delay_spec = dict(d, "delay")?;
    Ok(RunSpec {
        plant: plant(&dict(d, "model")?, optional_dict(d, "limits")?.as_ref())?,
        controller: controller(&dict(d, "controller")?)?,
        road: road(&dict(d, "road")?)?,
        delay: delay(&delay_spec)?,
        delay_bound: opt(&delay_spec, "bound")?,
        faults: match d.get_item("faults")? {
            Some(f) if !f.is_none() => Some(faults(&dict(d, "faults")?)?),
            _ => None,
        },
        actuator_nonlinearity: match d.get_item("actuator_nonlinearity")? {
            Some(g) if !g.is_none() => Some(matrix(d, "actuator_nonlinearity")?),
            _ => None,
        },
        force_limit: match d.get_item("force_limit")? {
            Some(f) if !f.is_none() => Some(vector(d, "force_limit")?),
            _ => None,
        },
        settings: settings(&dict(d, "settings")?)?,
    })
}
