//! Runs for profilers (callgrind, `perf record`) and quick timings of the core alone:
//!
//! `cargo run --release -p susp-core --example profile_run -- MODE [MODEL] [METHOD] [OPTIONS]`
//!
//! - MODE `exact` or `rk4`: one quarter-car (or MODEL) run of 100 s at 1 kHz on a white-noise
//!   road with the delay 1 + 4|sin t| ms and a zero state-feedback gain;
//! - MODE `lanes`: 16 such runs of 20 s differing by road seed, in lanes on one thread;
//! - MODE `ratio`: the 16 runs run by run and in lanes, best of 7 alternating rounds.
//!
//! MODEL is `quarter` (default), `half` or `full`; METHOD (for `lanes` and `ratio`) `exact`
//! (default) or `rk4`. Options: `--delay sine|samples|constant|none` (samples: the sine's
//! values at the step times, as a table; `constant:S` a constant delay of S seconds, 3 ms
//! when not given), `--flat` (a flat road), `--seconds S` (each run's duration).

use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use susp_core::control::Controller;
use susp_core::delay::DelayProfile;
use susp_core::error::Kind;
use susp_core::model::{ConstraintLimits, FullCar, HalfCar, QuarterCar, Vehicle};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::sim::{run, run_batch, Method, PlantSpec, RunSpec, Settings};
use susp_core::tabulated::Tabulated;

const DT: f64 = 1e-3;

/// The command line: positional words (options and their values aside) and options.
struct Args {
    words: Vec<String>,
    all: Vec<String>,
}

impl Args {
    fn read() -> Self {
        let all: Vec<String> = std::env::args().skip(1).collect();
        let mut words = Vec::new();
        let mut i = 0;
        while i < all.len() {
            match all[i].as_str() {
                "--delay" | "--seconds" => i += 1,
                a if !a.starts_with("--") => words.push(a.to_string()),
                _ => {}
            }
            i += 1;
        }
        Args { words, all }
    }

    fn word(&self, k: usize) -> &str {
        self.words.get(k).map_or("", String::as_str)
    }

    fn option(&self, name: &str) -> Option<&str> {
        let i = self.all.iter().position(|a| a == name)?;
        self.all.get(i + 1).map(String::as_str)
    }

    fn flag(&self, name: &str) -> bool {
        self.all.iter().any(|a| a == name)
    }
}

/// The delay named on the command line over a run of `seconds`.
fn delay_of(name: &str, seconds: f64) -> DelayProfile {
    let sine = DelayProfile::Sinusoidal {
        offset: 1e-3,
        amplitude: 4e-3,
        omega: 1.0,
        absolute: true,
    };
    match name {
        "samples" => {
            let t: Vec<f64> = (0..=(seconds / DT).round() as usize)
                .map(|i| i as f64 * DT)
                .collect();
            let d = t.iter().map(|&ti| sine.at(ti)).collect();
            DelayProfile::Samples(Tabulated::new(Kind::Delay, "delay", t, d).expect("samples"))
        }
        "constant" => DelayProfile::Constant(3e-3),
        c if c.starts_with("constant:") => {
            DelayProfile::Constant(c["constant:".len()..].parse().expect("constant:SECONDS"))
        }
        "none" => DelayProfile::None,
        _ => sine,
    }
}

/// The white-noise road of grade "C" at 25 km/h, or a flat road.
fn road_of(flat: bool) -> RoadProfile {
    if flat {
        return RoadProfile::Flat;
    }
    RoadProfile::WhiteNoise {
        g_q: 64e-6,
        speed: 25.0 / 3.6,
        sample_dt: 1e-3,
        scaling: NoiseScaling::Psd,
        seed: 1,
        independent_tracks: true,
    }
}

/// The run the command line asks for, and its duration in s.
fn spec_of(args: &Args) -> (RunSpec, f64) {
    let mode = args.word(0);
    let method = match (mode, args.word(2)) {
        ("exact", _) | ("lanes" | "ratio", "exact" | "") => Method::Exact,
        _ => Method::Rk4,
    };
    let vehicle = match args.word(1) {
        "half" => Vehicle::Half(HalfCar::default()),
        "full" => Vehicle::Full(FullCar::default()),
        _ => Vehicle::Quarter(QuarterCar::default()),
    };
    let default_seconds = if mode == "exact" || mode == "rk4" {
        100.0
    } else {
        20.0
    };
    let seconds: f64 = args
        .option("--seconds")
        .map_or(default_seconds, |s| s.parse().expect("S"));
    let dims = vehicle.dims();
    let spec = RunSpec {
        plant: PlantSpec::new(vehicle, ConstraintLimits::default()),
        controller: Controller::state_feedback(DMatrix::zeros(dims.inputs, dims.states), None),
        road: road_of(args.flag("--flat")),
        delay: delay_of(args.option("--delay").unwrap_or("sine"), seconds),
        delay_bound: None,
        faults: None,
        actuator_nonlinearity: None,
        force_limit: None,
        settings: Settings {
            duration: seconds,
            record_every: 0,
            method,
            ..Settings::default()
        },
    };
    (spec, seconds)
}

/// (steps per second over the batch, RMS of x1 in the first run) of 16 runs differing by
/// road seed, on one thread, in lanes or run by run.
fn batch(spec: &RunSpec, steps: f64, lanes: bool) -> (f64, f64) {
    let specs: Vec<RunSpec> = (0..16)
        .map(|seed| {
            let mut s = spec.clone();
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
    let outs = run_batch(&specs, 1, lanes, &done, &cancel);
    let secs = start.elapsed().as_secs_f64();
    let rms = outs[0].as_ref().expect("runs").stats.rms(0);
    (16.0 * steps / secs, rms)
}

fn main() {
    let args = Args::read();
    let (spec, seconds) = spec_of(&args);
    let method = spec.settings.method;
    let steps = seconds / DT;
    match args.word(0) {
        "exact" | "rk4" => {
            let start = std::time::Instant::now();
            let out = run(&spec).expect("runs");
            let rate = steps / start.elapsed().as_secs_f64();
            println!(
                "{method:?}: {rate:.3e} steps/s, rms x1 {:.6e}",
                out.stats.rms(0)
            );
        }
        "ratio" => {
            let (mut runs, mut lanes) = (0.0_f64, 0.0_f64);
            for _ in 0..7 {
                runs = runs.max(batch(&spec, steps, false).0);
                lanes = lanes.max(batch(&spec, steps, true).0);
            }
            println!(
                "{method:?}: run by run {runs:.3e}, in lanes {lanes:.3e} steps/s: {:.2} x",
                lanes / runs
            );
        }
        _ => {
            let (rate, rms) = batch(&spec, steps, true);
            println!("lanes: {rate:.3e} steps/s, rms x1 {rms:.6e}");
        }
    }
}
