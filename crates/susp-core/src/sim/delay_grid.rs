//! The delay d(t) on a run's grid of points: the internal steps' ends t_m = m h for the exact
//! step, and for RK4 also their midpoints (t_m, m = 2 i + 1, the step's t_i + h/2).
//!
//! A sinusoidal delay's sine is not evaluated at each point. The points come in blocks of
//! `TURNS`; the sine and cosine are evaluated at each block's first point (its anchor), and
//! every other point of the block turns them by its offset's angle, tabulated once:
//!
//!   sin(omega (t_a + r dt)) = sin(omega t_a) cos(r omega dt) + cos(omega t_a) sin(r omega dt).
//!
//! Two products and a sum instead of a sine (which took about 90 instructions, a sixth of the
//! quarter car's exact step): the same value to a few units in the last place of 1 (the
//! delay to about 1e-18 s; beyond, both carry the rounding of omega t), and a function of the point alone, so that a run gives the same
//! bits whatever chunks it is advanced in, alone or in any group of lanes, on any stepper.

use super::grid::step_time;
use crate::delay::{Delay, DelayProfile};

/// Points in a block of the sine's grid, turned from the block's first.
const TURNS: u64 = 64;

/// d(t) at the points of a run's grid (see the module).
#[derive(Debug, Clone)]
pub(super) struct DelayGrid {
    delay: Delay,
    h: f64,
    /// Points per internal step: 1 (the step ends) or 2 (and their midpoints).
    per_step: u64,
    sine: Option<SineTurns>,
}

impl DelayGrid {
    /// The grid of `per_step` points (1 or 2) per internal step of length `h`, for `delay`.
    pub fn new(delay: Delay, h: f64, per_step: u64) -> Self {
        debug_assert!(per_step == 1 || per_step == 2, "points per step");
        let sine = match delay.profile {
            DelayProfile::Sinusoidal {
                offset,
                amplitude,
                omega,
                absolute,
            } => Some(SineTurns::new(
                offset,
                amplitude,
                omega,
                absolute,
                h / per_step as f64,
            )),
            _ => None,
        };
        DelayGrid {
            delay,
            h,
            per_step,
            sine,
        }
    }

    /// Whether there is no delay at all.
    pub fn is_zero(&self) -> bool {
        self.delay.is_zero()
    }

    /// The point at the start of internal step `i` (and at the end of step i - 1).
    #[inline(always)]
    pub fn start(&self, i: u64) -> u64 {
        i * self.per_step
    }

    /// t_m: the step's start, or with two points a step, for odd m its start + h/2 (the
    /// very times the stages use).
    #[inline(always)]
    fn time(&self, m: u64) -> f64 {
        let t = step_time(m / self.per_step, self.h);
        if m.is_multiple_of(self.per_step) {
            t
        } else {
            t + 0.5 * self.h
        }
    }

    /// d(t_m).
    #[inline(always)]
    pub fn at(&mut self, m: u64) -> f64 {
        match &mut self.sine {
            Some(sine) => sine.at(m),
            None => self.delay.profile.at(self.time(m)),
        }
    }

    /// d at the points of internal steps `steps` after each one's start (its middle, with two
    /// points a step, then its end) into `out`, as many as it holds.
    #[inline(always)]
    pub fn fill_steps(&mut self, steps: std::ops::Range<u64>, out: &mut [f64]) {
        self.fill(self.start(steps.start) + 1..self.start(steps.end) + 1, out);
    }

    /// d at each of the `points` into `out` (as many as both hold), the profile told apart
    /// once for them all.
    #[inline(always)]
    fn fill(&mut self, points: std::ops::Range<u64>, out: &mut [f64]) {
        match &mut self.sine {
            Some(sine) => sine.fill(points, out),
            None => {
                let grid = &*self;
                let slots = out.iter_mut().zip(points);
                slots.for_each(|(d, m)| *d = grid.delay.profile.at(grid.time(m)));
            }
        }
    }
}

/// A sinusoidal delay offset + amplitude sin(omega t) (|sin| when `absolute`) on points
/// dt apart, t_m = m dt, by blocks of `TURNS` points turned from their first.
#[derive(Debug, Clone)]
struct SineTurns {
    offset: f64,
    amplitude: f64,
    omega: f64,
    absolute: bool,
    dt: f64,
    /// cos and sin of r omega dt, the turn from a block's first point to its r-th.
    cos: Box<[f64; TURNS as usize]>,
    sin: Box<[f64; TURNS as usize]>,
    /// The block whose first point's sin and cos are kept (u64::MAX: none yet).
    block: u64,
    anchor: (f64, f64),
}

impl SineTurns {
    fn new(offset: f64, amplitude: f64, omega: f64, absolute: bool, dt: f64) -> Self {
        let angle = |r: usize| omega * (r as f64 * dt);
        SineTurns {
            offset,
            amplitude,
            omega,
            absolute,
            dt,
            cos: Box::new(std::array::from_fn(|r| angle(r).cos())),
            sin: Box::new(std::array::from_fn(|r| angle(r).sin())),
            block: u64::MAX,
            anchor: (0.0, 1.0),
        }
    }

    /// d(t_m).
    #[inline(always)]
    fn at(&mut self, m: u64) -> f64 {
        let (block, r) = (m / TURNS, (m % TURNS) as usize);
        if block != self.block {
            self.anchor_at(block);
        }
        self.value(self.anchor.0 * self.cos[r] + self.anchor.1 * self.sin[r])
    }

    /// The delay of a sine's value.
    #[inline(always)]
    fn value(&self, sine: f64) -> f64 {
        self.offset + self.amplitude * if self.absolute { sine.abs() } else { sine }
    }

    /// d at each of the `points` into `out` (as many as both hold), as `at`: each block's
    /// points in one loop, which the compiler turns into vector operations.
    #[inline(always)]
    fn fill(&mut self, points: std::ops::Range<u64>, out: &mut [f64]) {
        let count = out.len().min((points.end - points.start) as usize);
        let (mut m, mut k) = (points.start, 0);
        while k < count {
            let (block, r) = (m / TURNS, (m % TURNS) as usize);
            if block != self.block {
                self.anchor_at(block);
            }
            let len = (TURNS as usize - r).min(count - k);
            let (sin_a, cos_a) = self.anchor;
            let turns = self.cos[r..r + len].iter().zip(&self.sin[r..r + len]);
            for (d, (c, s)) in out[k..k + len].iter_mut().zip(turns) {
                *d = self.value(sin_a * c + cos_a * s);
            }
            (m, k) = (m + len as u64, k + len);
        }
    }

    /// Evaluates the sine and cosine at `block`'s first point.
    #[inline(never)]
    fn anchor_at(&mut self, block: u64) {
        let t = step_time(block * TURNS, self.dt);
        self.anchor = (self.omega * t).sin_cos();
        self.block = block;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn delay(profile: &DelayProfile) -> Delay {
        Delay::new(profile.clone(), None, 1e4, 1e-3).unwrap()
    }

    fn thesis_delay() -> DelayProfile {
        DelayProfile::Sinusoidal {
            offset: 1e-3,
            amplitude: 4e-3,
            omega: 1.0,
            absolute: true,
        }
    }

    #[test]
    fn the_turned_sine_is_the_sine_to_rounding() {
        let h = 1e-3;
        for per_step in [1, 2] {
            let profile = thesis_delay();
            let mut grid = DelayGrid::new(delay(&profile), h, per_step);
            for m in (0..400_000).chain(1_000_000_000..1_000_000_300) {
                let t = grid.time(m);
                let (d, direct) = (grid.at(m), profile.at(t));
                // a few units in the last place of 1, and of omega t (the rounding of t,
                // which the direct evaluation has as well), times the amplitude
                let tol = 4e-3 * f64::EPSILON * (8.0 + 2.0 * t);
                assert!((d - direct).abs() <= tol, "point {m}: {d} and {direct}");
            }
        }
    }

    #[test]
    fn a_point_has_one_value_whatever_came_before() {
        let profile = thesis_delay();
        let mut ahead = DelayGrid::new(delay(&profile), 1e-3, 2);
        let mut values = [0.0; 300];
        ahead.fill(1000..1300, &mut values);
        let mut back = DelayGrid::new(delay(&profile), 1e-3, 2);
        for k in (0..values.len()).rev() {
            let m = 1000 + k as u64;
            let mut fresh = DelayGrid::new(delay(&profile), 1e-3, 2);
            assert_eq!(fresh.at(m).to_bits(), values[k].to_bits(), "point {m}");
            assert_eq!(back.at(m).to_bits(), values[k].to_bits(), "point {m}");
        }
    }

    #[test]
    fn other_profiles_are_evaluated_at_the_stage_times() {
        let profile = DelayProfile::Constant(3e-3);
        let mut grid = DelayGrid::new(delay(&profile), 1e-3, 2);
        assert_eq!(grid.at(7), 3e-3);
        assert_eq!(grid.time(7), 3.0 * 1e-3 + 0.5 * 1e-3);
        assert_eq!(grid.time(6), 3.0 * 1e-3);
        assert_eq!(grid.start(3), 6);
    }
}
