//! Exact discretisation of a time-invariant plant x' = A x + B f + B1 w over one step h, for
//! inputs that vary linearly over the step (first-order hold):
//!
//!   x(t + h) = Phi x(t) + Gamma0 f(t) + Gamma1 (f(t + h) - f(t)) + Psi0 w(t) + Psi1 (w(t + h) - w(t))
//!
//! with Phi = e^{A h}, Gamma0 = int_0^h e^{A s} ds B and Gamma1 = (1/h) int_0^h e^{A s} (h - s) ds B
//! (likewise Psi for B1), all read from one matrix exponential of the augmented generator
//! [[A, B, 0, B1, 0], [0, 0, I, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 0, I], [0, 0, 0, 0, 0]] h.
//! A white-noise road is piecewise constant, so its hold is exact when the step divides its
//! sample period; the applied force is linear between the delayed commands at the step ends.

use crate::model::StateSpace;
use nalgebra::DMatrix;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// A dense row-major matrix for the step's small products.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RowMajor {
    pub rows: usize,
    pub cols: usize,
    /// Row r is data[r * cols..(r + 1) * cols].
    pub data: Vec<f64>,
}

impl RowMajor {
    fn from_block(m: &DMatrix<f64>, r0: usize, c0: usize, rows: usize, cols: usize) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for r in 0..rows {
            for c in 0..cols {
                data.push(m[(r0 + r, c0 + c)]);
            }
        }
        RowMajor { rows, cols, data }
    }

    fn scaled(mut self, k: f64) -> Self {
        self.data.iter_mut().for_each(|v| *v *= k);
        self
    }

    /// out += self v, each row's products summed from -0.0 in column order (the lanes of
    /// `stepper::lanes` repeat this order, so that they stay bitwise equal).
    #[inline]
    pub fn mul_add(&self, v: &[f64], out: &mut [f64]) {
        debug_assert_eq!(v.len(), self.cols);
        for (o, row) in out.iter_mut().zip(self.data.chunks_exact(self.cols)) {
            let mut acc = -0.0;
            for (a, b) in row.iter().zip(v) {
                acc += a * b;
            }
            *o += acc;
        }
    }

    fn to_dmatrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.rows, self.cols, &self.data)
    }
}

/// The step matrices of the first-order-hold discretisation.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Discretised {
    pub phi: RowMajor,
    pub gamma0: RowMajor,
    pub gamma1: RowMajor,
    pub psi0: RowMajor,
    pub psi1: RowMajor,
}

impl Discretised {
    /// About the bytes `new` takes at its peak: the augmented generator and the working
    /// matrices of its exponential (nalgebra's Pade scaling and squaring keeps a handful).
    pub fn bytes(n: usize, nu: usize, nw: usize) -> f64 {
        let size = (n + 2 * nu + 2 * nw) as f64;
        8.0 * 8.0 * size * size
    }

    pub fn new(ss: &StateSpace, h: f64) -> Self {
        let n = ss.a.nrows();
        let nu = ss.b.ncols();
        let nw = ss.b1.ncols();
        let size = n + 2 * nu + 2 * nw;
        let mut m = DMatrix::zeros(size, size);
        m.view_mut((0, 0), (n, n)).copy_from(&(&ss.a * h));
        m.view_mut((0, n), (n, nu)).copy_from(&(&ss.b * h));
        m.view_mut((0, n + 2 * nu), (n, nw))
            .copy_from(&(&ss.b1 * h));
        for k in 0..nu {
            m[(n + k, n + nu + k)] = h;
        }
        for k in 0..nw {
            m[(n + 2 * nu + k, n + 2 * nu + nw + k)] = h;
        }
        let e = m.exp();
        Discretised {
            phi: RowMajor::from_block(&e, 0, 0, n, n),
            gamma0: RowMajor::from_block(&e, 0, n, n, nu),
            gamma1: RowMajor::from_block(&e, 0, n + nu, n, nu).scaled(1.0 / h),
            psi0: RowMajor::from_block(&e, 0, n + 2 * nu, n, nw),
            psi1: RowMajor::from_block(&e, 0, n + 2 * nu + nw, n, nw).scaled(1.0 / h),
        }
    }
}

/// The discretisations of one batch, shared by its runs (and lanes) whose plants have the same
/// A, B, B1 at the same step h: one matrix exponential for all of them. The key is the bits
/// of h and of the three matrices, so a run gets exactly the matrices it would compute alone.
#[derive(Debug, Default)]
pub(super) struct Discretisations {
    cache: Mutex<HashMap<Vec<u64>, Arc<Discretised>>>,
}

impl Discretisations {
    /// Distinct plants kept: beyond them (a batch of sampled plants, each its own), a run
    /// computes its own discretisation, as it would alone.
    const CAPACITY: usize = 64;

    /// The discretisation of `ss` at step `h`: the one computed for the same matrices and
    /// step before, or a new one (kept while there is room).
    pub(super) fn get(&self, ss: &StateSpace, h: f64) -> Arc<Discretised> {
        let key: Vec<u64> = std::iter::once(h)
            .chain([ss.a.nrows(), ss.b.ncols(), ss.b1.ncols()].map(|n| n as f64))
            .chain(ss.a.iter().chain(ss.b.iter()).chain(ss.b1.iter()).copied())
            .map(f64::to_bits)
            .collect();
        if let Some(d) = self.lock().get(&key) {
            return Arc::clone(d);
        }
        let d = Arc::new(Discretised::new(ss, h));
        let mut cache = self.lock();
        if cache.len() < Self::CAPACITY {
            cache.entry(key).or_insert_with(|| Arc::clone(&d));
        }
        d
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<Vec<u64>, Arc<Discretised>>> {
        // a panic while holding the lock leaves a map that is still consistent
        self.cache
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// (I - c Gamma1 K)^-1 for the step whose end force depends on the end state (a delay shorter
/// than the step), kept for the last (gain, c) so that a constant mode and delay invert once
/// and the step itself allocates nothing.
#[derive(Debug, Default)]
pub(super) struct ImplicitEnd {
    key: Option<(usize, u64)>,
    inverse: Option<RowMajor>,
    rhs: Vec<f64>,
}

impl ImplicitEnd {
    /// Solves (I - c Gamma1 K) x = rhs in place; `gain_index` and `c` identify the matrix.
    /// False when the matrix is singular.
    pub fn solve(
        &mut self,
        d: &Discretised,
        gain: &DMatrix<f64>,
        gain_index: usize,
        c: f64,
        rhs: &mut [f64],
    ) -> bool {
        self.rhs.resize(rhs.len(), 0.0);
        let Some(inverse) = Self::inverse(&mut self.key, &mut self.inverse, d, gain, gain_index, c)
        else {
            return false;
        };
        self.rhs.copy_from_slice(rhs);
        rhs.fill(0.0);
        inverse.mul_add(&self.rhs, rhs);
        true
    }

    /// (I - c Gamma1 K)^-1, computed when (gain_index, c) changes; None when singular.
    pub fn inverse_for(
        &mut self,
        d: &Discretised,
        gain: &DMatrix<f64>,
        gain_index: usize,
        c: f64,
    ) -> Option<&RowMajor> {
        Self::inverse(&mut self.key, &mut self.inverse, d, gain, gain_index, c)
    }

    fn inverse<'a>(
        key: &mut Option<(usize, u64)>,
        inverse: &'a mut Option<RowMajor>,
        d: &Discretised,
        gain: &DMatrix<f64>,
        gain_index: usize,
        c: f64,
    ) -> Option<&'a RowMajor> {
        let wanted = (gain_index, c.to_bits());
        if *key != Some(wanted) {
            let n = d.phi.rows;
            let m = DMatrix::identity(n, n) - d.gamma1.to_dmatrix() * gain * c;
            *inverse = m
                .try_inverse()
                .map(|inv| RowMajor::from_block(&inv, 0, 0, n, n));
            *key = Some(wanted);
        }
        inverse.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ConstraintLimits, QuarterCar, Vehicle};
    use nalgebra::DVector;

    #[test]
    fn scalar_hold_matrices_match_their_integrals() {
        // x' = -a x + f: Phi = e^{-ah}, Gamma0 = (1 - e^{-ah})/a,
        // Gamma1 = (1/h) int_0^h e^{-as}(h - s) ds = 1/a - (1 - e^{-ah})/(a^2 h)
        let (a, h) = (3.0, 0.2);
        let ss = StateSpace {
            a: DMatrix::from_element(1, 1, -a),
            b: DMatrix::from_element(1, 1, 1.0),
            b1: DMatrix::from_element(1, 1, 2.0),
            c1: DMatrix::zeros(1, 1),
            d1: DMatrix::zeros(1, 1),
            c2: DMatrix::zeros(1, 1),
            d2: DMatrix::zeros(1, 1),
        };
        let d = Discretised::new(&ss, h);
        let e = (-a * h).exp();
        let g0 = (1.0 - e) / a;
        let g1 = 1.0 / a - (1.0 - e) / (a * a * h);
        assert!((d.phi.data[0] - e).abs() < 1e-14);
        assert!((d.gamma0.data[0] - g0).abs() < 1e-14);
        assert!((d.gamma1.data[0] - g1).abs() < 1e-14);
        assert!((d.psi0.data[0] - 2.0 * g0).abs() < 1e-14);
        assert!((d.psi1.data[0] - 2.0 * g1).abs() < 1e-14);
    }

    #[test]
    fn equal_plants_and_steps_share_one_discretisation() {
        let v = Vehicle::Quarter(QuarterCar::default());
        let ss = v.state_space(&ConstraintLimits::default()).unwrap();
        let cache = Discretisations::default();
        let (a, b) = (cache.get(&ss, 1e-3), cache.get(&ss.clone(), 1e-3));
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(*a, Discretised::new(&ss, 1e-3));
        assert!(!Arc::ptr_eq(&a, &cache.get(&ss, 5e-4)));
        let mut other = ss.clone();
        other.a[(0, 0)] += 1e-12;
        let c = cache.get(&other, 1e-3);
        assert!(!Arc::ptr_eq(&a, &c));
        assert_eq!(*c, Discretised::new(&other, 1e-3));
    }

    #[test]
    fn a_linear_input_is_integrated_exactly() {
        // the quarter car driven by f(t) = 100 + 5000 t from rest: one exact step of 10 ms
        // against a fine RK4 of the same continuous system
        let v = Vehicle::Quarter(QuarterCar::default());
        let ss = v.state_space(&ConstraintLimits::default()).unwrap();
        let h = 0.01;
        let d = Discretised::new(&ss, h);
        let mut x = vec![0.0; 4];
        let f0 = [100.0];
        let f1 = [100.0 + 5000.0 * h];
        d.gamma0.mul_add(&f0, &mut x);
        d.gamma1.mul_add(&[f1[0] - f0[0]], &mut x);
        let n = 20_000;
        let dt = h / n as f64;
        let rhs = |t: f64, y: &DVector<f64>| &ss.a * y + &ss.b * (100.0 + 5000.0 * t);
        let mut y = DVector::zeros(4);
        for k in 0..n {
            let t = k as f64 * dt;
            let k1 = rhs(t, &y);
            let k2 = rhs(t + dt / 2.0, &(&y + &k1 * (dt / 2.0)));
            let k3 = rhs(t + dt / 2.0, &(&y + &k2 * (dt / 2.0)));
            let k4 = rhs(t + dt, &(&y + &k3 * dt));
            y += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        }
        for (i, (a, b)) in x.iter().zip(y.iter()).enumerate() {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{i}: {x:?} {y:?}");
        }
    }
}
