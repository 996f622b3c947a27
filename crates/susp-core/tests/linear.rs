//! Linear plants given by their matrices: a car's own matrices give the car's results bitwise
//! (alone, in lanes, under either method), and plants of other shapes run and batch.

use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use susp_core::control::{Controller, Law};
use susp_core::delay::DelayProfile;
use susp_core::fuzzy::{Premise, RuleBase};
use susp_core::model::{
    ConstraintLimits, Disturbance, HalfCar, LinearPlant, Model, QuarterCar, SignalNames, Track,
    Vehicle, Wheel,
};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::sim::{run, run_batch, Method, PlantSpec, RunSpec, Settings, SimOutput};

/// The linear plant with a car's matrices, names and wheels.
fn as_linear(vehicle: Vehicle) -> LinearPlant {
    let model = Model::Vehicle(vehicle);
    let names = |v: Vec<&str>| v.into_iter().map(String::from).collect();
    LinearPlant {
        ss: model.state_space(&ConstraintLimits::default()).unwrap(),
        names: SignalNames {
            states: names(model.state_names()),
            inputs: names(model.input_names()),
            performance: names(model.performance_names()),
            constraints: names(model.constraint_names()),
        },
        disturbance: model.disturbance(),
        wheels: model.wheels(),
    }
}

fn spec(model: Model, controller: Controller, seed: u64, method: Method) -> RunSpec {
    RunSpec {
        plant: PlantSpec::new(model, ConstraintLimits::default()),
        controller,
        road: RoadProfile::WhiteNoise {
            g_q: 256e-6,
            speed: 25.0 / 3.6,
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
            duration: 0.8,
            record_every: 7,
            method,
            ..Settings::default()
        },
    }
}

fn bits(out: &SimOutput) -> Vec<u64> {
    let t = &out.trace;
    let stats = out
        .stats
        .channels
        .iter()
        .flat_map(|c| [c.integral_sq, c.integral, c.peak, c.peak_time]);
    t.x.iter()
        .chain(&t.z1)
        .chain(&t.z2)
        .chain(&t.u_applied)
        .chain(&t.w)
        .copied()
        .chain(stats)
        .map(f64::to_bits)
        .collect()
}

#[test]
fn a_cars_matrices_as_a_linear_plant_give_the_cars_bits() {
    let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
    let half = Vehicle::Half(HalfCar::default());
    let gain = DMatrix::from_fn(2, 8, |r, c| -30.0 * ((1 + 8 * r + c) as f64).cos());
    for method in [Method::Exact, Method::Rk4] {
        let law = Controller::state_feedback(gain.clone(), None);
        let linear = Model::from(as_linear(half));
        let cars: Vec<RunSpec> = (0..9)
            .map(|s| spec(half.into(), law.clone(), s, method))
            .collect();
        let plants: Vec<RunSpec> = (0..9)
            .map(|s| spec(linear.clone(), law.clone(), s, method))
            .collect();
        let car_batch = run_batch(&cars, 2, true, &done, &cancel);
        let plant_batch = run_batch(&plants, 2, true, &done, &cancel);
        for (i, (c, p)) in car_batch.iter().zip(&plant_batch).enumerate() {
            let (c, p) = (c.as_ref().unwrap(), p.as_ref().unwrap());
            assert_eq!(bits(c), bits(p), "{method:?}, run {i}");
            assert_eq!(
                bits(c),
                bits(&run(&plants[i]).unwrap()),
                "{method:?}, run {i} alone"
            );
        }
    }
}

/// A quarter car with a seat (3 masses, 6 states): not a kernel shape.
fn seat_plant() -> LinearPlant {
    let (m_p, k_p, c_p) = (80.0, 5e3, 300.0);
    let q = QuarterCar::default();
    // x = [z_p - z_s, z_s - z_u, z_u - z_r, z_p', z_s', z_u'], w = z_r'
    let a = DMatrix::from_row_slice(
        6,
        6,
        &[
            0.0,
            0.0,
            0.0,
            1.0,
            -1.0,
            0.0, //
            0.0,
            0.0,
            0.0,
            0.0,
            1.0,
            -1.0, //
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0, //
            -k_p / m_p,
            0.0,
            0.0,
            -c_p / m_p,
            c_p / m_p,
            0.0, //
            k_p / q.m_s,
            -q.k_s / q.m_s,
            0.0,
            c_p / q.m_s,
            -(c_p + q.c_s) / q.m_s,
            q.c_s / q.m_s,
            0.0,
            q.k_s / q.m_u,
            -q.k_t / q.m_u,
            0.0,
            q.c_s / q.m_u,
            -q.c_s / q.m_u,
        ],
    );
    let b = DMatrix::from_column_slice(6, 1, &[0.0, 0.0, 0.0, 0.0, 1.0 / q.m_s, -1.0 / q.m_u]);
    let b1 = DMatrix::from_column_slice(6, 1, &[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]);
    let c1 = a.rows(3, 1).into_owned();
    let c2 = DMatrix::from_row_slice(1, 6, &[0.0, 1.0 / 0.08, 0.0, 0.0, 0.0, 0.0]);
    let names = |p: &str, n: usize| (1..=n).map(|i| format!("{p}{i}")).collect();
    LinearPlant {
        ss: susp_core::model::StateSpace {
            a,
            b,
            b1,
            c1,
            d1: DMatrix::zeros(1, 1),
            c2,
            d2: DMatrix::zeros(1, 1),
        },
        names: SignalNames {
            states: names("x", 6),
            inputs: vec!["force".into()],
            performance: vec!["seat_acceleration".into()],
            constraints: vec!["stroke_ratio".into()],
        },
        disturbance: Disturbance::RoadVelocity,
        wheels: vec![Wheel {
            name: "wheel".into(),
            offset: 0.0,
            track: Track::Left,
        }],
    }
}

#[test]
fn a_plant_of_another_shape_runs_alone_and_in_a_batch() {
    let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
    let seat = Model::from(seat_plant());
    let gain = DMatrix::from_row_slice(1, 6, &[0.0, 2e3, -5e3, 0.0, -800.0, 0.0]);
    for method in [Method::Exact, Method::Rk4] {
        let specs: Vec<RunSpec> = (0..10)
            .map(|s| {
                spec(
                    seat.clone(),
                    Controller::state_feedback(gain.clone(), None),
                    s,
                    method,
                )
            })
            .collect();
        let batch = run_batch(&specs, 2, true, &done, &cancel);
        for (i, out) in batch.iter().enumerate() {
            let out = out.as_ref().unwrap();
            assert_eq!(out.sizes, [6, 1, 1, 1, 1, 0]);
            assert_eq!(
                bits(out),
                bits(&run(&specs[i]).unwrap()),
                "{method:?} run {i}"
            );
        }
    }
}

#[test]
fn laws_premised_on_masses_and_wrong_shapes_are_refused() {
    let seat = Model::from(seat_plant());
    let fuzzy = Controller {
        law: Law::FuzzyStateFeedback {
            gains: vec![DMatrix::zeros(1, 6); 2],
            rules: RuleBase {
                premises: vec![Premise {
                    mass: 0,
                    min: 900.0,
                    max: 1000.0,
                }],
                rules: vec![vec![0], vec![1]],
                clamp: false,
            },
        },
        u_max: None,
    };
    let e = run(&spec(seat, fuzzy, 0, Method::Rk4)).unwrap_err();
    assert!(e.to_string().contains("premises are masses"), "{e}");
    let mut bad = seat_plant();
    bad.ss.c2 = DMatrix::zeros(1, 5);
    let e = run(&spec(bad.into(), Controller::passive(), 0, Method::Rk4)).unwrap_err();
    assert!(
        e.to_string().starts_with("C2: expected shape (1, 6)"),
        "{e}"
    );
    let mut no_wheel = seat_plant();
    no_wheel.wheels.clear();
    let e = run(&spec(
        no_wheel.into(),
        Controller::passive(),
        0,
        Method::Rk4,
    ))
    .unwrap_err();
    assert!(e.to_string().starts_with("wheel_offsets"), "{e}");
}

#[test]
fn a_sampled_road_drives_w_directly() {
    let seat = Model::from(seat_plant());
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let w: Vec<f64> = t.iter().map(|s| (6.0 * s).sin()).collect();
    let mut s = spec(seat, Controller::passive(), 0, Method::Rk4);
    s.road = RoadProfile::Samples {
        t: t.clone(),
        values: vec![w.clone()],
    };
    s.settings.duration = 1.0;
    s.settings.record_every = 10;
    let out = run(&s).unwrap();
    for (k, wk) in out.trace.w.iter().enumerate() {
        assert!((wk - w[k]).abs() < 1e-12, "{k}");
    }
    // a run longer than the samples is refused
    s.settings.duration = 1.5;
    let e = run(&s).unwrap_err();
    assert!(e.to_string().starts_with("road samples"), "{e}");
    // two channels for a plant with one disturbance
    s.settings.duration = 1.0;
    s.road = RoadProfile::Samples {
        t,
        values: vec![w.clone(), w],
    };
    let e = run(&s).unwrap_err();
    assert!(e.to_string().contains("2 channels"), "{e}");
}
