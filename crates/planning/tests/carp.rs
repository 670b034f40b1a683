//! CARP against cases with a known answer: constant wind (offset = wind x descent time), a
//! sheared profile (the solved release point lands on the target when flown again), a moving
//! aircraft on a fixed track.

use paradyn_flight::{WindParams, WindProfile};
use paradyn_planning::{
    fly, solve_carp, AircraftTrack, CarpParams, DropCase, IntegratorChoice, PlanningError,
};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn case_with_wind(wind: WindParams, profile: Option<WindProfile>) -> DropCase {
    let mut c = DropCase::paper_default();
    c.wind = wind;
    c.wind_profile = profile;
    c
}

fn constant_wind(v: [f64; 3]) -> WindParams {
    WindParams {
        velocity_mps: v,
        ..Default::default()
    }
}

#[test]
fn constant_wind_offset_is_wind_times_descent_time() {
    let w = [4.0, -3.0, 0.0];
    // Released drifting with the air (a balloon, or an airship holding its airspeed at zero):
    // in the air's frame the drop is the still-air drop, so the drift is w T.
    let mut case = case_with_wind(constant_wind(w), None);
    case.flight.initial.velocity_mps = w;
    let p = CarpParams {
        target_m: [100.0, 250.0],
        release_altitude_m: 300.0,
        ..Default::default()
    };
    let stop = AtomicBool::new(false);
    let r = solve_carp(&case, &p, &|_| {}, &stop).unwrap();
    assert!(r.converged && r.miss_m < 1.0, "{r:?}");
    let t = r.descent_time_s;
    let offset = [
        r.release_point_m[0] - p.target_m[0],
        r.release_point_m[1] - p.target_m[1],
    ];
    let expect = [-w[0] * t, -w[1] * t];
    let err = (offset[0] - expect[0]).hypot(offset[1] - expect[1]);
    let len = expect[0].hypot(expect[1]);
    eprintln!(
        "drifting release: offset {offset:?} vs -w T {expect:?} (T {t:.2} s): {:.3} %, {} flights",
        100.0 * err / len,
        r.iterations
    );
    assert!(err < 0.01 * len, "offset {offset:?} vs {expect:?}");
    // Drift is landing minus release and points downwind.
    assert!((r.drift_m[0] - w[0] * t).abs() < 0.01 * len);
    assert!((r.drift_bearing_deg - w[0].atan2(w[1]).to_degrees().rem_euclid(360.0)).abs() < 1.0);
    // Exactly: in the air's frame this is the still-air drop from rest, so the descent time is
    // that drop's T0 and the drift is w T0 plus its own drift d0 (zero but for roundoff: it
    // falls straight down). The two runs take the same fixed steps and differ by roundoff only
    // (the airspeed is (v' + w) - w against v'), about 1e-11 m over 140 m of drift.
    let calm = case_with_wind(WindParams::default(), None)
        .with_release([0.0, 0.0, p.release_altitude_m], [0.0; 3]);
    let settings = IntegratorChoice::Fast.settings(&calm.flight);
    let still = fly(&calm.model(), &calm.flight, &settings, &stop);
    let (t0, d0) = (
        still.landing_time_s.unwrap(),
        still.landing_position_m.unwrap(),
    );
    let galilean = [w[0] * t0 + d0[0], w[1] * t0 + d0[1]];
    let dev = (r.drift_m[0] - galilean[0]).hypot(r.drift_m[1] - galilean[1]);
    eprintln!(
        "Galilean: T {t} vs {t0} s, drift {:?} vs w T0 + d0 {galilean:?} (d0 {d0:?}): {dev:e} m",
        r.drift_m
    );
    assert!((t - t0).abs() < 1e-9, "{t} vs {t0}");
    assert!(dev < 1e-6, "{dev} m");

    // Released at rest over the ground (hovering airship): the system first has to pick up the
    // wind speed, so the drift falls short of w T by the wind times the lag (a few seconds,
    // mostly the packed free fall before line stretch).
    let case = case_with_wind(constant_wind(w), None);
    let r0 = solve_carp(&case, &p, &|_| {}, &stop).unwrap();
    let wn = w[0].hypot(w[1]);
    let lag = (wn * r0.descent_time_s - r0.drift_distance_m) / wn;
    eprintln!(
        "release at rest: drift {:.2} m vs w T {:.2} m: lag {lag:.2} s",
        r0.drift_distance_m,
        wn * r0.descent_time_s
    );
    assert!(r0.converged && lag > 0.0 && lag < 5.0, "lag {lag}");
}

#[test]
fn sheared_profile_release_point_lands_on_target() {
    let profile = WindProfile {
        altitude_m: vec![0.0, 50.0, 150.0, 300.0, 500.0],
        east_mps: vec![1.0, 3.0, 5.0, 7.0, 9.0],
        north_mps: vec![0.0, 1.0, -1.0, -4.0, 2.0],
    };
    let wind = WindParams {
        profile_table: Some("profile.csv".into()),
        ..Default::default()
    };
    let case = case_with_wind(wind, Some(profile));
    let p = CarpParams {
        target_m: [-40.0, 15.0],
        release_altitude_m: 450.0,
        ..Default::default()
    };
    let stop = AtomicBool::new(false);
    let calls = AtomicUsize::new(0);
    let r = solve_carp(&case, &p, &|n| calls.store(n, Ordering::Relaxed), &stop).unwrap();
    eprintln!(
        "shear: release {:?}, drift {:?} ({:.1} m), T {:.1} s, miss {:.2e} m after {} flights",
        r.release_point_m, r.drift_m, r.drift_distance_m, r.descent_time_s, r.miss_m, r.iterations
    );
    assert!(r.converged && r.miss_m < 1.0);
    assert_eq!(calls.load(Ordering::Relaxed), r.iterations);
    let check = r.integrator_check_m.unwrap();
    assert!(check < 0.5, "fast preset vs flight settings: {check} m");
    let sm = r.summary();
    assert_eq!(
        (sm.release_east_m, sm.miss_m),
        (r.release_point_m[0], r.miss_m)
    );
    assert!(serde_json::to_string(&sm)
        .unwrap()
        .contains("\"drift_distance_m\""));
    assert!(r.drift_distance_m > 100.0, "a real drift: {:?}", r.drift_m);
    // Fly the solution again, independently of the solver.
    let c2 = case.with_release(
        [
            r.release_point_m[0],
            r.release_point_m[1],
            p.release_altitude_m,
        ],
        r.release_velocity_mps,
    );
    let out = fly(
        &c2.model(),
        &c2.flight,
        &IntegratorChoice::Fast.settings(&c2.flight),
        &stop,
    );
    let l = out.landing_position_m.unwrap();
    let miss = (l[0] - p.target_m[0]).hypot(l[1] - p.target_m[1]);
    assert!(miss < 1.0, "re-flown landing {l:?} misses by {miss} m");
}

#[test]
fn aircraft_track_gives_release_time_and_fixed_track_keeps_cross_track_miss() {
    let case = case_with_wind(constant_wind([0.0, 5.0, 0.0]), None);
    let track = AircraftTrack {
        heading_deg: 90.0, // flying east
        ground_speed_mps: 40.0,
        reference_point_m: [-2000.0, 0.0],
        reference_time_s: 10.0,
        fixed_track: false,
    };
    let mut p = CarpParams {
        target_m: [0.0, 30.0],
        release_altitude_m: 300.0,
        aircraft: Some(track.clone()),
        ..Default::default()
    };
    let stop = AtomicBool::new(false);
    let r = solve_carp(&case, &p, &|_| {}, &stop).unwrap();
    assert!(r.converged && r.miss_m < 1.0);
    let v = r.release_velocity_mps;
    assert!(
        (v[0] - 40.0).abs() < 1e-12 && v[1].abs() < 1e-12 && v[2] == 0.0,
        "{v:?}"
    );
    // Forward throw: release well before (west of) the target; wind from the south: release
    // south of the target.
    assert!(
        r.release_point_m[0] < -20.0 && r.release_point_m[1] < 30.0,
        "{r:?}"
    );
    let s = r.along_track_distance_m.unwrap();
    assert!((s - (r.release_point_m[0] + 2000.0)).abs() < 1e-9);
    assert!((r.release_time_s.unwrap() - (10.0 + s / 40.0)).abs() < 1e-9);
    // Right of an eastbound track is south.
    assert!((r.cross_track_offset_m.unwrap() + r.release_point_m[1]).abs() < 1e-9);

    p.aircraft.as_mut().unwrap().fixed_track = true;
    let rf = solve_carp(&case, &p, &|_| {}, &stop).unwrap();
    assert!(rf.converged, "{rf:?}");
    assert!(
        rf.release_point_m[1].abs() < 1e-9,
        "on the track: {:?}",
        rf.release_point_m
    );
    assert!((rf.release_point_m[0] - r.release_point_m[0]).abs() < 1.0);
    // Flying the unshifted track lands off by the cross-track offset the free solution needed,
    // on the other side (the track had to move right: the landing is left).
    let cm = rf.cross_track_miss_m.unwrap();
    let off = r.cross_track_offset_m.unwrap();
    assert!(off.abs() > 50.0 && (cm + off).abs() < 1.0, "{cm} vs {off}");
}

#[test]
fn stop_flag_interrupts_and_bad_input_names_the_key() {
    let case = DropCase::paper_default();
    let stop = AtomicBool::new(true);
    let p = CarpParams {
        release_altitude_m: 200.0,
        ..Default::default()
    };
    assert_eq!(
        solve_carp(&case, &p, &|_| {}, &stop).unwrap_err(),
        PlanningError::Interrupted
    );
    let stop = AtomicBool::new(false);
    let bad = CarpParams {
        tolerance_m: 0.0,
        ..p.clone()
    };
    match solve_carp(&case, &bad, &|_| {}, &stop) {
        Err(PlanningError::Input(e)) => assert_eq!(e.key, "carp.tolerance_m"),
        other => panic!("{other:?}"),
    }
    let mut bad = p.clone();
    bad.aircraft = Some(AircraftTrack {
        heading_deg: 0.0,
        ground_speed_mps: -3.0,
        reference_point_m: [0.0; 2],
        reference_time_s: 0.0,
        fixed_track: false,
    });
    assert_eq!(
        bad.validate().unwrap_err().key,
        "carp.aircraft.ground_speed_mps"
    );
    let mut short = DropCase::paper_default();
    short.flight.max_time_s = 5.0;
    assert!(matches!(
        solve_carp(&short, &p, &|_| {}, &stop),
        Err(PlanningError::DidNotLand { .. })
    ));
}

#[test]
fn carp_config_parses_from_toml_and_rejects_unknown_keys() {
    let text = r#"
        target_m = [100.0, -20.0]
        release_altitude_m = 800
        tolerance_m = 0.5
        [aircraft]
        heading_deg = 270
        ground_speed_mps = 60
        fixed_track = true
    "#;
    let p: CarpParams = toml::from_str(text).unwrap();
    p.validate().unwrap();
    let a = p.aircraft.as_ref().unwrap();
    assert_eq!(
        (a.heading_deg, a.reference_point_m, a.reference_time_s),
        (270.0, [0.0; 2], 0.0)
    );
    assert_eq!(p.max_iterations, 20);
    assert_eq!(p.integrator, IntegratorChoice::Fast);
    let v = a.velocity_mps();
    assert!((v[0] + 60.0).abs() < 1e-12 && v[1].abs() < 1e-9);
    assert!(toml::from_str::<CarpParams>("target = [0.0, 0.0]").is_err());
    assert!(toml::from_str::<CarpParams>("[aircraft]\nheading_deg = 1\n").is_err());
    let back: CarpParams =
        toml::from_str(&toml::to_string(&CarpParams::default()).unwrap()).unwrap();
    assert_eq!(back, CarpParams::default());
}

/// A canopy table that only weakly restores about O: in a 10 m/s wind the drop settles with
/// the canopy inverted (a stable state of that table, 180 deg), which is no landing to plan
/// on: the CARP fails and says why.
#[test]
fn carp_fails_when_the_nominal_drop_does_not_land_physically() {
    let mut case = case_with_wind(constant_wind([10.0, 0.0, 0.0]), None);
    case.canopy_table = paradyn_flight::CanopyTable::parse_csv(
        "alpha_deg,cd,cm\n0,0.62,0\n20,0.62,-0.03\n40,0.62,-0.08\n90,0.62,-0.15\n",
        "weak.csv",
    )
    .unwrap();
    let e = solve_carp(
        &case,
        &CarpParams::default(),
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap_err();
    eprintln!("{e}");
    assert!(matches!(e, PlanningError::NotPhysical { .. }), "{e}");
    assert!(e.to_string().contains("inverted"), "{e}");
}

/// With `flight.release` (an aircraft at 65 m/s and the deployment phase) the CARP moves the
/// aircraft's release point, flies the deployment and lands on the target.
#[test]
fn carp_moves_an_aircraft_release() {
    let mut case = case_with_wind(constant_wind([5.0, 2.0, 0.0]), None);
    case.flight.release = Some(paradyn_flight::params::ReleaseParams::default());
    let r = solve_carp(
        &case,
        &CarpParams {
            target_m: [300.0, -200.0],
            ..Default::default()
        },
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    eprintln!(
        "aircraft release: CARP {:?}, miss {:.3} m after {} flights, release velocity {:?}",
        r.release_point_m, r.miss_m, r.iterations, r.release_velocity_mps
    );
    assert!(r.converged && r.miss_m < 1.0, "{r:?}");
    // The aircraft's velocity (heading 90 deg: east), not the 9DOF initial velocity.
    assert!(
        (r.release_velocity_mps[0] - 65.0).abs() < 1e-9 && r.release_velocity_mps[1].abs() < 1e-9
    );
    // Released upwind and short of the target by the drift plus the forward throw.
    assert!(r.release_point_m[0] < 300.0 - 5.0 * 90.0);
}
