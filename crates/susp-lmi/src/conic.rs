//! Linear matrix inequalities in Clarabel's form: minimise q^T x subject to A x + s = b with s
//! in a product of cones. An LMI is an affine symmetric-matrix function of the decision vector,
//! F(x) = F_0 + sum_k x_k F_k; its coefficient matrices are read off by evaluating F at zero
//! and at the unit vectors (exact: the constant blocks are copied, not computed).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, PSDTriangleConeT,
    SolverStatus, SupportedConeT,
};
use nalgebra::DMatrix;

use crate::LmiError;

/// Which side of the margin an LMI asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// F(x) <= -margin I
    Negative,
    /// F(x) >= margin I
    Positive,
}

/// A conic problem assembled column by column (one column per decision variable).
pub struct ConicProblem {
    columns: Vec<Vec<(usize, f64)>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

/// What Clarabel returned for an accepted solve.
pub struct Solution {
    /// The decision variables.
    pub x: Vec<f64>,
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's own solve time, s.
    pub solve_time: f64,
}

/// Clarabel's vectorisation of a symmetric matrix: the upper triangle column by column, the
/// off-diagonal entries times sqrt(2) (so that the inner product is the trace one).
fn svec_into(m: &DMatrix<f64>, out: &mut Vec<f64>) {
    let d = m.nrows();
    for j in 0..d {
        for i in 0..=j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            out.push(if i == j {
                v
            } else {
                v * std::f64::consts::SQRT_2
            });
        }
    }
}

impl ConicProblem {
    /// An empty problem over `variables` decision variables.
    pub fn new(variables: usize) -> Self {
        Self {
            columns: vec![Vec::new(); variables],
            b: Vec::new(),
            cones: Vec::new(),
        }
    }

    fn variables(&self) -> usize {
        self.columns.len()
    }

    /// x_k >= 0 for one variable.
    pub fn add_nonnegative(&mut self, k: usize) {
        // s = x_k = b - A x with b = 0 and A = -e_k^T
        let row = self.b.len();
        self.b.push(0.0);
        self.columns[k].push((row, -1.0));
        self.cones.push(NonnegativeConeT(1));
    }

    /// The LMI F(x) <= -margin I (or >= margin I) of the affine function `f` (d x d).
    pub fn add_lmi(&mut self, f: impl Fn(&[f64]) -> DMatrix<f64>, sense: Sense, margin: f64) {
        let n = self.variables();
        let mut x = vec![0.0; n];
        let f0 = f(&x);
        let d = f0.nrows();
        let sign = match sense {
            Sense::Negative => -1.0,
            Sense::Positive => 1.0,
        };
        // s = sign F(x) - margin I = b - A x: b = svec(sign F_0 - margin I), A_k = -sign svec(F_k)
        let row0 = self.b.len();
        let shifted = f0.map(|v| sign * v) - DMatrix::identity(d, d) * margin;
        svec_into(&shifted, &mut self.b);
        let mut column = Vec::with_capacity(d * (d + 1) / 2);
        for k in 0..n {
            x[k] = 1.0;
            let fk = f(&x) - &f0;
            x[k] = 0.0;
            column.clear();
            svec_into(&fk, &mut column);
            self.columns[k].extend(
                column
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(r, v)| (row0 + r, -sign * v)),
            );
        }
        // a 1 x 1 inequality is a linear one
        self.cones.push(if d == 1 {
            NonnegativeConeT(1)
        } else {
            PSDTriangleConeT(d)
        });
    }

    /// Minimises q^T x; an error unless Clarabel reports Solved or AlmostSolved.
    pub fn minimise(&self, q: &[f64]) -> Result<Solution, LmiError> {
        let n = self.variables();
        let m = self.b.len();
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for column in &self.columns {
            for &(r, v) in column {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, n, colptr, rowval, nzval);
        let p = CscMatrix::zeros((n, n));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .expect("Clarabel's default settings are valid");
        let mut solver =
            DefaultSolver::new(&p, q, &a, &self.b, &self.cones, settings).map_err(|e| {
                LmiError::NotCertified {
                    status: format!("setup failed: {e}"),
                }
            })?;
        solver.solve();
        let status = solver.solution.status;
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Solution {
                x: solver.solution.x.clone(),
                status,
                iterations: solver.solution.iterations,
                solve_time: solver.solution.solve_time,
            }),
            other => Err(LmiError::NotCertified {
                status: format!("{other:?}"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svec_is_clarabels_scaled_upper_triangle() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 3.0]);
        let mut v = Vec::new();
        svec_into(&m, &mut v);
        assert_eq!(v, vec![1.0, 2.0 * std::f64::consts::SQRT_2, 3.0]);
    }

    #[test]
    fn smallest_eigenvalue_bound_of_a_fixed_matrix() {
        // min t subject to M - t I <= -margin I, i.e. t >= lambda_max(M) + margin
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]);
        let mut problem = ConicProblem::new(1);
        problem.add_lmi(
            |x| &m - DMatrix::identity(2, 2) * x[0],
            Sense::Negative,
            1e-6,
        );
        let solution = problem.minimise(&[1.0]).unwrap();
        assert!(
            (solution.x[0] - (3.0 + 1e-6)).abs() < 1e-6,
            "{}",
            solution.x[0]
        );
    }

    #[test]
    fn an_infeasible_lmi_is_an_error() {
        // x I <= -I and x >= 0 cannot both hold
        let mut problem = ConicProblem::new(1);
        problem.add_lmi(
            |x| DMatrix::identity(2, 2) * (x[0] + 1.0),
            Sense::Negative,
            0.0,
        );
        problem.add_nonnegative(0);
        assert!(matches!(
            problem.minimise(&[1.0]),
            Err(LmiError::NotCertified { .. })
        ));
    }
}
