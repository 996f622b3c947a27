//! The lean exact step: a constant plant under a passive or state-feedback law, without
//! faults (the case of most studies, and of the benchmark), run with the state in locals and
//! none of the general kernel's per-step options.
//!
//! It sums each next state in one accumulator, in its own order,
//!
//!   x(t + h) = Phi x + Gamma0 f(t) + Psi0 w(t) + Psi1 (w(t + h) - w(t)) + Gamma1 (f(t + h) - f(t)),
//!
//! (the general kernel and the scalar step sum each product on its own first), so its states
//! agree with theirs to rounding (`tests/lanes.rs` holds every statistic within 1e-12), and a
//! run gives the same bits alone (one lane) and in any group of lanes: every lane performs
//! the same operations in the same order.

// The kernels index fixed-size arrays by state and lane on purpose (see the parent module).
#![allow(clippy::needless_range_loop)]

use super::super::takes_lean_step;
use super::{
    cols_mul_add, end_share, step_end, step_time, Cols, Kernel, OutputClock, Scheme, Simulation,
    DELAY_BLOCK,
};
use crate::error::{Error, Result};

/// The delayed time t - d(t) at a step's boundary, and the force read there when it is known.
#[derive(Clone, Copy)]
pub(super) struct Delayed<const L: usize, const NU: usize> {
    tau: f64,
    force: Option<[[f64; L]; NU]>,
}

/// The exact step's matrices by columns, for the lean loop.
#[derive(Clone, Copy)]
pub(super) struct LeanExact<const N: usize, const NU: usize, const NW: usize> {
    phi: Cols<N, N>,
    gamma0: Cols<N, NU>,
    gamma1: Cols<N, NU>,
    psi0: Cols<N, NW>,
    psi1: Cols<N, NW>,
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
    /// The lean loop's matrices when the group's runs take it (`takes_lean_step`; a group's
    /// runs all do or none, `compatible`).
    pub(super) fn lean_part(&self, first: &Simulation) -> Option<LeanExact<N, NU, NW>> {
        let Scheme::Exact(e) = &self.scheme else {
            return None;
        };
        let method = first.settings.method;
        let lean = takes_lean_step(method, &first.controller.law, first.faults.is_some());
        (lean && NC == 0 && LINE == NU).then_some(LeanExact {
            phi: e.phi,
            gamma0: e.gamma0,
            gamma1: e.gamma1,
            psi0: e.psi0,
            psi1: e.psi1,
        })
    }

    /// Output steps `done..end` of every lane, `sub` exact steps each, as `advance` with the
    /// lean step. The delay profile is evaluated for a block of steps ahead (the same values
    /// at the same times): its evaluations, independent of one another, then overlap, where
    /// inside each step the next state waited for its own (the road's evaluation ahead
    /// gained nothing measurable: its reads are short).
    #[inline(always)]
    pub(super) fn advance_lean(
        &mut self,
        m: &LeanExact<N, NU, NW>,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        done: &mut u64,
        end: u64,
        sub: u64,
    ) {
        let h = self.h;
        let (first, last) = (*done * sub, end * sub);
        let t = step_time(first, h);
        let grid = &mut sims[0].delays;
        let mut start = Delayed {
            tau: t - grid.at(grid.start(first)),
            force: None,
        };
        let mut ends = [0.0; DELAY_BLOCK];
        let mut clock = OutputClock::new(*done, sub);
        for block in (first..last).step_by(DELAY_BLOCK) {
            let steps = block..last.min(block + DELAY_BLOCK as u64);
            sims[0].delays.fill_steps(steps.clone(), &mut ends);
            for (&d1, i) in ends.iter().zip(steps) {
                match self.lean_step(m, sims, failed, i, (start, d1), clock.record_at()) {
                    Ok(next) => start = next,
                    Err(e) => {
                        super::super::fail_all(failed, e);
                        return;
                    }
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

    /// One lean exact step of every lane from internal step `i`, `start` the delayed time
    /// t - d(t) at its start (and the force there, when the previous step read it), `d1` the
    /// delay at its end; returns the next step's start.
    #[inline(always)]
    fn lean_step(
        &mut self,
        m: &LeanExact<N, NU, NW>,
        sims: &mut [Simulation],
        failed: &mut [Option<Error>],
        i: u64,
        (start, d1): (Delayed<L, NU>, f64),
        record_at: Option<u64>,
    ) -> Result<Delayed<L, NU>> {
        let h = self.h;
        let t = step_time(i, h);
        self.roads(sims, t);
        let x = self.x;
        let u = self.command::<true>(&x, &self.xc);
        let line = Self::line(&u, &self.xc);
        let delayed = match start.force {
            Some(force) => force,
            None => Self::delayed(&self.history, start.tau, t, &line).0,
        };
        let applied = self.saturated(delayed);
        self.u = u;
        self.u_applied = delayed;
        self.plant_input = applied;
        if let Some(j) = record_at {
            self.take_sample();
            self.record(sims, failed, j);
        }
        self.history.push(&line);
        let t1 = step_end(i, h);
        let tau1 = t1 - d1;
        let mut next = [[-0.0; L]; N];
        cols_mul_add(&m.phi, &x, &mut next);
        cols_mul_add(&m.gamma0, &applied, &mut next);
        cols_mul_add(&m.psi0, &self.w0, &mut next);
        cols_mul_add(
            &m.psi1,
            &Self::road_increment(&self.w0, &self.w1),
            &mut next,
        );
        let mut end = Delayed {
            tau: tau1,
            force: None,
        };
        if tau1 <= t {
            let (end_force, _) = Self::delayed(&self.history, tau1, t1, &line);
            // before t the read takes the history alone, which stands until the next
            // step's start reads the same tau: that read would give these bits
            end.force = (tau1 < t).then_some(end_force);
            let end_force = self.saturated(end_force);
            let mut df = [[0.0; L]; NU];
            for k in 0..NU {
                for l in 0..L {
                    df[k][l] = end_force[k][l] - applied[k][l];
                }
            }
            cols_mul_add(&m.gamma1, &df, &mut next);
        } else {
            next = self.lean_implicit_end(m, sims, d1, next)?;
        }
        self.x = next;
        self.check_divergence(sims, failed, t1);
        Ok(end)
    }

    /// The end of a step shorter than the delay: u(t + h - d) = (1 - s) u(t) + s K x(t + h),
    /// so x(t + h) = (I - s Gamma1 K)^-1 (r + Gamma1 ((1 - s) u(t) - f(t))), as the general
    /// kernel solves it.
    #[inline(never)]
    fn lean_implicit_end(
        &mut self,
        m: &LeanExact<N, NU, NW>,
        sims: &[Simulation],
        d1: f64,
        mut next: [[f64; L]; N],
    ) -> Result<[[f64; L]; N]> {
        let s = end_share(self.h, d1);
        if self.u_max.is_some() || self.force_limit.is_some() {
            return Err(super::short_delay_needs_unclipped_law(
                sims[0].delays.is_zero(),
            ));
        }
        let mut df = [[0.0; L]; NU];
        for k in 0..NU {
            for l in 0..L {
                df[k][l] = (1.0 - s) * self.u[k][l] - self.plant_input[k][l];
            }
        }
        cols_mul_add(&m.gamma1, &df, &mut next);
        let Some((gain, _)) = &self.gain else {
            return Ok(next);
        };
        let Scheme::Exact(e) = &mut self.scheme else {
            unreachable!("the lean step runs the exact scheme")
        };
        e.solve_end(gain, s, &next)
    }
}
