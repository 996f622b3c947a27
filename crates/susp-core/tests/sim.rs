//! Closed-loop simulator: convergence, delay, determinism, divergence.

use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use susp_core::control::Controller;
use susp_core::delay::DelayProfile;
use susp_core::model::{ConstraintLimits, HalfCar, QuarterCar, Vehicle};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::schedule::Schedule;
use susp_core::sim::{run, run_batch, Method, PlantSpec, RunSpec, Settings};
use susp_core::Error;

/// The Chapter 4 state-feedback gain K_s of (4.33).
fn k_s() -> DMatrix<f64> {
    DMatrix::from_row_slice(1, 4, &[-26.1, 3888.6, -5262.0, -200.3])
}

fn bump_spec(dt: f64, controller: Controller) -> RunSpec {
    RunSpec {
        plant: PlantSpec::new(
            Vehicle::Quarter(QuarterCar::default()),
            ConstraintLimits::default(),
        ),
        controller,
        road: RoadProfile::Bump {
            height: 0.06,
            length: 5.0,
            speed: 30.0 / 3.6,
        },
        delay: DelayProfile::None,
        delay_bound: None,
        faults: None,
        actuator_nonlinearity: None,
        force_limit: None,
        settings: Settings {
            duration: 2.4,
            dt,
            ..Settings::default()
        },
    }
}

/// Body acceleration at t = 0.3 s, 0.6 s, ..., 2.4 s.
fn checkpoints(spec: &RunSpec) -> Vec<f64> {
    let out = run(spec).unwrap();
    let dt = spec.settings.dt;
    (1..=8)
        .map(|i| {
            let row = (0.3 * i as f64 / dt).round() as usize;
            out.trace.z1[row]
        })
        .collect()
}

fn max_error(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rk4_converges_at_fourth_order() {
    for controller in [
        Controller::passive(),
        Controller::state_feedback(k_s(), None),
    ] {
        let reference = checkpoints(&bump_spec(1.25e-4, controller.clone()));
        let e: Vec<f64> = [4e-3, 2e-3, 1e-3]
            .iter()
            .map(|dt| {
                max_error(
                    &checkpoints(&bump_spec(*dt, controller.clone())),
                    &reference,
                )
            })
            .collect();
        for pair in e.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!(
                (3.7..4.4).contains(&order),
                "observed order {order}, errors {e:?}"
            );
        }
    }
}

#[test]
fn substeps_refine_the_integration_on_the_same_output_grid() {
    let coarse = bump_spec(2e-3, Controller::state_feedback(k_s(), None));
    let mut fine = coarse.clone();
    fine.settings.substeps = 4;
    let reference = checkpoints(&bump_spec(1.25e-4, Controller::state_feedback(k_s(), None)));
    let (a, b) = (checkpoints(&coarse), checkpoints(&fine));
    assert!(max_error(&b, &reference) < max_error(&a, &reference) / 100.0);
}

#[test]
fn a_zero_constant_delay_is_no_delay_and_a_delay_changes_the_response() {
    let base = bump_spec(1e-3, Controller::state_feedback(k_s(), None));
    let mut zero = base.clone();
    zero.delay = DelayProfile::Constant(0.0);
    let mut delayed = base.clone();
    delayed.delay = DelayProfile::Constant(10e-3);
    let (a, b, c) = (
        run(&base).unwrap(),
        run(&zero).unwrap(),
        run(&delayed).unwrap(),
    );
    assert_eq!(a.trace.z1, b.trace.z1);
    assert!(max_error(&a.trace.z1, &c.trace.z1) > 1e-3);
    // the applied force is the command 10 steps earlier (whole-step delay)
    let u = &c.trace.u;
    let ua = &c.trace.u_applied;
    for k in 10..u.len() {
        assert!((ua[k] - u[k - 10]).abs() <= 1e-12 * u[k - 10].abs().max(1.0));
    }
    assert!(ua[..10].iter().all(|v| *v == 0.0));
}

#[test]
fn streaming_statistics_match_the_trace() {
    let out = run(&bump_spec(1e-3, Controller::state_feedback(k_s(), None))).unwrap();
    let z1 = &out.trace.z1;
    let dt = 1e-3;
    let n = z1.len();
    let integral: f64 = z1.iter().map(|v| v * v * dt).sum::<f64>()
        - 0.5 * dt * (z1[0] * z1[0] + z1[n - 1] * z1[n - 1]);
    let channel = out.sizes[0]; // z1 follows the states
    assert!((out.stats.channels[channel].integral_sq - integral).abs() < 1e-12 * integral);
    let peak = z1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert_eq!(out.stats.channels[channel].peak, peak);
    assert_eq!(n, 2401);
}

#[test]
fn an_unstable_loop_reports_when_and_which_state_diverged() {
    let k = DMatrix::from_row_slice(1, 4, &[0.0, 0.0, 5.0e4, 0.0]);
    let spec = bump_spec(1e-3, Controller::state_feedback(k, None));
    match run(&spec) {
        Err(Error::Diverged { time, state, .. }) => {
            assert!(time > 0.0 && time <= 2.4);
            assert!(state < 4);
        }
        other => panic!("expected divergence, got {other:?}"),
    }
}

fn random_spec(seed: u64) -> RunSpec {
    RunSpec {
        plant: PlantSpec::new(
            Vehicle::Half(HalfCar::default()),
            ConstraintLimits::default(),
        ),
        controller: Controller::passive(),
        road: RoadProfile::WhiteNoise {
            g_q: 256e-6,
            speed: 25.0 / 3.6,
            sample_dt: 1e-3,
            scaling: NoiseScaling::Psd,
            seed,
            independent_tracks: false,
        },
        delay: DelayProfile::Sinusoidal {
            offset: 1e-3,
            amplitude: 4e-3,
            omega: 1.0,
            absolute: true,
        },
        delay_bound: None,
        faults: None,
        actuator_nonlinearity: None,
        force_limit: None,
        settings: Settings {
            duration: 5.0,
            record_every: 10,
            ..Settings::default()
        },
    }
}

#[test]
fn batches_are_identical_for_one_and_two_threads() {
    let specs: Vec<RunSpec> = (0..6).map(random_spec).collect();
    let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
    let one = run_batch(&specs, 1, false, &done, &cancel);
    let two = run_batch(&specs, 2, false, &done, &cancel);
    assert_eq!(done.into_inner(), 12);
    for (a, b) in one.iter().zip(&two) {
        let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
        assert_eq!(a, b);
    }
    assert_ne!(
        one[0].as_ref().unwrap().trace.z1,
        one[1].as_ref().unwrap().trace.z1
    );
}

#[test]
fn time_varying_masses_change_the_plant() {
    let mut spec = bump_spec(1e-3, Controller::state_feedback(k_s(), None));
    let constant = run(&spec).unwrap();
    spec.plant.masses = vec![
        Schedule::Sinusoid {
            offset: 973.0,
            amplitude: 100.0,
            omega: 1.0,
            phase: 0.0,
        },
        Schedule::Sinusoid {
            offset: 114.0,
            amplitude: 10.0,
            omega: 1.0,
            phase: std::f64::consts::FRAC_PI_2,
        },
    ];
    let varying = run(&spec).unwrap();
    assert!(max_error(&constant.trace.z1, &varying.trace.z1) > 1e-3);
    spec.plant.masses[0] = Schedule::Sinusoid {
        offset: 50.0,
        amplitude: 100.0,
        omega: 1.0,
        phase: 0.0,
    };
    assert!(run(&spec).unwrap_err().to_string().starts_with("m_s:"));
}

fn exact(mut spec: RunSpec) -> RunSpec {
    spec.settings.method = Method::Exact;
    spec
}

#[test]
fn exact_discretisation_converges_at_second_order_with_and_without_delay() {
    // the force and the bump are held linearly over a step: second order in dt, for the
    // passive car, for u = K x without delay (the implicit end force) and with 5 ms
    for (controller, delay) in [
        (Controller::passive(), DelayProfile::None),
        (Controller::state_feedback(k_s(), None), DelayProfile::None),
        (
            Controller::state_feedback(k_s(), None),
            DelayProfile::Constant(5e-3),
        ),
    ] {
        let mut reference = bump_spec(1.25e-4, controller.clone());
        reference.delay = delay.clone();
        let reference = checkpoints(&reference);
        // steps that divide the delay, so that its history is read on the grid
        let e: Vec<f64> = [2.5e-3, 1.25e-3, 6.25e-4]
            .iter()
            .map(|dt| {
                let mut s = exact(bump_spec(*dt, controller.clone()));
                s.delay = delay.clone();
                max_error(&checkpoints(&s), &reference)
            })
            .collect();
        for pair in e.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!(
                (1.7..2.5).contains(&order),
                "observed order {order}, errors {e:?}"
            );
        }
        assert!(e[1] < 2e-3 * reference.iter().fold(0.0_f64, |m, v| m.max(v.abs())));
    }
}

#[test]
fn exact_discretisation_is_exact_for_a_piecewise_constant_road() {
    // white-noise velocity held over each 1 ms sample: the exact step at 1 ms against RK4 with
    // 16 substeps (its error is 1e-5 of RK4 at 1 ms)
    let mut rk4 = bump_spec(1e-3, Controller::passive());
    rk4.road = RoadProfile::WhiteNoise {
        g_q: 64e-6,
        speed: 20.0,
        sample_dt: 1e-3,
        scaling: NoiseScaling::Psd,
        seed: 3,
        independent_tracks: false,
    };
    rk4.settings.substeps = 16;
    let mut step = exact(rk4.clone());
    step.settings.substeps = 1;
    let (a, b) = (run(&rk4).unwrap(), run(&step).unwrap());
    let scale = a.trace.x.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    assert!(max_error(&a.trace.x, &b.trace.x) < 1e-9 * scale);
}

#[test]
fn exact_discretisation_refuses_what_it_cannot_discretise() {
    let mut varying = exact(bump_spec(1e-3, Controller::passive()));
    varying.plant.masses = vec![
        Schedule::Sinusoid {
            offset: 973.0,
            amplitude: 100.0,
            omega: 1.0,
            phase: 0.0,
        },
        Schedule::Constant(114.0),
    ];
    let mut clipped = exact(bump_spec(
        1e-3,
        Controller::state_feedback(k_s(), Some(1500.0)),
    ));
    clipped.delay = DelayProfile::Constant(5e-4);
    for spec in [varying, clipped] {
        match run(&spec) {
            Err(Error::Invalid { argument, .. }) => assert_eq!(argument, "method"),
            other => panic!("expected an error naming 'method', got {other:?}"),
        }
    }
}
