//! The kernel: one model's exact step or RK4 step for L runs side by side, over fixed-size
//! arrays (`[[f64; L]; N]` is state i of every lane), in the general stepper's order of
//! operations (see the parent module); the plant's matrices and the law's gain are the
//! group's, re-evaluated per stage when masses follow schedules or the law blends gains.

// The kernels index fixed-size arrays by state and lane on purpose: the loops over lanes are
// what the compiler turns into vector operations.
#![allow(clippy::needless_range_loop)]

use super::super::{
    end_share, short_delay_needs_unclipped_law, singular_implicit_end, step_end, step_time,
    Simulation,
};
use crate::control::{Law, SlidingMode};
use crate::delay::{HistoryIndex, Reading};
use crate::error::{Error, Result};
use crate::road::NoiseLanes;
use crate::sim::delay_grid::DelayGrid;
use crate::sim::exact::{Discretised, ImplicitEnd, RowMajor};
use crate::sim::ChannelStats;
use aligned_vec::{avec, AVec};
use nalgebra::DMatrix;
use std::sync::atomic::{compiler_fence, Ordering};

mod lean;
use lean::LeanExact;

/// A matrix of R rows and C columns, row by row.
type Mat<const R: usize, const C: usize> = [[f64; C]; R];

fn from_row_major<const R: usize, const C: usize>(m: &RowMajor) -> Mat<R, C> {
    assert_eq!((m.rows, m.cols), (R, C), "kernel dimensions");
    std::array::from_fn(|r| std::array::from_fn(|c| m.data[r * C + c]))
}

fn from_dmatrix<const R: usize, const C: usize>(m: &DMatrix<f64>) -> Mat<R, C> {
    assert_eq!(m.shape(), (R, C), "kernel dimensions");
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

/// A matrix of R rows and C columns, column by column (`m[c][r]`).
type Cols<const R: usize, const C: usize> = [[f64; R]; C];

fn columns_from_row_major<const R: usize, const C: usize>(m: &RowMajor) -> Cols<R, C> {
    assert_eq!((m.rows, m.cols), (R, C), "kernel dimensions");
    std::array::from_fn(|c| std::array::from_fn(|r| m.data[r * C + c]))
}

fn columns_from_dmatrix<const R: usize, const C: usize>(m: &DMatrix<f64>) -> Cols<R, C> {
    assert_eq!(m.shape(), (R, C), "kernel dimensions");
    std::array::from_fn(|c| std::array::from_fn(|r| m[(r, c)]))
}

/// out += m v for `m` by columns, as `control::mul_add` does for a column-major matrix: each
/// out[r] adds its products in column order, starting from its own value. One lane: the
/// columns outer, so that the rows' additions run side by side in vectors; several lanes:
/// the rows outer, so that the lanes do.
#[inline(always)]
fn cols_mul_add<const L: usize, const R: usize, const C: usize>(
    m: &Cols<R, C>,
    v: &[[f64; L]; C],
    out: &mut [[f64; L]; R],
) {
    if L == 1 {
        // the sums in a plain array of their own: kept in `out`'s shape, the first row's
        // sum went through an integer register at every column (seen in the full car's
        // exact step)
        let mut acc: [f64; R] = std::array::from_fn(|r| out[r][0]);
        for (column, vc) in m.iter().zip(v) {
            for (o, &a) in acc.iter_mut().zip(column) {
                *o += a * vc[0];
            }
        }
        for (o, a) in out.iter_mut().zip(acc) {
            o[0] = a;
        }
        return;
    }
    for (r, o) in out.iter_mut().enumerate() {
        let mut acc = *o;
        for (column, vc) in m.iter().zip(v) {
            let a = column[r];
            for l in 0..L {
                acc[l] += a * vc[l];
            }
        }
        *o = acc;
        // LLVM's loop vectoriser took this loop's rows side by side, with gathers and
        // scatters across the lanes' arrays (the AVX-512 copies of the half and full car,
        // where a matrix has few columns: their lanes ran 1.3-2.2 x slower); it leaves a
        // loop with a fence alone. A compiler fence emits no instruction.
        compiler_fence(Ordering::SeqCst);
    }
}

/// out += m v, each row's products summed from -0.0, as `RowMajor::mul_add`.
#[inline(always)]
fn row_mul_add<const L: usize, const R: usize, const C: usize>(
    m: &Mat<R, C>,
    v: &[[f64; L]; C],
    out: &mut [[f64; L]; R],
) {
    for r in 0..R {
        let mut acc = [-0.0; L];
        for c in 0..C {
            let a = m[r][c];
            for l in 0..L {
                acc[l] += a * v[c][l];
            }
        }
        for l in 0..L {
            out[r][l] += acc[l];
        }
    }
}

/// out += m v for `m` by columns, with `row_mul_add`'s bits: each row's products summed in
/// column order from -0.0, then added to out. One lane: the columns outer (the rows run side
/// by side in vectors); several lanes: the rows outer (the lanes do).
#[inline(always)]
fn cols_row_mul_add<const L: usize, const R: usize, const C: usize>(
    m: &Cols<R, C>,
    v: &[[f64; L]; C],
    out: &mut [[f64; L]; R],
) {
    let mut acc = [[-0.0; L]; R];
    cols_mul_add(m, v, &mut acc);
    for (o, a) in out.iter_mut().zip(&acc) {
        for l in 0..L {
            o[l] += a[l];
        }
    }
}

/// Forces of every lane saturated at +-their limit, when there is one, as `stepper::saturate`.
#[inline(always)]
fn saturated<const L: usize, const NU: usize>(
    limit: Option<&[f64; NU]>,
    mut f: [[f64; L]; NU],
) -> [[f64; L]; NU] {
    if let Some(limit) = limit {
        for (row, &m) in f.iter_mut().zip(limit) {
            for v in row.iter_mut() {
                *v = v.clamp(-m, m);
            }
        }
    }
    f
}

/// A stage state x + a k of every lane (the plant's or the controller's), as `rk4_step`.
#[inline(always)]
fn stage_state<const L: usize, const R: usize>(
    x: &[[f64; L]; R],
    k: &[[f64; L]; R],
    a: f64,
    out: &mut [[f64; L]; R],
) {
    // flat: a loop over rows around one over lanes was vectorised across rows, with gathers
    // (as in `cols_mul_add`)
    let (x, k) = (x.as_flattened(), k.as_flattened());
    for ((o, &x), &k) in out.as_flattened_mut().iter_mut().zip(x).zip(k) {
        *o = x + a * k;
    }
}

/// x += h/6 (k1 + 2 k2 + 2 k3 + k4) for every lane, as `rk4_step`.
#[inline(always)]
fn rk4_combine<const L: usize, const R: usize>(
    x: &mut [[f64; L]; R],
    k: &[[[f64; L]; R]; 4],
    h: f64,
) {
    let [k1, k2, k3, k4] = k.each_ref().map(|k| k.as_flattened());
    for (i, x) in x.as_flattened_mut().iter_mut().enumerate() {
        *x += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The lanes' ring of past commands, read as `ControlHistory::read`: on a cache-line
/// boundary, so that with L a multiple of 8 every entry starts on one.
struct LaneHistory<const L: usize, const NU: usize> {
    index: HistoryIndex,
    data: AVec<[[f64; L]; NU]>,
}

impl<const L: usize, const NU: usize> LaneHistory<L, NU> {
    #[inline(always)]
    fn push(&mut self, u: &[[f64; L]; NU]) {
        let slot = self.index.push();
        self.data[slot] = *u;
    }

    /// u(tau) as `ControlHistory::read`: when tau lies between two grid points of the ring
    /// (a delay of at least a step, the common case) without `HistoryIndex::locate`'s
    /// dispatch, with its j, s and blend (so its bits); otherwise through it.
    #[inline(always)]
    fn read(&self, tau: f64, t_stage: f64, u_stage: &[[f64; L]; NU], out: &mut [[f64; L]; NU]) {
        let index = &self.index;
        let t_newest = index.newest as f64 * index.step();
        if tau >= 0.0 && tau < t_newest {
            let x = tau / index.step();
            let j = (x as i64).min(index.newest - 1); // x >= 0: truncation is the floor
            if j > index.newest - index.capacity as i64 {
                let s = (x - j as f64).min(1.0);
                let (a, b) = (&self.data[index.slot(j)], &self.data[index.slot(j + 1)]);
                Self::blend(a, b, s, out);
                return;
            }
        }
        self.read_located(tau, t_stage, u_stage, out);
    }

    #[inline(always)]
    fn blend(a: &[[f64; L]; NU], b: &[[f64; L]; NU], s: f64, out: &mut [[f64; L]; NU]) {
        for k in 0..NU {
            for l in 0..L {
                out[k][l] = a[k][l] + s * (b[k][l] - a[k][l]);
            }
        }
    }

    #[inline(never)]
    fn read_located(
        &self,
        tau: f64,
        t_stage: f64,
        u_stage: &[[f64; L]; NU],
        out: &mut [[f64; L]; NU],
    ) {
        let (a, b, s) = match self.index.locate(tau, t_stage) {
            Reading::Zero => {
                *out = [[0.0; L]; NU];
                return;
            }
            Reading::Stage => {
                *out = *u_stage;
                return;
            }
            Reading::NewestToStage { newest, s } => {
                (&self.data[self.index.slot(newest)], u_stage, s)
            }
            Reading::Between { j, s } => (
                &self.data[self.index.slot(j)],
                &self.data[self.index.slot(j + 1)],
                s,
            ),
        };
        Self::blend(a, b, s, out);
    }

    /// Lane l's ring, laid out as `ControlHistory` keeps it.
    fn column(&self, l: usize) -> impl Iterator<Item = f64> + '_ {
        self.data
            .iter()
            .flat_map(move |entry| entry.iter().map(move |v| v[l]))
    }
}

/// The statistics of every channel and lane, accumulated as `Simulation::record` does
/// (rows of whole cache lines, in this order: see `Kernel`).
#[repr(C)]
struct LaneStats<const L: usize, const W: usize> {
    integral_sq: [[f64; L]; W],
    integral: [[f64; L]; W],
    peak: [[f64; L]; W],
    peak_time: [[f64; L]; W],
}

impl<const L: usize, const W: usize> LaneStats<L, W> {
    /// Statistics of no sample.
    fn zero() -> Self {
        let zero = [[0.0; L]; W];
        LaneStats {
            integral_sq: zero,
            integral: zero,
            peak: zero,
            peak_time: zero,
        }
    }

    /// One pass over channels x lanes as flat arrays (a loop over channels around a loop over
    /// lanes was vectorised across channels, with gathers).
    #[inline(always)]
    fn record(&mut self, sample: &[[f64; L]; W], t: f64, dt: f64) {
        let values = sample.as_flattened();
        let sq = self.integral_sq.as_flattened_mut();
        let int = self.integral.as_flattened_mut();
        let peak = self.peak.as_flattened_mut();
        let peak_time = self.peak_time.as_flattened_mut();
        // the two sums one loop each, then the peak with its time: each loop vectorises on
        // its own (a loop of all four, the peak then written as selects, fed the sums
        // through one scalar chain per channel)
        for (sq, v) in sq.iter_mut().zip(values) {
            *sq += v * v * dt;
        }
        for (int, v) in int.iter_mut().zip(values) {
            *int += v * dt;
        }
        // The scalar `if |v| > peak { peak = |v|; peak_time = t }` as maxima, not as selects
        // of the stored values: LLVM makes a store of `if c { a } else { *p }` a masked
        // store, slow on AMD's Zen 3 (there the two selects took 40 % of the quarter car's
        // lanes). The same bits: a peak is never NaN nor -0 (zero or a magnitude), so
        // `peak.max(|v|)` is the select; the samples come in time order, so t >= peak_time,
        // and the larger of peak_time and (t when |v| > peak, else -inf) is the select too.
        for (peak_time, (peak, v)) in peak_time.iter_mut().zip(peak.iter_mut().zip(values)) {
            let candidate = if v.abs() > *peak {
                t
            } else {
                f64::NEG_INFINITY
            };
            *peak_time = peak_time.max(candidate);
            *peak = peak.max(v.abs());
        }
    }

    fn column(&self, l: usize) -> Vec<ChannelStats> {
        (0..W)
            .map(|c| ChannelStats {
                integral_sq: self.integral_sq[c][l],
                integral: self.integral[c][l],
                peak: self.peak[c][l],
                peak_time: self.peak_time[c][l],
            })
            .collect()
    }
}

/// The exact step's matrices (`exact.rs`).
struct ExactPart<const N: usize, const NU: usize, const NW: usize> {
    phi: Cols<N, N>,
    gamma0: Cols<N, NU>,
    gamma1: Cols<N, NU>,
    psi0: Cols<N, NW>,
    psi1: Cols<N, NW>,
    /// The implicit end's inverse, computed by the scalar step's own code for the last
    /// (gain, m_a s).
    discretised: std::sync::Arc<Discretised>,
    implicit: ImplicitEnd,
    inverse: Option<((usize, u64), Mat<N, N>)>,
}

impl<const N: usize, const NU: usize, const NW: usize> ExactPart<N, NU, NW> {
    /// (I - c Gamma1 K)^-1 (c = m_a s) from the scalar step's `ImplicitEnd`, kept for the
    /// last gain (its mode) and c.
    #[inline(never)]
    fn inverse_for(&mut self, gain: &DMatrix<f64>, mode: usize, c: f64) -> Result<Mat<N, N>> {
        let key = (mode, c.to_bits());
        if let Some((last, inverse)) = &self.inverse {
            if *last == key {
                return Ok(*inverse);
            }
        }
        let inverse = self
            .implicit
            .inverse_for(&self.discretised, gain, mode, c)
            .map(from_row_major)
            .ok_or_else(singular_implicit_end)?;
        self.inverse = Some((key, inverse));
        Ok(inverse)
    }

    /// x(t + h) = (I - c Gamma1 K)^-1 rhs of every lane, one inverse for all (m_a = 1).
    #[inline(always)]
    fn solve_end<const L: usize>(
        &mut self,
        gain: &DMatrix<f64>,
        c: f64,
        rhs: &[[f64; L]; N],
    ) -> Result<[[f64; L]; N]> {
        let inverse = self.inverse_for(gain, 0, c)?;
        let mut next = [[0.0; L]; N];
        row_mul_add(&inverse, rhs, &mut next);
        Ok(next)
    }
}

/// Which output step an internal step belongs to, counted as the loops (`advance`'s and
/// `advance_lean`'s) go: the output step j and internal step s of it, where i / sub and
/// i % sub cost an integer division a step.
struct OutputClock {
    j: u64,
    s: u64,
    sub: u64,
}

impl OutputClock {
    /// At the start of output step `done`, of `sub` internal steps.
    fn new(done: u64, sub: u64) -> Self {
        OutputClock { j: done, s: 0, sub }
    }

    /// The output step to record at the current internal step: its first one records.
    #[inline(always)]
    fn record_at(&self) -> Option<u64> {
        (self.s == 0).then_some(self.j)
    }

    /// Counts the current internal step done; the output steps done when it ends one.
    #[inline(always)]
    fn tick(&mut self) -> Option<u64> {
        self.s += 1;
        if self.s < self.sub {
            return None;
        }
        (self.j, self.s) = (self.j + 1, 0);
        Some(self.j)
    }
}

/// Steps whose delays the loops (RK4's and the lean exact step's) evaluate ahead of them.
const DELAY_BLOCK: usize = 32;

/// The delay at an RK4 step's start, middle and end, evaluated ahead of the step (the same
/// values at the same times): the evaluations, independent of one another, then overlap,
/// where inside each step the stages waited for their own.
#[derive(Clone, Copy, Default)]
struct StageDelays {
    start: f64,
    middle: f64,
    end: f64,
}

impl StageDelays {
    /// The delays of internal steps `steps` (at most `DELAY_BLOCK`) into `ahead`, `start` the
    /// first one's start (the previous step's end: the same point); returns the last one's
    /// end.
    #[inline(always)]
    fn fill(
        grid: &mut DelayGrid,
        start: f64,
        steps: std::ops::Range<u64>,
        ahead: &mut [StageDelays; DELAY_BLOCK],
    ) -> f64 {
        // each step's middle and end
        let mut points = [0.0; 2 * DELAY_BLOCK];
        grid.fill_steps(steps.clone(), &mut points);
        let mut start = start;
        let taken = ahead.iter_mut().zip(points.chunks_exact(2));
        for (d, pair) in taken.take((steps.end - steps.start) as usize) {
            *d = StageDelays {
                start,
                middle: pair[0],
                end: pair[1],
            };
            start = pair[1];
        }
        start
    }
}

/// RK4's plant matrices.
struct Rk4Part<const N: usize, const NU: usize, const NW: usize> {
    a: Cols<N, N>,
    b: Cols<N, NU>,
    b1: Cols<N, NW>,
}

/// The dynamic output-feedback law (3.46): x_c' = A_c x_c + A_cd x_c(t - d) + B_c C x,
/// u = C_c x_c, with NC controller states.
struct OutputPart<const N: usize, const NU: usize, const NC: usize> {
    ac: Cols<NC, NC>,
    acd: Cols<NC, NC>,
    cc: Cols<NU, NC>,
    /// Columns of B_c and rows of C, one per measured output.
    bc_columns: Vec<[f64; NC]>,
    c_rows: Vec<[f64; N]>,
}

/// The adaptive sliding-mode law (6.4), (6.17): controller state [sigma, delta_hat]
/// (NC = NU + 1), the surface G and the compensation Gamma of (6.5), and G A(h), G B(h) of
/// sigma' blended for the group's masses (`Kernel::evaluate`, with the law's gain K(h)).
struct SlidingPart<const N: usize, const NU: usize> {
    /// lambda, eta and the boundary layer.
    law: SlidingMode,
    surface: Cols<NU, N>,
    compensation: Option<Cols<NU, N>>,
    ga: Cols<NU, N>,
    gb: Cols<NU, NU>,
}

impl<const N: usize, const NU: usize> SlidingPart<N, NU> {
    /// s = G x - sigma of every lane, as `control::sliding_variable`.
    #[inline(always)]
    fn sliding_variable<const L: usize, const NC: usize>(
        &self,
        x: &[[f64; L]; N],
        xc: &[[f64; L]; NC],
    ) -> [[f64; L]; NU] {
        let mut s = [[0.0; L]; NU];
        for r in 0..NU {
            for l in 0..L {
                s[r][l] = -xc[r][l];
            }
        }
        cols_mul_add(&self.surface, x, &mut s);
        s
    }

    /// u -= rho sgn(s) (rho = lambda + delta_hat ||x||) and u -= Gamma x, as
    /// `Controller::command` adds them to the PDC part.
    #[inline(always)]
    fn switch<const L: usize, const NC: usize>(
        &self,
        x: &[[f64; L]; N],
        xc: &[[f64; L]; NC],
        u: &mut [[f64; L]; NU],
    ) {
        let s = self.sliding_variable(x, xc);
        let norm_x = lane_norms(x);
        for r in 0..NU {
            for l in 0..L {
                let rho = self.law.lambda + xc[NU][l] * norm_x[l];
                u[r][l] -= rho * self.law.switching(s[r][l]);
            }
        }
        if let Some(gamma) = &self.compensation {
            let mut g = [[0.0; L]; NU];
            cols_mul_add(gamma, x, &mut g);
            for r in 0..NU {
                for l in 0..L {
                    u[r][l] -= g[r][l];
                }
            }
        }
    }

    /// [sigma', delta_hat'] = [(G A(h) + G B(h) K(h)) x, eta ||s|| ||x||], as
    /// `Controller::state_derivative`.
    #[inline(always)]
    fn derivative<const L: usize, const NC: usize>(
        &self,
        gain: &Cols<NU, N>,
        x: &[[f64; L]; N],
        xc: &[[f64; L]; NC],
        dxc: &mut [[f64; L]; NC],
    ) {
        let mut sigma_dot = [[0.0; L]; NU];
        cols_mul_add(&self.ga, x, &mut sigma_dot);
        let mut kx = [[0.0; L]; NU];
        cols_mul_add(gain, x, &mut kx);
        cols_mul_add(&self.gb, &kx, &mut sigma_dot);
        dxc[..NU].copy_from_slice(&sigma_dot);
        let (norm_s, norm_x) = (lane_norms(&self.sliding_variable(x, xc)), lane_norms(x));
        for l in 0..L {
            dxc[NU][l] = self.law.eta.map_or(0.0, |eta| eta * norm_s[l] * norm_x[l]);
        }
    }
}

/// ||v|| of every lane, the squares summed in order as `control::norm`.
#[inline(always)]
fn lane_norms<const L: usize, const R: usize>(v: &[[f64; L]; R]) -> [f64; L] {
    let mut sq = [-0.0; L];
    for row in v {
        for l in 0..L {
            sq[l] += row[l] * row[l];
        }
    }
    sq.map(f64::sqrt)
}

enum Scheme<const L: usize, const N: usize, const NU: usize, const NW: usize> {
    Exact(Box<ExactPart<N, NU, NW>>),
    Rk4(Box<Rk4Part<N, NU, NW>>),
}

/// The exact step (or RK4) of one model for `LANES` runs: N states, NU forces, NW road inputs,
/// NZ1 performance and NZ2 constraint outputs, W = N + NZ1 + NZ2 + 2 NU + NW sample channels,
/// NC controller states (output feedback: as many as the plant's; sliding mode: NU + 1; 0
/// otherwise) and LINE values in the delay line (the command, and output feedback's
/// controller state: NU + NC there, NU otherwise).
#[repr(C, align(64))]
pub(super) struct Kernel<
    const L: usize,
    const N: usize,
    const NU: usize,
    const NW: usize,
    const NZ1: usize,
    const NZ2: usize,
    const W: usize,
    const NC: usize,
    const LINE: usize,
> {
    // The lanes' rows first, in this order (`repr(C)`): with L a multiple of 8, each has a
    // size of whole cache lines, so that on the struct's 64-byte boundary every row starts
    // on one and a row's wide loads and stores never span two lines.
    x: [[f64; L]; N],
    xc: [[f64; L]; NC],
    /// Commanded u, and the applied m_a u(t - d(t)).
    u: [[f64; L]; NU],
    u_applied: [[f64; L]; NU],
    /// What the plant takes at the step start: u_applied + g(x), saturated at the force limit.
    plant_input: [[f64; L]; NU],
    u_end: [[f64; L]; NU],
    df: [[f64; L]; NU],
    w0: [[f64; L]; NW],
    w1: [[f64; L]; NW],
    /// [x, z1, z2, u, plant_input, w] at the step start, and at t = 0.
    sample: [[f64; L]; W],
    first_sample: [[f64; L]; W],
    stats: LaneStats<L, W>,
    /// Mode feedback: each lane's current gain (its mode's, from `mode_gains`).
    lane_gain: [[[f64; L]; N]; NU],
    /// Each lane's actuator effectiveness m_a (1 without faults).
    effectiveness: [f64; L],
    /// Each lane's output samples at which a limit was reached (`Stats::limited_samples`).
    limited_samples: [u64; L],
    h: f64,
    dt: f64,
    divergence_limit: f64,
    u_max: Option<f64>,
    /// The actuator's force limit, one per input (`RunSpec::force_limit`).
    force_limit: Option<[f64; NU]>,
    /// The lanes' white-noise roads side by side, when every road is one with the same
    /// parameters; otherwise each lane's road is evaluated on its own.
    noise: Option<NoiseLanes<L>>,
    scheme: Scheme<L, N, NU, NW>,
    gain: Option<(DMatrix<f64>, Cols<NU, N>)>,
    /// What `at` re-evaluates at each stage: the plant's matrices (a mass follows a schedule)
    /// and the law's gain (fuzzy PDC), and the stage time they were last evaluated at.
    varying_plant: bool,
    blended_gain: bool,
    evaluated_at: f64,
    /// Markov faults in some lane: each lane's mode and actuator effectiveness, read from its
    /// run's fault process at every stage, as `Simulation::inputs` reads them.
    faulty: bool,
    /// Mode feedback: the gain of every mode, and each lane's current mode.
    mode_gains: Vec<Mat<NU, N>>,
    lane_mode: [usize; L],
    output: Option<Box<OutputPart<N, NU, NC>>>,
    sliding: Option<Box<SlidingPart<N, NU>>>,
    /// The actuator nonlinearity g(x) = Gamma x added to the applied force.
    nonlinearity: Option<Cols<NU, N>>,
    c1: Cols<NZ1, N>,
    d1: Cols<NZ1, NU>,
    c2: Cols<NZ2, N>,
    d2: Cols<NZ2, NW>,
    history: LaneHistory<L, LINE>,
    /// The time of `sample` while its statistics wait for the next sample (`settle_stats`).
    unsettled: Option<f64>,
    /// The lean exact step's matrices, when the group qualifies (`lean.rs`).
    lean: Option<LeanExact<N, NU, NW>>,
}

impl<
        const L: usize,
        const N: usize,
        const NU: usize,
        const NW: usize,
        const NZ1: usize,
        const NZ2: usize,
        const W: usize,
        const NC: usize,
        const LINE: usize,
    > Kernel<L, N, NU, NW, NZ1, NZ2, W, NC, LINE>
{
    pub(super) fn new(sims: &[Simulation]) -> Box<Self> {
        let first = &sims[0];
        assert_eq!(first.sizes[..5], [N, NZ1, NZ2, NU, NW], "kernel dimensions");
        assert_eq!(W, N + NZ1 + NZ2 + 2 * NU + NW, "kernel dimensions");
        assert_eq!(first.xc.len(), NC, "kernel dimensions");
        assert_eq!(
            (first.line_now.len(), LINE),
            (NU + first.delayed_states, NU + first.delayed_states),
            "kernel dimensions"
        );
        let ss = &first.plant.ss;
        let scheme = Self::scheme(first);
        let gain = match &first.controller.law {
            Law::StateFeedback { gain } => Some((gain.clone(), columns_from_dmatrix(gain))),
            // blended at each stage by `at`
            Law::FuzzyStateFeedback { .. } | Law::SlidingMode(_) => {
                Some((DMatrix::zeros(NU, N), [[0.0; NU]; N]))
            }
            _ => None,
        };
        let blended_gain = matches!(
            first.controller.law,
            Law::FuzzyStateFeedback { .. } | Law::SlidingMode(_)
        );
        let mode_gains = match &first.controller.law {
            Law::ModeFeedback { gains } => gains.iter().map(from_dmatrix).collect(),
            _ => Vec::new(),
        };
        let output = Self::output_part(&first.controller.law);
        let sliding = Self::sliding_part(&first.controller.law);
        let (x, xc) = Self::lane_states(sims);
        let force_limit = (first.force_limit.as_ref()).map(|l| std::array::from_fn(|k| l[k]));
        let mut kernel = Box::new(Kernel {
            h: first.h,
            dt: first.settings.dt,
            divergence_limit: first.settings.divergence_limit,
            u_max: first.controller.u_max,
            force_limit,
            limited_samples: [0; L],
            noise: NoiseLanes::new(sims.iter().map(|s| &s.road)),
            scheme,
            gain,
            varying_plant: !first.plant.is_time_invariant(),
            blended_gain,
            evaluated_at: f64::NAN,
            faulty: sims.iter().any(|s| s.faults.is_some()),
            effectiveness: [1.0; L],
            mode_gains,
            lane_gain: [[[0.0; L]; N]; NU],
            lane_mode: [usize::MAX; L],
            output,
            sliding,
            nonlinearity: first.nonlinearity.as_ref().map(columns_from_dmatrix),
            c1: columns_from_dmatrix(&ss.c1),
            d1: columns_from_dmatrix(&ss.d1),
            c2: columns_from_dmatrix(&ss.c2),
            d2: columns_from_dmatrix(&ss.d2),
            history: LaneHistory {
                data: avec![[[0.0; L]; LINE]; first.history.index().capacity],
                index: first.history.index().clone(),
            },
            x,
            xc,
            u: [[0.0; L]; NU],
            u_applied: [[0.0; L]; NU],
            plant_input: [[0.0; L]; NU],
            u_end: [[0.0; L]; NU],
            df: [[0.0; L]; NU],
            w0: [[0.0; L]; NW],
            w1: [[0.0; L]; NW],
            sample: [[0.0; L]; W],
            first_sample: [[0.0; L]; W],
            stats: LaneStats::zero(),
            unsettled: None,
            lean: None,
        });
        kernel.lean = kernel.lean_part(first);
        kernel
    }

    /// The step of the first run's method: its exact discretisation or its RK4 matrices.
    fn scheme(first: &Simulation) -> Scheme<L, N, NU, NW> {
        let ss = &first.plant.ss;
        match &first.exact {
            Some(ex) => Scheme::Exact(Box::new(ExactPart {
                phi: columns_from_row_major(&ex.d.phi),
                gamma0: columns_from_row_major(&ex.d.gamma0),
                gamma1: columns_from_row_major(&ex.d.gamma1),
                psi0: columns_from_row_major(&ex.d.psi0),
                psi1: columns_from_row_major(&ex.d.psi1),
                discretised: ex.d.clone(),
                implicit: ImplicitEnd::default(),
                inverse: None,
            })),
            None => Scheme::Rk4(Box::new(Rk4Part {
                a: columns_from_dmatrix(&ss.a),
                b: columns_from_dmatrix(&ss.b),
                b1: columns_from_dmatrix(&ss.b1),
            })),
        }
    }

    /// Whether the group's RK4 step can go without what a constant plant under a passive or
    /// state-feedback law, without faults, a nonlinearity or a controller state, leaves as it
    /// is (`at`, `effective`, `plant_input`, the controller's derivative, the command's other
    /// parts): the same operations on the same values, none of the checks. Constant in NC, so
    /// that kernels with a controller state compile no lean copy.
    #[inline(always)]
    fn rk4_is_lean(&self) -> bool {
        matches!(self.scheme, Scheme::Rk4(_))
            && NC == 0
            && !(self.varying_plant || self.blended_gain || self.faulty)
            && self.mode_gains.is_empty()
            && self.output.is_none()
            && self.sliding.is_none()
            && self.nonlinearity.is_none()
            && self.force_limit.is_none()
    }

    /// The fixed-size matrices of a dynamic output feedback (3.46), None for another law.
    fn output_part(law: &Law) -> Option<Box<OutputPart<N, NU, NC>>> {
        let Law::OutputFeedback { ac, acd, bc, cc, c } = law else {
            return None;
        };
        Some(Box::new(OutputPart {
            ac: columns_from_dmatrix(ac),
            acd: columns_from_dmatrix(acd),
            cc: columns_from_dmatrix(cc),
            bc_columns: (0..bc.ncols())
                .map(|j| std::array::from_fn(|r| bc[(r, j)]))
                .collect(),
            c_rows: (0..c.nrows())
                .map(|j| std::array::from_fn(|k| c[(j, k)]))
                .collect(),
        }))
    }

    /// The sliding-mode law's fixed-size part, None for another law (G A(h) and G B(h) are
    /// blended by `evaluate`).
    fn sliding_part(law: &Law) -> Option<Box<SlidingPart<N, NU>>> {
        let Law::SlidingMode(sm) = law else {
            return None;
        };
        assert_eq!(NC, NU + 1, "kernel dimensions");
        Some(Box::new(SlidingPart {
            law: (**sm).clone(),
            surface: columns_from_dmatrix(&sm.surface),
            compensation: sm.compensation.as_ref().map(columns_from_dmatrix),
            ga: [[0.0; NU]; N],
            gb: [[0.0; NU]; NU],
        }))
    }

    /// The runs' plant and controller states, one lane each.
    fn lane_states(sims: &[Simulation]) -> ([[f64; L]; N], [[f64; L]; NC]) {
        let (mut x, mut xc) = ([[0.0; L]; N], [[0.0; L]; NC]);
        for (l, sim) in sims.iter().enumerate() {
            for (xi, v) in x.iter_mut().zip(&sim.x) {
                xi[l] = *v;
            }
            for (xi, v) in xc.iter_mut().zip(&sim.xc) {
                xi[l] = *v;
            }
        }
        (x, xc)
    }

    /// The lanes' road values at the step ends, each lane's road advanced as its run's.
    #[inline(always)]
    fn roads(&mut self, sims: &mut [Simulation], t: f64) {
        if let Some(noise) = &mut self.noise {
            noise.ends(t, self.h, &mut self.w0, &mut self.w1);
            return;
        }
        for (l, sim) in sims.iter_mut().enumerate() {
            sim.road.prepare_ends(t, self.h);
            let (a, b) = (sim.road.w(0), sim.road.w(2));
            for k in 0..NW {
                self.w0[k][l] = a[k];
                self.w1[k][l] = b[k];
            }
        }
    }

    /// The lanes' road values at the three stages of an RK4 step into `w`, as
    /// `RoadState::prepare_step`; `w0` gets stage 0 (for the sample).
    #[inline(always)]
    fn road_stages(&mut self, sims: &mut [Simulation], t: f64, w: &mut [[[f64; L]; NW]; 3]) {
        if let Some(noise) = &mut self.noise {
            noise.stages(t, self.h, w);
        } else {
            for (l, sim) in sims.iter_mut().enumerate() {
                sim.road.prepare_step(t, self.h);
                for (stage, ws) in w.iter_mut().enumerate() {
                    let values = sim.road.w(stage);
                    for k in 0..NW {
                        ws[k][l] = values[k];
                    }
                }
            }
        }
        self.w0 = w[0];
    }

    /// The plant's matrices and the law's gain at stage time `ts`, shared by every lane (a
    /// group's runs have one plant and one law): re-evaluated, as the general stepper's
    /// `Plant::at` and `Controller::command` do, when a mass follows a schedule or the law
    /// blends fuzzy gains (once for constant masses).
    #[inline(always)]
    fn at<const LEAN: bool>(&mut self, sims: &mut [Simulation], ts: f64) {
        if LEAN {
            return;
        }
        let stale = if self.varying_plant {
            ts != self.evaluated_at
        } else {
            self.blended_gain && self.evaluated_at.is_nan()
        };
        if stale {
            self.evaluate(&mut sims[0], ts);
        }
        if self.faulty || !self.mode_gains.is_empty() {
            self.lanes_at(sims, ts);
        }
    }

    /// Each lane's fault mode and effectiveness at `ts` (its run's own process, advanced as
    /// the general stepper advances it), and its mode's gain under mode feedback.
    #[inline(always)]
    fn lanes_at(&mut self, sims: &mut [Simulation], ts: f64) {
        for (l, sim) in sims.iter_mut().enumerate() {
            if let Some(f) = &mut sim.faults {
                (sim.mode, sim.effectiveness) = f.at(ts);
            }
            self.effectiveness[l] = sim.effectiveness;
            if !self.mode_gains.is_empty() && sim.mode != self.lane_mode[l] {
                self.lane_mode[l] = sim.mode;
                let gain = &self.mode_gains[sim.mode];
                for r in 0..NU {
                    for c in 0..N {
                        self.lane_gain[r][c][l] = gain[r][c];
                    }
                }
            }
        }
    }

    #[inline(never)]
    fn evaluate(&mut self, sim: &mut Simulation, ts: f64) {
        self.evaluated_at = ts;
        sim.plant.at(ts);
        if self.varying_plant {
            let ss = &sim.plant.ss;
            if let Scheme::Rk4(rk) = &mut self.scheme {
                (rk.a, rk.b, rk.b1) = (
                    columns_from_dmatrix(&ss.a),
                    columns_from_dmatrix(&ss.b),
                    columns_from_dmatrix(&ss.b1),
                );
            }
            (self.c1, self.d1) = (columns_from_dmatrix(&ss.c1), columns_from_dmatrix(&ss.d1));
            (self.c2, self.d2) = (columns_from_dmatrix(&ss.c2), columns_from_dmatrix(&ss.d2));
        }
        if let Some(sm) = &mut self.sliding {
            let blend = sim
                .controller
                .sliding_blend(sim.plant.masses(), &mut sim.scratch)
                .expect("a sliding-mode law has its blends");
            (sm.ga, sm.gb) = (
                columns_from_dmatrix(blend.ga),
                columns_from_dmatrix(blend.gb),
            );
            if let Some((_, mat)) = &mut self.gain {
                *mat = columns_from_dmatrix(blend.gain);
            }
        } else if self.blended_gain {
            let gain = sim
                .controller
                .state_gain(sim.plant.masses(), &mut sim.scratch)
                .expect("a fuzzy PDC law has a gain");
            if let Some((_, mat)) = &mut self.gain {
                *mat = columns_from_dmatrix(gain);
            }
        }
    }

    /// u = K x, u = C_c x_c or the sliding-mode law, clipped, as `Controller::command` (K x
    /// alone, clipped, when `LEAN`: a passive or state-feedback law).
    #[inline(always)]
    fn command<const LEAN: bool>(&self, x: &[[f64; L]; N], xc: &[[f64; L]; NC]) -> [[f64; L]; NU] {
        let mut u = [[0.0; L]; NU];
        if let Some((_, gain)) = &self.gain {
            cols_mul_add(gain, x, &mut u);
        }
        if LEAN {
            return self.clipped(u);
        }
        if let Some(of) = &self.output {
            cols_mul_add(&of.cc, xc, &mut u);
        }
        if !self.mode_gains.is_empty() {
            // u = K_{r_t} x lane by lane, each row's products in column order from 0.0
            for (ur, gr) in u.iter_mut().zip(&self.lane_gain) {
                for (g, xc) in gr.iter().zip(x) {
                    for l in 0..L {
                        ur[l] += g[l] * xc[l];
                    }
                }
            }
        }
        if let Some(sm) = &self.sliding {
            sm.switch(x, xc, &mut u);
        }
        self.clipped(u)
    }

    /// u clipped to the actuator's limit, when it has one.
    #[inline(always)]
    fn clipped(&self, mut u: [[f64; L]; NU]) -> [[f64; L]; NU] {
        if let Some(limit) = self.u_max {
            for v in u.as_flattened_mut() {
                *v = v.clamp(-limit, limit);
            }
        }
        u
    }

    /// The applied force m_a u(t - d(t)) of each lane under faults, as `Simulation::inputs`
    /// scales it (without faults m_a = 1, and 1 u = u).
    #[inline(always)]
    fn effective<const LEAN: bool>(&self, mut u: [[f64; L]; NU]) -> [[f64; L]; NU] {
        if !LEAN && self.faulty {
            for row in &mut u {
                for l in 0..L {
                    row[l] *= self.effectiveness[l];
                }
            }
        }
        u
    }

    /// What the plant takes: u_applied + g(x) under an actuator nonlinearity, saturated at the
    /// force limit, as `Simulation::inputs` forms it.
    #[inline(always)]
    fn plant_input<const LEAN: bool>(
        &self,
        x: &[[f64; L]; N],
        u_applied: &[[f64; L]; NU],
    ) -> [[f64; L]; NU] {
        let mut input = *u_applied;
        if LEAN {
            return input;
        }
        if let Some(gamma) = &self.nonlinearity {
            cols_mul_add(gamma, x, &mut input);
        }
        self.saturated(input)
    }

    /// Forces saturated at +-the actuator's force limit, when it has one, as
    /// `stepper::saturate`.
    #[inline(always)]
    fn saturated(&self, f: [[f64; L]; NU]) -> [[f64; L]; NU] {
        saturated(self.force_limit.as_ref(), f)
    }

    /// Counts, for each lane, whether the current sample has a limit reached: the command at
    /// the law's clip or the force on the plant at the actuator's limit, as
    /// `Simulation::limit_reached`.
    #[inline(always)]
    fn count_limits(&mut self) {
        if self.u_max.is_none() && self.force_limit.is_none() {
            return;
        }
        let u_max = self.u_max.unwrap_or(f64::INFINITY);
        let force_limit = self.force_limit.unwrap_or([f64::INFINITY; NU]);
        for l in 0..L {
            let mut reached = false;
            for k in 0..NU {
                reached |= self.u[k][l].abs() >= u_max;
                reached |= self.plant_input[k][l].abs() >= force_limit[k];
            }
            self.limited_samples[l] += u64::from(reached);
        }
    }

    /// [u, x_c]: what the delay line holds, as `Simulation::inputs` builds it (x_c for
    /// output feedback only).
    #[inline(always)]
    fn line(u: &[[f64; L]; NU], xc: &[[f64; L]; NC]) -> [[f64; L]; LINE] {
        let mut line = [[0.0; L]; LINE];
        line[..NU].copy_from_slice(u);
        line[NU..].copy_from_slice(&xc[..LINE - NU]);
        line
    }

    /// u(tau) and x_c(tau) from the delay line, `line` being the stage's own values.
    #[inline(always)]
    fn delayed(
        history: &LaneHistory<L, LINE>,
        tau: f64,
        t_stage: f64,
        line: &[[f64; L]; LINE],
    ) -> ([[f64; L]; NU], [[f64; L]; NC]) {
        let mut read = [[0.0; L]; LINE];
        history.read(tau, t_stage, line, &mut read);
        let (mut u, mut xc) = ([[0.0; L]; NU], [[0.0; L]; NC]);
        u.copy_from_slice(&read[..NU]);
        xc[..LINE - NU].copy_from_slice(&read[NU..]);
        (u, xc)
    }

    /// The controller state's derivative, as `Controller::state_derivative` (zero but for
    /// output feedback and sliding mode).
    #[inline(always)]
    fn controller_derivative<const LEAN: bool>(
        &self,
        x: &[[f64; L]; N],
        xc: &[[f64; L]; NC],
        xc_delayed: &[[f64; L]; NC],
    ) -> [[f64; L]; NC] {
        let mut dxc = [[0.0; L]; NC];
        if LEAN {
            return dxc;
        }
        if let Some(of) = &self.output {
            cols_mul_add(&of.ac, xc, &mut dxc);
            cols_mul_add(&of.acd, xc_delayed, &mut dxc);
            // Bc (C x): column j of Bc times y_j, y_j summed from -0.0 as `sum` does
            for (bc, c) in of.bc_columns.iter().zip(&of.c_rows) {
                let mut y = [-0.0; L];
                for k in 0..N {
                    for l in 0..L {
                        y[l] += c[k] * x[k][l];
                    }
                }
                for r in 0..NC {
                    for l in 0..L {
                        dxc[r][l] += bc[r] * y[l];
                    }
                }
            }
        }
        if let (Some(sm), Some((_, gain))) = (&self.sliding, &self.gain) {
            sm.derivative(gain, x, xc, &mut dxc);
        }
        dxc
    }

    /// `sample` at the step start, as `Simulation::take_sample` (the previous sample's
    /// statistics taken first).
    #[inline(always)]
    fn take_sample(&mut self) {
        self.settle_stats();
        let mut z1 = [[0.0; L]; NZ1];
        cols_mul_add(&self.c1, &self.x, &mut z1);
        cols_mul_add(&self.d1, &self.plant_input, &mut z1);
        let mut z2 = [[0.0; L]; NZ2];
        cols_mul_add(&self.c2, &self.x, &mut z2);
        cols_mul_add(&self.d2, &self.w0, &mut z2);
        let parts: [&[[f64; L]]; 6] = [&self.x, &z1, &z2, &self.u, &self.plant_input, &self.w0];
        let mut k = 0;
        for part in parts {
            self.sample[k..k + part.len()].copy_from_slice(part);
            k += part.len();
        }
    }

    /// The statistics of the last sample, when they wait: a sample's statistics are taken
    /// when the next sample is (or when `advance` returns), so that their loads follow its
    /// stores by a step. Taken at once, the sample's wide loads (channels side by side) read
    /// stores of single channels still in flight, which the processor cannot forward (the
    /// quarter car's exact step ran 1.27 x faster without its statistics, about 1.05 x
    /// faster with them taken a step later).
    #[inline(always)]
    fn settle_stats(&mut self) {
        if let Some(t) = self.unsettled.take() {
            self.stats.record(&self.sample, t, self.dt);
        }
    }

    /// Statistics of every lane (`settle_stats`), and each running lane's trace, as
    /// `Simulation::record`.
    #[inline(always)]
    fn record(&mut self, sims: &mut [Simulation], failed: &[Option<Error>], j: u64) {
        if j == 0 {
            self.first_sample = self.sample;
        }
        self.count_limits();
        self.unsettled = Some(step_time(j, self.dt));
        // a group's runs share their settings, so the first run's weighting is every run's:
        // asked of it alone, not of every lane's run at every sample
        if sims[0].weighted.is_some() {
            for (l, sim) in sims.iter_mut().enumerate() {
                if let Some(w) = &mut sim.weighted {
                    w.record(self.sample[w.index][l], j, self.dt);
                }
            }
        }
        if sims[0].records_trace_at(j) {
            for (l, sim) in sims.iter_mut().enumerate() {
                if failed[l].is_none() {
                    for (s, v) in sim.sample.iter_mut().zip(&self.sample) {
                        *s = v[l];
                    }
                    for (s, v) in sim.xc.iter_mut().zip(&self.xc) {
                        *s = v[l];
                    }
                    sim.push_trace(j);
                }
            }
        }
    }

    /// Output steps `done..end` of every lane, `sub` integration steps each; `done` counts
    /// them. An error of the whole group ends every lane. Its own frame in debug builds
    /// (whose frames give every inlined local its own slot); inlined into each instruction
    /// set's copy otherwise (`lanes`'s entries).
    #[cfg_attr(debug_assertions, inline(never))]
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn advance(
        &mut self,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        done: &mut u64,
        end: u64,
        sub: u64,
    ) {
        if let Some(lean) = self.lean {
            self.advance_lean(&lean, sims, failed, done, end, sub);
        } else if self.rk4_is_lean() {
            self.advance_blocks::<true>(sims, failed, done, end, sub);
        } else {
            self.advance_blocks::<false>(sims, failed, done, end, sub);
        }
        self.settle_stats();
    }

    /// `advance` but for the lean exact step and the last sample's statistics; the RK4 step
    /// without the checks `rk4_is_lean` finds needless when `LEAN`.
    #[inline(always)]
    fn advance_blocks<const LEAN: bool>(
        &mut self,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        done: &mut u64,
        end: u64,
        sub: u64,
    ) {
        let (first, last) = (*done * sub, end * sub);
        let rk4 = matches!(self.scheme, Scheme::Rk4(_));
        let mut start = if rk4 {
            let grid = &mut sims[0].delays;
            grid.at(grid.start(first))
        } else {
            0.0
        };
        let mut ahead = [StageDelays::default(); DELAY_BLOCK];
        let mut clock = OutputClock::new(*done, sub);
        for block in (first..last).step_by(DELAY_BLOCK) {
            let steps = block..last.min(block + DELAY_BLOCK as u64);
            if rk4 {
                start = StageDelays::fill(&mut sims[0].delays, start, steps.clone(), &mut ahead);
            }
            for (d, i) in ahead.iter().zip(steps) {
                if let Err(e) = self.step::<LEAN>(sims, failed, i, clock.record_at(), d) {
                    super::fail_all(failed, e);
                    return;
                }
                if let Some(ended) = clock.tick() {
                    *done = ended;
                    if failed.iter().all(Option::is_some) {
                        return;
                    }
                }
            }
        }
    }

    /// One step of every lane from internal step index `i` (RK4 without the checks
    /// `rk4_is_lean` finds needless when `LEAN`).
    #[inline(always)]
    fn step<const LEAN: bool>(
        &mut self,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        i: u64,
        record_at: Option<u64>,
        delays: &StageDelays,
    ) -> Result<()> {
        if matches!(self.scheme, Scheme::Exact(_)) {
            self.step_exact(sims, failed, i, record_at)
        } else {
            self.step_rk4::<LEAN>(sims, failed, i, record_at, delays);
            Ok(())
        }
    }

    /// One RK4 step of every lane, as `Simulation::rk4_step`: the delayed line read at every
    /// stage, k = A x + B (m_a u_d + g(x)) + B1 w, with the controller state beside x;
    /// `delays` the delay at its later stages.
    #[inline(always)]
    fn step_rk4<const LEAN: bool>(
        &mut self,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        i: u64,
        record_at: Option<u64>,
        delays: &StageDelays,
    ) {
        let mut w = [[[0.0; L]; NW]; 3];
        let h = self.h;
        let t = step_time(i, h);
        self.road_stages(sims, t, &mut w);
        let (mut k, mut kc) = ([[[0.0; L]; N]; 4], [[[0.0; L]; NC]; 4]);
        self.at::<LEAN>(sims, t);
        let tau = t - delays.start;
        self.u = self.command::<LEAN>(&self.x, &self.xc);
        let line = Self::line(&self.u, &self.xc);
        let (u_applied, xc_delayed) = Self::delayed(&self.history, tau, t, &line);
        self.u_applied = self.effective::<LEAN>(u_applied);
        self.plant_input = self.plant_input::<LEAN>(&self.x, &self.u_applied);
        self.derivative(&self.x, &self.plant_input, &w[0], &mut k[0]);
        kc[0] = self.controller_derivative::<LEAN>(&self.x, &self.xc, &xc_delayed);
        if let Some(j) = record_at {
            self.take_sample();
            self.record(sims, failed, j);
        }
        self.history.push(&line);
        let (mut stage_x, mut stage_xc) = ([[0.0; L]; N], [[0.0; L]; NC]);
        for (slot, stage, c) in [(1usize, 1usize, 0.5), (2, 1, 0.5), (3, 2, 1.0)] {
            stage_state(&self.x, &k[slot - 1], c * h, &mut stage_x);
            stage_state(&self.xc, &kc[slot - 1], c * h, &mut stage_xc);
            let (ts, d) = if slot == 3 {
                (step_end(i, h), delays.end)
            } else {
                (t + c * h, delays.middle)
            };
            self.at::<LEAN>(sims, ts);
            let tau = ts - d;
            let u = self.command::<LEAN>(&stage_x, &stage_xc);
            let (u_applied, xc_delayed) =
                Self::delayed(&self.history, tau, ts, &Self::line(&u, &stage_xc));
            let input = self.plant_input::<LEAN>(&stage_x, &self.effective::<LEAN>(u_applied));
            let mut out = [[0.0; L]; N];
            self.derivative(&stage_x, &input, &w[stage], &mut out);
            k[slot] = out;
            kc[slot] = self.controller_derivative::<LEAN>(&stage_x, &stage_xc, &xc_delayed);
        }
        rk4_combine(&mut self.x, &k, h);
        rk4_combine(&mut self.xc, &kc, h);
        self.check_divergence(sims, failed, step_end(i, h));
    }

    /// out = A x + B u + B1 w, as `Simulation::derivative` (out starts at zero).
    #[inline(always)]
    fn derivative(
        &self,
        x: &[[f64; L]; N],
        u: &[[f64; L]; NU],
        w: &[[f64; L]; NW],
        out: &mut [[f64; L]; N],
    ) {
        let Scheme::Rk4(rk) = &self.scheme else {
            unreachable!("derivative runs the RK4 scheme")
        };
        cols_mul_add(&rk.a, x, out);
        cols_mul_add(&rk.b, u, out);
        cols_mul_add(&rk.b1, w, out);
    }

    /// w(t + h) - w(t) of every lane.
    #[inline(always)]
    fn road_increment(w0: &[[f64; L]; NW], w1: &[[f64; L]; NW]) -> [[f64; L]; NW] {
        let mut dw = [[0.0; L]; NW];
        for k in 0..NW {
            for l in 0..L {
                dw[k][l] = w1[k][l] - w0[k][l];
            }
        }
        dw
    }

    /// The exact step's start at t = t_i: the roads at both ends, each lane's mode and m_a (when
    /// `per_lane`), the command, the applied force and the sample; the line pushed and
    /// returned.
    #[inline(always)]
    fn exact_start(
        &mut self,
        sims: &mut [Simulation],
        failed: &[Option<Error>],
        i: u64,
        per_lane: bool,
        record_at: Option<u64>,
    ) -> [[f64; L]; LINE] {
        let t = step_time(i, self.h);
        self.roads(sims, t);
        if per_lane {
            self.lanes_at(sims, t);
        }
        let tau = t - sims[0].delays.at(sims[0].delays.start(i));
        self.u = self.command::<false>(&self.x, &self.xc);
        let line = Self::line(&self.u, &self.xc);
        let (u_delayed, _) = Self::delayed(&self.history, tau, t, &line);
        self.u_applied = self.effective::<false>(u_delayed);
        self.plant_input = self.saturated(self.u_applied);
        if let Some(j) = record_at {
            self.take_sample();
            self.record(sims, failed, j);
        }
        self.history.push(&line);
        line
    }

    /// One exact step of every lane from internal step index `i`, as `Simulation::exact_step`:
    /// each lane's fault mode and effectiveness read at both ends of the step (m_a = 1
    /// without faults).
    #[inline(always)]
    fn step_exact(
        &mut self,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        i: u64,
        record_at: Option<u64>,
    ) -> Result<()> {
        let h = self.h;
        let t = step_time(i, h);
        let per_lane = self.faulty || !self.mode_gains.is_empty();
        let line = self.exact_start(sims, failed, i, per_lane, record_at);
        let t1 = step_end(i, h);
        if per_lane {
            // m_a and the mode at the step's end (the next step's start reads them again)
            self.lanes_at(sims, t1);
        }
        let d1 = sims[0].delays.at(sims[0].delays.start(i + 1));
        let tau1 = t1 - d1;
        let m_a1 = self.effectiveness;
        let Scheme::Exact(e) = &mut self.scheme else {
            unreachable!("step_exact runs the exact scheme")
        };
        // a local, so that its sums stay in registers (in the struct, each product's
        // accumulation went through a store and a reload on the step's dependent chain)
        let mut next = [[0.0; L]; N];
        cols_row_mul_add(&e.phi, &self.x, &mut next);
        cols_row_mul_add(&e.gamma0, &self.plant_input, &mut next);
        cols_row_mul_add(&e.psi0, &self.w0, &mut next);
        cols_row_mul_add(
            &e.psi1,
            &Self::road_increment(&self.w0, &self.w1),
            &mut next,
        );
        if tau1 <= t {
            (self.u_end, _) = Self::delayed(&self.history, tau1, t1, &line);
            let mut f1 = [[0.0; L]; NU];
            for k in 0..NU {
                for l in 0..L {
                    f1[k][l] = m_a1[l] * self.u_end[k][l];
                }
            }
            let f1 = saturated(self.force_limit.as_ref(), f1);
            for k in 0..NU {
                for l in 0..L {
                    self.df[k][l] = f1[k][l] - self.plant_input[k][l];
                }
            }
            cols_row_mul_add(&e.gamma1, &self.df, &mut next);
        } else {
            let s = end_share(h, d1);
            if self.u_max.is_some() || self.force_limit.is_some() {
                return Err(short_delay_needs_unclipped_law(sims[0].delays.is_zero()));
            }
            for k in 0..NU {
                for l in 0..L {
                    self.df[k][l] = m_a1[l] * (1.0 - s) * self.u[k][l] - self.plant_input[k][l];
                }
            }
            cols_row_mul_add(&e.gamma1, &self.df, &mut next);
            if per_lane {
                next = Self::implicit_end_per_lane(e, sims, &m_a1, s, &next)?;
            } else if let Some((gain, _)) = &self.gain {
                // m_a = 1 (and 1 s = s): one inverse for every lane
                next = e.solve_end(gain, s, &next)?;
            }
        }
        self.x = next;
        self.check_divergence(sims, failed, t1);
        Ok(())
    }

    /// x(t + h) = (I - m_a s Gamma1 K_{r(t + h)})^-1 rhs lane by lane, each with its own
    /// mode's gain and effectiveness, as `ImplicitEnd::solve` (lanes beyond the runs keep 0).
    #[inline(never)]
    fn implicit_end_per_lane(
        e: &mut ExactPart<N, NU, NW>,
        sims: &[Simulation],
        m_a1: &[f64; L],
        s: f64,
        rhs: &[[f64; L]; N],
    ) -> Result<[[f64; L]; N]> {
        let mut next = [[0.0; L]; N];
        for (l, sim) in sims.iter().enumerate() {
            let (mode, gain) = match &sim.controller.law {
                Law::StateFeedback { gain } => (0, gain),
                Law::ModeFeedback { gains } => (sim.mode, &gains[sim.mode]),
                _ => return Ok(*rhs),
            };
            let inverse = e.inverse_for(gain, mode, m_a1[l] * s)?;
            for (out, row) in next.iter_mut().zip(&inverse) {
                let mut acc = -0.0;
                for (a, v) in row.iter().zip(rhs) {
                    acc += a * v[l];
                }
                out[l] += acc;
            }
        }
        Ok(next)
    }

    /// Ends a lane whose state is NaN or beyond the limit, as `Simulation::check_divergence`.
    #[inline(always)]
    fn check_divergence(&self, sims: &[Simulation], failed: &mut [Option<Error>], t: f64) {
        let limit = self.divergence_limit;
        let mut bad = false;
        for v in self.x.as_flattened().iter().chain(self.xc.as_flattened()) {
            bad |= v.is_nan() || v.abs() > limit;
        }
        if bad {
            self.find_divergence(sims, failed, t);
        }
    }

    #[inline(never)]
    fn find_divergence(&self, sims: &[Simulation], failed: &mut [Option<Error>], t: f64) {
        let limit = self.divergence_limit;
        for (l, sim) in sims.iter().enumerate() {
            if failed[l].is_some() {
                continue;
            }
            // states first, then the controller's (index n + i), as the general stepper
            let position = self
                .x
                .iter()
                .chain(&self.xc)
                .position(|v| v[l].is_nan() || v[l].abs() > limit);
            if let Some(index) = position {
                let value = self.x.iter().chain(&self.xc).nth(index).expect("found")[l];
                failed[l] = Some(sim.diverged(t, index, value));
            }
        }
    }

    /// Hands lane l's state, statistics, history and road back to its run, as if it had run
    /// alone (so that `Simulation::finish` takes the final sample).
    pub(super) fn hand_back(&self, l: usize, sim: &mut Simulation) {
        for (v, xi) in sim.x.iter_mut().zip(&self.x) {
            *v = xi[l];
        }
        for (v, xi) in sim.xc.iter_mut().zip(&self.xc) {
            *v = xi[l];
        }
        for (v, s) in sim.first_sample.iter_mut().zip(&self.first_sample) {
            *v = s[l];
        }
        sim.stats = self.stats.column(l);
        sim.limited_samples = self.limited_samples[l];
        sim.history
            .restore(&self.history.index, self.history.column(l));
        if let Some(noise) = &self.noise {
            noise.restore(l, &mut sim.road);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Kernel, LaneStats};
    use std::mem::{align_of, offset_of};

    /// The offsets of a kernel's lane rows (and of its statistics' rows), in bytes.
    macro_rules! row_offsets {
        ($k:ty, $stats:ty) => {{
            let stats = offset_of!($k, stats);
            [
                offset_of!($k, x),
                offset_of!($k, xc),
                offset_of!($k, u),
                offset_of!($k, u_applied),
                offset_of!($k, plant_input),
                offset_of!($k, u_end),
                offset_of!($k, df),
                offset_of!($k, w0),
                offset_of!($k, w1),
                offset_of!($k, sample),
                offset_of!($k, first_sample),
                stats + offset_of!($stats, integral_sq),
                stats + offset_of!($stats, integral),
                stats + offset_of!($stats, peak),
                stats + offset_of!($stats, peak_time),
                offset_of!($k, lane_gain),
                offset_of!($k, effectiveness),
            ]
        }};
    }

    #[test]
    fn every_lane_row_of_eight_lanes_starts_on_a_cache_line() {
        type Quarter = Kernel<8, 4, 1, 1, 1, 2, 10, 0, 1>;
        type Full = Kernel<8, 14, 4, 4, 3, 8, 37, 14, 18>;
        assert_eq!(align_of::<Quarter>(), 64);
        let quarter = row_offsets!(Quarter, LaneStats<8, 10>);
        let full = row_offsets!(Full, LaneStats<8, 37>);
        for offset in quarter.into_iter().chain(full) {
            assert_eq!(offset % 64, 0, "a row at byte {offset}");
        }
    }
}
