//! T-S fuzzy blending of Chapters 5 and 6: sector-nonlinearity memberships of the premise
//! variables xi = 1/m and the rule weights h_i, products of memberships (Tables 5.1 and 6.1).
//!
//! For a premise mass m in [m_min, m_max], with xi_hat = 1/m_min and xi_check = 1/m_max:
//!   M1 = (1/m - xi_check) / (xi_hat - xi_check),  M2 = (xi_hat - 1/m) / (xi_hat - xi_check),
//! so 1/m = M1 xi_hat + M2 xi_check exactly. Membership index 0 is M1 (the vertex at m_min),
//! index 1 is M2 (the vertex at m_max).

use crate::error::{positive, Error, Kind, Result};

/// One premise: which schedulable mass (index into `Model::mass_names`) and its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Premise {
    /// The index of the mass in `Model::mass_names`.
    pub mass: usize,
    /// The premise's smallest value, kg.
    pub min: f64,
    /// Its largest value, kg.
    pub max: f64,
}

/// Premises and rules: rule r takes membership `rules[r][p]` (0 or 1) of premise p.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleBase {
    /// The premise variables.
    pub premises: Vec<Premise>,
    /// Per rule, which end (0: min, 1: max) of each premise it takes.
    pub rules: Vec<Vec<u8>>,
    /// Clamp a mass outside its range to the range instead of rejecting it.
    pub clamp: bool,
}

impl RuleBase {
    /// Checks the premises against a plant with `mass_count` schedulable masses, and the rules.
    pub fn validate(&self, mass_count: usize) -> Result<()> {
        let k = Kind::Controller;
        if self.premises.is_empty() {
            return Err(Error::invalid(
                k,
                "premises",
                "expected at least one premise",
            ));
        }
        for (p, prem) in self.premises.iter().enumerate() {
            if prem.mass >= mass_count {
                return Err(Error::invalid(
                    k,
                    "premises",
                    format!("premise {p} names mass {} of {mass_count}", prem.mass),
                ));
            }
            positive(k, "premise range min", prem.min)?;
            positive(k, "premise range max", prem.max)?;
            if prem.min >= prem.max {
                return Err(Error::invalid(
                    k,
                    "premise range",
                    format!(
                        "premise {p}: expected min < max, got [{}, {}]",
                        prem.min, prem.max
                    ),
                ));
            }
        }
        if self.rules.is_empty() {
            return Err(Error::invalid(k, "rules", "expected at least one rule"));
        }
        for (r, rule) in self.rules.iter().enumerate() {
            if rule.len() != self.premises.len() || rule.iter().any(|&m| m > 1) {
                return Err(Error::invalid(
                    k,
                    "rules",
                    format!(
                        "rule {r}: expected one membership index (0 or 1) per premise ({}), \
                         got {rule:?}",
                        self.premises.len()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The number of rules.
    pub fn rule_count(&self) -> usize {
        self.rules.len()
    }

    /// Checks a mass history stays inside the premise ranges (unless clamping).
    pub fn check_range(&self, p: usize, lo: f64, hi: f64) -> Result<()> {
        let prem = &self.premises[p];
        let tol = 1e-9 * prem.max;
        if !self.clamp && (lo < prem.min - tol || hi > prem.max + tol) {
            return Err(Error::invalid(
                Kind::Controller,
                "premise range",
                format!(
                    "the premise mass takes values in [{lo}, {hi}] outside its range [{}, {}]; \
                     widen the range or ask for clamping",
                    prem.min, prem.max
                ),
            ));
        }
        Ok(())
    }

    /// Memberships (M1, M2) of premise p at mass m.
    pub fn memberships(&self, p: usize, m: f64) -> (f64, f64) {
        let prem = &self.premises[p];
        let (hat, check) = (1.0 / prem.min, 1.0 / prem.max);
        let m1 = ((1.0 / m - check) / (hat - check)).clamp(0.0, 1.0);
        (m1, 1.0 - m1)
    }

    /// Rule weights h_r at the vehicle masses `masses`, written to `h`.
    pub fn weights(&self, masses: &[f64], h: &mut [f64]) {
        // each premise's memberships once, not once per rule (up to 8 premises on the stack)
        let mut at = [(0.0, 0.0); 8];
        let cached = self.premises.len() <= at.len();
        if cached {
            for (p, m) in at.iter_mut().enumerate().take(self.premises.len()) {
                *m = self.memberships(p, masses[self.premises[p].mass]);
            }
        }
        for (hr, rule) in h.iter_mut().zip(&self.rules) {
            let mut w = 1.0;
            for (p, &which) in rule.iter().enumerate() {
                let (m1, m2) = if cached {
                    at[p]
                } else {
                    self.memberships(p, masses[self.premises[p].mass])
                };
                w *= if which == 0 { m1 } else { m2 };
            }
            *hr = w;
        }
    }

    /// The masses of rule r's vertex (m_min for membership 0, m_max for 1), over `nominal`.
    pub fn vertex_masses(&self, r: usize, nominal: &[f64]) -> Vec<f64> {
        let mut m = nominal.to_vec();
        for (p, &which) in self.rules[r].iter().enumerate() {
            let prem = &self.premises[p];
            m[prem.mass] = if which == 0 { prem.min } else { prem.max };
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 5.1 on the Section 5.5 ranges.
    fn table_5_1() -> RuleBase {
        RuleBase {
            premises: vec![
                Premise {
                    mass: 0,
                    min: 873.0,
                    max: 1073.0,
                },
                Premise {
                    mass: 1,
                    min: 104.0,
                    max: 124.0,
                },
            ],
            rules: vec![vec![0, 0], vec![0, 1], vec![1, 0], vec![1, 1]],
            clamp: false,
        }
    }

    #[test]
    fn weights_are_a_partition_and_reconstruct_one_over_m() {
        let rb = table_5_1();
        rb.validate(2).unwrap();
        let mut h = [0.0; 4];
        for k in 0..=200 {
            let m_s = 873.0 + k as f64;
            let m_u = 104.0 + 0.1 * k as f64;
            rb.weights(&[m_s, m_u], &mut h);
            assert!(h.iter().all(|w| (0.0..=1.0).contains(w)));
            assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // sum_r h_r / m_s(vertex r) = 1 / m_s
            let blended: f64 = (0..4)
                .map(|r| h[r] / rb.vertex_masses(r, &[0.0, 0.0])[0])
                .sum();
            assert!((blended - 1.0 / m_s).abs() < 1e-12 / m_s);
        }
    }

    #[test]
    fn bad_rule_bases_are_rejected() {
        let mut rb = table_5_1();
        rb.premises[0].min = 2000.0;
        assert!(rb.validate(2).is_err());
        let mut rb = table_5_1();
        rb.rules[2] = vec![0, 2];
        assert!(rb.validate(2).is_err());
        let rb = table_5_1();
        assert!(rb.check_range(0, 800.0, 900.0).is_err());
        assert!(rb.check_range(0, 900.0, 1000.0).is_ok());
    }
}
