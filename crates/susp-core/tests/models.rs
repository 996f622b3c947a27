//! Physical checks of the Chapter 2 models.

use nalgebra::DMatrix;
use susp_core::model::{ConstraintLimits, FullCar, HalfCar, QuarterCar, TyreRows, Vehicle};
use susp_core::schedule::Schedule;
use susp_core::sim::PlantSpec;
use susp_core::tabulated::Tabulated;
use susp_core::Kind;

fn eigen_frequencies_hz(a: &DMatrix<f64>) -> Vec<(f64, f64)> {
    // (real part, damped frequency in Hz) of each eigenvalue
    a.complex_eigenvalues()
        .iter()
        .map(|l| (l.re, l.im.abs() / (2.0 * std::f64::consts::PI)))
        .collect()
}

#[test]
fn half_car_static_tyre_loads_match_section_3_2_3() {
    let (f_f, f_r) = HalfCar::default().static_tyre_loads();
    assert!((f_f - 4014.5).abs() < 1e-9, "{f_f}");
    assert!((f_r - 3580.5).abs() < 1e-9, "{f_r}");
}

#[test]
fn quarter_car_body_mode_near_1_hz_and_wheel_hop_between_5_and_15_hz() {
    let ss = Vehicle::Quarter(QuarterCar::default())
        .state_space(&ConstraintLimits::default())
        .unwrap();
    let mut f: Vec<f64> = eigen_frequencies_hz(&ss.a)
        .into_iter()
        .inspect(|(re, _)| assert!(*re < 0.0))
        .map(|(_, f)| f)
        .collect();
    f.sort_by(f64::total_cmp);
    // conjugate pairs: [body, body, hop, hop]
    assert!((0.7..1.3).contains(&f[0]), "body mode {} Hz", f[0]);
    assert!((5.0..15.0).contains(&f[3]), "wheel hop {} Hz", f[3]);
}

#[test]
fn full_car_has_14_states_and_stable_modes() {
    let ss = Vehicle::Full(FullCar::default())
        .state_space(&ConstraintLimits::default())
        .unwrap();
    assert_eq!(ss.a.shape(), (14, 14));
    assert_eq!(ss.b.shape(), (14, 4));
    assert_eq!(ss.b1.shape(), (14, 4));
    let modes = eigen_frequencies_hz(&ss.a);
    assert_eq!(modes.len(), 14);
    for (re, _) in &modes {
        assert!(*re < 0.0, "unstable eigenvalue with real part {re}");
    }
    let oscillating = modes.iter().filter(|(_, f)| *f > 0.0).count();
    assert_eq!(oscillating, 14, "seven underdamped conjugate pairs");
}

#[test]
fn full_car_is_left_right_symmetric_in_heave() {
    // equal forces on the four corners excite no roll
    let ss = Vehicle::Full(FullCar::default())
        .state_space(&ConstraintLimits::default())
        .unwrap();
    let roll_response: f64 = (0..4).map(|i| ss.d1[(2, i)]).sum();
    assert!(roll_response.abs() < 1e-15);
    let heave: f64 = (0..4).map(|i| ss.d1[(0, i)]).sum();
    assert!((heave - 4.0 / 1400.0).abs() < 1e-15);
}

#[test]
fn half_car_tyre_rows_printed_or_physical() {
    let car = Vehicle::Half(HalfCar::default());
    let phys = car
        .state_space(&ConstraintLimits::new(0.08, 0.08, TyreRows::Physical).unwrap())
        .unwrap();
    let printed = car
        .state_space(&ConstraintLimits::new(0.08, 0.08, TyreRows::Printed).unwrap())
        .unwrap();
    assert!((phys.c2[(2, 2)] - 200000.0 / 4014.5).abs() < 1e-12);
    assert!((printed.c2[(2, 2)] - 18000.0 / 4014.5).abs() < 1e-12);
    assert!((printed.c2[(3, 3)] - 22000.0 / 3580.5).abs() < 1e-12);
    assert_eq!(phys.c2[(0, 0)], 1.0 / 0.08);
}

#[test]
fn invalid_parameters_name_the_argument() {
    let car = Vehicle::Quarter(QuarterCar {
        m_s: -973.0,
        ..Default::default()
    });
    let e = car.state_space(&ConstraintLimits::default()).unwrap_err();
    assert!(
        e.to_string().starts_with("m_s: expected a positive number"),
        "{e}"
    );
    let car = Vehicle::Half(HalfCar {
        k_tr: f64::NAN,
        ..Default::default()
    });
    let e = car.state_space(&ConstraintLimits::default()).unwrap_err();
    assert!(
        e.to_string().starts_with("k_tr: expected a finite number"),
        "{e}"
    );
    assert!(ConstraintLimits::new(0.0, 0.08, TyreRows::Physical).is_err());
}

#[test]
fn every_parameter_is_declared_once_with_its_default_and_range() {
    use susp_core::model::Range;
    let defaults = [
        ("quarter", Vehicle::Quarter(QuarterCar::default())),
        ("half", Vehicle::Half(HalfCar::default())),
        ("full", Vehicle::Full(susp_core::model::FullCar::default())),
    ];
    for (kind, default) in defaults {
        let table = Vehicle::parameters_of(kind).unwrap();
        assert_eq!(default.parameters(), table);
        let value = |name: &str| table.iter().find(|p| p.name == name).unwrap().default;
        let car = Vehicle::from_named(kind, |n| Ok::<f64, ()>(value(n))).unwrap();
        assert_eq!(car, Ok(default));
        for p in table {
            assert_eq!(default.get(p.name), Some(p.default));
            let bad = match p.range {
                Range::Positive => 0.0,
                Range::NonNegative => -1.0,
            };
            let broken = Vehicle::from_named(kind, |n| {
                Ok::<f64, ()>(if n == p.name { bad } else { value(n) })
            });
            let message = broken.unwrap().unwrap().validate().unwrap_err().to_string();
            assert!(message.contains(p.name), "{kind} {}: {message}", p.name);
        }
        let masses: Vec<&str> = table
            .iter()
            .filter(|p| p.schedulable)
            .map(|p| p.name)
            .collect();
        assert_eq!(default.mass_names(), masses);
    }
    assert!(Vehicle::from_named("boat", |_| Ok::<f64, ()>(1.0)).is_none());
}

#[test]
fn setting_the_masses_sets_the_named_masses_and_nothing_else() {
    // a mass schedule's step sets the masses in place, by position in `mass_names`
    for default in [
        Vehicle::Quarter(QuarterCar::default()),
        Vehicle::Half(HalfCar::default()),
        Vehicle::Full(FullCar::default()),
    ] {
        let names = default.mass_names();
        let masses: Vec<f64> = (0..names.len()).map(|i| 500.0 + i as f64).collect();
        let mut car = default;
        car.set_masses(&masses);
        assert_eq!(car.masses(), masses);
        for p in default.parameters() {
            let expected = match names.iter().position(|n| *n == p.name) {
                Some(i) => masses[i],
                None => p.default,
            };
            assert_eq!(car.get(p.name), Some(expected), "{default:?}: {}", p.name);
        }
        assert_eq!(default.with_masses(&masses), car);
        let mut first_only = default;
        first_only.set_masses(&masses[..1]);
        assert_eq!(first_only.masses()[1..], default.masses()[1..]);
    }
}

#[test]
fn refilling_a_cars_matrices_at_other_masses_equals_filling_them_afresh() {
    // the simulator re-evaluates a car with `refill` (no clearing) while its masses vary
    for tyre_rows in [TyreRows::Physical, TyreRows::Printed] {
        let limits = ConstraintLimits::new(0.08, 0.1, tyre_rows).unwrap();
        for car in [
            Vehicle::Quarter(QuarterCar::default()),
            Vehicle::Half(HalfCar::default()),
            Vehicle::Full(FullCar::default()),
        ] {
            let mut ss = car.state_space(&limits).unwrap();
            let heavier: Vec<f64> = car.masses().iter().map(|m| 1.3 * m).collect();
            let other = car.with_masses(&heavier);
            other.refill(&limits, &mut ss);
            let fresh = other.state_space(&limits).unwrap();
            for (name, a, b) in [
                ("A", &ss.a, &fresh.a),
                ("B", &ss.b, &fresh.b),
                ("B1", &ss.b1, &fresh.b1),
                ("C1", &ss.c1, &fresh.c1),
                ("D1", &ss.d1, &fresh.d1),
                ("C2", &ss.c2, &fresh.c2),
                ("D2", &ss.d2, &fresh.d2),
            ] {
                assert_eq!(a, b, "{car:?}, {tyre_rows:?}: {name}");
            }
            assert_ne!(
                ss.a,
                car.state_space(&limits).unwrap().a,
                "the masses moved"
            );
        }
    }
}

#[test]
fn parameters_whose_static_tyre_load_overflows_are_refused_naming_the_parameter() {
    // a finite sprung mass of 1e308 kg gives an infinite static tyre load, and k_t / inf = 0
    // would silently drop the tyre-load row of z2
    let cars = [
        Vehicle::Quarter(QuarterCar {
            m_s: 1e308,
            ..Default::default()
        }),
        Vehicle::Half(HalfCar {
            m_s: 1e308,
            ..Default::default()
        }),
        Vehicle::Full(FullCar {
            m_s: 1e308,
            ..Default::default()
        }),
    ];
    for car in cars {
        let e = car.validate().unwrap_err().to_string();
        assert!(e.starts_with("m_s: the static tyre load"), "{e}");
        assert!(car.state_space(&ConstraintLimits::default()).is_err());
    }
    let e = Vehicle::Quarter(QuarterCar {
        g: 1e308,
        ..Default::default()
    })
    .validate()
    .unwrap_err();
    assert!(e.to_string().starts_with("g: the static tyre load"), "{e}");
}

#[test]
fn non_finite_matrices_name_the_parameter_that_overflows() {
    let e = Vehicle::Quarter(QuarterCar {
        m_u: 1e-320,
        ..Default::default()
    })
    .validate()
    .unwrap_err();
    assert!(
        e.to_string().starts_with("m_u: the model's A matrix"),
        "{e}"
    );
}

fn quarter_with(schedule: Schedule) -> PlantSpec {
    let mut spec = PlantSpec::new(Vehicle::Quarter(QuarterCar::default()), Default::default());
    spec.masses = vec![schedule, Schedule::Constant(114.0)];
    spec
}

#[test]
fn a_schedule_whose_range_gives_unusable_matrices_is_refused() {
    let samples = Tabulated::new(Kind::Model, "m_s", vec![0.0, 1.0], vec![1.0, 1e308]).unwrap();
    let spec = quarter_with(Schedule::Samples(samples));
    let e = spec.check_masses().unwrap_err().to_string();
    assert!(e.starts_with("m_s: at the masses m_s = 1e308 kg"), "{e}");
    // at t = 0 the mass is 1 kg, but the schedule reaches 1e308 kg
    assert!(spec.state_space_at(0.0).is_err());
    let sine = Schedule::Sinusoid {
        offset: 1e308,
        amplitude: 1.0,
        omega: 1.0,
        phase: 0.0,
    };
    assert!(quarter_with(sine).check_masses().is_err());
    let fine = Tabulated::new(Kind::Model, "m_s", vec![0.0, 1.0], vec![900.0, 1000.0]).unwrap();
    assert!(quarter_with(Schedule::Samples(fine)).check_masses().is_ok());
}

#[test]
fn a_sampled_mass_is_not_extrapolated() {
    let samples = Tabulated::new(Kind::Model, "m_s", vec![0.0, 1.0], vec![900.0, 1000.0]).unwrap();
    let spec = quarter_with(Schedule::Samples(samples));
    assert!(spec.state_space_at(0.5).is_ok());
    assert!(spec.state_space_at(1.0).is_ok());
    let e = spec.state_space_at(5.0).unwrap_err().to_string();
    assert!(
        e.starts_with("m_s: t = 5 s lies outside the mass samples"),
        "{e}"
    );
}
