//! The `fast` integrator preset against the flight crate's tight defaults on the paper's
//! 1000 m drop in a sheared profile (hundreds of metres of drift): the landing points agree
//! within 0.5 m at a fraction of the right-hand-side evaluations.

use paradyn_flight::{WindParams, WindProfile};
use paradyn_planning::{fly, DropCase, IntegratorChoice};
use std::sync::atomic::AtomicBool;

#[test]
fn fast_preset_lands_within_half_a_metre_of_the_tight_answer() {
    let mut case = DropCase::paper_default();
    case.wind = WindParams {
        profile_table: Some("p.csv".into()),
        ..Default::default()
    };
    case.wind_profile = Some(WindProfile {
        altitude_m: vec![0.0, 100.0, 400.0, 1000.0],
        east_mps: vec![2.0, 5.0, 8.0, 12.0],
        north_mps: vec![0.0, 2.0, -2.0, 3.0],
    });
    let model = case.model();
    let stop = AtomicBool::new(false);
    let run = |c: IntegratorChoice| fly(&model, &case.flight, &c.settings(&case.flight), &stop);
    let tight = run(IntegratorChoice::Flight);
    let fast = run(IntegratorChoice::Fast);
    let (a, b) = (
        tight.landing_position_m.unwrap(),
        fast.landing_position_m.unwrap(),
    );
    let d = (a[0] - b[0]).hypot(a[1] - b[1]);
    eprintln!(
        "tight {a:?} ({} rhs), fast {b:?} ({} rhs): {d:.3} m apart, drift {:.0} m",
        tight.rhs_evaluations,
        fast.rhs_evaluations,
        a[0].hypot(a[1])
    );
    assert!(a[0].hypot(a[1]) > 500.0, "the case has a large drift");
    assert!(d < 0.5, "{d} m");
    // 26,738 against 8,284 on the default (FSI) canopy table (2026-12-24): a third of the
    // work; the synthetic table's livelier swing made the tight run take over 4 times more.
    assert!(fast.rhs_evaluations * 3 < tight.rhs_evaluations);
    let dt = (tight.landing_time_s.unwrap() - fast.landing_time_s.unwrap()).abs();
    assert!(dt < 0.1, "{dt} s");
}
