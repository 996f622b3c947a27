//! A 100 s quarter-car run at 1 kHz on a white-noise road with the delay 1 + 4|sin t| ms and
//! a zero state-feedback gain, for profilers (callgrind, `perf record`):
//! `cargo run --release -p susp-core --example profile_run -- exact|rk4|lanes [quarter|half|full]
//! [exact|rk4]` (lanes: 16 such runs of 20 s differing by road seed, in lanes on one thread).

use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use susp_core::control::Controller;
use susp_core::delay::DelayProfile;
use susp_core::model::{ConstraintLimits, FullCar, HalfCar, QuarterCar, Vehicle};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::sim::{run, run_batch, Method, PlantSpec, RunSpec, Settings};

fn main() {
    let arg = std::env::args().nth(1);
    let lanes = arg.as_deref() == Some("lanes");
    let method = match (arg.as_deref(), std::env::args().nth(3).as_deref()) {
        (Some("lanes"), Some("rk4")) => Method::Rk4,
        (Some("exact" | "lanes"), _) => Method::Exact,
        _ => Method::Rk4,
    };
    let vehicle = match std::env::args().nth(2).as_deref() {
        Some("half") => Vehicle::Half(HalfCar::default()),
        Some("full") => Vehicle::Full(FullCar::default()),
        _ => Vehicle::Quarter(QuarterCar::default()),
    };
    let dims = vehicle.dims();
    let spec = RunSpec {
        plant: PlantSpec::new(vehicle, ConstraintLimits::default()),
        controller: Controller::state_feedback(DMatrix::zeros(dims.inputs, dims.states), None),
        road: RoadProfile::WhiteNoise {
            g_q: 64e-6,
            speed: 25.0 / 3.6,
            sample_dt: 1e-3,
            scaling: NoiseScaling::Psd,
            seed: 1,
            independent_tracks: true,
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
        settings: Settings {
            duration: 100.0,
            record_every: 0,
            method,
            ..Settings::default()
        },
    };
    if lanes {
        let specs: Vec<RunSpec> = (0..16)
            .map(|seed| {
                let mut s = spec.clone();
                s.settings.duration = 20.0;
                if let RoadProfile::WhiteNoise {
                    seed: road_seed, ..
                } = &mut s.road
                {
                    *road_seed = seed;
                }
                s
            })
            .collect();
        let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
        let start = std::time::Instant::now();
        let outs = run_batch(&specs, 1, true, &done, &cancel);
        let secs = start.elapsed().as_secs_f64();
        let out = outs[0].as_ref().expect("runs");
        println!(
            "lanes: {:.3e} steps/s, rms x1 {:.6e}",
            16.0 * 2e4 / secs,
            out.stats.rms(0)
        );
        return;
    }
    let start = std::time::Instant::now();
    let out = run(&spec).expect("runs");
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{method:?}: {:.3e} steps/s, rms x1 {:.6e}",
        1e5 / secs,
        out.stats.rms(0)
    );
}
