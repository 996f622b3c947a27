//! Vehicle models of Chapter 2 (parameters -> state space in the thesis's state order) and
//! linear plants given by their matrices (`linear.rs`); `Model` is either.
//!
//! Every model produces
//!   x' = A x + B u + B1 w,   z1 = C1 x + D1 u,   z2 = C2 x + D2 w,
//! with z1 the performance output (body accelerations) and z2 the constraint outputs,
//! normalised so that |z2_q| <= 1 is the hard limit. SI units throughout.

mod full;
mod half;
mod linear;
pub mod parameters;
mod quarter;

pub use full::FullCar;
pub use half::HalfCar;
pub use linear::{LinearPlant, SignalNames};
pub use parameters::{Parameter, Range};
pub use quarter::QuarterCar;

use crate::error::{positive, Error, Kind, Result};
use nalgebra::DMatrix;
use std::sync::Arc;

/// The thesis's gravitational acceleration (it reproduces F_f = 4014.5 N, F_r = 3580.5 N).
pub const GRAVITY: f64 = 9.8;

/// State-space matrices of one vehicle model.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// A, (states, states).
    pub a: DMatrix<f64>,
    /// B, (states, inputs).
    pub b: DMatrix<f64>,
    /// B1, (states, disturbances).
    pub b1: DMatrix<f64>,
    /// C1, (performance, states).
    pub c1: DMatrix<f64>,
    /// D1, (performance, inputs).
    pub d1: DMatrix<f64>,
    /// C2, (constraints, states).
    pub c2: DMatrix<f64>,
    /// Feedthrough of w into z2: zero where w is a road velocity (quarter and half car),
    /// the tyre-load rows where w is a road displacement (full car).
    pub d2: DMatrix<f64>,
}

impl StateSpace {
    /// Zero matrices of the sizes `d`.
    pub fn zeros(d: Dims) -> Self {
        StateSpace {
            a: DMatrix::zeros(d.states, d.states),
            b: DMatrix::zeros(d.states, d.inputs),
            b1: DMatrix::zeros(d.states, d.disturbances),
            c1: DMatrix::zeros(d.performance, d.states),
            d1: DMatrix::zeros(d.performance, d.inputs),
            c2: DMatrix::zeros(d.constraints, d.states),
            d2: DMatrix::zeros(d.constraints, d.disturbances),
        }
    }

    /// The first matrix with a non-finite entry, by its name in (2.3).
    fn non_finite(&self) -> Option<&'static str> {
        [
            ("A", &self.a),
            ("B", &self.b),
            ("B1", &self.b1),
            ("C1", &self.c1),
            ("D1", &self.d1),
            ("C2", &self.c2),
            ("D2", &self.d2),
        ]
        .into_iter()
        .find(|(_, m)| m.iter().any(|v| !v.is_finite()))
        .map(|(name, _)| name)
    }

    fn clear(&mut self) {
        for m in [
            &mut self.a,
            &mut self.b,
            &mut self.b1,
            &mut self.c1,
            &mut self.d1,
            &mut self.c2,
            &mut self.d2,
        ] {
            m.fill(0.0);
        }
    }
}

/// Sizes of a model's signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Of x.
    pub states: usize,
    /// Of u.
    pub inputs: usize,
    /// Of w.
    pub disturbances: usize,
    /// Of z1.
    pub performance: usize,
    /// Of z2.
    pub constraints: usize,
}

/// What the disturbance w of a model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Disturbance {
    /// w = road vertical velocity at each wheel (quarter car (2.2), half car (2.10)).
    RoadVelocity,
    /// w = road vertical displacement at each wheel (full car (2.20)).
    RoadDisplacement,
}

/// Which wheel track a wheel runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Track {
    /// The left track (the only one of a quarter or half car).
    Left,
    /// The right track.
    Right,
}

/// A wheel: where it meets the road, relative to the front axle.
#[derive(Debug, Clone, PartialEq)]
pub struct Wheel {
    /// Its name ('front left').
    pub name: String,
    /// Distance behind the front axle, m (the wheelbase for rear wheels).
    pub offset: f64,
    /// The track it runs on.
    pub track: Track,
}

/// How the tyre-load rows of the half car's C2 (2.17) are built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TyreRows {
    /// k_tf / F_f and k_tr / F_r: the dynamic tyre load, physically meant.
    #[default]
    Physical,
    /// k_sf / F_f and k_sr / F_r as (2.17) prints them; the thesis's Theorem 3.2 and 6.1
    /// numbers were computed with these rows.
    Printed,
}

/// Limits that normalise the constraint output z2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstraintLimits {
    /// Maximum suspension stroke, m: [front, rear] (the quarter car uses the first).
    pub stroke: [f64; 2],
    /// How the tyre-load rows are built.
    pub tyre_rows: TyreRows,
}

impl ConstraintLimits {
    /// The limits of the stroke limits `front`, `rear` (m, positive).
    pub fn new(front: f64, rear: f64, tyre_rows: TyreRows) -> Result<Self> {
        positive(Kind::Model, "stroke_limit (front)", front)?;
        positive(Kind::Model, "stroke_limit (rear)", rear)?;
        Ok(ConstraintLimits {
            stroke: [front, rear],
            tyre_rows,
        })
    }
}

impl Default for ConstraintLimits {
    fn default() -> Self {
        ConstraintLimits {
            stroke: [0.08, 0.08],
            tyre_rows: TyreRows::Physical,
        }
    }
}

/// One of the thesis's vehicle models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Vehicle {
    /// The quarter car of Table 2.1.
    Quarter(QuarterCar),
    /// The half car of Table 2.2.
    Half(HalfCar),
    /// The full car of Table 2.3.
    Full(FullCar),
}

impl Vehicle {
    /// Checks each parameter's range, then the quantities the core derives from them (a mass
    /// of 1e-320 is positive, but k / m overflows; a mass of 1e308 is finite, but its static
    /// tyre load is not, and the tyre row of C2 divided by it would silently be 0).
    pub fn validate(&self) -> Result<()> {
        match self {
            Vehicle::Quarter(m) => m.validate(),
            Vehicle::Half(m) => m.validate(),
            Vehicle::Full(m) => m.validate(),
        }?;
        self.check_derived(&ConstraintLimits::default())
    }

    /// Refuses parameters whose derived quantities are unusable: a static tyre load (the
    /// tyre rows of z2 divide by it) that is not positive and finite, or a matrix entry that
    /// is not finite. The error names the parameter that, set back to the thesis's value,
    /// makes the quantity usable (`parameters` when no single one does).
    fn check_derived(&self, limits: &ConstraintLimits) -> Result<()> {
        let bad_load = |car: &Vehicle| {
            car.static_tyre_loads()
                .into_iter()
                .position(|f| !(f.is_finite() && f > 0.0))
        };
        if let Some(i) = bad_load(self) {
            let which = &self.wheels()[i].name;
            return Err(Error::invalid(
                Kind::Model,
                self.culprit(|car| bad_load(car).is_none()),
                format!(
                    "the static tyre load ({which}) is {} N; expected a positive \
                     finite load (the tyre-load row of z2 divides by it): the parameters are \
                     out of any physical scale",
                    self.static_tyre_loads()[i]
                ),
            ));
        }
        let bad_matrix = |car: &Vehicle| {
            let mut ss = StateSpace::zeros(car.dims());
            car.fill(limits, &mut ss);
            ss.non_finite()
        };
        match bad_matrix(self) {
            None => Ok(()),
            Some(name) => Err(Error::invalid(
                Kind::Model,
                self.culprit(|car| bad_matrix(car).is_none()),
                format!(
                    "the model's {name} matrix has non-finite entries: the parameters are \
                     out of any physical scale"
                ),
            )),
        }
    }

    /// The first parameter that, set back to the thesis's value, makes `usable` hold;
    /// `parameters` when none does alone.
    fn culprit(&self, usable: impl Fn(&Vehicle) -> bool) -> &'static str {
        self.parameters()
            .iter()
            .find(|p| {
                let mut car = *self;
                car.set(p.name, p.default).is_ok() && usable(&car)
            })
            .map_or("parameters", |p| p.name)
    }

    /// Checks the car over the box of its masses `ranges` ((min, max) per `mass_names`, kg,
    /// as a schedule or a polytope spans them): every corner must give usable derived
    /// quantities (`validate`). Each matrix entry and tyre load is monotone in each mass, so
    /// the corners bound them over the whole box. The error names the mass and the corner.
    pub fn check_mass_ranges(&self, ranges: &[(f64, f64)]) -> Result<()> {
        let names = self.mass_names();
        for corner in 0..1usize << ranges.len() {
            let masses: Vec<f64> = ranges
                .iter()
                .enumerate()
                .map(|(i, (lo, hi))| if corner >> i & 1 == 0 { *lo } else { *hi })
                .collect();
            if let Err(Error::Invalid {
                argument, message, ..
            }) = self.with_masses(&masses).validate()
            {
                let at: Vec<String> = names
                    .iter()
                    .zip(&masses)
                    .map(|(n, m)| format!("{n} = {m:e} kg"))
                    .collect();
                return Err(Error::invalid(
                    Kind::Model,
                    argument,
                    format!("at the masses {} that it reaches: {message}", at.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// Sets the parameter with the thesis symbol `name`.
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        match self {
            Vehicle::Quarter(m) => m.set(name, value),
            Vehicle::Half(m) => m.set(name, value),
            Vehicle::Full(m) => m.set(name, value),
        }
    }

    /// The sizes of the model's signals.
    pub fn dims(&self) -> Dims {
        match self {
            Vehicle::Quarter(_) => QuarterCar::DIMS,
            Vehicle::Half(_) => HalfCar::DIMS,
            Vehicle::Full(_) => FullCar::DIMS,
        }
    }

    /// Writes the model's matrices into `ss` (which has this model's dimensions).
    /// Allocates nothing, so the simulator can re-evaluate it as masses vary.
    pub fn fill(&self, limits: &ConstraintLimits, ss: &mut StateSpace) {
        ss.clear();
        self.refill(limits, ss);
    }

    /// Writes the model's entries into `ss`, which holds this car's matrices already (from
    /// `fill` or `state_space`, at other masses): every entry a car's matrices can hold is
    /// written whatever the masses, the others stay zero, so nothing needs clearing (the
    /// simulator re-evaluates a car this way at every stage while its masses vary).
    pub fn refill(&self, limits: &ConstraintLimits, ss: &mut StateSpace) {
        match self {
            Vehicle::Quarter(m) => m.fill(limits, ss),
            Vehicle::Half(m) => m.fill(limits, ss),
            Vehicle::Full(m) => m.fill(limits, ss),
        }
    }

    /// The model's state space, after validating its parameters.
    pub fn state_space(&self, limits: &ConstraintLimits) -> Result<StateSpace> {
        self.validate()?;
        self.check_derived(limits)?;
        let mut ss = StateSpace::zeros(self.dims());
        self.fill(limits, &mut ss);
        Ok(ss)
    }

    /// What the model's w is.
    pub fn disturbance(&self) -> Disturbance {
        match self {
            Vehicle::Full(_) => Disturbance::RoadDisplacement,
            _ => Disturbance::RoadVelocity,
        }
    }

    /// The wheels, in the order of w's channels.
    pub fn wheels(&self) -> Vec<Wheel> {
        match self {
            Vehicle::Quarter(_) => vec![Wheel {
                name: "wheel".into(),
                offset: 0.0,
                track: Track::Left,
            }],
            Vehicle::Half(m) => vec![
                Wheel {
                    name: "front".into(),
                    offset: 0.0,
                    track: Track::Left,
                },
                Wheel {
                    name: "rear".into(),
                    offset: m.l1 + m.l2,
                    track: Track::Left,
                },
            ],
            Vehicle::Full(m) => {
                let base = m.l_f + m.l_r;
                vec![
                    Wheel {
                        name: "front left".into(),
                        offset: 0.0,
                        track: Track::Left,
                    },
                    Wheel {
                        name: "front right".into(),
                        offset: 0.0,
                        track: Track::Right,
                    },
                    Wheel {
                        name: "rear left".into(),
                        offset: base,
                        track: Track::Left,
                    },
                    Wheel {
                        name: "rear right".into(),
                        offset: base,
                        track: Track::Right,
                    },
                ]
            }
        }
    }

    /// The car named by `kind` ("quarter", "half", "full") with the values `value(symbol)`
    /// gives for each of its parameters (unchecked: see `validate`).
    pub fn from_named<E>(
        kind: &str,
        value: impl FnMut(&'static str) -> std::result::Result<f64, E>,
    ) -> Option<std::result::Result<Vehicle, E>> {
        Some(match kind {
            "quarter" => QuarterCar::from_named(value).map(Vehicle::Quarter),
            "half" => HalfCar::from_named(value).map(Vehicle::Half),
            "full" => FullCar::from_named(value).map(Vehicle::Full),
            _ => return None,
        })
    }

    /// The parameter table of the car named by `kind`, None for an unknown kind.
    pub fn parameters_of(kind: &str) -> Option<&'static [Parameter]> {
        Some(match kind {
            "quarter" => QuarterCar::PARAMETERS,
            "half" => HalfCar::PARAMETERS,
            "full" => FullCar::PARAMETERS,
            _ => return None,
        })
    }

    /// This car's parameter table.
    pub fn parameters(&self) -> &'static [Parameter] {
        match self {
            Vehicle::Quarter(_) => QuarterCar::PARAMETERS,
            Vehicle::Half(_) => HalfCar::PARAMETERS,
            Vehicle::Full(_) => FullCar::PARAMETERS,
        }
    }

    /// The value of the parameter with the thesis symbol `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        match self {
            Vehicle::Quarter(m) => m.get(name),
            Vehicle::Half(m) => m.get(name),
            Vehicle::Full(m) => m.get(name),
        }
    }

    /// Sets the schedulable masses in place (same order as `mass_names`; as many as given).
    pub fn set_masses(&mut self, masses: &[f64]) {
        match self {
            Vehicle::Quarter(m) => m.set_masses(masses),
            Vehicle::Half(m) => m.set_masses(masses),
            Vehicle::Full(m) => m.set_masses(masses),
        }
    }

    /// The static load of each tyre, N, in `wheels()` order: (2.4) for the quarter car,
    /// (2.14)-(2.15) for the half car, the axle shares plus the wheel's weight for the full car.
    pub fn static_tyre_loads(&self) -> Vec<f64> {
        match self {
            Vehicle::Quarter(q) => vec![q.static_tyre_load()],
            Vehicle::Half(h) => {
                let (front, rear) = h.static_tyre_loads();
                vec![front, rear]
            }
            Vehicle::Full(f) => f.static_tyre_loads().to_vec(),
        }
    }

    /// Names of the masses that may follow a schedule, in the order of `masses()`.
    pub fn mass_names(&self) -> Vec<&'static str> {
        self.parameters()
            .iter()
            .filter(|p| p.schedulable)
            .map(|p| p.name)
            .collect()
    }

    /// The schedulable masses, in `mass_names` order.
    pub fn masses(&self) -> Vec<f64> {
        self.mass_names()
            .iter()
            .map(|n| self.get(n).unwrap_or(f64::NAN))
            .collect()
    }

    /// A copy with the schedulable masses replaced (same order as `mass_names`).
    pub fn with_masses(&self, masses: &[f64]) -> Vehicle {
        let mut car = *self;
        car.set_masses(masses);
        car
    }

    /// The states' names.
    pub fn state_names(&self) -> &'static [&'static str] {
        match self {
            Vehicle::Quarter(_) => QuarterCar::STATES,
            Vehicle::Half(_) => HalfCar::STATES,
            Vehicle::Full(_) => FullCar::STATES,
        }
    }

    /// The names of z1's channels.
    pub fn performance_names(&self) -> &'static [&'static str] {
        match self {
            Vehicle::Quarter(_) => &["body_acceleration"],
            Vehicle::Half(_) => &["heave_acceleration", "pitch_acceleration"],
            Vehicle::Full(_) => &[
                "heave_acceleration",
                "pitch_acceleration",
                "roll_acceleration",
            ],
        }
    }

    /// The names of z2's channels.
    pub fn constraint_names(&self) -> &'static [&'static str] {
        match self {
            Vehicle::Quarter(_) => &["stroke_ratio", "tyre_load_ratio"],
            Vehicle::Half(_) => &[
                "front_stroke_ratio",
                "rear_stroke_ratio",
                "front_tyre_load_ratio",
                "rear_tyre_load_ratio",
            ],
            Vehicle::Full(_) => &[
                "front_left_stroke_ratio",
                "front_right_stroke_ratio",
                "rear_left_stroke_ratio",
                "rear_right_stroke_ratio",
                "front_left_tyre_load_ratio",
                "front_right_tyre_load_ratio",
                "rear_left_tyre_load_ratio",
                "rear_right_tyre_load_ratio",
            ],
        }
    }

    /// The names of u's channels.
    pub fn input_names(&self) -> &'static [&'static str] {
        match self {
            Vehicle::Quarter(_) => &["force"],
            Vehicle::Half(_) => &["front_force", "rear_force"],
            Vehicle::Full(_) => &[
                "front_left_force",
                "front_right_force",
                "rear_left_force",
                "rear_right_force",
            ],
        }
    }
}

/// What the simulator runs: one of the thesis's cars (matrices from physical parameters,
/// masses that may follow a schedule) or a linear plant given by its matrices.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// A built-in car.
    Vehicle(Vehicle),
    /// Shared, so that the runs of a batch do not each copy the matrices.
    Linear(Arc<LinearPlant>),
}

impl From<Vehicle> for Model {
    fn from(v: Vehicle) -> Self {
        Model::Vehicle(v)
    }
}

impl From<LinearPlant> for Model {
    fn from(p: LinearPlant) -> Self {
        Model::Linear(Arc::new(p))
    }
}

impl Model {
    /// Checks the model's parameters or matrices.
    pub fn validate(&self) -> Result<()> {
        match self {
            Model::Vehicle(v) => v.validate(),
            Model::Linear(p) => p.validate(),
        }
    }

    /// The sizes of the model's signals.
    pub fn dims(&self) -> Dims {
        match self {
            Model::Vehicle(v) => v.dims(),
            Model::Linear(p) => p.dims(),
        }
    }

    /// The matrices, after validating the model (`limits` normalise a car's z2; a linear
    /// plant's z2 is normalised already).
    pub fn state_space(&self, limits: &ConstraintLimits) -> Result<StateSpace> {
        match self {
            Model::Vehicle(v) => v.state_space(limits),
            Model::Linear(p) => {
                p.validate()?;
                Ok(p.ss.clone())
            }
        }
    }

    /// What the model's w is.
    pub fn disturbance(&self) -> Disturbance {
        match self {
            Model::Vehicle(v) => v.disturbance(),
            Model::Linear(p) => p.disturbance,
        }
    }

    /// The wheels, in the order of w's channels.
    pub fn wheels(&self) -> Vec<Wheel> {
        match self {
            Model::Vehicle(v) => v.wheels(),
            Model::Linear(p) => p.wheels.clone(),
        }
    }

    /// Names of the masses that may follow a schedule (none for a linear plant).
    pub fn mass_names(&self) -> Vec<&'static str> {
        match self {
            Model::Vehicle(v) => v.mass_names(),
            Model::Linear(_) => Vec::new(),
        }
    }

    /// The schedulable masses, in `mass_names` order.
    pub fn masses(&self) -> Vec<f64> {
        match self {
            Model::Vehicle(v) => v.masses(),
            Model::Linear(_) => Vec::new(),
        }
    }

    /// The states' names.
    pub fn state_names(&self) -> Vec<&str> {
        match self {
            Model::Vehicle(v) => v.state_names().to_vec(),
            Model::Linear(p) => p.names.states.iter().map(String::as_str).collect(),
        }
    }

    /// The names of u's channels.
    pub fn input_names(&self) -> Vec<&str> {
        match self {
            Model::Vehicle(v) => v.input_names().to_vec(),
            Model::Linear(p) => p.names.inputs.iter().map(String::as_str).collect(),
        }
    }

    /// The names of z1's channels.
    pub fn performance_names(&self) -> Vec<&str> {
        match self {
            Model::Vehicle(v) => v.performance_names().to_vec(),
            Model::Linear(p) => p.names.performance.iter().map(String::as_str).collect(),
        }
    }

    /// The names of z2's channels.
    pub fn constraint_names(&self) -> Vec<&str> {
        match self {
            Model::Vehicle(v) => v.constraint_names().to_vec(),
            Model::Linear(p) => p.names.constraints.iter().map(String::as_str).collect(),
        }
    }
}
