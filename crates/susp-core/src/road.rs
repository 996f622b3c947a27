//! Road inputs: the bump of (3.41), the sine sum of (5.30), and random roads with the PSD
//! (3.80)-(3.82), as white-noise ground velocity or as a spatial sum of sinusoids.
//!
//! Every wheel reads the same profile, shifted by its distance behind the front axle
//! (the rear wheels of the half car see the front profile (l1 + l2)/V later); left and right
//! tracks are one profile unless the random road asks for independent tracks. A plant reads
//! the road's velocity or its displacement under each wheel, as its disturbance w takes it;
//! a road given as samples of w (a measured signal) is w itself, one series per channel.

use crate::budget::{MAX_SAMPLES_PER_STEP, MAX_SINES};
use crate::error::{finite, positive, Error, Kind, Result};
use crate::model::{Disturbance, Track, Wheel};
use crate::tabulated::Tabulated;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal, Uniform};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

mod lanes;
pub(crate) use lanes::NoiseLanes;

/// White-noise samples drawn ahead at a time (`NoiseTrack::draw_block`).
const NOISE_BLOCK: usize = 64;

/// Reference spatial frequency n0 of (3.80), cycles/m.
pub const N0: f64 = 0.1;

/// Road roughness G_q(n0) of ISO 8608 class A..H (k = 0..7), m^3: 16e-6 * 4^k.
pub fn iso8608_roughness(class_index: u32) -> f64 {
    16e-6 * 4f64.powi(class_index as i32)
}

/// How the white-noise ground velocity is scaled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseScaling {
    /// Piecewise-constant samples whose one-sided PSD is G_q'(f) = 4 pi^2 G_q(n0) n0^2 V,
    /// eq. (3.82) with the square of 2 pi restored: sigma = sqrt(G_q' / (2 ts)).
    Psd,
    /// The convention that reproduces the thesis's RMS tables: sigma = 2 pi n0 sqrt(G_q(n0) V)
    /// per sample, with no 1/sqrt(ts) (docs/reproduction.md).
    Thesis,
}

/// A road profile: what the wheels run over.
#[derive(Debug, Clone, PartialEq)]
pub enum RoadProfile {
    /// No road input.
    Flat,
    /// z_r = height/2 (1 - cos(2 pi V t / length)) for 0 <= t <= length / V, eq. (3.41).
    Bump {
        /// The bump's height, m.
        height: f64,
        /// Its length, m.
        length: f64,
        /// The vehicle speed V, m/s.
        speed: f64,
    },
    /// z_r = sum a_i sin(omega_i t), eq. (5.30); `speed` shifts the rear axle.
    SineSum {
        /// (a_i in m, omega_i in rad/s) of each component.
        components: Vec<(f64, f64)>,
        /// The vehicle speed, m/s (None: every wheel sees the same signal).
        speed: Option<f64>,
    },
    /// White-noise ground velocity, one sample per `sample_dt`.
    WhiteNoise {
        /// The roughness G_q(n0), m^3.
        g_q: f64,
        /// The vehicle speed, m/s.
        speed: f64,
        /// How long each sample holds, s.
        sample_dt: f64,
        /// How the samples' deviation follows from G_q.
        scaling: NoiseScaling,
        /// The seed of the samples.
        seed: u64,
        /// Whether the right track has its own samples (full car).
        independent_tracks: bool,
    },
    /// Spatial sum of sinusoids with the displacement PSD G_q(n) = G_q(n0) (n / n0)^-waviness
    /// of (3.80), log-spaced spatial frequencies in [n_min, n_max], random phases.
    SpatialSines {
        /// The roughness G_q(n0), m^3.
        g_q: f64,
        /// The vehicle speed, m/s.
        speed: f64,
        /// The lowest spatial frequency, cycles/m.
        n_min: f64,
        /// The highest spatial frequency, cycles/m.
        n_max: f64,
        /// The number of sinusoids.
        count: usize,
        /// The PSD's exponent (2 in ISO 8608).
        waviness: f64,
        /// The seed of the phases.
        seed: u64,
        /// Whether the right track has its own phases (full car).
        independent_tracks: bool,
    },
    /// The disturbance w itself, one series of samples per channel at the times `t` (s),
    /// read by linear interpolation; the samples must span the run.
    Samples {
        /// The sample times, s, strictly increasing.
        t: Vec<f64>,
        /// One series per channel of w.
        values: Vec<Vec<f64>>,
    },
}

/// The standard deviation (m/s) of the white-noise road velocity's samples.
fn noise_sigma(g_q: f64, speed: f64, sample_dt: f64, scaling: NoiseScaling) -> f64 {
    match scaling {
        NoiseScaling::Psd => {
            let psd = 4.0 * PI * PI * g_q * N0 * N0 * speed; // eq. (3.82)
            (psd / (2.0 * sample_dt)).sqrt()
        }
        NoiseScaling::Thesis => 2.0 * PI * N0 * (g_q * speed).sqrt(),
    }
}

/// The amplitude (m) and spatial angular frequency (rad/m) of sinusoid k of a spatial random
/// road: band [n_min r^k, n_min r^(k+1)] of the spatial PSD (3.80) at its geometric centre.
fn spatial_component(g_q: f64, n_min: f64, ratio: f64, waviness: f64, k: usize) -> (f64, f64) {
    let lo = n_min * ratio.powi(k as i32);
    let hi = lo * ratio;
    let n = (lo * hi).sqrt();
    let psd = g_q * (n / N0).powf(-waviness); // eq. (3.80)
    ((2.0 * psd * (hi - lo)).sqrt(), 2.0 * PI * n)
}

/// A spatial road whose first or last sinusoid has a non-finite amplitude, rate or road
/// velocity (each parameter in its range, together beyond what a float resolves) is
/// refused: the PSD is monotone in n, so the ends bound every sinusoid.
fn check_spatial_scale(
    g_q: f64,
    speed: f64,
    n_min: f64,
    n_max: f64,
    count: usize,
    waviness: f64,
) -> Result<()> {
    let ratio = (n_max / n_min).powf(1.0 / count as f64);
    for k in [0, count - 1] {
        let (amplitude, omega) = spatial_component(g_q, n_min, ratio, waviness, k);
        let velocity = amplitude * omega * speed;
        if !(amplitude.is_finite() && velocity.is_finite() && ratio.is_finite()) {
            return Err(Error::invalid(
                Kind::Road,
                "n_min",
                format!(
                    "sinusoid {k} of the band [{n_min}, {n_max}] 1/m (g_q {g_q}, waviness \
                     {waviness}) has amplitude {amplitude} m and road velocity {velocity} \
                     m/s: expected finite ones"
                ),
            ));
        }
    }
    Ok(())
}

/// A bump whose passage time length / speed, angular rate 2 pi speed / length or peak road
/// velocity pi height speed / length is not a positive finite number (each parameter in its
/// range, together beyond what a float resolves) is refused.
fn check_bump_scale(height: f64, length: f64, speed: f64) -> Result<()> {
    let passage = length / speed;
    let omega = 2.0 * PI * speed / length;
    let resolved = passage > 0.0 && passage.is_finite() && omega.is_finite();
    if resolved && (0.5 * height * omega).is_finite() {
        return Ok(());
    }
    Err(Error::invalid(
        Kind::Road,
        "length",
        format!(
            "a bump of length {length} m at {speed} m/s (height {height} m) passes in \
             {passage} s at a peak road velocity {} m/s: expected a positive finite passage \
             time and velocity",
            0.5 * height * omega
        ),
    ))
}

impl RoadProfile {
    /// The same road with another random seed (identity for deterministic roads).
    pub fn with_seed(&self, new_seed: u64) -> RoadProfile {
        let mut road = self.clone();
        match &mut road {
            RoadProfile::WhiteNoise { seed, .. } | RoadProfile::SpatialSines { seed, .. } => {
                *seed = new_seed
            }
            _ => {}
        }
        road
    }

    /// The seed of a random road, None for a deterministic one.
    pub fn seed(&self) -> Option<u64> {
        match self {
            RoadProfile::WhiteNoise { seed, .. } | RoadProfile::SpatialSines { seed, .. } => {
                Some(*seed)
            }
            _ => None,
        }
    }

    fn speed(&self) -> Option<f64> {
        match self {
            RoadProfile::Flat | RoadProfile::Samples { .. } => None,
            RoadProfile::Bump { speed, .. }
            | RoadProfile::WhiteNoise { speed, .. }
            | RoadProfile::SpatialSines { speed, .. } => Some(*speed),
            RoadProfile::SineSum { speed, .. } => *speed,
        }
    }

    /// Checks the profile's parameters by themselves (see `footprint` for the work they ask).
    pub fn validate(&self) -> Result<()> {
        let k = Kind::Road;
        match self {
            RoadProfile::Flat => {}
            RoadProfile::Bump {
                height,
                length,
                speed,
            } => {
                finite(k, "height", *height)?;
                positive(k, "length", *length)?;
                positive(k, "speed", *speed)?;
                check_bump_scale(*height, *length, *speed)?;
            }
            RoadProfile::SineSum { components, speed } => {
                for (i, (a, w)) in components.iter().enumerate() {
                    finite(k, &format!("components[{i}] amplitude"), *a)?;
                    finite(k, &format!("components[{i}] omega"), *w)?;
                    finite(k, &format!("components[{i}] amplitude x omega"), a * w)?;
                }
                if let Some(v) = speed {
                    positive(k, "speed", *v)?;
                }
            }
            RoadProfile::WhiteNoise {
                g_q,
                speed,
                sample_dt,
                scaling,
                ..
            } => check_noise(*g_q, *speed, *sample_dt, *scaling)?,
            RoadProfile::SpatialSines {
                g_q,
                speed,
                n_min,
                n_max,
                count,
                waviness,
                ..
            } => check_spatial(*g_q, *speed, *n_min, *n_max, *count, *waviness)?,
            RoadProfile::Samples { t, values } => {
                if values.is_empty() {
                    return Err(Error::invalid(k, "w", "expected at least one channel"));
                }
                for v in values {
                    Tabulated::check(k, "w", t, v)?;
                }
            }
        }
        Ok(())
    }

    /// The bytes the road takes under `wheels` at integration step `step` (the white-noise
    /// ring over the rear wheels' lag, the spatial sinusoids, a sampled road's copies), after
    /// refusing work no model needs: more than `MAX_SAMPLES_PER_STEP` noise samples per step,
    /// more than `MAX_SINES` sinusoids. Computed in floating point, so that no input overflows.
    pub fn footprint(&self, wheels: &[Wheel], step: f64) -> Result<f64> {
        self.validate()?;
        let tracks = if self.independent_tracks() { 2.0 } else { 1.0 };
        Ok(match self {
            RoadProfile::WhiteNoise {
                sample_dt, speed, ..
            } => {
                let per_step = step / sample_dt;
                if per_step > MAX_SAMPLES_PER_STEP {
                    return Err(Error::invalid(
                        Kind::Road,
                        "sample_dt",
                        format!(
                            "a sample every {sample_dt:e} s draws {per_step:e} samples per step \
                             of {step:e} s; expected at most {MAX_SAMPLES_PER_STEP}"
                        ),
                    ));
                }
                let lag = wheels.iter().map(|w| w.offset).fold(0.0, f64::max) / speed;
                16.0 * tracks * noise_capacity(lag, step, *sample_dt)
            }
            RoadProfile::SpatialSines { count, .. } => {
                if *count > MAX_SINES {
                    return Err(Error::invalid(
                        Kind::Road,
                        "count",
                        format!("expected at most {MAX_SINES} sinusoids, got {count}"),
                    ));
                }
                24.0 * tracks * *count as f64
            }
            RoadProfile::Samples { t, values } => 16.0 * (t.len() * values.len()) as f64,
            _ => 0.0,
        })
    }

    fn independent_tracks(&self) -> bool {
        matches!(
            self,
            RoadProfile::WhiteNoise {
                independent_tracks: true,
                ..
            } | RoadProfile::SpatialSines {
                independent_tracks: true,
                ..
            }
        )
    }

    /// Checks that a sampled road spans the run [0, duration] (to half a step `dt`).
    pub fn check_covers(&self, duration: f64, dt: f64) -> Result<()> {
        if let RoadProfile::Samples { t, values } = self {
            Tabulated::check(Kind::Road, "w", t, &values[0])?;
            crate::tabulated::covers(Kind::Road, "road samples", t, duration, 0.5 * dt)?;
        }
        Ok(())
    }
}

/// White-noise ground velocity of one track: samples v_i on [i ts, (i + 1) ts) and the
/// road displacement Z_i = ts sum_{j < i} v_j at the sample boundaries, kept in a ring.
#[derive(Debug, Clone)]
struct NoiseTrack {
    rng: Xoshiro256PlusPlus,
    sigma: f64,
    ts: f64,
    inv_ts: f64,
    /// Ring size - 1 (a power of two minus one, so an index wraps with a mask).
    mask: usize,
    /// (Z_i, v_i) for the last `mask + 1` indices.
    ring: Vec<(f64, f64)>,
    newest: i64,
}

impl NoiseTrack {
    /// A track whose ring holds `capacity` samples (a power of two, `noise_capacity`).
    fn new(seed: u64, sigma: f64, ts: f64, capacity: usize) -> Result<Self> {
        Ok(NoiseTrack {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            sigma,
            ts,
            inv_ts: 1.0 / ts,
            mask: capacity - 1,
            ring: crate::budget::filled(capacity, (0.0, 0.0), "sample_dt")?,
            newest: -1,
        })
    }

    fn sample(&mut self, i: i64) -> (f64, f64) {
        if self.newest < i {
            self.draw_block(i);
        }
        debug_assert!(i > self.newest - self.mask as i64 - 1);
        self.ring[i as usize & self.mask]
    }

    /// Draws the next `NOISE_BLOCK` samples, or up to index i if that is further, in one tight
    /// loop (the generator's state stays in registers); the same draws in the same order as
    /// one at a time, so the road does not depend on the block.
    #[inline(never)]
    fn draw_block(&mut self, i: i64) {
        let last = i.max(self.newest + NOISE_BLOCK as i64);
        let (mut z_prev, mut v_prev) = if self.newest >= 0 {
            self.ring[self.newest as usize & self.mask]
        } else {
            (0.0, 0.0)
        };
        let mut rng = self.rng.clone();
        for index in self.newest + 1..last + 1 {
            let v: f64 = StandardNormal.sample(&mut rng);
            let sample = (z_prev + self.ts * v_prev, self.sigma * v);
            self.ring[index as usize & self.mask] = sample;
            (z_prev, v_prev) = sample;
        }
        self.rng = rng;
        self.newest = last;
    }

    /// Road displacement at track time s (zero before the start).
    fn displacement(&mut self, s: f64) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        let i = (s * self.inv_ts) as i64; // s > 0: truncation is the floor
        let (z, v) = self.sample(i);
        z + (s - i as f64 * self.ts) * v
    }

    /// Road velocity at track time s: the sample held over its interval (zero before the
    /// start).
    fn velocity(&mut self, s: f64) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        self.sample((s * self.inv_ts) as i64).1
    }
}

/// Phases and amplitudes of one track of the spatial sum of sinusoids.
#[derive(Debug, Clone)]
struct SineTrack {
    /// (amplitude m, angular spatial frequency 2 pi n rad/m, phase rad)
    components: Vec<(f64, f64, f64)>,
}

#[derive(Debug, Clone)]
enum Source {
    Flat,
    /// The bump (3.41) with its passage time L/V and angular frequency 2 pi V/L, computed
    /// once (a division per stage here cost more than the rest of the step).
    Bump {
        height: f64,
        passage: f64,
        omega: f64,
    },
    SineSum(Vec<(f64, f64)>),
    Noise(Vec<NoiseTrack>),
    Sines {
        speed: f64,
        tracks: Vec<SineTrack>,
    },
    /// w itself, one series per channel.
    Signal(Vec<Tabulated>),
}

/// A road as the simulator reads it: for each integration step, the disturbance w (the
/// displacement or the velocity under every wheel, as the plant takes it) at the three RK4
/// stage times t, t + h/2, t + h.
#[derive(Debug, Clone)]
pub struct RoadState {
    source: Source,
    /// What w is under each wheel (a sampled road is w whatever this says).
    reads: Disturbance,
    /// Per wheel: time lag behind the front axle (s) and track index.
    lags: Vec<(f64, usize)>,
    /// w at the three stages, stage by stage.
    w: Vec<f64>,
}

/// The white-noise ring's slots: the rear wheels' lag, a step, and the samples drawn ahead,
/// rounded up to a power of two (in floating point: no input overflows it).
fn noise_capacity(lag: f64, step: f64, sample_dt: f64) -> f64 {
    let slots = ((lag + step) / sample_dt).ceil() + 4.0 + NOISE_BLOCK as f64;
    2f64.powf(slots.log2().ceil())
}

/// Derives an independent 64-bit seed from (seed, stream) (SplitMix64 finaliser).
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed
        .wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(stream.wrapping_add(1)))
        .wrapping_add(0xD1B5_4A32_D192_ED69);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Checks a white-noise road (3.82): positive inputs giving a finite velocity deviation.
fn check_noise(g_q: f64, speed: f64, sample_dt: f64, scaling: NoiseScaling) -> Result<()> {
    let k = Kind::Road;
    positive(k, "g_q", g_q)?;
    positive(k, "speed", speed)?;
    positive(k, "sample_dt", sample_dt)?;
    let sigma = noise_sigma(g_q, speed, sample_dt, scaling);
    if !sigma.is_finite() {
        return Err(Error::invalid(
            k,
            "g_q",
            format!(
                "g_q {g_q} m^3 at {speed} m/s sampled every {sample_dt} s gives \
                 a road velocity of standard deviation {sigma}: expected a finite one"
            ),
        ));
    }
    Ok(())
}

/// Checks a spatial sum of sinusoids (3.80): a band n_min < n_max, at least one sinusoid,
/// amplitudes on a physical scale.
fn check_spatial(
    g_q: f64,
    speed: f64,
    n_min: f64,
    n_max: f64,
    count: usize,
    waviness: f64,
) -> Result<()> {
    let k = Kind::Road;
    positive(k, "g_q", g_q)?;
    positive(k, "speed", speed)?;
    positive(k, "n_min", n_min)?;
    positive(k, "n_max", n_max)?;
    finite(k, "waviness", waviness)?;
    if n_max <= n_min {
        return Err(Error::invalid(
            k,
            "n_max",
            format!("expected n_max > n_min, got {n_max} <= {n_min}"),
        ));
    }
    if count == 0 {
        return Err(Error::invalid(k, "count", "expected at least one sinusoid"));
    }
    check_spatial_scale(g_q, speed, n_min, n_max, count, waviness)
}

/// Checks that `profile` can drive a plant with `wheels`: as many sampled channels as
/// disturbances, and a speed when rear wheels must see the front profile later.
fn check_fits(profile: &RoadProfile, wheels: &[Wheel]) -> Result<()> {
    if let RoadProfile::Samples { values, .. } = profile {
        if values.len() != wheels.len() {
            return Err(Error::invalid(
                Kind::Road,
                "road",
                format!(
                    "the sampled road has {} channels, and this plant takes {} \
                     disturbances (the columns of B1)",
                    values.len(),
                    wheels.len()
                ),
            ));
        }
    }
    let max_offset = wheels.iter().map(|w| w.offset).fold(0.0, f64::max);
    let lagged = !matches!(profile, RoadProfile::Flat | RoadProfile::Samples { .. });
    if max_offset > 0.0 && profile.speed().is_none() && lagged {
        return Err(Error::invalid(
            Kind::Road,
            "speed_kmh",
            "a model with front and rear axles needs the vehicle speed to delay the \
             rear wheels; give speed_kmh",
        ));
    }
    Ok(())
}

/// (lag behind the front axle in s, track index) of each wheel.
fn wheel_lags(profile: &RoadProfile, wheels: &[Wheel]) -> Vec<(f64, usize)> {
    let speed = profile.speed();
    let independent = profile.independent_tracks();
    wheels
        .iter()
        .map(|w| {
            let lag = speed.map_or(0.0, |v| w.offset / v);
            let right = independent && w.track == Track::Right;
            (lag, usize::from(right))
        })
        .collect()
}

/// The white-noise tracks of (3.82): one ring per track, sized for the largest lag.
fn noise_source(
    (g_q, speed, sample_dt, scaling, seed): (f64, f64, f64, NoiseScaling, u64),
    tracks: usize,
    max_lag: f64,
    step: f64,
) -> Result<Source> {
    let sigma = noise_sigma(g_q, speed, sample_dt, scaling);
    let capacity = noise_capacity(max_lag, step, sample_dt);
    if capacity > crate::budget::DEFAULT_BUDGET as f64 {
        return Err(Error::invalid(
            Kind::Road,
            "sample_dt",
            format!("the noise ring would hold {capacity:e} samples"),
        ));
    }
    let tracks = (0..tracks)
        .map(|j| {
            NoiseTrack::new(
                derive_seed(seed, j as u64),
                sigma,
                sample_dt,
                capacity as usize,
            )
        })
        .collect::<Result<_>>()?;
    Ok(Source::Noise(tracks))
}

/// The spatial sums of sinusoids of (3.80), one random phase set per track.
fn spatial_source(
    (g_q, speed, n_min, n_max, count, waviness, seed): (f64, f64, f64, f64, usize, f64, u64),
    tracks: usize,
) -> Source {
    let ratio = (n_max / n_min).powf(1.0 / count as f64);
    let tracks = (0..tracks)
        .map(|j| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, j as u64));
            let phase = Uniform::new(0.0, 2.0 * PI).expect("valid range");
            let components = (0..count)
                .map(|k| {
                    let (amplitude, omega) = spatial_component(g_q, n_min, ratio, waviness, k);
                    (amplitude, omega, phase.sample(&mut rng))
                })
                .collect();
            SineTrack { components }
        })
        .collect();
    Source::Sines { speed, tracks }
}

impl Source {
    /// The signal source of `profile` on `tracks` tracks, for wheels lagging up to `max_lag`
    /// s and steps of `step` s.
    fn new(profile: &RoadProfile, tracks: usize, max_lag: f64, step: f64) -> Result<Self> {
        Ok(match profile {
            RoadProfile::Flat => Source::Flat,
            RoadProfile::Bump {
                height,
                length,
                speed,
            } => Source::Bump {
                height: *height,
                passage: length / speed,
                omega: 2.0 * PI * speed / length,
            },
            RoadProfile::SineSum { components, .. } => Source::SineSum(components.clone()),
            RoadProfile::WhiteNoise {
                g_q,
                speed,
                sample_dt,
                scaling,
                seed,
                ..
            } => noise_source(
                (*g_q, *speed, *sample_dt, *scaling, *seed),
                tracks,
                max_lag,
                step,
            )?,
            RoadProfile::SpatialSines {
                g_q,
                speed,
                n_min,
                n_max,
                count,
                waviness,
                seed,
                ..
            } => spatial_source(
                (*g_q, *speed, *n_min, *n_max, *count, *waviness, *seed),
                tracks,
            ),
            RoadProfile::Samples { t, values } => Source::Signal(
                values
                    .iter()
                    .map(|v| Tabulated::new(Kind::Road, "w", t.clone(), v.clone()))
                    .collect::<Result<_>>()?,
            ),
        })
    }
}

impl RoadState {
    /// The road under `wheels` (one per channel of w, read as `reads` says), for steps of
    /// length `step`.
    pub fn new(
        profile: &RoadProfile,
        wheels: &[Wheel],
        reads: Disturbance,
        step: f64,
    ) -> Result<Self> {
        profile.validate()?;
        check_fits(profile, wheels)?;
        let lags = wheel_lags(profile, wheels);
        let tracks = if profile.independent_tracks() { 2 } else { 1 };
        let max_lag = lags.iter().map(|l| l.0).fold(0.0, f64::max);
        Ok(RoadState {
            source: Source::new(profile, tracks, max_lag, step)?,
            reads,
            w: vec![0.0; 3 * lags.len()],
            lags,
        })
    }

    /// The number of wheels the road drives.
    pub fn wheels(&self) -> usize {
        self.lags.len()
    }

    /// Evaluates the road for the step [t, t + h]. White-noise velocity is held at its mean
    /// over the step, so the integrated displacement is exact at the step ends.
    pub fn prepare_step(&mut self, t: f64, h: f64) {
        self.prepare(t, h, false);
    }

    /// As `prepare_step` for a scheme that reads the step ends only (the exact step): a
    /// white-noise road skips the midpoint, whose displacement is left NaN. The ends are the
    /// same values `prepare_step` gives.
    pub fn prepare_ends(&mut self, t: f64, h: f64) {
        self.prepare(t, h, true);
    }

    fn prepare(&mut self, t: f64, h: f64, ends_only: bool) {
        let wheels = self.lags.len();
        let inv_h = 1.0 / h;
        for (w, &(lag, track)) in self.lags.iter().enumerate() {
            let s0 = t - lag;
            let times = [s0, s0 + 0.5 * h, s0 + h];
            // one function per source, kept out of line: inlined into one match, the compiler
            // hoisted the sines' speed * s above the branch, and on the other sources' bytes
            // that product hit subnormal operands (a microcode assist costing half the step)
            let (z, v) = match &mut self.source {
                Source::Flat => ([0.0; 3], [0.0; 3]),
                Source::Bump {
                    height,
                    passage,
                    omega,
                } => bump_stages(*height, *passage, *omega, &times),
                Source::SineSum(components) => sine_sum_stages(components, &times),
                Source::Noise(tracks) => noise_stages(&mut tracks[track], &times, inv_h, ends_only),
                Source::Sines { speed, tracks } => sines_stages(*speed, &tracks[track], &times),
                Source::Signal(channels) => {
                    let values = times.map(|s| channels[w].value(s));
                    (values, values)
                }
            };
            let value = match self.reads {
                Disturbance::RoadVelocity => v,
                Disturbance::RoadDisplacement => z,
            };
            for (stage, w_stage) in value.into_iter().enumerate() {
                self.w[stage * wheels + w] = w_stage;
            }
        }
    }

    /// The disturbance w (one value per wheel) at stage 0, 1, 2 (t, t + h/2, t + h).
    pub fn w(&self, stage: usize) -> &[f64] {
        let n = self.lags.len();
        &self.w[stage * n..(stage + 1) * n]
    }

    /// w at the instant t, one value per wheel, into `out`: the continuous-time road the
    /// steps average (a white-noise velocity is its sample's value, constant over the sample
    /// interval). Times must not decrease from one call to the next.
    fn instant(&mut self, t: f64, out: &mut [f64]) {
        let velocity = self.reads == Disturbance::RoadVelocity;
        for ((o, &(lag, track)), w) in out.iter_mut().zip(&self.lags).zip(0..) {
            let s = t - lag;
            let (z, v) = match &mut self.source {
                Source::Flat => (0.0, 0.0),
                Source::Bump {
                    height,
                    passage,
                    omega,
                } => bump(*height, *passage, *omega, s),
                Source::SineSum(components) => {
                    let (z, v) = sine_sum_stages(components, &[s; 3]);
                    (z[0], v[0])
                }
                Source::Noise(tracks) => {
                    let track = &mut tracks[track];
                    (track.displacement(s), track.velocity(s))
                }
                Source::Sines { speed, tracks } => {
                    let (z, v) = sines_stages(*speed, &tracks[track], &[s; 3]);
                    (z[0], v[0])
                }
                Source::Signal(channels) => {
                    let value = channels[w].value(s);
                    (value, value)
                }
            };
            *o = if velocity { v } else { z };
        }
    }
}

/// The most white-noise samples `signal` draws (a tenth of a second of work).
pub const MAX_SIGNAL_SAMPLES: f64 = 1e7;

/// The disturbance w a road applies to a plant with these wheels at each of `times` (s,
/// non-decreasing), row by row (one row per time, one value per wheel): the signal the
/// simulator's steps integrate, for plotting or for an independent integration.
pub fn signal(
    profile: &RoadProfile,
    wheels: &[Wheel],
    reads: Disturbance,
    times: &[f64],
) -> Result<Vec<f64>> {
    crate::error::all_finite(Kind::Road, "t", times)?;
    if let Some(i) = times.windows(2).position(|p| p[1] < p[0]) {
        return Err(Error::invalid(
            Kind::Road,
            "t",
            format!("expected non-decreasing times, t[{}] > t[{}]", i, i + 1),
        ));
    }
    if let (RoadProfile::WhiteNoise { sample_dt, .. }, Some(last)) = (profile, times.last()) {
        let draws = last / sample_dt;
        if draws > MAX_SIGNAL_SAMPLES {
            return Err(Error::invalid(
                Kind::Road,
                "t",
                format!(
                    "sampling the noise to t = {last:e} s draws {draws:e} samples; expected at \
                     most {MAX_SIGNAL_SAMPLES:e}"
                ),
            ));
        }
    }
    crate::budget::check(
        "road",
        "the road's samples or sinusoids",
        profile.footprint(wheels, 0.0)?,
        crate::budget::DEFAULT_BUDGET,
    )?;
    let mut road = RoadState::new(profile, wheels, reads, 0.0)?;
    let n = wheels.len();
    let mut out = vec![0.0; times.len() * n];
    for (row, &t) in out.chunks_exact_mut(n.max(1)).zip(times) {
        road.instant(t, row);
    }
    Ok(out)
}

#[inline(never)]
fn bump_stages(height: f64, passage: f64, omega: f64, times: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
    let (mut z, mut v) = ([0.0; 3], [0.0; 3]);
    for i in 0..3 {
        (z[i], v[i]) = bump(height, passage, omega, times[i]);
    }
    (z, v)
}

#[inline(never)]
fn sine_sum_stages(components: &[(f64, f64)], times: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
    let (mut z, mut v) = ([0.0; 3], [0.0; 3]);
    for i in 0..3 {
        for (a, om) in components {
            let (sin, cos) = (om * times[i]).sin_cos();
            z[i] += a * sin;
            v[i] += a * om * cos;
        }
    }
    (z, v)
}

/// White noise: the displacement at the stage times and the mean velocity over the step.
#[inline(never)]
fn noise_stages(
    track: &mut NoiseTrack,
    times: &[f64; 3],
    inv_h: f64,
    ends_only: bool,
) -> ([f64; 3], [f64; 3]) {
    let z0 = track.displacement(times[0]);
    let z1 = if ends_only {
        f64::NAN
    } else {
        track.displacement(times[1])
    };
    let z = [z0, z1, track.displacement(times[2])];
    (z, [(z[2] - z[0]) * inv_h; 3])
}

#[inline(never)]
fn sines_stages(speed: f64, track: &SineTrack, times: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
    let (mut z, mut v) = ([0.0; 3], [0.0; 3]);
    for i in 0..3 {
        let x = speed * times[i];
        for (a, k, phi) in &track.components {
            let (sin, cos) = (k * x + phi).sin_cos();
            z[i] += a * cos;
            v[i] -= a * k * speed * sin;
        }
    }
    (z, v)
}

/// Displacement and velocity of the bump (3.41) at time s after the wheel reaches it
/// (passage L/V, omega = 2 pi V/L).
fn bump(height: f64, passage: f64, omega: f64, s: f64) -> (f64, f64) {
    if !(0.0..=passage).contains(&s) {
        return (0.0, 0.0);
    }
    let (sin, cos) = (omega * s).sin_cos();
    (0.5 * height * (1.0 - cos), 0.5 * height * omega * sin)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Vehicle;

    const DISPLACEMENT: Disturbance = Disturbance::RoadDisplacement;
    const VELOCITY: Disturbance = Disturbance::RoadVelocity;

    fn half_wheels() -> Vec<Wheel> {
        Vehicle::Half(Default::default()).wheels()
    }

    #[test]
    fn iso_classes() {
        assert_eq!(iso8608_roughness(0), 16e-6);
        assert!((iso8608_roughness(1) - 64e-6).abs() < 1e-18);
        assert!((iso8608_roughness(4) - 16e-6 * 256.0).abs() < 1e-15);
    }

    #[test]
    fn rear_wheel_sees_the_bump_a_wheelbase_later() {
        let speed = 10.0 / 3.6;
        let road = RoadProfile::Bump {
            height: 0.1,
            length: 2.0,
            speed,
        };
        let mut state = RoadState::new(&road, &half_wheels(), DISPLACEMENT, 1e-3).unwrap();
        let lag = 2.8 / speed;
        state.prepare_step(0.3, 1e-3);
        let front = state.w(0)[0];
        state.prepare_step(0.3 + lag, 1e-3);
        let rear = state.w(0)[1];
        assert!(front > 0.0);
        assert!((front - rear).abs() < 1e-12);
        // the front bump ends after length / V
        state.prepare_step(2.0 / speed + 1e-3, 1e-3);
        assert_eq!(state.w(0)[0], 0.0);
    }

    #[test]
    fn white_noise_velocity_integrates_to_its_displacement() {
        let road = RoadProfile::WhiteNoise {
            g_q: 64e-6,
            speed: 25.0 / 3.6,
            sample_dt: 1e-3,
            scaling: NoiseScaling::Psd,
            seed: 3,
            independent_tracks: false,
        };
        let h = 1e-3;
        let mut displacement = RoadState::new(&road, &half_wheels(), DISPLACEMENT, h).unwrap();
        let mut velocity = RoadState::new(&road, &half_wheels(), VELOCITY, h).unwrap();
        let mut z = 0.0;
        for k in 0..5000 {
            displacement.prepare_step(k as f64 * h, h);
            velocity.prepare_step(k as f64 * h, h);
            assert!((displacement.w(0)[0] - z).abs() < 1e-12);
            z += h * velocity.w(0)[0];
        }
    }

    #[test]
    fn white_noise_variance_matches_the_psd() {
        let (g_q, speed, ts) = (256e-6, 20.0, 1e-3);
        let road = RoadProfile::WhiteNoise {
            g_q,
            speed,
            sample_dt: ts,
            scaling: NoiseScaling::Psd,
            seed: 11,
            independent_tracks: false,
        };
        let wheel = half_wheels()[0].clone();
        let mut state = RoadState::new(&road, &[wheel], VELOCITY, ts).unwrap();
        let n = 200_000;
        let mut sum_sq = 0.0;
        for k in 0..n {
            state.prepare_step(k as f64 * ts, ts);
            sum_sq += state.w(0)[0].powi(2);
        }
        let expected = 4.0 * PI * PI * g_q * N0 * N0 * speed / (2.0 * ts);
        let ratio = sum_sq / n as f64 / expected;
        // the sample variance of n normals has relative standard error sqrt(2 / n) = 0.3 %
        assert!((ratio - 1.0).abs() < 0.015, "{ratio}");
    }

    #[test]
    fn white_noise_is_its_generators_draws_in_order_under_every_wheel() {
        // the samples drawn ahead in blocks are the same draws as one per sample interval
        let (seed, ts, h) = (5, 1e-3, 2.5e-4);
        let road = RoadProfile::WhiteNoise {
            g_q: 64e-6,
            speed: 25.0 / 3.6,
            sample_dt: ts,
            scaling: NoiseScaling::Thesis,
            seed,
            independent_tracks: false,
        };
        let sigma = 2.0 * PI * N0 * (64e-6 * 25.0 / 3.6_f64).sqrt();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(derive_seed(seed, 0));
        let velocity: Vec<f64> = (0..3 * NOISE_BLOCK + 7)
            .map(|_| sigma * Distribution::<f64>::sample(&StandardNormal, &mut rng))
            .collect();
        let wheels = half_wheels();
        let mut state = RoadState::new(&road, &wheels, VELOCITY, h).unwrap();
        let lag = wheels[1].offset / (25.0 / 3.6);
        for k in 0..(2 * NOISE_BLOCK * 4) {
            state.prepare_step(k as f64 * h, h);
            for (w, s) in [(0, k as f64 * h), (1, k as f64 * h - lag)] {
                let expected = if s > 0.0 {
                    velocity[(s / ts) as usize]
                } else {
                    0.0
                };
                let got = state.w(0)[w];
                // the step's mean velocity is the sample's unless the step crosses a boundary
                let i = (s / ts).floor();
                if s > 0.0 && ((s + h) / ts).floor() == i {
                    assert!((got - expected).abs() <= 1e-12 * sigma, "k {k} wheel {w}");
                }
            }
        }
    }

    #[test]
    fn seeds_are_deterministic_and_distinct() {
        let road = |seed| RoadProfile::WhiteNoise {
            g_q: 64e-6,
            speed: 10.0,
            sample_dt: 1e-3,
            scaling: NoiseScaling::Thesis,
            seed,
            independent_tracks: false,
        };
        let first = |seed| {
            let mut s = RoadState::new(&road(seed), &half_wheels(), VELOCITY, 1e-3).unwrap();
            s.prepare_step(0.0, 1e-3);
            s.w(0)[0]
        };
        assert_eq!(first(1), first(1));
        assert_ne!(first(1), first(2));
        assert_ne!(derive_seed(1, 0), derive_seed(1, 1));
        assert_ne!(derive_seed(1, 0), derive_seed(2, 0));
    }

    #[test]
    fn spatial_sines_have_the_band_variance() {
        let road = RoadProfile::SpatialSines {
            g_q: 64e-6,
            speed: 10.0,
            n_min: 0.05,
            n_max: 2.0,
            count: 400,
            waviness: 2.0,
            seed: 5,
            independent_tracks: false,
        };
        let RoadState { source, .. } =
            RoadState::new(&road, &half_wheels(), DISPLACEMENT, 1e-3).unwrap();
        let Source::Sines { tracks, .. } = source else {
            panic!("expected sines")
        };
        let variance: f64 = tracks[0].components.iter().map(|c| c.0 * c.0 / 2.0).sum();
        // integral of G_q(n0) (n/n0)^-2 over [n_min, n_max]
        let exact = 64e-6 * N0 * N0 * (1.0 / 0.05 - 1.0 / 2.0);
        assert!(
            (variance / exact - 1.0).abs() < 1e-3,
            "{}",
            variance / exact
        );
    }

    #[test]
    fn a_two_axle_sine_sum_needs_a_speed() {
        let road = RoadProfile::SineSum {
            components: vec![(0.0254, 2.0 * PI)],
            speed: None,
        };
        let e = RoadState::new(&road, &half_wheels(), DISPLACEMENT, 1e-3).unwrap_err();
        assert!(e.to_string().starts_with("speed_kmh"), "{e}");
    }

    #[test]
    fn a_sampled_road_is_w_itself_and_needs_one_series_per_channel() {
        let road = RoadProfile::Samples {
            t: vec![0.0, 1.0, 2.0],
            values: vec![vec![0.0, 1.0, -1.0], vec![2.0, 2.0, 2.0]],
        };
        let mut state = RoadState::new(&road, &half_wheels(), VELOCITY, 0.5).unwrap();
        state.prepare_step(0.5, 0.5);
        assert_eq!(state.w(0), &[0.5, 2.0]);
        assert_eq!(state.w(2), &[1.0, 2.0]);
        let one = [half_wheels()[0].clone()];
        let e = RoadState::new(&road, &one, VELOCITY, 0.5).unwrap_err();
        assert!(e.to_string().contains("2 channels"), "{e}");
    }

    #[test]
    fn the_signal_is_what_the_steps_read() {
        let road = RoadProfile::WhiteNoise {
            g_q: 64e-6,
            speed: 25.0 / 3.6,
            sample_dt: 1e-3,
            scaling: NoiseScaling::Psd,
            seed: 9,
            independent_tracks: false,
        };
        let wheels = half_wheels();
        let lag = wheels[1].offset / (25.0 / 3.6);
        let h = 2.5e-4;
        let times: Vec<f64> = (0..12000).map(|k| k as f64 * h).collect();
        let z = signal(&road, &wheels, DISPLACEMENT, &times).unwrap();
        let v = signal(&road, &wheels, VELOCITY, &times).unwrap();
        let mut displacement = RoadState::new(&road, &wheels, DISPLACEMENT, h).unwrap();
        let mut velocity = RoadState::new(&road, &wheels, VELOCITY, h).unwrap();
        for (k, &t) in times.iter().enumerate() {
            displacement.prepare_step(t, h);
            velocity.prepare_step(t, h);
            assert_eq!(displacement.w(0), &z[2 * k..2 * k + 2], "t = {t}");
            for (w, s) in [(0, t), (1, t - lag)] {
                // a step inside one sample interval reads that sample's velocity
                if s > 0.0 && (s / 1e-3).floor() == ((s + h) / 1e-3).floor() {
                    let (a, b) = (velocity.w(0)[w], v[2 * k + w]);
                    assert!(
                        (a - b).abs() <= 1e-9 * b.abs().max(1e-3),
                        "t = {t}: {a} {b}"
                    );
                }
            }
        }
        let e = signal(&road, &wheels, VELOCITY, &[1.0, 0.5]).unwrap_err();
        assert!(
            e.to_string().starts_with("t: expected non-decreasing"),
            "{e}"
        );
    }
}
