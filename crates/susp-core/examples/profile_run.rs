//! A 100 s quarter-car run on a random road, for profilers.
use susp_core::control::Controller;
use susp_core::delay::DelayProfile;
use susp_core::model::{ConstraintLimits, QuarterCar, Vehicle};
use susp_core::road::{NoiseScaling, RoadProfile};
use susp_core::sim::{run, PlantSpec, RunSpec, Settings};

fn main() {
    let spec = RunSpec {
        plant: PlantSpec::new(
            Vehicle::Quarter(QuarterCar::default()),
            ConstraintLimits::default(),
        ),
        controller: Controller::passive(),
        road: RoadProfile::WhiteNoise {
            g_q: 64e-6,
            speed: 25.0 / 3.6,
            sample_dt: 1e-3,
            scaling: NoiseScaling::Psd,
            seed: 1,
            independent_tracks: false,
        },
        delay: DelayProfile::None,
        delay_bound: None,
        faults: None,
        actuator_nonlinearity: None,
        settings: Settings {
            duration: 100.0,
            record_every: 0,
            ..Settings::default()
        },
    };
    let t = std::time::Instant::now();
    let out = run(&spec).unwrap();
    println!("{:?} {}", t.elapsed(), out.stats.rms(4));
}
