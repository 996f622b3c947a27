//! Lanes: up to `LANES` runs that differ only in their road and initial state, advanced
//! together in structure of arrays (value i of every run side by side), so that each product
//! of the exact step (`exact.rs`) or of RK4 is one vector operation across the runs; with one
//! lane, the same kernel is the fast path of a single run (`sim::Run`). Each model has its
//! own kernel with its dimensions as constants, so every loop has a fixed trip count.
//!
//! Every lane performs the scalar step's arithmetic in the scalar step's order (the same
//! column-major and row-major summations, the same delay reading, the same statistics), so a
//! lane's result is bitwise the result of its run alone, whatever the grouping. Each lane
//! draws its road from its own generator, as its run alone would; white-noise roads of equal
//! parameters are read side by side (`road::NoiseLanes`).
//!
//! A run qualifies (`eligible`) under the exact method with a passive, state-feedback or
//! mode-feedback law (with or without Markov faults; no actuator nonlinearity), or under RK4
//! with those, a fuzzy PDC law or the adaptive sliding-mode law (with or without faults and
//! an actuator nonlinearity) or a full-order output feedback (without faults), its masses
//! constant or following schedules. Runs share a group (`compatible`) when everything but their road,
//! initial state and fault path is equal, so the lanes share their plant's matrices and their
//! law's gains at every stage: a mass schedule or a fuzzy blend is evaluated once per stage
//! for the whole group, each lane's fault mode and effectiveness from its own run's fault
//! process (`Kernel::at`), and each lane's sliding variable and adaptive gain from its own
//! controller state.

mod kernel;

use super::Simulation;
use crate::control::Law;
use crate::error::{Error, Result};
use crate::model::{Dims, FullCar, HalfCar, QuarterCar};
use crate::sim::{Method, RunSpec, Settings, SimOutput};
use kernel::Kernel;

/// Runs advanced together: eight doubles, one AVX-512 register, two AVX2 or four SSE2 ones.
pub const LANES: usize = 8;

/// The plant shapes with a kernel: those of the three cars, whatever plant has them (a car,
/// or a linear plant of the same dimensions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Shape {
    Quarter,
    Half,
    Full,
}

fn shape(dims: Dims) -> Option<Shape> {
    [
        (QuarterCar::DIMS, Shape::Quarter),
        (HalfCar::DIMS, Shape::Half),
        (FullCar::DIMS, Shape::Full),
    ]
    .into_iter()
    .find_map(|(d, s)| (d == dims).then_some(s))
}

/// Whether a run can be advanced in a lane: a plant of a kernel's shape; the exact method
/// under a passive, state-feedback or mode-feedback law, with or without Markov faults, and
/// no actuator nonlinearity, or RK4 (of constant masses or masses that follow schedules)
/// under those, a fuzzy PDC law or sliding mode, with or without faults and an actuator
/// nonlinearity, or a full-order dynamic output feedback without faults.
pub fn eligible(spec: &RunSpec) -> bool {
    let states = spec.plant.model.dims().states;
    let law = &spec.controller.law;
    let linear = matches!(law, Law::Passive | Law::StateFeedback { .. });
    let eligible_law = match spec.settings.method {
        Method::Exact => {
            let switched = matches!(law, Law::ModeFeedback { .. });
            (linear || switched) && spec.actuator_nonlinearity.is_none()
        }
        Method::Rk4 => {
            let full_order = matches!(law, Law::OutputFeedback { ac, .. } if ac.nrows() == states);
            let scheduled = matches!(
                law,
                Law::FuzzyStateFeedback { .. } | Law::ModeFeedback { .. } | Law::SlidingMode(_)
            );
            linear || scheduled || (full_order && spec.faults.is_none())
        }
    };
    eligible_law && shape(spec.plant.model.dims()).is_some()
}

/// Whether a run takes the lean exact step (`kernel/lean.rs`): the exact method under a
/// passive or state-feedback law without faults (the exact method's plant is constant).
fn takes_lean_step(method: Method, law: &Law, faulty: bool) -> bool {
    let linear = matches!(law, Law::Passive | Law::StateFeedback { .. });
    method == Method::Exact && linear && !faulty
}

/// Whether two eligible runs can share a group: equal but for the road, x0 and the fault path,
/// and both taking the lean step or neither (a run's bits do not depend on its group).
pub fn compatible(a: &RunSpec, b: &RunSpec) -> bool {
    let lean =
        |s: &RunSpec| takes_lean_step(s.settings.method, &s.controller.law, s.faults.is_some());
    let without_x0 = |s: &Settings| Settings {
        x0: None,
        ..s.clone()
    };
    a.plant == b.plant
        && a.controller == b.controller
        && a.delay == b.delay
        && a.delay_bound == b.delay_bound
        && a.actuator_nonlinearity == b.actuator_nonlinearity
        && a.force_limit == b.force_limit
        && without_x0(&a.settings) == without_x0(&b.settings)
        && lean(a) == lean(b)
}

/// The laws whose controller states size a kernel differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Family {
    /// No controller state.
    Static,
    Output,
    Sliding,
}

fn family(law: &Law) -> Family {
    match law {
        Law::OutputFeedback { .. } => Family::Output,
        Law::SlidingMode(_) => Family::Sliding,
        _ => Family::Static,
    }
}

/// The instruction sets the kernels are compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    Portable,
    Avx2,
    Avx512,
}

impl Isa {
    /// The widest set the processor has (found at run time).
    fn widest() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }
}

/// `Kernel::advance` compiled for one x86 instruction set: `$name`, with `$feature` enabled,
/// for the kernel of dimensions `$dim` (one definition for every set's copy).
macro_rules! isa_copy {
    ($name:ident, $feature:literal, $($dim:literal),+) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        fn $name<const L: usize>(
            k: &mut Kernel<L, $($dim),+>,
            sims: &mut [Simulation],
            failed: &mut [Option<Error>],
            done: &mut u64,
            (end, sub): (u64, u64),
        ) {
            k.advance(sims, failed, done, end, sub);
        }
    };
}

/// The kernels, one per plant shape and law family (`Kernels`), each with its entry
/// `advance_on` in a module of its own: the build's codegen units follow modules (every copy
/// of a generic function defined in one module lands in one unit), so the kernels' copies,
/// each inlining its whole step, compile in parallel (one unit holding them all took most
/// of the release build).
macro_rules! kernels {
    ($($(#[$doc:meta])* $variant:ident in $module:ident for $shape:ident, $family:ident:
        $($dim:literal),+;)+) => {
        /// One kernel per plant shape and law family.
        enum Kernels<const L: usize> {
            $($(#[$doc])* $variant(Box<Kernel<L, $($dim),+>>),)+
        }

        impl<const L: usize> Kernels<L> {
            /// The kernel of the runs' plant shape and law family.
            fn new(shape: Shape, family: Family, sims: &[Simulation]) -> Self {
                match (shape, family) {
                    $((Shape::$shape, Family::$family) => Kernels::$variant(Kernel::new(sims)),)+
                }
            }

            fn advance_on(
                &mut self,
                isa: Isa,
                sims: &mut [Simulation],
                failed: &mut [Option<Error>],
                done: &mut u64,
                steps: (u64, u64),
            ) {
                match self {
                    $(Kernels::$variant(k) => $module::advance_on(k, isa, sims, failed, done, steps),)+
                }
            }

            fn hand_back(&self, l: usize, sim: &mut Simulation) {
                match self {
                    $(Kernels::$variant(k) => k.hand_back(l, sim),)+
                }
            }
        }

        $(mod $module {
            use super::{Error, Isa, Kernel, Simulation};

            /// `Kernel::advance` compiled for instruction set `isa` (the portable copy when
            /// the processor lacks it). The lanes' operations are the same IEEE additions
            /// and multiplications at any width (Rust never fuses them), so the results do
            /// not depend on the set.
            pub(super) fn advance_on<const L: usize>(
                k: &mut Kernel<L, $($dim),+>,
                isa: Isa,
                sims: &mut [Simulation],
                failed: &mut [Option<Error>],
                done: &mut u64,
                (end, sub): (u64, u64),
            ) {
                #[cfg(target_arch = "x86_64")]
                match isa {
                    Isa::Avx512 if std::arch::is_x86_feature_detected!("avx512f") => {
                        // SAFETY: the processor has AVX-512F (checked just above)
                        return unsafe { avx512(k, sims, failed, done, (end, sub)) };
                    }
                    Isa::Avx2 if std::arch::is_x86_feature_detected!("avx2") => {
                        // SAFETY: the processor has AVX2 (checked just above)
                        return unsafe { avx2(k, sims, failed, done, (end, sub)) };
                    }
                    _ => {}
                }
                k.advance(sims, failed, done, end, sub);
            }

            isa_copy!(avx512, "avx512f", $($dim),+);
            isa_copy!(avx2, "avx2", $($dim),+);
        })+
    };
}

// Each kernel's dimensions as `Kernel`'s parameters after L: states, inputs, disturbances,
// z1 and z2 outputs, sample channels, controller states, delayed line.
kernels! {
    Quarter in quarter for Quarter, Static: 4, 1, 1, 1, 2, 10, 0, 1;
    Half in half for Half, Static: 8, 2, 2, 2, 4, 20, 0, 2;
    Full in full for Full, Static: 14, 4, 4, 3, 8, 37, 0, 4;
    /// Full-order dynamic output feedback (as many controller states as the plant's).
    QuarterOutput in quarter_output for Quarter, Output: 4, 1, 1, 1, 2, 10, 4, 5;
    HalfOutput in half_output for Half, Output: 8, 2, 2, 2, 4, 20, 8, 10;
    FullOutput in full_output for Full, Output: 14, 4, 4, 3, 8, 37, 14, 18;
    /// Sliding mode (controller state [sigma, delta_hat], none of it delayed).
    QuarterSliding in quarter_sliding for Quarter, Sliding: 4, 1, 1, 1, 2, 10, 2, 1;
    HalfSliding in half_sliding for Half, Sliding: 8, 2, 2, 2, 4, 20, 3, 2;
    FullSliding in full_sliding for Full, Sliding: 14, 4, 4, 3, 8, 37, 5, 4;
}

/// Up to `LANES` compatible runs (each built and validated as a `Simulation`), advanced
/// together; lanes beyond the runs hold zeros.
pub struct LaneGroup<const L: usize = LANES> {
    sims: Vec<Simulation>,
    /// A lane's error ends that lane only (divergence); the others go on.
    failed: Vec<Option<Error>>,
    kernels: Kernels<L>,
    done: u64,
}

impl<const L: usize> LaneGroup<L> {
    /// Groups the runs; all must be `eligible` and pairwise `compatible`, at most `LANES`.
    pub fn new(sims: Vec<Simulation>) -> Self {
        assert!(!sims.is_empty() && sims.len() <= L);
        let family = family(&sims[0].controller.law);
        let shape = shape(sims[0].plant.model.dims()).expect("eligible runs have a kernel shape");
        let kernels = Kernels::new(shape, family, &sims);
        LaneGroup {
            failed: (0..sims.len()).map(|_| None).collect(),
            sims,
            kernels,
            done: 0,
        }
    }

    pub fn is_finished(&self) -> bool {
        self.done == self.sims[0].total || self.failed.iter().all(Option::is_some)
    }

    pub fn total_steps(&self) -> u64 {
        self.sims[0].total
    }

    pub fn steps_done(&self) -> u64 {
        self.done
    }

    /// Lane l's error, if it has ended with one (taken: the lane is then running again).
    pub fn take_error(&mut self, l: usize) -> Option<Error> {
        self.failed[l].take()
    }

    /// Advances at most `max_steps` output steps, as `Simulation::advance`. An error of the
    /// whole group (one every run alone would meet at the same step) ends every lane.
    pub fn advance(&mut self, max_steps: u64) {
        self.advance_on(Isa::widest(), max_steps);
    }

    /// `advance` in instruction set `isa` (the portable one when the processor lacks it).
    fn advance_on(&mut self, isa: Isa, max_steps: u64) {
        let total = self.sims[0].total;
        let sub = self.sims[0].settings.substeps as u64;
        let end = self.done.saturating_add(max_steps).min(total);
        let (sims, failed, done) = (&mut self.sims, &mut self.failed, &mut self.done);
        self.kernels.advance_on(isa, sims, failed, done, (end, sub));
    }

    /// Ends every lane still running with `error`.
    pub fn fail_all(&mut self, error: Error) {
        fail_all(&mut self.failed, error);
    }

    /// Hands each lane back to its run and finishes it (the final sample at t = duration).
    pub fn finish(self) -> Vec<Result<SimOutput>> {
        let LaneGroup {
            sims,
            failed,
            kernels,
            done,
        } = self;
        sims.into_iter()
            .zip(failed)
            .enumerate()
            .map(|(l, (mut sim, failed))| {
                if let Some(e) = failed {
                    return Err(e);
                }
                kernels.hand_back(l, &mut sim);
                sim.done = done;
                Ok(sim.finish())
            })
            .collect()
    }
}

fn fail_all(failed: &mut [Option<Error>], error: Error) {
    for f in failed.iter_mut().filter(|f| f.is_none()) {
        *f = Some(error.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Controller;
    use crate::delay::DelayProfile;
    use crate::model::{ConstraintLimits, Vehicle};
    use crate::road::{NoiseScaling, RoadProfile};
    use crate::sim::PlantSpec;
    use nalgebra::DMatrix;

    fn group(seeds: std::ops::Range<u64>) -> LaneGroup {
        let sims = seeds
            .map(|seed| {
                let spec = RunSpec {
                    plant: PlantSpec::new(
                        Vehicle::Half(HalfCar::default()),
                        ConstraintLimits::default(),
                    ),
                    controller: Controller::state_feedback(
                        DMatrix::from_fn(2, 8, |r, c| -30.0 * ((1 + 8 * r + c) as f64).cos()),
                        None,
                    ),
                    road: RoadProfile::WhiteNoise {
                        g_q: 256e-6,
                        speed: 20.0,
                        sample_dt: 1e-3,
                        scaling: NoiseScaling::Psd,
                        seed,
                        independent_tracks: false,
                    },
                    delay: DelayProfile::Constant(2.5e-3),
                    delay_bound: None,
                    faults: None,
                    actuator_nonlinearity: None,
                    force_limit: None,
                    settings: Settings {
                        duration: 0.5,
                        method: Method::Exact,
                        ..Settings::default()
                    },
                };
                Simulation::new(&spec).unwrap()
            })
            .collect();
        LaneGroup::new(sims)
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let mut portable = group(0..5);
        portable.advance_on(Isa::Portable, u64::MAX);
        let portable = portable.finish();
        let mut widest = group(0..5);
        widest.advance(u64::MAX);
        let widest = widest.finish();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut avx2 = group(0..5);
            avx2.advance_on(Isa::Avx2, u64::MAX);
            let avx2 = avx2.finish();
            for (a, b) in portable.iter().zip(&avx2) {
                let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a.trace.z1), bits(&b.trace.z1));
                assert_eq!(bits(&a.trace.x), bits(&b.trace.x));
            }
        }
        for (a, b) in portable.iter().zip(&widest) {
            let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.trace.z1), bits(&b.trace.z1));
            assert_eq!(bits(&a.trace.x), bits(&b.trace.x));
            assert_eq!(a.stats, b.stats);
        }
    }
}
