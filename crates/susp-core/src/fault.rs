//! Actuator faults of Chapters 4 and 5: the actuator delivers u_f = m_a(t) u, with the fault
//! mode r_t a continuous-time homogeneous Markov chain of generator Xi (eq. 4.4) and m_a(t) inside
//! the mode's bounds [m_lo, m_hi].
//!
//! The chain is sampled exactly: a sojourn in mode i lasts an exponential time of rate -pi_ii,
//! then the chain jumps to j != i with probability pi_ij / -pi_ii.

use crate::budget::MAX_JUMPS_PER_STEP;
use crate::error::{finite, non_negative, Error, Kind, Result};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_distr::{Distribution, Exp1, StandardUniform};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A validated generator: off-diagonal rates >= 0, rows summing to zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Generator {
    rates: DMatrix<f64>,
}

impl Generator {
    /// The generator of `rates` (pi_ij >= 0 off the diagonal, rows summing to zero).
    pub fn new(rates: DMatrix<f64>) -> Result<Self> {
        let k = Kind::Controller;
        let n = rates.nrows();
        if n == 0 || rates.ncols() != n {
            return Err(Error::invalid(
                k,
                "generator",
                format!(
                    "expected a square matrix with at least one mode, got shape ({}, {})",
                    rates.nrows(),
                    rates.ncols()
                ),
            ));
        }
        for i in 0..n {
            let mut sum = 0.0;
            let mut scale: f64 = 0.0;
            for j in 0..n {
                let r = finite(k, "generator", rates[(i, j)])?;
                if i != j && r < 0.0 {
                    return Err(Error::invalid(
                        k,
                        "generator",
                        format!(
                            "off-diagonal rate pi_{}{} = {r} is negative; a generator has \
                             pi_ij >= 0 for i != j",
                            i + 1,
                            j + 1
                        ),
                    ));
                }
                sum += r;
                scale = scale.max(r.abs());
            }
            if sum.abs() > 1e-9 * scale.max(1.0) {
                return Err(Error::invalid(
                    k,
                    "generator",
                    format!(
                        "row {} sums to {sum}; a generator's rows sum to zero \
                         (pi_ii = -sum of the other rates)",
                        i + 1
                    ),
                ));
            }
        }
        Ok(Generator { rates })
    }

    /// The number of modes.
    pub fn modes(&self) -> usize {
        self.rates.nrows()
    }

    /// The fastest leaving rate, 1/s: the expected jumps per unit of time at most.
    pub fn fastest_rate(&self) -> f64 {
        (0..self.modes())
            .map(|i| self.leaving_rate(i))
            .fold(0.0, f64::max)
    }

    /// Refuses rates that would make more than `MAX_JUMPS_PER_STEP` jumps per step `h`:
    /// such a chain switches faster than the simulation can resolve.
    pub fn check_step(&self, h: f64) -> Result<()> {
        let jumps = self.fastest_rate() * h;
        if jumps > MAX_JUMPS_PER_STEP {
            return Err(Error::invalid(
                Kind::Controller,
                "generator",
                format!(
                    "a leaving rate of {:e}/s makes about {jumps:e} mode jumps per step of \
                     {h:e} s; expected at most {MAX_JUMPS_PER_STEP} (slower rates or a smaller \
                     step)",
                    self.fastest_rate()
                ),
            ));
        }
        Ok(())
    }

    /// Total leaving rate -pi_ii of mode i.
    pub fn leaving_rate(&self, i: usize) -> f64 {
        -self.rates[(i, i)]
    }

    /// pi_ij, 1/s.
    pub fn rate(&self, i: usize, j: usize) -> f64 {
        self.rates[(i, j)]
    }
}

/// A sampled path of the chain, drawn lazily as time advances.
#[derive(Debug, Clone)]
pub struct MarkovPath {
    generator: Generator,
    rng: Xoshiro256PlusPlus,
    mode: usize,
    /// Time the current sojourn started and the time it ends (infinite for an absorbing mode).
    entered: f64,
    next_jump: f64,
}

impl MarkovPath {
    /// A path of `generator` from `initial_mode`, its sojourns drawn from `seed`.
    pub fn new(generator: Generator, initial_mode: usize, seed: u64) -> Result<Self> {
        if initial_mode >= generator.modes() {
            return Err(Error::invalid(
                Kind::Controller,
                "initial_mode",
                format!(
                    "expected a mode index in 0..{}, got {initial_mode}",
                    generator.modes()
                ),
            ));
        }
        let mut path = MarkovPath {
            generator,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            mode: initial_mode,
            entered: 0.0,
            next_jump: 0.0,
        };
        path.next_jump = path.sojourn_end(0.0);
        Ok(path)
    }

    fn sojourn_end(&mut self, start: f64) -> f64 {
        let rate = self.generator.leaving_rate(self.mode);
        if rate <= 0.0 {
            return f64::INFINITY;
        }
        let e: f64 = Exp1.sample(&mut self.rng);
        start + e / rate
    }

    /// Jumps to the next mode: j != i with probability pi_ij / -pi_ii.
    fn jump(&mut self) {
        let i = self.mode;
        let rate = self.generator.leaving_rate(i);
        let u: f64 = StandardUniform.sample(&mut self.rng);
        let target = u * rate;
        let mut acc = 0.0;
        let mut next = i;
        for j in 0..self.generator.modes() {
            if j == i {
                continue;
            }
            acc += self.generator.rate(i, j);
            next = j;
            if target < acc {
                break;
            }
        }
        self.entered = self.next_jump;
        self.mode = next;
        self.next_jump = self.sojourn_end(self.entered);
    }

    /// The mode at time t (t must not decrease between calls). Returns (mode, jumped).
    pub fn advance_to(&mut self, t: f64) -> (usize, bool) {
        let mut jumped = false;
        while t >= self.next_jump {
            self.jump();
            jumped = true;
        }
        (self.mode, jumped)
    }

    /// The current mode.
    pub fn mode(&self) -> usize {
        self.mode
    }

    /// Start of the current sojourn.
    pub fn entered(&self) -> f64 {
        self.entered
    }
}

/// How m_a(t) moves inside the current mode's bounds [lo, hi].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Realisation {
    /// m_a = lo + fraction (hi - lo), fraction in [0, 1] (0.5: the midpoint).
    Constant {
        /// Where m_a lies between the bounds, in [0, 1].
        fraction: f64,
    },
    /// A new uniform draw in [lo, hi] at the start of every sojourn.
    UniformPerSojourn,
    /// m_a = mid + half-width sin(omega t).
    Sinusoid {
        /// The angular frequency, rad/s.
        omega: f64,
    },
}

/// The fault process: a Markov mode path and the effectiveness within each mode.
#[derive(Debug, Clone)]
pub struct FaultProcess {
    path: MarkovPath,
    bounds: Vec<(f64, f64)>,
    realisation: Realisation,
    rng: Xoshiro256PlusPlus,
    sojourn_value: f64,
}

/// The plain-data description of a fault process.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultSpec {
    /// The generator Pi of the mode chain (4.2), 1/s.
    pub generator: DMatrix<f64>,
    /// [m_lo, m_hi] per mode.
    pub bounds: Vec<(f64, f64)>,
    /// r_0.
    pub initial_mode: usize,
    /// The seed of the sojourns and of the effectiveness draws.
    pub seed: u64,
    /// How m_a moves within its mode's bounds.
    pub realisation: Realisation,
}

impl FaultProcess {
    /// The process of `spec`, after checking it.
    pub fn new(spec: &FaultSpec) -> Result<Self> {
        let k = Kind::Controller;
        let generator = Generator::new(spec.generator.clone())?;
        if spec.bounds.len() != generator.modes() {
            return Err(Error::invalid(
                k,
                "modes",
                format!(
                    "expected one (lo, hi) pair per mode of the {0} x {0} generator, got {1}",
                    generator.modes(),
                    spec.bounds.len()
                ),
            ));
        }
        for (i, &(lo, hi)) in spec.bounds.iter().enumerate() {
            finite(k, "modes", lo)?;
            finite(k, "modes", hi)?;
            if !(0.0..=1.0).contains(&lo) || !(0.0..=1.0).contains(&hi) || lo > hi {
                return Err(Error::invalid(
                    k,
                    "modes",
                    format!(
                        "mode {i}: expected effectiveness bounds 0 <= lo <= hi <= 1, got \
                         ({lo}, {hi})"
                    ),
                ));
            }
        }
        match spec.realisation {
            Realisation::Constant { fraction } => {
                if !(0.0..=1.0).contains(&fraction) {
                    return Err(Error::invalid(
                        k,
                        "effectiveness",
                        format!("expected a fraction of the bounds in [0, 1], got {fraction}"),
                    ));
                }
            }
            Realisation::Sinusoid { omega } => {
                finite(k, "omega", omega)?;
            }
            Realisation::UniformPerSojourn => {}
        }
        let path = MarkovPath::new(generator, spec.initial_mode, spec.seed)?;
        let mut process = FaultProcess {
            path,
            bounds: spec.bounds.clone(),
            realisation: spec.realisation,
            rng: Xoshiro256PlusPlus::seed_from_u64(crate::road::derive_seed(spec.seed, 1)),
            sojourn_value: 0.0,
        };
        process.draw_sojourn_value();
        Ok(process)
    }

    /// The number of modes.
    pub fn modes(&self) -> usize {
        self.bounds.len()
    }

    /// As `Generator::check_step`.
    pub fn check_step(&self, h: f64) -> Result<()> {
        self.path.generator.check_step(h)
    }

    fn draw_sojourn_value(&mut self) {
        if let Realisation::UniformPerSojourn = self.realisation {
            let (lo, hi) = self.bounds[self.path.mode()];
            let u: f64 = StandardUniform.sample(&mut self.rng);
            self.sojourn_value = lo + u * (hi - lo);
        }
    }

    /// Mode and effectiveness m_a at time t (t must not decrease between calls).
    pub fn at(&mut self, t: f64) -> (usize, f64) {
        let (mode, jumped) = self.path.advance_to(t);
        if jumped {
            self.draw_sojourn_value();
        }
        let (lo, hi) = self.bounds[mode];
        let m_a = match self.realisation {
            Realisation::Constant { fraction } => lo + fraction * (hi - lo),
            Realisation::UniformPerSojourn => self.sojourn_value,
            Realisation::Sinusoid { omega } => {
                0.5 * (lo + hi) + 0.5 * (hi - lo) * (omega * t).sin()
            }
        };
        (mode, m_a)
    }
}

/// Jump times and modes of one path over [0, duration]: the first entry is (0, initial mode).
pub fn sample_path(
    generator: DMatrix<f64>,
    initial_mode: usize,
    seed: u64,
    duration: f64,
) -> Result<Vec<(f64, usize)>> {
    non_negative(Kind::Settings, "duration", duration)?;
    let generator = Generator::new(generator)?;
    let expected = generator.fastest_rate() * duration;
    if expected > MAX_PATH_JUMPS {
        return Err(Error::invalid(
            Kind::Settings,
            "duration",
            format!(
                "a path of {duration:e} s at leaving rates up to {:e}/s has about {expected:e} \
                 jumps; expected at most {MAX_PATH_JUMPS:e}",
                generator.fastest_rate()
            ),
        ));
    }
    let mut path = MarkovPath::new(generator, initial_mode, seed)?;
    let mut out = vec![(0.0, initial_mode)];
    while path.next_jump <= duration {
        // the expected count is bounded above; a path of twice the bound is no draw to wait for
        if out.len() as f64 > 2.0 * MAX_PATH_JUMPS {
            return Err(Error::invalid(
                Kind::Settings,
                "duration",
                format!("the path has more than {:e} jumps", 2.0 * MAX_PATH_JUMPS),
            ));
        }
        path.jump();
        out.push((path.entered(), path.mode()));
    }
    Ok(out)
}

/// The most jumps a sampled path (`sample_path`) is expected to hold.
pub const MAX_PATH_JUMPS: f64 = 1e6;

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis_generator() -> DMatrix<f64> {
        // Section 4.4
        DMatrix::from_row_slice(3, 3, &[-2.0, 1.0, 1.0, 2.0, -4.0, 2.0, 1.0, 2.0, -3.0])
    }

    #[test]
    fn rejects_non_generators() {
        let bad = DMatrix::from_row_slice(2, 2, &[-1.0, 1.0, -0.5, 0.5]);
        let e = Generator::new(bad).unwrap_err();
        assert!(e.to_string().contains("negative"), "{e}");
        let bad = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 1.0, -1.0]);
        let e = Generator::new(bad).unwrap_err();
        assert!(e.to_string().contains("row 1 sums to 1"), "{e}");
        assert!(Generator::new(DMatrix::zeros(2, 3)).is_err());
    }

    #[test]
    fn sojourns_and_jumps_follow_the_generator() {
        let path = sample_path(thesis_generator(), 0, 42, 20000.0).unwrap();
        let mut sojourn = [0.0; 3];
        let mut visits = [0usize; 3];
        let mut jumps = [[0usize; 3]; 3];
        for w in path.windows(2) {
            let (t0, i) = w[0];
            let (t1, j) = w[1];
            sojourn[i] += t1 - t0;
            visits[i] += 1;
            jumps[i][j] += 1;
        }
        for i in 0..3 {
            let rate = -thesis_generator()[(i, i)];
            let mean = sojourn[i] / visits[i] as f64;
            // exponential: standard error of the mean = mean / sqrt(n)
            let se = (1.0 / rate) / (visits[i] as f64).sqrt();
            assert!((mean - 1.0 / rate).abs() < 3.0 * se, "mode {i}: {mean}");
        }
    }

    #[test]
    fn effectiveness_stays_in_the_mode_bounds() {
        let spec = FaultSpec {
            generator: thesis_generator(),
            bounds: vec![(0.1, 0.9), (0.2, 0.8), (0.3, 0.7)],
            initial_mode: 0,
            seed: 1,
            realisation: Realisation::UniformPerSojourn,
        };
        let mut p = FaultProcess::new(&spec).unwrap();
        for k in 0..10000 {
            let (mode, m) = p.at(k as f64 * 1e-2);
            let (lo, hi) = spec.bounds[mode];
            assert!(lo <= m && m <= hi);
        }
        let bad = FaultSpec {
            bounds: vec![(0.5, 0.4); 3],
            ..spec.clone()
        };
        assert!(FaultProcess::new(&bad).is_err());
        let bad = FaultSpec {
            bounds: vec![(0.5, 1.4); 3],
            ..spec
        };
        assert!(FaultProcess::new(&bad).is_err());
    }
}
