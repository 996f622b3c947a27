//! Property tests (proptest) of the core's validation: for any floating-point inputs (NaN,
//! infinities, subnormals and extremes included) and any sizes, the checks answer with a value
//! or a typed `Error::Invalid` and never panic; what they accept is finite, and a run they
//! accept is built within its memory budget.

use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use susp_core::control::{Controller, Law};
use susp_core::delay::DelayProfile;
use susp_core::fault::sample_path;
use susp_core::model::{ConstraintLimits, Disturbance, QuarterCar, Vehicle};
use susp_core::road::{signal, NoiseScaling, RoadProfile};
use susp_core::sim::{PlantSpec, Run, RunSpec, Settings};
use susp_core::Error;

/// Any f64, weighted towards the values that break arithmetic.
fn any_f64() -> BoxedStrategy<f64> {
    prop_oneof![
        proptest::num::f64::ANY,
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        Just(f64::MAX),
        Just(f64::INFINITY),
        Just(f64::NAN),
        -1e3..1e3,
    ]
    .boxed()
}

/// A plausible positive magnitude around `value`, or any f64.
fn around(value: f64) -> BoxedStrategy<f64> {
    prop_oneof![3 => (0.1 * value)..(10.0 * value), 1 => any_f64()].boxed()
}

/// Any size, weighted towards small ones and the extremes.
fn any_size() -> BoxedStrategy<usize> {
    prop_oneof![0usize..16, Just(usize::MAX), Just(1 << 40), any::<usize>()].boxed()
}

fn is_invalid(e: &Error) -> bool {
    matches!(e, Error::Invalid { .. })
}

fn quarter_car() -> BoxedStrategy<QuarterCar> {
    let d = QuarterCar::default();
    (
        around(d.m_s),
        around(d.m_u),
        around(d.k_s),
        around(d.k_t),
        around(d.c_s),
        around(d.c_t),
        around(d.g),
    )
        .prop_map(|(m_s, m_u, k_s, k_t, c_s, c_t, g)| QuarterCar {
            m_s,
            m_u,
            k_s,
            k_t,
            c_s,
            c_t,
            g,
        })
        .boxed()
}

fn road() -> BoxedStrategy<RoadProfile> {
    prop_oneof![
        (any_f64(), around(5.0), around(8.0)).prop_map(|(height, length, speed)| {
            RoadProfile::Bump {
                height,
                length,
                speed,
            }
        }),
        (around(256e-6), around(20.0), around(1e-3), any::<u64>()).prop_map(
            |(g_q, speed, sample_dt, seed)| RoadProfile::WhiteNoise {
                g_q,
                speed,
                sample_dt,
                seed,
                scaling: NoiseScaling::Psd,
                independent_tracks: false,
            }
        ),
        (
            around(256e-6),
            around(20.0),
            around(0.011),
            around(2.83),
            any_size(),
            any_f64(),
            any::<u64>()
        )
            .prop_map(|(g_q, speed, n_min, n_max, count, waviness, seed)| {
                RoadProfile::SpatialSines {
                    g_q,
                    speed,
                    n_min,
                    n_max,
                    count,
                    waviness,
                    seed,
                    independent_tracks: false,
                }
            }),
    ]
    .boxed()
}

fn delay() -> BoxedStrategy<DelayProfile> {
    prop_oneof![
        Just(DelayProfile::None),
        around(0.01).prop_map(DelayProfile::Constant),
        (around(0.01), around(0.005), any_f64(), any::<bool>()).prop_map(
            |(offset, amplitude, omega, absolute)| DelayProfile::Sinusoidal {
                offset,
                amplitude,
                omega,
                absolute,
            }
        ),
    ]
    .boxed()
}

fn settings() -> BoxedStrategy<Settings> {
    (around(1.0), around(1e-3), any_size(), any_size(), any_f64())
        .prop_map(
            |(duration, dt, substeps, record_every, divergence_limit)| Settings {
                duration,
                dt,
                substeps,
                record_every,
                divergence_limit,
                // a small budget, so that what the checks accept is allocated quickly
                memory_budget: 1 << 24,
                ..Settings::default()
            },
        )
        .boxed()
}

proptest! {
    // a fixed seed: the same cases on every run, so CI cannot turn red by chance
    #![proptest_config(ProptestConfig {
        cases: 512,
        rng_seed: RngSeed::Fixed(1),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn models_are_finite_or_refused(car in quarter_car()) {
        match Vehicle::Quarter(car).state_space(&ConstraintLimits::default()) {
            Ok(ss) => {
                let all = [&ss.a, &ss.b, &ss.b1, &ss.c1, &ss.d1, &ss.c2, &ss.d2];
                prop_assert!(all.iter().all(|m| m.iter().all(|v| v.is_finite())));
                // the tyre-load row divides k_t by the static tyre load: an accepted car's
                // is finite and positive (an overflow to inf would silently zero the row)
                let load = car.static_tyre_load();
                prop_assert!(load.is_finite() && load > 0.0, "{car:?}");
            }
            Err(e) => prop_assert!(is_invalid(&e), "{e:?}"),
        }
    }

    #[test]
    fn roads_are_finite_or_refused(profile in road(), step in around(1e-3)) {
        let wheels = Vehicle::Quarter(QuarterCar::default()).wheels();
        if let Err(e) = profile.footprint(&wheels, step) {
            prop_assert!(is_invalid(&e), "{e:?}");
        }
        let times: Vec<f64> = (0..=10).map(|i| 0.01 * f64::from(i)).collect();
        for reads in [Disturbance::RoadVelocity, Disturbance::RoadDisplacement] {
            match signal(&profile, &wheels, reads, &times) {
                Ok(w) => prop_assert!(w.iter().all(|v| v.is_finite()), "{profile:?}: {w:?}"),
                Err(e) => prop_assert!(is_invalid(&e), "{e:?}"),
            }
        }
    }

    #[test]
    fn markov_paths_are_bounded_or_refused(
        rate in around(2.0),
        duration in any_f64(),
        initial_mode in 0usize..3,
        seed in any::<u64>(),
    ) {
        let generator = DMatrix::from_row_slice(2, 2, &[-rate, rate, rate, -rate]);
        match sample_path(generator, initial_mode, seed, duration) {
            Ok(path) => {
                prop_assert!(path.windows(2).all(|w| w[0].0 <= w[1].0));
                prop_assert!(path.iter().all(|&(_, mode)| mode < 2));
            }
            Err(e) => prop_assert!(is_invalid(&e), "{e:?}"),
        }
    }

    #[test]
    fn runs_are_built_or_refused(
        car in quarter_car(),
        profile in road(),
        delay in delay(),
        settings in settings(),
        gain in any_f64(),
    ) {
        let spec = RunSpec {
            plant: PlantSpec::new(Vehicle::Quarter(car), ConstraintLimits::default()),
            controller: Controller {
                law: Law::StateFeedback {
                    gain: DMatrix::from_row_slice(1, 4, &[gain, 0.0, 0.0, 0.0]),
                },
                u_max: None,
            },
            road: profile,
            delay,
            delay_bound: None,
            faults: None,
            actuator_nonlinearity: None,
            force_limit: None,
            settings,
        };
        if let Err(e) = Run::new(&spec) {
            prop_assert!(is_invalid(&e), "{e:?}");
        }
    }
}
