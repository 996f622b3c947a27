//! A frequency weighting streamed over one performance output: the ISO 2631-1 W_k weighted
//! RMS of a vertical acceleration without storing its trace.
//!
//! The weighting is a cascade of second-order sections applied to the output-grid samples,
//! each in the transposed direct form II of scipy's `sosfilt` (same operations, same order):
//!
//! ```text
//! y = b0 x + z0,   z0 <- b1 x - a1 y + z1,   z1 <- b2 x - a2 y
//! ```
//!
//! and its output's square is integrated by the trapezoid rule on the output grid, as every
//! other channel's ([`super::ChannelStats`]).

use super::ChannelStats;
use crate::error::{Error, Kind, Result};

/// A weighting of one performance output by second-order sections (a digital filter at the
/// run's output step, as scipy's `tf2sos` of the bilinear transform gives it).
#[derive(Debug, Clone, PartialEq)]
pub struct Weighting {
    /// The weighted z1 channel (from 0).
    pub output: usize,
    /// One row [b0, b1, b2, a0, a1, a2] per section, a0 = 1.
    pub sections: Vec<[f64; 6]>,
}

impl Weighting {
    /// Refuses an output outside `performance` channels, no sections, a0 other than 1 or a
    /// non-finite coefficient.
    pub(crate) fn check(&self, performance: usize) -> Result<()> {
        if self.output >= performance {
            return Err(Error::invalid(
                Kind::Settings,
                "wk_output",
                format!(
                    "expected the index of one of the {performance} performance outputs, got {}",
                    self.output
                ),
            ));
        }
        let invalid = |message: String| Err(Error::invalid(Kind::Settings, "weighting", message));
        if self.sections.is_empty() || self.sections.len() > MAX_SECTIONS {
            return invalid(format!(
                "expected 1 to {MAX_SECTIONS} second-order sections, got {}",
                self.sections.len()
            ));
        }
        for (k, s) in self.sections.iter().enumerate() {
            if s.iter().any(|c| !c.is_finite()) || s[3] != 1.0 {
                return invalid(format!(
                    "section {k}: expected finite [b0, b1, b2, 1, a1, a2], got {s:?}"
                ));
            }
        }
        Ok(())
    }
}

/// The most sections a weighting may have (W_k has four).
pub const MAX_SECTIONS: usize = 16;

/// A run's weighted channel: the sections' state and the weighted output's statistics.
#[derive(Debug, Clone)]
pub(crate) struct WeightedChannel {
    sections: Vec<[f64; 6]>,
    state: Vec<[f64; 2]>,
    /// Where the weighted output sits in the run's sample.
    pub(crate) index: usize,
    stats: ChannelStats,
    first: f64,
    last: f64,
}

impl WeightedChannel {
    /// The channel of `weighting` on a sample whose z1 starts at `z1_start`.
    pub(crate) fn new(weighting: &Weighting, z1_start: usize) -> Self {
        WeightedChannel {
            sections: weighting.sections.clone(),
            state: vec![[0.0; 2]; weighting.sections.len()],
            index: z1_start + weighting.output,
            stats: ChannelStats::default(),
            first: 0.0,
            last: 0.0,
        }
    }

    /// Filters the output sample `value` of output step `j` and accumulates the result as
    /// `Simulation::record` accumulates a channel.
    pub(crate) fn record(&mut self, value: f64, j: u64, dt: f64) {
        let mut x = value;
        for (s, z) in self.sections.iter().zip(&mut self.state) {
            let y = s[0] * x + z[0];
            z[0] = s[1] * x - s[4] * y + z[1];
            z[1] = s[2] * x - s[5] * y;
            x = y;
        }
        if j == 0 {
            self.first = x;
        }
        self.last = x;
        self.stats.accumulate(x, j as f64 * dt, dt);
    }

    /// The statistics with the trapezoid's half weight at both ends (after the final sample).
    pub(crate) fn finish(&self, dt: f64) -> ChannelStats {
        let mut c = self.stats;
        c.halve_ends(self.first, self.last, dt);
        c
    }
}
