//! The kernels (one run, or lane-grouped batches): every run's result is bitwise its result
//! alone, whatever the grouping, the thread count and the neighbours in its group; and
//! bitwise the general stepper's, but for the lean exact step (a constant plant under a
//! passive or state-feedback law without faults), which sums in its own order and agrees with
//! the general stepper to 1e-12.

use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use susp_core::control::{Controller, Law};
use susp_core::delay::DelayProfile;
use susp_core::fuzzy::{Premise, RuleBase};
use susp_core::model::{ConstraintLimits, FullCar, HalfCar, QuarterCar, Vehicle};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::schedule::Schedule;
use susp_core::sim::{
    run, run_batch, ChannelStats, Method, PlantSpec, Run, RunSpec, Settings, SimOutput, Simulation,
    Weighting,
};
use susp_core::Error;

/// The Chapter 4 state-feedback gain K_s of (4.33).
fn k_s() -> DMatrix<f64> {
    DMatrix::from_row_slice(1, 4, &[-26.1, 3888.6, -5262.0, -200.3])
}

fn noise(seed: u64) -> RoadProfile {
    RoadProfile::WhiteNoise {
        g_q: 256e-6,
        speed: 25.0 / 3.6,
        sample_dt: 1e-3,
        scaling: NoiseScaling::Psd,
        seed,
        independent_tracks: true,
    }
}

/// 1 + 4 |sin 3t| ms, the thesis's profile sped up so that a short run sees all of it.
fn thesis_delay() -> DelayProfile {
    DelayProfile::Sinusoidal {
        offset: 1e-3,
        amplitude: 4e-3,
        omega: 3.0,
        absolute: true,
    }
}

fn spec(vehicle: Vehicle, controller: Controller, road: RoadProfile) -> RunSpec {
    RunSpec {
        plant: PlantSpec::new(vehicle, ConstraintLimits::default()),
        controller,
        road,
        delay: thesis_delay(),
        delay_bound: None,
        faults: None,
        actuator_nonlinearity: None,
        force_limit: None,
        settings: Settings {
            duration: 1.5,
            dt: 1e-3,
            record_every: 0,
            method: Method::Exact,
            ..Settings::default()
        },
    }
}

fn quarter(seed: u64) -> RunSpec {
    spec(
        Vehicle::Quarter(QuarterCar::default()),
        Controller::state_feedback(k_s(), None),
        noise(seed),
    )
}

/// A small damping-like gain that reads every state of a model with `inputs` forces.
fn small_gain(inputs: usize, states: usize) -> DMatrix<f64> {
    DMatrix::from_fn(inputs, states, |r, c| {
        -40.0 * ((1 + r * states + c) as f64).sin()
    })
}

/// How two results must agree: bit for bit, or within a relative tolerance.
#[derive(Clone, Copy, PartialEq)]
enum Agreement {
    Bitwise,
    Within(f64),
}

impl Agreement {
    /// Whether `a` and `b` agree, `scale` the size of the values they are compared among.
    fn holds(self, a: f64, b: f64, scale: f64) -> bool {
        match self {
            Agreement::Bitwise => a.to_bits() == b.to_bits(),
            Agreement::Within(tol) => a == b || (a - b).abs() <= tol * scale,
        }
    }

    fn slices(self, case: &str, name: &str, a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len(), "{case}: trace {name}");
        let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if let Some(k) = (0..a.len()).find(|&k| !self.holds(a[k], b[k], scale)) {
            panic!("{case}: trace {name}[{k}]: {} and {}", a[k], b[k]);
        }
    }

    /// The statistics of one channel: sums and peak within the tolerance of their value (or
    /// of `floor`, the run's largest value of that statistic, for a channel that is rounding
    /// noise, such as the roll of a car on a symmetric road), the peak's
    /// time the same unless two samples tie for the peak within it.
    fn channel(self, case: &str, a: &ChannelStats, b: &ChannelStats, floor: [f64; 3]) {
        for ((name, x, y), floor) in [
            ("integral_sq", a.integral_sq, b.integral_sq),
            ("integral", a.integral, b.integral),
            ("peak", a.peak, b.peak),
        ]
        .into_iter()
        .zip(floor)
        {
            let scale = x.abs().max(floor);
            assert!(self.holds(x, y, scale), "{case}: {name} {x} and {y}");
        }
        let tie = matches!(self, Agreement::Within(_)) && a.peak_time != b.peak_time;
        assert!(
            tie || self.holds(a.peak_time, b.peak_time, 0.0),
            "{case}: peak_time {} and {}",
            a.peak_time,
            b.peak_time
        );
    }
}

/// The largest |integral_sq|, |integral| and peak among a run's channels.
fn largest(channels: &[ChannelStats]) -> [f64; 3] {
    channels.iter().fold([0.0; 3], |m, c| {
        [
            m[0].max(c.integral_sq.abs()),
            m[1].max(c.integral.abs()),
            m[2].max(c.peak),
        ]
    })
}

fn assert_bitwise(case: &str, alone: &Result<SimOutput, Error>, lane: &Result<SimOutput, Error>) {
    assert_agree(case, alone, lane, Agreement::Bitwise);
}

fn assert_agree(
    case: &str,
    alone: &Result<SimOutput, Error>,
    lane: &Result<SimOutput, Error>,
    agreement: Agreement,
) {
    match (alone, lane) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a.sizes, b.sizes, "{case}");
            let (ta, tb) = (&a.trace, &b.trace);
            for (name, x, y) in [
                ("t", &ta.t, &tb.t),
                ("x", &ta.x, &tb.x),
                ("z1", &ta.z1, &tb.z1),
                ("z2", &ta.z2, &tb.z2),
                ("u", &ta.u, &tb.u),
                ("u_applied", &ta.u_applied, &tb.u_applied),
                ("w", &ta.w, &tb.w),
                ("xc", &ta.xc, &tb.xc),
                ("effectiveness", &ta.effectiveness, &tb.effectiveness),
            ] {
                agreement.slices(case, name, x, y);
            }
            assert_eq!(ta.mode, tb.mode, "{case}");
            assert_eq!(a.stats.duration.to_bits(), b.stats.duration.to_bits());
            assert_eq!(a.stats.samples, b.stats.samples, "{case}");
            if agreement == Agreement::Bitwise {
                let (la, lb) = (a.stats.limited_samples, b.stats.limited_samples);
                assert_eq!(la, lb, "{case}: samples at a limit");
            }
            assert_eq!(a.stats.channels.len(), b.stats.channels.len(), "{case}");
            let floor = largest(&a.stats.channels);
            for (c, (x, y)) in a.stats.channels.iter().zip(&b.stats.channels).enumerate() {
                agreement.channel(&format!("{case}: channel {c}"), x, y, floor);
            }
        }
        (Err(a), Err(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "{case}"),
        _ => panic!("{case}: alone {alone:?}, in a lane {lane:?}"),
    }
}

/// How a run's kernel agrees with the general stepper: within 1e-12 for the lean exact step
/// (`kernel/lean.rs`: the exact method, a passive or state-feedback law, no faults), bitwise
/// otherwise.
fn with_the_general_stepper(spec: &RunSpec) -> Agreement {
    let linear = matches!(
        spec.controller.law,
        Law::Passive | Law::StateFeedback { .. }
    );
    if spec.settings.method == Method::Exact && linear && spec.faults.is_none() {
        Agreement::Within(1e-12)
    } else {
        Agreement::Bitwise
    }
}

/// The general stepper, step by step, whatever the run.
fn general(spec: &RunSpec) -> Result<SimOutput, Error> {
    let mut sim = Simulation::new(spec)?;
    sim.advance(u64::MAX)?;
    Ok(sim.finish())
}

/// Runs `specs` with the general stepper, each alone with `run` (the one-lane kernel), and as
/// a batch in lanes (1 and 2 threads) and without: each batch bitwise the runs alone, and
/// these as `with_the_general_stepper` says. Returns the runs alone.
fn check_batch(case: &str, specs: &[RunSpec]) -> Vec<Result<SimOutput, Error>> {
    let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
    let alone: Vec<_> = specs.iter().map(run).collect();
    for (i, (spec, a)) in specs.iter().zip(&alone).enumerate() {
        let agreement = with_the_general_stepper(spec);
        assert_agree(&format!("{case}, run {i}"), &general(spec), a, agreement);
    }
    for (threads, lanes) in [(1, true), (2, true), (2, false)] {
        let batch = run_batch(specs, threads, lanes, &done, &cancel);
        assert_eq!(batch.len(), specs.len());
        for (i, (a, b)) in alone.iter().zip(&batch).enumerate() {
            assert_bitwise(
                &format!("{case}, run {i}, {threads} threads, lanes {lanes}"),
                a,
                b,
            );
        }
    }
    alone
}

#[test]
fn quarter_car_lanes_equal_their_runs_alone_with_the_time_varying_delay() {
    // 19 runs: two full groups of eight and one of three
    let specs: Vec<RunSpec> = (0..19).map(quarter).collect();
    let alone = check_batch("quarter", &specs);
    assert!(alone.iter().all(Result::is_ok));
    let z1 = |r: &Result<SimOutput, Error>| r.as_ref().unwrap().stats.channels[4].integral_sq;
    assert_ne!(z1(&alone[0]), z1(&alone[1]), "the roads differ by seed");
}

#[test]
fn traces_substeps_initial_states_and_clipping_follow_each_run() {
    let specs: Vec<RunSpec> = (0..5)
        .map(|seed| {
            let mut s = quarter(seed);
            s.controller.u_max = Some(100.0);
            s.settings.record_every = 3;
            s.settings.substeps = 2;
            s.settings.x0 = Some(vec![0.01 * seed as f64, 0.0, -0.02, 0.1]);
            s
        })
        .collect();
    let alone = check_batch("traced", &specs);
    let out = alone[2].as_ref().unwrap();
    assert_eq!(out.trace.t.len(), 1500 / 3 + 1);
    assert!(
        out.trace.u.iter().any(|u| u.abs() == 100.0),
        "the limit is reached"
    );
}

#[test]
fn delays_shorter_than_the_step_and_no_delay_take_the_implicit_end() {
    for delay in [DelayProfile::None, thesis_delay()] {
        let specs: Vec<RunSpec> = (0..4)
            .map(|seed| {
                let mut s = quarter(seed);
                s.delay = delay.clone();
                s.settings.dt = 5e-3; // longer than the delay's 1-5 ms
                s
            })
            .collect();
        let alone = check_batch(&format!("{delay:?}"), &specs);
        assert!(alone.iter().all(Result::is_ok));
    }
    // a clipped law cannot take the implicit end: every lane reports it, as alone
    let specs: Vec<RunSpec> = (0..3)
        .map(|seed| {
            let mut s = quarter(seed);
            s.delay = DelayProfile::None;
            s.controller.u_max = Some(1000.0);
            s
        })
        .collect();
    let alone = check_batch("clipped, no delay", &specs);
    let message = alone[0].as_ref().unwrap_err().to_string();
    assert!(message.contains("unclipped law (u_max=None)"), "{message}");
}

#[test]
fn half_and_full_cars_passive_and_bump_roads_in_lanes() {
    let half = Vehicle::Half(HalfCar::default());
    let full = Vehicle::Full(FullCar::default());
    for (vehicle, inputs, states) in [(half, 2, 8), (full, 4, 14)] {
        for (controller, with_bump) in [
            (Controller::passive(), true),
            (Controller::passive(), false),
            (
                Controller::state_feedback(small_gain(inputs, states), None),
                true,
            ),
            (
                Controller::state_feedback(small_gain(inputs, states), None),
                false,
            ),
        ] {
            // all roads white noise: read side by side; one bump: each road on its own
            let specs: Vec<RunSpec> = (0..6)
                .map(|seed| {
                    let road = if with_bump && seed == 2 {
                        RoadProfile::Bump {
                            height: 0.05,
                            length: 5.0,
                            speed: 30.0 / 3.6,
                        }
                    } else {
                        noise(seed)
                    };
                    spec(vehicle, controller.clone(), road)
                })
                .collect();
            let alone = check_batch(&format!("{vehicle:?} {controller:?}"), &specs);
            assert!(alone.iter().all(Result::is_ok), "{alone:?}");
        }
    }
}

#[test]
fn a_diverging_lane_ends_alone_and_mixed_batches_keep_their_order() {
    let mut specs: Vec<RunSpec> = (0..6).map(quarter).collect();
    for s in &mut specs {
        s.settings.divergence_limit = 2.0;
    }
    // run 3 starts beyond the limit; run 1 is RK4 (not in a lane); run 4 is invalid
    specs[3].settings.x0 = Some(vec![0.0, 0.0, 3.0, 0.0]);
    specs[1].settings.method = Method::Rk4;
    specs[4].settings.x0 = Some(vec![0.0; 3]);
    let alone = check_batch("mixed", &specs);
    assert!(matches!(alone[3], Err(Error::Diverged { state: 2, .. })));
    assert!(alone[4].as_ref().unwrap_err().to_string().contains("x0"));
    for i in [0, 1, 2, 5] {
        assert!(alone[i].is_ok(), "{i}: {:?}", alone[i]);
    }
}

#[test]
fn rk4_lanes_equal_the_general_stepper() {
    let half = Vehicle::Half(HalfCar::default());
    let full = Vehicle::Full(FullCar::default());
    let mut cases: Vec<(String, Vec<RunSpec>)> = Vec::new();
    let rk4 = |mut s: RunSpec| {
        s.settings.method = Method::Rk4;
        s
    };
    cases.push(("quarter".into(), (0..11).map(|i| rk4(quarter(i))).collect()));
    cases.push((
        "quarter, clipped, traced, substeps, x0, no delay".into(),
        (0..4)
            .map(|i| {
                let mut s = rk4(quarter(i));
                s.controller.u_max = Some(100.0);
                s.delay = DelayProfile::None;
                s.settings.record_every = 5;
                s.settings.substeps = 3;
                s.settings.x0 = Some(vec![0.0, 0.01 * i as f64, 0.0, 0.0]);
                s
            })
            .collect(),
    ));
    for (vehicle, inputs, states) in [(half, 2, 8), (full, 4, 14)] {
        let controller = Controller::state_feedback(small_gain(inputs, states), None);
        cases.push((
            format!("{vehicle:?}"),
            (0..5)
                .map(|i| {
                    let mut s = rk4(spec(vehicle, controller.clone(), noise(i)));
                    s.settings.record_every = 4;
                    s
                })
                .collect(),
        ));
        cases.push((
            format!("{vehicle:?}, a bump among the roads"),
            (0..3)
                .map(|i| {
                    let road = if i == 1 {
                        RoadProfile::Bump {
                            height: 0.05,
                            length: 5.0,
                            speed: 30.0 / 3.6,
                        }
                    } else {
                        noise(i)
                    };
                    rk4(spec(vehicle, controller.clone(), road))
                })
                .collect(),
        ));
    }
    for (case, specs) in &cases {
        let alone = check_batch(case, specs);
        assert!(alone.iter().all(Result::is_ok), "{case}: {alone:?}");
    }
}

/// A stable full-order output-feedback law reading the first `outputs` states:
/// x_c' = A_c x_c + A_cd x_c(t - d) + B_c C x, u = C_c x_c.
fn output_feedback(inputs: usize, states: usize, outputs: usize) -> Controller {
    use susp_core::control::Law;
    let wave = |scale: f64, offset: usize| {
        move |r: usize, c: usize| scale * ((offset + 3 * r + 7 * c) as f64).sin()
    };
    let ac = DMatrix::from_fn(states, states, |r, c| {
        if r == c {
            -20.0
        } else {
            wave(2.0, 1)(r, c)
        }
    });
    Controller {
        law: Law::OutputFeedback {
            ac,
            acd: DMatrix::from_fn(states, states, wave(1.5, 2)),
            bc: DMatrix::from_fn(states, outputs, wave(30.0, 3)),
            cc: DMatrix::from_fn(inputs, states, wave(40.0, 4)),
            c: DMatrix::from_fn(outputs, states, |r, c| if r == c { 1.0 } else { 0.0 }),
        },
        u_max: None,
    }
}

#[test]
fn output_feedback_lanes_equal_the_general_stepper() {
    let models = [
        (Vehicle::Quarter(QuarterCar::default()), 1, 4, 2),
        (Vehicle::Half(HalfCar::default()), 2, 8, 3),
        (Vehicle::Full(FullCar::default()), 4, 14, 5),
    ];
    for (vehicle, inputs, states, outputs) in models {
        let controller = output_feedback(inputs, states, outputs);
        let specs: Vec<RunSpec> = (0..10)
            .map(|i| {
                let mut s = spec(vehicle, controller.clone(), noise(i));
                s.settings.method = Method::Rk4;
                s.settings.record_every = 6;
                s
            })
            .collect();
        let alone = check_batch(&format!("output feedback {vehicle:?}"), &specs);
        assert!(alone.iter().all(Result::is_ok), "{alone:?}");
        let xc = &alone[0].as_ref().unwrap().trace.xc;
        assert!(xc.iter().any(|v| *v != 0.0), "the controller state moves");
    }
    // clipped, and a controller state that diverges (it is reported as state n + i)
    let mut unstable = output_feedback(1, 4, 2);
    if let susp_core::control::Law::OutputFeedback { ac, .. } = &mut unstable.law {
        ac[(2, 2)] = 60.0;
    }
    let specs: Vec<RunSpec> = (0..3)
        .map(|i| {
            let mut s = quarter(i);
            s.controller = if i == 1 {
                unstable.clone()
            } else {
                Controller {
                    u_max: Some(50.0),
                    ..output_feedback(1, 4, 2)
                }
            };
            s.settings.method = Method::Rk4;
            s
        })
        .collect();
    let alone = check_batch("output feedback, clipped and diverging", &specs);
    assert!(alone[0].is_ok() && alone[2].is_ok());
    assert!(
        matches!(alone[1], Err(Error::Diverged { state, .. }) if state >= 4),
        "{:?}",
        alone[1]
    );
}

/// Each mass of `vehicle` swinging by 10 % about its value (phases apart), and a fuzzy PDC
/// law over those ranges: two rules per mass, each rule's gain a different multiple of
/// `gain`.
fn scheduled(vehicle: Vehicle, gain: &DMatrix<f64>) -> (Vec<Schedule>, Controller) {
    let masses = susp_core::model::Model::from(vehicle).masses();
    let schedules: Vec<Schedule> = masses
        .iter()
        .enumerate()
        .map(|(i, &m)| Schedule::Sinusoid {
            offset: m,
            amplitude: 0.1 * m,
            omega: 2.0 + i as f64,
            phase: i as f64,
        })
        .collect();
    let premises: Vec<Premise> = masses
        .iter()
        .enumerate()
        .map(|(mass, &m)| Premise {
            mass,
            min: 0.85 * m,
            max: 1.15 * m,
        })
        .collect();
    let rules: Vec<Vec<u8>> = (0..1usize << premises.len())
        .map(|r| (0..premises.len()).map(|p| ((r >> p) & 1) as u8).collect())
        .collect();
    let gains = (0..rules.len())
        .map(|r| gain * (0.6 + 0.1 * r as f64))
        .collect();
    let law = Law::FuzzyStateFeedback {
        gains,
        rules: RuleBase {
            premises,
            rules,
            clamp: false,
        },
    };
    (schedules, Controller { law, u_max: None })
}

/// The three cars, each with a gain that reads every state.
fn cars_and_gains() -> [(Vehicle, DMatrix<f64>); 3] {
    [
        (Vehicle::Quarter(QuarterCar::default()), k_s()),
        (Vehicle::Half(HalfCar::default()), small_gain(2, 8)),
        (Vehicle::Full(FullCar::default()), small_gain(4, 14)),
    ]
}

#[test]
fn mass_schedules_and_fuzzy_gains_in_lanes_equal_the_general_stepper() {
    for (vehicle, gain) in cars_and_gains() {
        let (schedules, fuzzy) = scheduled(vehicle, &gain);
        let laws = [
            (
                "state feedback",
                Controller::state_feedback(gain.clone(), None),
            ),
            ("fuzzy PDC", fuzzy.clone()),
        ];
        for (law, controller) in laws {
            for varying in [true, false] {
                let specs: Vec<RunSpec> = (0..9)
                    .map(|i| {
                        let mut s = spec(vehicle, controller.clone(), noise(i));
                        s.settings.method = Method::Rk4;
                        s.settings.record_every = 3;
                        if varying {
                            s.plant.masses = schedules.clone();
                        }
                        s
                    })
                    .collect();
                let case = format!("{vehicle:?}, {law}, masses varying {varying}");
                let alone = check_batch(&case, &specs);
                assert!(alone.iter().all(Result::is_ok), "{case}: {alone:?}");
                let one = susp_core::sim::Run::new(&specs[0]).unwrap();
                assert!(one.takes_kernel(), "{case}: the run takes the kernel");
            }
        }
    }
}

/// `check_batch`, and that every run ends without error and takes the kernel; run 0's trace.
fn check_in_kernel(case: &str, specs: &[RunSpec]) -> susp_core::sim::Trace {
    let alone = check_batch(case, specs);
    let errors: Vec<_> = alone.iter().filter_map(|r| r.as_ref().err()).collect();
    assert!(errors.is_empty(), "{case}: {errors:?}");
    let one = susp_core::sim::Run::new(&specs[0]).unwrap();
    assert!(one.takes_kernel(), "{case}: the run takes the kernel");
    alone.into_iter().next().unwrap().unwrap().trace
}

/// Markov faults of (4.2) on three modes, fast enough that a short run jumps, drawn from
/// `seed`: each lane follows its own path.
fn faults(seed: u64) -> susp_core::fault::FaultSpec {
    susp_core::fault::FaultSpec {
        generator: DMatrix::from_row_slice(3, 3, &[-8.0, 5.0, 3.0, 4.0, -6.0, 2.0, 3.0, 3.0, -6.0]),
        bounds: vec![(1.0, 1.0), (0.6, 0.9), (0.2, 0.5)],
        initial_mode: 0,
        seed,
        realisation: susp_core::fault::Realisation::UniformPerSojourn,
    }
}

#[test]
fn markov_faults_and_mode_feedback_in_lanes_equal_the_general_stepper() {
    let modes = |gain: &DMatrix<f64>| (0..3).map(|i| gain * (1.0 - 0.2 * i as f64)).collect();
    for (vehicle, gain) in cars_and_gains() {
        let (schedules, fuzzy) = scheduled(vehicle, &gain);
        let mode_feedback = Controller {
            law: Law::ModeFeedback {
                gains: modes(&gain),
            },
            u_max: None,
        };
        let laws = [
            ("mode feedback", mode_feedback),
            (
                "state feedback",
                Controller::state_feedback(gain.clone(), None),
            ),
            ("fuzzy PDC on varying masses", fuzzy),
        ];
        for (law, controller) in laws {
            let specs: Vec<RunSpec> = (0..9)
                .map(|i| {
                    let mut s = spec(vehicle, controller.clone(), noise(i));
                    s.settings.method = Method::Rk4;
                    s.settings.record_every = 2;
                    // a lane without faults among faulty ones (mode feedback needs them)
                    let spared = i == 4 && law != "mode feedback";
                    s.faults = (!spared).then(|| faults(100 + i));
                    if law.starts_with("fuzzy") {
                        s.plant.masses = schedules.clone();
                    }
                    s
                })
                .collect();
            let case = format!("{vehicle:?}, {law}");
            let trace = check_in_kernel(&case, &specs);
            assert!(trace.mode.iter().any(|&m| m != 0), "{case}: the path jumps");
        }
    }
}

/// The adaptive sliding-mode law (6.4), (6.17) on the fuzzy rules of `scheduled`: surface
/// G = B^T (so G B_i is nonsingular), the rules' gains, and the given switching options.
fn sliding_mode(
    vehicle: Vehicle,
    gain: &DMatrix<f64>,
    boundary_layer: Option<f64>,
    eta: Option<f64>,
    compensation: Option<DMatrix<f64>>,
) -> Controller {
    let Law::FuzzyStateFeedback { gains, rules } = scheduled(vehicle, gain).1.law else {
        unreachable!("scheduled gives a fuzzy PDC law")
    };
    let b = vehicle.state_space(&ConstraintLimits::default()).unwrap().b;
    let law = Law::SlidingMode(Box::new(susp_core::control::SlidingMode {
        gains,
        rules,
        surface: b.transpose(),
        lambda: 40.0,
        eta,
        delta0: 200.0,
        boundary_layer,
        compensation,
        vertices: Vec::new(),
    }));
    Controller { law, u_max: None }
}

#[test]
fn sliding_mode_and_actuator_nonlinearities_in_lanes_equal_the_general_stepper() {
    for (vehicle, gain) in cars_and_gains() {
        let (schedules, _) = scheduled(vehicle, &gain);
        let gamma = &gain * 0.05;
        let mut clipped = sliding_mode(vehicle, &gain, None, None, None);
        clipped.u_max = Some(60.0);
        let cases = [
            (
                "sgn, adaptive, compensated nonlinearity",
                sliding_mode(vehicle, &gain, None, Some(1e3), Some(gamma.clone())),
                Some(gamma.clone()),
                false,
            ),
            (
                "boundary layer, masses varying, faults, nonlinearity",
                sliding_mode(vehicle, &gain, Some(2e-5), Some(1e3), None),
                Some(gamma.clone()),
                true,
            ),
            ("fixed bound, clipped", clipped, None, false),
            (
                "state feedback, nonlinearity",
                Controller::state_feedback(gain.clone(), None),
                Some(gamma.clone()),
                false,
            ),
        ];
        for (law, controller, nonlinearity, varying) in cases {
            let specs: Vec<RunSpec> = (0..9)
                .map(|i| {
                    let mut s = spec(vehicle, controller.clone(), noise(i));
                    s.settings.method = Method::Rk4;
                    s.settings.record_every = 3;
                    s.settings.duration = 0.6;
                    s.actuator_nonlinearity = nonlinearity.clone();
                    if varying {
                        s.plant.masses = schedules.clone();
                        s.faults = (i != 4).then(|| faults(200 + i));
                    }
                    s
                })
                .collect();
            let case = format!("{vehicle:?}, {law}");
            let trace = check_in_kernel(&case, &specs);
            if law.starts_with("sgn") {
                // the last entry of the trace's xc: [sigma, delta_hat] at the end
                let delta_hat = *trace.xc.last().unwrap();
                assert!(delta_hat > 200.0, "{case}: delta_hat adapts");
            }
        }
    }
}

#[test]
fn the_exact_step_with_markov_faults_in_lanes_equals_the_general_stepper() {
    let modes = |gain: &DMatrix<f64>| (0..3).map(|i| gain * (1.0 - 0.2 * i as f64)).collect();
    for (vehicle, gain) in cars_and_gains() {
        let mode_feedback = Controller {
            law: Law::ModeFeedback {
                gains: modes(&gain),
            },
            u_max: None,
        };
        let laws = [
            ("mode feedback", mode_feedback),
            (
                "state feedback",
                Controller::state_feedback(gain.clone(), None),
            ),
        ];
        // the thesis's delay, one shorter than the step and none: the latter two end each
        // step implicitly, lane by lane with its own mode and effectiveness
        let delays = [
            thesis_delay(),
            DelayProfile::Constant(0.4e-3),
            DelayProfile::None,
        ];
        for ((law, controller), delay) in
            laws.iter().flat_map(|l| delays.iter().map(move |d| (l, d)))
        {
            let specs: Vec<RunSpec> = (0..9)
                .map(|i| {
                    let mut s = spec(vehicle, controller.clone(), noise(i));
                    s.delay = delay.clone();
                    s.settings.record_every = 2;
                    s.settings.duration = 0.6;
                    let spared = i == 4 && *law != "mode feedback";
                    s.faults = (!spared).then(|| faults(300 + i));
                    s
                })
                .collect();
            let case = format!("{vehicle:?}, exact, {law}, {delay:?}");
            let trace = check_in_kernel(&case, &specs);
            assert!(trace.mode.iter().any(|&m| m != 0), "{case}: the path jumps");
        }
    }
}

/// Two stable second-order sections (a low-pass and a resonance), as scipy's `tf2sos` rows.
fn weighting(output: usize) -> Weighting {
    Weighting {
        output,
        sections: vec![
            [0.2, 0.4, 0.2, 1.0, -0.5, 0.3],
            [1.0, -1.2, 0.5, 1.0, -1.1, 0.45],
        ],
    }
}

#[test]
fn a_streamed_weighting_in_lanes_equals_the_general_stepper() {
    for method in [Method::Rk4, Method::Exact] {
        let specs: Vec<RunSpec> = (0..10)
            .map(|seed| {
                let mut s = quarter(seed);
                s.settings.method = method;
                // one run of the group without the weighting
                s.settings.weighting = (seed != 3).then(|| weighting(0));
                s
            })
            .collect();
        let alone = check_batch(&format!("weighted, {method:?}"), &specs);
        let out = alone[0].as_ref().unwrap();
        let plain = alone[3].as_ref().unwrap();
        assert_eq!(out.stats.channels.len(), plain.stats.channels.len() + 1);
        let weighted = out.stats.channels.last().unwrap();
        assert!(weighted.integral_sq > 0.0 && weighted.peak > 0.0);
        let z1 = out.stats.channels[4];
        assert_ne!(
            weighted.integral_sq, z1.integral_sq,
            "the weighting changes the RMS"
        );
    }
    let mut bad = quarter(0);
    bad.settings.weighting = Some(weighting(1));
    match Simulation::new(&bad) {
        Err(Error::Invalid { argument, .. }) => assert_eq!(argument, "wk_output"),
        other => panic!("expected an invalid wk_output, got {:?}", other.map(|_| ())),
    }
    bad.settings.weighting = Some(Weighting {
        output: 0,
        sections: vec![[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]],
    });
    assert!(Simulation::new(&bad).is_err(), "a0 must be 1");
}

#[test]
fn a_run_advanced_in_chunks_is_the_run_advanced_at_once() {
    // the delay grid's sine turns from anchors that are points of the run, not of a chunk:
    // chunks of 37 output steps (two substeps each) start between anchors and mid-block
    for method in [Method::Exact, Method::Rk4] {
        let mut spec = quarter(3);
        spec.settings.method = method;
        spec.settings.substeps = 2;
        spec.settings.record_every = 1;
        let at_once = run(&spec);
        let mut chunked = Run::new(&spec).unwrap();
        while !chunked.is_finished() {
            chunked.advance(37).unwrap();
        }
        let chunked = Ok(chunked.finish());
        assert_bitwise(&format!("{method:?} in chunks"), &at_once, &chunked);
        let mut general = Simulation::new(&spec).unwrap();
        while !general.is_finished() {
            general.advance(37).unwrap();
        }
        let agreement = with_the_general_stepper(&spec);
        let general = Ok(general.finish());
        assert_agree(
            &format!("{method:?}, general, in chunks"),
            &general,
            &at_once,
            agreement,
        );
    }
}

/// The run's largest applied force and its samples at a limit.
fn applied_peak(out: &SimOutput) -> f64 {
    out.trace
        .u_applied
        .iter()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
}

#[test]
fn a_force_limit_saturates_the_applied_force_on_every_path() {
    // the exact step (lean without faults, general with them) under the thesis's delay, and
    // RK4 with faults and with an actuator nonlinearity: each saturates what acts on the
    // plant, bitwise the same alone, in lanes and on the general stepper (lean: 1e-12)
    for (vehicle, gain) in cars_and_gains() {
        let d = vehicle.dims();
        let paths: [(&str, Method, bool, bool); 4] = [
            ("exact", Method::Exact, false, false),
            ("exact, faults", Method::Exact, true, false),
            ("rk4, faults", Method::Rk4, true, false),
            ("rk4, nonlinearity", Method::Rk4, false, true),
        ];
        for (path, method, faulty, nonlinear) in paths {
            let specs: Vec<RunSpec> = (0..9)
                .map(|i| {
                    let mut s = spec(
                        vehicle,
                        Controller::state_feedback(gain.clone(), None),
                        noise(i),
                    );
                    s.settings.method = method;
                    s.settings.record_every = 1;
                    s.settings.duration = 0.6;
                    s.faults = faulty.then(|| faults(500 + i));
                    s.actuator_nonlinearity = nonlinear.then(|| {
                        DMatrix::from_fn(d.inputs, d.states, |r, c| if c == r { 50.0 } else { 0.0 })
                    });
                    s.force_limit = Some((0..d.inputs).map(|k| 3.0 + k as f64).collect());
                    s
                })
                .collect();
            let case = format!("{vehicle:?}, {path}");
            let alone = check_batch(&case, &specs);
            for (i, out) in alone.iter().enumerate() {
                let out = out.as_ref().unwrap();
                let per_input = out.trace.u_applied.chunks(d.inputs);
                for row in per_input {
                    for (k, f) in row.iter().enumerate() {
                        assert!(f.abs() <= 3.0 + k as f64, "{case}, run {i}: {f}");
                    }
                }
                assert!(
                    applied_peak(out) >= 3.0,
                    "{case}, run {i}: the limit is reached"
                );
                let reached = out.stats.limited_samples;
                assert!(
                    reached > 0 && reached < out.stats.samples,
                    "{case}, run {i}: {reached}"
                );
            }
        }
    }
}

#[test]
fn without_a_force_limit_or_with_one_never_reached_the_run_is_unchanged() {
    for (vehicle, gain) in cars_and_gains() {
        for method in [Method::Exact, Method::Rk4] {
            let mut free = spec(
                vehicle,
                Controller::state_feedback(gain.clone(), None),
                noise(7),
            );
            free.settings.method = method;
            free.settings.record_every = 1;
            free.settings.duration = 0.5;
            free.faults = Some(faults(9));
            let mut wide = free.clone();
            wide.force_limit = Some(vec![1e30]);
            let case = format!("{vehicle:?}, {method:?}");
            let (a, b) = (run(&free), run(&wide));
            assert_bitwise(&case, &a, &b);
            let (a, b) = (a.unwrap(), b.unwrap());
            assert_eq!(a.stats, b.stats, "{case}");
            assert_eq!(a.stats.limited_samples, 0, "{case}");
        }
    }
}

#[test]
fn the_law_clip_is_counted_as_a_limit_reached() {
    let mut s = quarter(3);
    s.controller = Controller::state_feedback(k_s(), Some(40.0));
    s.settings.record_every = 1;
    s.settings.method = Method::Rk4;
    let out = run(&s).unwrap();
    let at_clip = out.trace.u.iter().filter(|u| u.abs() >= 40.0).count() as u64;
    assert!(at_clip > 0);
    assert_eq!(out.stats.limited_samples, at_clip);
    assert_eq!(out.stats.samples, out.trace.t.len() as u64);
}

#[test]
fn the_exact_step_refuses_a_force_limit_it_cannot_honour_and_bad_limits_are_named() {
    for delay in [DelayProfile::None, DelayProfile::Constant(0.4e-3)] {
        let mut s = quarter(1);
        s.delay = delay;
        s.force_limit = Some(vec![100.0]);
        let err = run(&s).unwrap_err();
        assert!(format!("{err}").contains("force_limit"), "{err}");
        assert!(matches!(err, Error::Invalid { ref argument, .. } if argument == "method"));
    }
    for bad in [
        vec![0.0],
        vec![-1.0],
        vec![f64::NAN],
        vec![f64::INFINITY],
        vec![1.0, 2.0],
    ] {
        let mut s = quarter(1);
        s.force_limit = Some(bad.clone());
        let err = Simulation::new(&s).err().expect("refused");
        assert!(
            matches!(err, Error::Invalid { ref argument, .. } if argument == "force_limit"),
            "{bad:?}: {err}"
        );
    }
}
