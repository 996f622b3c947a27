//! White-noise roads of up to L runs advanced together (for `sim::stepper::lanes`): the same
//! parameters and wheels, each run with its own generator. The sample ring holds every lane's
//! (Z_i, v_i) side by side, so the displacement reads are vector operations; each lane draws
//! its normal samples from its own generator in the order its run alone would, and computes
//! Z_{i+1} = Z_i + ts v_i and the reads as `NoiseTrack` does, so the values are bitwise its own.
//! The rows of lanes start on cache-line boundaries (with L a multiple of 8), so that their
//! wide loads and stores never span two lines.

use super::{NoiseTrack, RoadState, Source, NOISE_BLOCK};
use crate::model::Disturbance;
use aligned_vec::{avec, AVec};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// One track of every lane.
struct TrackLanes<const L: usize> {
    rngs: Vec<Xoshiro256PlusPlus>,
    sigma: f64,
    ts: f64,
    inv_ts: f64,
    mask: usize,
    /// (Z_i, v_i) of every lane for the last `mask + 1` indices.
    ring: AVec<([f64; L], [f64; L])>,
    newest: i64,
}

impl<const L: usize> TrackLanes<L> {
    #[inline(always)]
    fn displacement(&mut self, s: f64) -> [f64; L] {
        if s <= 0.0 {
            return [0.0; L];
        }
        let i = (s * self.inv_ts) as i64; // s > 0: truncation is the floor
        if self.newest < i {
            self.draw_block(i);
        }
        let (z, v) = &self.ring[i as usize & self.mask];
        let offset = s - i as f64 * self.ts;
        std::array::from_fn(|l| z[l] + offset * v[l])
    }

    /// The next samples of every lane, as many as `NoiseTrack::draw_block` draws: lane by
    /// lane, each generator's draws in its own order.
    #[inline(never)]
    fn draw_block(&mut self, i: i64) {
        let last = i.max(self.newest + NOISE_BLOCK as i64);
        let first = self.newest + 1;
        let (mut z_prev, mut v_prev) = if self.newest >= 0 {
            self.ring[self.newest as usize & self.mask]
        } else {
            ([0.0; L], [0.0; L])
        };
        // exclusive ranges: an inclusive one's loop checks its exhausted flag at every draw
        let indices = first..last + 1;
        for (l, rng) in self.rngs.iter_mut().enumerate() {
            let mut generator = rng.clone();
            for index in indices.clone() {
                let normal: f64 = StandardNormal.sample(&mut generator);
                self.ring[index as usize & self.mask].1[l] = self.sigma * normal;
            }
            *rng = generator;
        }
        for index in indices {
            let slot = &mut self.ring[index as usize & self.mask];
            slot.0 = std::array::from_fn(|l| z_prev[l] + self.ts * v_prev[l]);
            (z_prev, v_prev) = *slot;
        }
        self.newest = last;
    }
}

/// The white-noise roads of a group of runs.
pub(crate) struct NoiseLanes<const L: usize> {
    /// Whether w is the road velocity (else its displacement).
    velocity: bool,
    /// Per wheel: time lag behind the front axle (s) and track index.
    lags: Vec<(f64, usize)>,
    tracks: Vec<TrackLanes<L>>,
    /// Per wheel: the last step's end read, which the next step's start reads again when its
    /// time is the same.
    last_end: Vec<EndRead<L>>,
}

/// The displacement of every lane read at a track time.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct EndRead<const L: usize> {
    z: [f64; L],
    s: f64,
}

impl<const L: usize> NoiseLanes<L> {
    /// Takes over the roads' generators when every road is a fresh white-noise road with the
    /// same parameters; None otherwise (the lanes then evaluate each road on its own).
    pub fn new<'a>(roads: impl Iterator<Item = &'a RoadState>) -> Option<Self> {
        let roads: Vec<&RoadState> = roads.collect();
        if roads.is_empty() || roads.len() > L {
            return None;
        }
        let tracks_of = |r: &'a RoadState| match &r.source {
            Source::Noise(tracks) => Some(tracks),
            _ => None,
        };
        let first = tracks_of(roads[0])?;
        let same = |a: &NoiseTrack, b: &NoiseTrack| {
            (a.sigma, a.ts, a.inv_ts, a.mask) == (b.sigma, b.ts, b.inv_ts, b.mask)
                && a.newest == -1
                && b.newest == -1
        };
        for r in &roads {
            let tracks = tracks_of(r)?;
            if r.lags != roads[0].lags
                || r.reads != roads[0].reads
                || tracks.len() != first.len()
                || !tracks.iter().zip(first).all(|(a, b)| same(a, b))
            {
                return None;
            }
        }
        let tracks = (0..first.len())
            .map(|k| {
                let t = &first[k];
                TrackLanes {
                    rngs: roads
                        .iter()
                        .map(|r| tracks_of(r).expect("checked")[k].rng.clone())
                        .collect(),
                    sigma: t.sigma,
                    ts: t.ts,
                    inv_ts: t.inv_ts,
                    mask: t.mask,
                    ring: avec![([0.0; L], [0.0; L]); t.mask + 1],
                    newest: -1,
                }
            })
            .collect();
        Some(NoiseLanes {
            velocity: roads[0].reads == Disturbance::RoadVelocity,
            last_end: vec![
                EndRead {
                    z: [0.0; L],
                    s: f64::NAN,
                };
                roads[0].lags.len()
            ],
            lags: roads[0].lags.clone(),
            tracks,
        })
    }

    /// w at the ends of the step [t, t + h], as `RoadState::prepare_ends` followed by
    /// `w(0)`, `w(2)`: one row per wheel.
    #[inline(always)]
    pub fn ends(&mut self, t: f64, h: f64, start: &mut [[f64; L]], end: &mut [[f64; L]]) {
        let velocity = self.velocity;
        let inv_h = 1.0 / h;
        for (w, &(lag, track)) in self.lags.iter().enumerate() {
            let s0 = t - lag;
            let (z0, z2) = Self::end_reads(&mut self.tracks[track], &mut self.last_end[w], s0, h);
            if velocity {
                let v: [f64; L] = std::array::from_fn(|l| (z2[l] - z0[l]) * inv_h);
                (start[w], end[w]) = (v, v);
            } else {
                (start[w], end[w]) = (z0, z2);
            }
        }
    }

    /// w at the three stages t, t + h/2, t + h of the step, as `RoadState::prepare_step`
    /// followed by `w(stage)`: `stages[stage][wheel]`. The velocity, the same at every stage,
    /// reads the ends only (the midpoint's sample lies between theirs: the same draws).
    #[inline(always)]
    pub fn stages<const W: usize>(&mut self, t: f64, h: f64, stages: &mut [[[f64; L]; W]; 3]) {
        let velocity = self.velocity;
        let inv_h = 1.0 / h;
        for (w, &(lag, track)) in self.lags.iter().enumerate() {
            let s0 = t - lag;
            let (z0, z2) = Self::end_reads(&mut self.tracks[track], &mut self.last_end[w], s0, h);
            if velocity {
                let v: [f64; L] = std::array::from_fn(|l| (z2[l] - z0[l]) * inv_h);
                for stage in stages.iter_mut() {
                    stage[w] = v;
                }
            } else {
                let z1 = self.tracks[track].displacement(s0 + 0.5 * h);
                (stages[0][w], stages[1][w], stages[2][w]) = (z0, z1, z2);
            }
        }
    }

    /// The displacements at track times s0 and s0 + h, the first taken from `last_end` when
    /// the previous step ended at s0 (the same read: the same bits), the second kept there.
    #[inline(always)]
    fn end_reads(
        track: &mut TrackLanes<L>,
        last_end: &mut EndRead<L>,
        s0: f64,
        h: f64,
    ) -> ([f64; L], [f64; L]) {
        let z0 = if last_end.s == s0 {
            last_end.z
        } else {
            track.displacement(s0)
        };
        let s2 = s0 + h;
        let z2 = track.displacement(s2);
        *last_end = EndRead { z: z2, s: s2 };
        (z0, z2)
    }

    /// Hands lane l's generator and samples back to its road, as if it had run alone.
    pub fn restore(&self, l: usize, road: &mut RoadState) {
        let Source::Noise(tracks) = &mut road.source else {
            unreachable!("NoiseLanes::new checked every road is white noise");
        };
        for (scalar, lanes) in tracks.iter_mut().zip(&self.tracks) {
            scalar.rng = lanes.rngs[l].clone();
            scalar.newest = lanes.newest;
            for (slot, (z, v)) in scalar.ring.iter_mut().zip(lanes.ring.iter()) {
                *slot = (z[l], v[l]);
            }
        }
    }
}
