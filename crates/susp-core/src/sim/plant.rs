//! The plant as the stepper sees it: matrices re-evaluated at each stage when a mass follows a
//! schedule, and the current masses (the fuzzy laws' premise variables).

use super::{PlantSpec, Settings};
use crate::error::{Error, Kind, Result};
use crate::model::{ConstraintLimits, Model, StateSpace};
use crate::schedule::Schedule;

#[derive(Debug, Clone)]
pub(super) struct Plant {
    /// The model, a car's masses at the last evaluated time.
    pub model: Model,
    schedules: Vec<Schedule>,
    limits: ConstraintLimits,
    pub ss: StateSpace,
    masses: [f64; 3],
    mass_count: usize,
    /// The time the matrices were last evaluated at (RK4's two midpoint stages share it).
    evaluated_at: f64,
}

impl Plant {
    pub fn new(spec: &PlantSpec, settings: &Settings) -> Result<Self> {
        let names = spec.model.mass_names();
        let ss = spec.model.state_space(&spec.limits)?;
        let mut schedules = Vec::new();
        if !spec.masses.is_empty() {
            if spec.masses.len() != names.len() {
                return Err(wrong_schedule_count(&names, spec.masses.len()));
            }
            for (s, name) in spec.masses.iter().zip(&names) {
                s.validate(name, settings.duration, 0.5 * settings.dt)?;
            }
            spec.check_masses()?;
            if spec.masses.iter().any(|s| !s.is_constant()) {
                schedules = spec.masses.clone();
            }
        }
        let mass_count = names.len();
        let mut plant = Plant {
            model: spec.model.clone(),
            schedules,
            limits: spec.limits,
            ss,
            masses: [0.0; 3],
            mass_count,
            evaluated_at: f64::NAN,
        };
        if let Model::Vehicle(v) = &mut plant.model {
            if !spec.masses.is_empty() {
                let start: Vec<f64> = spec.masses.iter().map(|s| s.value(0.0)).collect();
                v.set_masses(&start);
                v.fill(&plant.limits, &mut plant.ss);
            }
        }
        plant.masses[..mass_count].copy_from_slice(&plant.model.masses());
        Ok(plant)
    }

    /// Smallest and largest value of each schedulable mass over the run.
    pub fn mass_ranges(spec: &PlantSpec) -> Vec<(f64, f64)> {
        if spec.masses.is_empty() {
            spec.model.masses().iter().map(|m| (*m, *m)).collect()
        } else {
            spec.masses.iter().map(Schedule::range).collect()
        }
    }

    /// Re-evaluates the matrices at time t when a mass follows a schedule.
    pub fn at(&mut self, t: f64) {
        if self.schedules.is_empty() || t == self.evaluated_at {
            return;
        }
        self.evaluated_at = t;
        for (m, s) in self.masses.iter_mut().zip(&self.schedules) {
            *m = s.value(t);
        }
        if let Model::Vehicle(v) = &mut self.model {
            v.set_masses(&self.masses[..self.mass_count]);
            v.refill(&self.limits, &mut self.ss);
        }
    }

    /// Whether the matrices stay fixed over the run (no mass follows a schedule).
    pub fn is_time_invariant(&self) -> bool {
        self.schedules.is_empty()
    }

    /// The masses at the last evaluated time, in `Model::mass_names` order.
    pub fn masses(&self) -> &[f64] {
        &self.masses[..self.mass_count]
    }

    pub fn limits(&self) -> &ConstraintLimits {
        &self.limits
    }
}

fn wrong_schedule_count(names: &[&str], got: usize) -> Error {
    let message = if names.is_empty() {
        format!("a linear plant has no masses to schedule, got {got} schedules")
    } else {
        format!(
            "expected {} schedules ({}), got {got}",
            names.len(),
            names.join(", ")
        )
    };
    Error::invalid(Kind::Model, "masses", message)
}
