//! Corollary 4.1: the smallest gamma certified for a fixed state feedback u = K x, in the
//! congruent form (4.30)-(4.32) with Pb = P^-1, which is linear in Pb for a given K:
//!
//!   (4.30)  [sym((A + B K) Pb), B1, Pb (C1 + D1 K)^T; *, -gamma^2 I, 0; *, *, -I] < 0
//!   (4.31)  [-u_max^2 Pb, sqrt(rho) Pb K^T; *, -I] < 0           (only with a force limit)
//!   (4.32)  [-Pb, sqrt(rho) Pb {C2}_q^T; *, -1] < 0               (each constrained output)
//!
//! with Pb > 0. Given Pb > 0, (4.31) and (4.32) are solved as their Schur complements about
//! the identity blocks, rho K Pb K^T < u_max^2 I and rho {C2}_q Pb {C2}_q^T < 1 (exact, and
//! much smaller cones). The data are expected in the scaled units of the Python side (states
//! by their constraint ranges, the force by u_max), where Clarabel solves reliably; the
//! margins are in those units too. Python verifies the thesis's own (4.30)-(4.32) afterwards.

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::conic::{ConicProblem, Sense};
use crate::LmiError;

/// The plant: the core's state space, x' = A x + B u + B1 w, z1 = C1 x + D1 u, z2 = C2 x
/// (constrained outputs, bound 1). Corollary 4.1 reads no D2.
pub use susp_core::model::StateSpace as Plant;

/// The limits of the analysis: the force bound (None: no force LMI), the energy level rho of
/// the disturbance, and the strictness margin of every inequality.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// The force bound (scaled units); None poses no force LMI (4.31).
    pub u_max: Option<f64>,
    /// The energy level rho of the disturbance.
    pub rho: f64,
    /// The strictness margin of every inequality.
    pub margin: f64,
}

/// The certified bound and its certificate.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// gamma^2, the solved variable
    pub gamma_squared: f64,
    /// Pb = P^-1 (scaled units)
    pub pbar: DMatrix<f64>,
    /// Clarabel's status.
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// seconds, Clarabel's own solve time
    pub solve_time: f64,
}

fn check(
    m: &DMatrix<f64>,
    argument: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), LmiError> {
    if m.shape() != (rows, cols) {
        return Err(LmiError::Input {
            argument,
            expected: format!(
                "a {rows} x {cols} matrix, got {} x {}",
                m.nrows(),
                m.ncols()
            ),
        });
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(LmiError::Input {
            argument,
            expected: "finite entries".into(),
        });
    }
    Ok(())
}

/// Checks the shapes and entries of `plant`'s matrices and of the gain `k`.
fn validate(plant: &Plant, k: &DMatrix<f64>) -> Result<(), LmiError> {
    let n = plant.a.nrows();
    let (nu, nw, nz, nq) = (
        plant.b.ncols(),
        plant.b1.ncols(),
        plant.c1.nrows(),
        plant.c2.nrows(),
    );
    check(&plant.a, "A", n, n)?;
    check(&plant.b, "B", n, nu)?;
    check(&plant.b1, "B1", n, nw)?;
    check(&plant.c1, "C1", nz, n)?;
    check(&plant.d1, "D1", nz, nu)?;
    check(&plant.c2, "C2", nq, n)?;
    check(k, "K", nu, n)
}

/// Pb from the decision vector: its upper triangle column by column, then gamma^2.
fn pbar(x: &[f64], n: usize) -> DMatrix<f64> {
    let mut p = DMatrix::zeros(n, n);
    let mut k = 0;
    for j in 0..n {
        for i in 0..=j {
            p[(i, j)] = x[k];
            p[(j, i)] = x[k];
            k += 1;
        }
    }
    p
}

/// Corollary 4.1 on one plant: minimise gamma^2 over Pb for the gain `k`.
pub fn analyze(plant: &Plant, k: &DMatrix<f64>, limits: Limits) -> Result<Analysis, LmiError> {
    validate(plant, k)?;
    for (value, argument) in [(limits.rho, "rho"), (limits.margin, "margin")] {
        if !(value.is_finite() && value > 0.0) {
            return Err(LmiError::Input {
                argument,
                expected: format!("a positive number, got {value}"),
            });
        }
    }
    let n = plant.a.nrows();
    let (nw, nz) = (plant.b1.ncols(), plant.c1.nrows());
    let coordinates = n * (n + 1) / 2;
    let g = coordinates; // index of gamma^2
    let closed_a = &plant.a + &plant.b * k;
    let closed_c = &plant.c1 + &plant.d1 * k;
    let margin = limits.margin;
    let mut problem = ConicProblem::new(coordinates + 1);

    problem.add_lmi(|x| pbar(x, n), Sense::Positive, margin);
    problem.add_nonnegative(g);
    // (4.30)
    problem.add_lmi(
        |x| {
            let pb = pbar(x, n);
            let mut m = DMatrix::zeros(n + nw + nz, n + nw + nz);
            let ap = &closed_a * &pb;
            m.view_mut((0, 0), (n, n))
                .copy_from(&(&ap + ap.transpose()));
            m.view_mut((0, n), (n, nw)).copy_from(&plant.b1);
            m.view_mut((n, 0), (nw, n)).copy_from(&plant.b1.transpose());
            let cp = &closed_c * &pb;
            m.view_mut((n + nw, 0), (nz, n)).copy_from(&cp);
            m.view_mut((0, n + nw), (n, nz)).copy_from(&cp.transpose());
            m.view_mut((n, n), (nw, nw))
                .copy_from(&(DMatrix::identity(nw, nw) * -x[g]));
            m.view_mut((n + nw, n + nw), (nz, nz))
                .copy_from(&(-DMatrix::identity(nz, nz)));
            m
        },
        Sense::Negative,
        margin,
    );
    // (4.31) by its Schur complement about -I (exact for Pb > 0, required above):
    // rho K Pb K^T < u_max^2 I, an nu x nu inequality instead of (n + nu) x (n + nu)
    if let Some(u_max) = limits.u_max {
        let nu = plant.b.ncols();
        problem.add_lmi(
            |x| {
                k * pbar(x, n) * k.transpose() * limits.rho
                    - DMatrix::identity(nu, nu) * (u_max * u_max)
            },
            Sense::Negative,
            margin,
        );
    }
    // (4.32) likewise: rho {C2}_q Pb {C2}_q^T < 1, one linear inequality per output
    for q in 0..plant.c2.nrows() {
        let cq = plant.c2.rows(q, 1).into_owned();
        problem.add_lmi(
            |x| &cq * pbar(x, n) * cq.transpose() * limits.rho - DMatrix::identity(1, 1),
            Sense::Negative,
            margin,
        );
    }

    let mut objective = vec![0.0; coordinates + 1];
    objective[g] = 1.0;
    let solution = problem.minimise(&objective)?;
    Ok(Analysis {
        gamma_squared: solution.x[g],
        pbar: pbar(&solution.x, n),
        status: format!("{:?}", solution.status),
        iterations: solution.iterations,
        solve_time: solution.solve_time,
    })
}

extern "C" {
    /// OpenBLAS's own thread count (a process-wide setting of the linked library).
    fn openblas_set_num_threads(threads: std::ffi::c_int);
}

/// Corollary 4.1 on every (plant, gain) sample, in parallel on the current rayon pool; each
/// sample is independent, so the results do not depend on the thread count.
pub fn analyze_batch(
    samples: &[(Plant, DMatrix<f64>)],
    limits: Limits,
) -> Vec<Result<Analysis, LmiError>> {
    // Clarabel's BLAS calls here are on matrices of a few rows: OpenBLAS's threads only
    // contend with rayon's (with them, 2 rayon threads ran 4 x slower than 1)
    // SAFETY: a plain setter of the linked OpenBLAS, with no pointer arguments
    unsafe { openblas_set_num_threads(1) };
    samples
        .par_iter()
        .map(|(plant, k)| analyze(plant, k, limits))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x' = -x + w (+ u), z1 = x, z2 = x / 10: with K = 0 the H-infinity norm is 1, and
    /// (4.30) gives gamma^2 >= 1 + margin terms; the bound approaches the norm.
    fn scalar_plant() -> Plant {
        Plant {
            a: DMatrix::from_element(1, 1, -1.0),
            b: DMatrix::from_element(1, 1, 1.0),
            b1: DMatrix::from_element(1, 1, 1.0),
            c1: DMatrix::from_element(1, 1, 1.0),
            d1: DMatrix::zeros(1, 1),
            c2: DMatrix::from_element(1, 1, 0.1),
            d2: DMatrix::zeros(1, 1),
        }
    }

    const LIMITS: Limits = Limits {
        u_max: None,
        rho: 1.0,
        margin: 1e-8,
    };

    #[test]
    fn the_scalar_loop_is_certified_at_its_norm() {
        let a = analyze(&scalar_plant(), &DMatrix::zeros(1, 1), LIMITS).unwrap();
        // the Riccati bound of x' = -x + w, z = x is gamma = 1 (the norm, at s = 0)
        assert!(
            (a.gamma_squared.sqrt() - 1.0).abs() < 1e-3,
            "{}",
            a.gamma_squared
        );
        assert!(a.pbar[(0, 0)] > 0.0);
    }

    #[test]
    fn a_stabilising_gain_lowers_the_bound() {
        let k = DMatrix::from_element(1, 1, -3.0); // x' = -4 x + w: norm 1/4
        let a = analyze(&scalar_plant(), &k, LIMITS).unwrap();
        assert!(
            (a.gamma_squared.sqrt() - 0.25).abs() < 1e-3,
            "{}",
            a.gamma_squared
        );
    }

    #[test]
    fn an_unstable_loop_has_no_certificate() {
        let k = DMatrix::from_element(1, 1, 2.0); // x' = x + w
        assert!(matches!(
            analyze(&scalar_plant(), &k, LIMITS),
            Err(LmiError::NotCertified { .. })
        ));
    }

    #[test]
    fn bad_input_names_the_argument() {
        let mut p = scalar_plant();
        p.b1 = DMatrix::from_element(2, 1, 1.0);
        let e = analyze(&p, &DMatrix::zeros(1, 1), LIMITS).unwrap_err();
        assert!(matches!(e, LmiError::Input { argument: "B1", .. }), "{e}");
        let e = analyze(
            &scalar_plant(),
            &DMatrix::from_element(1, 1, f64::NAN),
            LIMITS,
        )
        .unwrap_err();
        assert!(matches!(e, LmiError::Input { argument: "K", .. }), "{e}");
    }

    #[test]
    fn the_batch_is_the_single_analysis_per_sample() {
        let samples: Vec<_> = (0..6)
            .map(|i| (scalar_plant(), DMatrix::from_element(1, 1, -(i as f64))))
            .collect();
        let batch = analyze_batch(&samples, LIMITS);
        for ((p, k), b) in samples.iter().zip(&batch) {
            let one = analyze(p, k, LIMITS).unwrap();
            assert_eq!(one.gamma_squared, b.as_ref().unwrap().gamma_squared);
        }
    }
}
