//! Steps per second of the native closed loop: 10 s at 1 kHz on a white-noise road with and
//! without the time-varying delay 1 + 4|sin t| ms, for the quarter, half and full car, by RK4
//! and by the exact discretisation; and batches of 16 such runs (differing by road seed) on
//! one thread, run by run and in lanes.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::DMatrix;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use susp_core::control::Controller;
use susp_core::delay::DelayProfile;
use susp_core::model::{ConstraintLimits, FullCar, HalfCar, QuarterCar, Vehicle};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::sim::{run, run_batch, Method, PlantSpec, RunSpec, Settings};

fn spec(vehicle: Vehicle, delayed: bool, method: Method) -> RunSpec {
    let dims = vehicle.dims();
    RunSpec {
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
        delay: if delayed {
            DelayProfile::Sinusoidal {
                offset: 1e-3,
                amplitude: 4e-3,
                omega: 1.0,
                absolute: true,
            }
        } else {
            DelayProfile::None
        },
        delay_bound: None,
        faults: None,
        actuator_nonlinearity: None,
        force_limit: None,
        settings: Settings {
            duration: 10.0,
            record_every: 0,
            method,
            ..Settings::default()
        },
    }
}

fn bench(c: &mut Criterion) {
    for (group_name, method) in [
        ("rk4_10s_1kHz", Method::Rk4),
        ("exact_10s_1kHz", Method::Exact),
    ] {
        let mut group = c.benchmark_group(group_name);
        group.throughput(Throughput::Elements(10_000));
        group.sample_size(20);
        for (name, vehicle) in [
            ("quarter", Vehicle::Quarter(QuarterCar::default())),
            ("half", Vehicle::Half(HalfCar::default())),
            ("full", Vehicle::Full(FullCar::default())),
        ] {
            for delayed in [false, true] {
                let s = spec(vehicle, delayed, method);
                let label = format!("{name}/{}", if delayed { "delay" } else { "no_delay" });
                group.bench_function(label, |b| b.iter(|| run(&s).expect("runs")));
            }
        }
        group.finish();
    }
    let mut group = c.benchmark_group("batch16_exact_10s_1kHz_1thread");
    group.throughput(Throughput::Elements(16 * 10_000));
    group.sample_size(10);
    let (done, cancel) = (AtomicUsize::new(0), AtomicBool::new(false));
    for (name, vehicle) in [
        ("quarter", Vehicle::Quarter(QuarterCar::default())),
        ("half", Vehicle::Half(HalfCar::default())),
        ("full", Vehicle::Full(FullCar::default())),
    ] {
        let specs: Vec<RunSpec> = (0..16)
            .map(|seed| {
                let mut s = spec(vehicle, true, Method::Exact);
                if let RoadProfile::WhiteNoise {
                    seed: road_seed, ..
                } = &mut s.road
                {
                    *road_seed = seed;
                }
                s
            })
            .collect();
        for lanes in [false, true] {
            let label = format!("{name}/{}", if lanes { "lanes" } else { "runs" });
            group.bench_function(label, |b| {
                b.iter(|| run_batch(&specs, 1, lanes, &done, &cancel))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
