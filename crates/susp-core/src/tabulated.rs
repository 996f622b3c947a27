//! A signal given by samples, read by linear interpolation (delays, mass schedules).

use crate::error::{all_finite, Error, Kind, Result};

#[derive(Debug, Clone, PartialEq)]
pub struct Tabulated {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Tabulated {
    /// `t` strictly increasing, same length as `y`, at least two samples, all finite.
    pub fn new(kind: Kind, argument: &str, t: Vec<f64>, y: Vec<f64>) -> Result<Self> {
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
        all_finite(kind, &format!("{argument} times"), &t)?;
        all_finite(kind, &format!("{argument} values"), &y)?;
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
        Ok(Tabulated { t, y })
    }

    pub fn start(&self) -> f64 {
        self.t[0]
    }

    pub fn end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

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
        let j = self.t.partition_point(|&s| s <= t) - 1;
        let (t0, t1) = (self.t[j], self.t[j + 1]);
        let s = (t - t0) / (t1 - t0);
        self.y[j] + s * (self.y[j + 1] - self.y[j])
    }

    /// Checks that the samples span exactly the run [0, duration] (to half a step).
    pub fn check_covers(
        &self,
        kind: Kind,
        argument: &str,
        duration: f64,
        tolerance: f64,
    ) -> Result<()> {
        let (a, b) = (self.start(), self.end());
        if (a - 0.0).abs() > tolerance || (b - duration).abs() > tolerance {
            return Err(Error::invalid(
                kind,
                argument,
                format!(
                    "samples span [{a}, {b}] s but the run spans [0, {duration}] s; \
                     give samples from 0 to the duration"
                ),
            ));
        }
        Ok(())
    }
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
    fn rejects_bad_samples() {
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0, 0.0], vec![1.0, 1.0]).is_err());
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0], vec![1.0]).is_err());
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0, 1.0], vec![1.0]).is_err());
        assert!(Tabulated::new(Kind::Delay, "d", vec![0.0, 1.0], vec![1.0, f64::NAN]).is_err());
    }
}
