//! A signal given by samples, read by linear interpolation (delays, mass schedules).

use crate::error::{all_finite, Error, Kind, Result};

#[derive(Debug, Clone, PartialEq)]
/// Samples (t_k, y_k), t strictly increasing, read by linear interpolation.
pub struct Tabulated {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Intervals per second were the samples evenly spaced: `segment`'s first guess.
    rate: f64,
}

impl Tabulated {
    /// `t` strictly increasing, same length as `y`, at least two samples, all finite.
    pub fn new(kind: Kind, argument: &str, t: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        Self::check(kind, argument, &t, &y)?;
        let rate = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
        Ok(Tabulated { t, y, rate })
    }

    /// Checks samples as `new` does, without copying them.
    pub fn check(kind: Kind, argument: &str, t: &[f64], y: &[f64]) -> Result<()> {
        if t.len() != y.len() {
            return Err(Error::invalid(
                kind,
                argument,
                format!(
                    "times and values must have the same length, got {} and {}",
                    t.len(),
                    y.len()
                ),
            ));
        }
        if t.len() < 2 {
            return Err(Error::invalid(
                kind,
                argument,
                "expected at least two samples",
            ));
        }
        all_finite(kind, &format!("{argument} times"), t)?;
        all_finite(kind, &format!("{argument} values"), y)?;
        if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                kind,
                argument,
                format!(
                    "times must be strictly increasing, t[{}] >= t[{}]",
                    i,
                    i + 1
                ),
            ));
        }
        Ok(())
    }

    /// The first sample time, s.
    pub fn start(&self) -> f64 {
        self.t[0]
    }

    /// The last sample time, s.
    pub fn end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// The sampled values.
    pub fn values(&self) -> &[f64] {
        &self.y
    }

    /// Linear interpolation; constant beyond the ends.
    pub fn value(&self, t: f64) -> f64 {
        let n = self.t.len();
        if t <= self.t[0] {
            return self.y[0];
        }
        if t >= self.t[n - 1] {
            return self.y[n - 1];
        }
        let j = self.segment(t);
        let (t0, t1) = (self.t[j], self.t[j + 1]);
        let s = (t - t0) / (t1 - t0);
        self.y[j] + s * (self.y[j + 1] - self.y[j])
    }

    /// The last j with t_j <= t, for t_0 < t < t_n: found in a few comparisons from the guess
    /// of evenly spaced samples (a delay or schedule given per step), by bisection when the
    /// guess is far off.
    #[inline]
    fn segment(&self, t: f64) -> usize {
        let last = self.t.len() - 2;
        let mut j = (((t - self.t[0]) * self.rate) as usize).min(last);
        for _ in 0..4 {
            // t_0 < t keeps j >= 1 when stepping down, t < t_n keeps j + 1 <= last stepping up
            if self.t[j] > t {
                j -= 1;
            } else if self.t[j + 1] <= t {
                j += 1;
            } else {
                return j;
            }
        }
        self.t.partition_point(|&s| s <= t) - 1
    }

    /// Checks that the samples span the run [0, duration]: the first at 0, the last at or
    /// after the duration (to `tolerance`, half a step); samples beyond the run are legitimate
    /// (a measured signal longer than the run) and not read.
    pub fn check_covers(
        &self,
        kind: Kind,
        argument: &str,
        duration: f64,
        tolerance: f64,
    ) -> Result<()> {
        covers(kind, argument, &self.t, duration, tolerance)
    }
}

/// Checks that the sample times `t` (strictly increasing) span [0, duration] to `tolerance`:
/// see `Tabulated::check_covers`.
pub fn covers(kind: Kind, argument: &str, t: &[f64], duration: f64, tolerance: f64) -> Result<()> {
    let (a, b) = (t[0], t[t.len() - 1]);
    if a.abs() > tolerance || b < duration - tolerance {
        return Err(Error::invalid(
            kind,
            argument,
            format!(
                "samples span [{a}, {b}] s but the run spans [0, {duration}] s; \
                 give samples from 0 to at least the duration"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_linearly_and_holds_the_ends() {
        let s = Tabulated::new(Kind::Delay, "d", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 0.0]).unwrap();
        assert_eq!(s.value(-1.0), 0.0);
        assert_eq!(s.value(0.5), 1.0);
        assert_eq!(s.value(2.0), 1.0);
        assert_eq!(s.value(1.0), 2.0);
        assert_eq!(s.value(5.0), 0.0);
    }

    #[test]
    fn finds_the_segment_bisection_finds() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        // evenly spaced as numpy's linspace gives them, jittered, and far from even
        let even: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-3).collect();
        let jittered: Vec<f64> = (0..=1000)
            .map(|i| i as f64 * 1e-3 + rng.random_range(-3e-4..3e-4))
            .collect();
        let uneven: Vec<f64> = (0..200).map(|i| (i as f64 / 199.0).powi(3)).collect();
        for t in [even, jittered, uneven] {
            let y = vec![0.0; t.len()];
            let s = Tabulated::new(Kind::Delay, "d", t.clone(), y).unwrap();
            let queries = (0..5000)
                .map(|_| rng.random_range(s.start()..s.end()))
                .chain(t[1..t.len() - 1].iter().copied())
                .filter(|&q| q > s.start() && q < s.end());
            for q in queries {
                assert_eq!(s.segment(q), t.partition_point(|&v| v <= q) - 1, "at {q}");
            }
        }
    }

    #[test]
    fn rejects_bad_samples() {
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0, 0.0], vec![1.0, 1.0]).is_err());
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0], vec![1.0]).is_err());
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0, 1.0], vec![1.0]).is_err());
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0, 1.0], vec![1.0, f64::NAN]).is_err());
    }
}
