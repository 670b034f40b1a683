//! Dispersion: zero uncertainty gives one point; a Gaussian release error gives the Rayleigh
//! CEP; the same seed gives bit-identical landings on 1 and 2 threads; config validation and
//! serde representation; the stop flag.

use paradyn_flight::wind::{TurbulenceIntensity, TurbulenceParams};
use paradyn_planning::{
    run_dispersion, DispersionParams, DispersionReport, Distribution, DropCase, GeodeticOrigin,
    RunStatus,
};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A short drop (release at 150 m) to keep the tests fast.
fn short_case() -> DropCase {
    let mut c = DropCase::paper_default();
    c.flight.initial.altitude_m = 150.0;
    c
}

fn run(case: &DropCase, p: &DispersionParams) -> DispersionReport {
    run_dispersion(case, p, &|_| {}, &AtomicBool::new(false)).unwrap()
}

#[test]
fn zero_uncertainty_gives_one_point_and_zero_cep() {
    let mut case = short_case();
    case.wind.velocity_mps = [3.0, 1.0, 0.0];
    let p = DispersionParams {
        runs: 16,
        target_m: Some([0.0, 0.0]),
        ..DispersionParams::exact()
    };
    let r = run(&case, &p);
    assert_eq!(r.runs_landed, 16);
    let first = r.records[0].landing_m.unwrap();
    assert!(r.records.iter().all(|x| x.landing_m == Some(first)));
    let s = r.stats.as_ref().unwrap();
    assert_eq!((s.cep50_m, s.cep90_m), (0.0, 0.0));
    assert_eq!(s.covariance_m2, [[0.0; 2]; 2]);
    assert_eq!(s.mean_m, first);
    assert!((s.cep50_target_m.unwrap() - first[0].hypot(first[1])).abs() < 1e-9);
    assert!(r.geojson.is_none());
    let check = r.integrator_check_m.unwrap();
    assert!(check < 0.5, "fast preset vs flight settings: {check} m");
    assert_eq!(r.summary().integrator_check_m, Some(check));
}

#[test]
fn gaussian_release_error_gives_rayleigh_cep50() {
    let sigma = 20.0;
    let n = Distribution::Normal {
        mean: Some(0.0),
        sigma,
    };
    let p = DispersionParams {
        runs: 2000,
        seed: 42,
        release_east_m: n,
        release_north_m: n,
        geodetic_origin: Some(GeodeticOrigin {
            lat_deg: 47.0,
            lon_deg: 8.0,
            height_m: 400.0,
        }),
        ..DispersionParams::exact()
    };
    let done = AtomicUsize::new(0);
    let t0 = std::time::Instant::now();
    let r = run_dispersion(
        &short_case(),
        &p,
        &|k| {
            done.fetch_max(k, Ordering::Relaxed);
        },
        &AtomicBool::new(false),
    )
    .unwrap();
    let s = r.stats.as_ref().unwrap();
    let expect = sigma * (2.0 * 2f64.ln()).sqrt(); // 1.1774 sigma
    eprintln!(
        "2000 runs from 150 m in {:.2} s: CEP50 {:.2} m (Rayleigh {expect:.2}), CEP90 {:.2} m \
         (Rayleigh {:.2}), 1-sigma axes {:.2} / {:.2} m",
        t0.elapsed().as_secs_f64(),
        s.cep50_m,
        s.cep90_m,
        sigma * (2.0 * 10f64.ln()).sqrt(),
        s.ellipses[0].semi_major_m,
        s.ellipses[0].semi_minor_m
    );
    assert_eq!(done.load(Ordering::Relaxed), 2000);
    assert_eq!(r.runs_landed, 2000);
    assert!((s.cep50_m / expect - 1.0).abs() < 0.05, "{}", s.cep50_m);
    assert!((s.cep90_m / (sigma * (2.0 * 10f64.ln()).sqrt()) - 1.0).abs() < 0.05);
    for k in 0..2 {
        assert!((s.covariance_m2[k][k].sqrt() / sigma - 1.0).abs() < 0.05);
    }
    assert!(s.covariance_m2[0][1].abs() < 0.1 * sigma * sigma);
    // The landing moves with the release point in still air.
    for rec in &r.records[..20] {
        let l = rec.landing_m.unwrap();
        let o = rec.inputs.release_offset_m;
        assert!((l[0] - o[0]).abs() < 1.0 && (l[1] - o[1]).abs() < 1.0);
    }
    let g = r.geojson.as_ref().unwrap();
    assert_eq!(g["features"].as_array().unwrap().len(), 2000 + 1 + 3);
    let sm = r.summary();
    assert_eq!(sm.cep50_m, Some(s.cep50_m));
    assert!(serde_json::to_string(&sm).unwrap().contains("\"cep90_m\""));
}

fn everything_uncertain(runs: usize) -> (DropCase, DispersionParams) {
    let mut case = short_case();
    case.wind.velocity_mps = [2.0, 0.0, 0.0];
    case.wind.turbulence = Some(TurbulenceParams {
        intensity: TurbulenceIntensity::Light,
        w20_kt: None,
        seed: 1,
        reference_airspeed_mps: 9.0,
        min_airspeed_mps: 1.0,
        reference_altitude_m: 100.0,
        dt_s: 0.05,
    });
    case.flight.max_time_s = 120.0;
    let n = |s: f64| Distribution::Normal {
        mean: Some(0.0),
        sigma: s,
    };
    let p = DispersionParams {
        runs,
        seed: 7,
        release_east_m: n(10.0),
        release_north_m: n(10.0),
        release_altitude_m: Distribution::Uniform {
            low: -5.0,
            high: 5.0,
        },
        release_velocity_east_mps: n(1.0),
        release_velocity_north_mps: n(1.0),
        release_velocity_up_mps: n(0.5),
        wind_east_mps: n(1.0),
        wind_north_mps: Distribution::Uniform {
            low: -1.0,
            high: 1.0,
        },
        random_turbulence_seed: true,
        mass_offset_kg: n(5.0),
        cd_scale: Distribution::Normal {
            mean: Some(1.0),
            sigma: 0.05,
        },
        target_m: Some([250.0, 0.0]),
        ..DispersionParams::exact()
    };
    (case, p)
}

#[test]
fn same_seed_same_landings_on_one_and_two_threads() {
    let (case, p) = everything_uncertain(48);
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let a = pool(1).install(|| run(&case, &p));
    let b = pool(2).install(|| run(&case, &p));
    assert_eq!(a.runs_landed, 48);
    assert_eq!(a, b);
    let ja = serde_json::to_string(&a).unwrap();
    assert_eq!(ja, serde_json::to_string(&b).unwrap());
    for (x, y) in a.records.iter().zip(&b.records) {
        let (lx, ly) = (x.landing_m.unwrap(), y.landing_m.unwrap());
        assert_eq!(lx[0].to_bits(), ly[0].to_bits());
        assert_eq!(lx[1].to_bits(), ly[1].to_bits());
    }
    // A different seed gives different landings; the inputs really vary.
    let mut q = p.clone();
    q.seed = 8;
    let c = pool(2).install(|| run(&case, &q));
    assert_ne!(a.records[0].landing_m, c.records[0].landing_m);
    let seeds: std::collections::HashSet<u64> = a
        .records
        .iter()
        .filter_map(|r| r.inputs.turbulence_seed)
        .collect();
    assert_eq!(seeds.len(), 48);
    // Heavier or less draggy payloads come down sooner (correlation of the landing time with
    // mass / cd_scale is negative).
    let pts: Vec<(f64, f64)> = a
        .records
        .iter()
        .map(|r| {
            (
                r.inputs.mass_kg / r.inputs.cd_scale,
                r.landing_time_s.unwrap(),
            )
        })
        .collect();
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / 48.0;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / 48.0;
    let cov: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    assert!(cov < 0.0, "{cov}");
}

#[test]
fn run_inputs_depend_only_on_seed_and_index() {
    let (case, p) = everything_uncertain(10);
    let mut q = p.clone();
    q.runs = 3;
    let a = paradyn_planning::draw_inputs(&p, case.payload.mass_kg, 2);
    let b = paradyn_planning::draw_inputs(&q, case.payload.mass_kg, 2);
    assert_eq!(a, b);
    // Switching one input off leaves the others' draws alone.
    q.cd_scale = Distribution::None;
    let c = paradyn_planning::draw_inputs(&q, case.payload.mass_kg, 2);
    assert_eq!(c.cd_scale, 1.0);
    assert_eq!(c.release_offset_m, a.release_offset_m);
    assert_eq!(c.mass_kg, a.mass_kg);
}

#[test]
fn stop_flag_skips_runs_and_reports_interruption() {
    let (case, p) = everything_uncertain(8);
    let r = run_dispersion(&case, &p, &|_| {}, &AtomicBool::new(true)).unwrap();
    assert!(r.interrupted && r.runs_completed == 0 && r.stats.is_none());
    assert!(r.records.iter().all(|x| x.status == RunStatus::Stopped));
}

#[test]
fn validation_names_the_key() {
    let bad = |f: &dyn Fn(&mut DispersionParams)| {
        let mut p = DispersionParams::exact();
        f(&mut p);
        p.validate_for(&DropCase::paper_default()).unwrap_err().key
    };
    assert_eq!(bad(&|p| p.runs = 0), "dispersion.runs");
    assert_eq!(
        bad(&|p| p.release_east_m = Distribution::Normal {
            mean: Some(0.0),
            sigma: -1.0
        }),
        "dispersion.release_east_m.sigma"
    );
    assert_eq!(
        bad(&|p| p.wind_north_mps = Distribution::Uniform {
            low: 2.0,
            high: 1.0
        }),
        "dispersion.wind_north_mps.low"
    );
    assert_eq!(
        bad(&|p| p.cd_scale = Distribution::Uniform {
            low: -0.1,
            high: 1.0
        }),
        "dispersion.cd_scale"
    );
    assert_eq!(
        bad(&|p| p.mass_offset_kg = Distribution::Uniform {
            low: -150.0,
            high: 0.0
        }),
        "dispersion.mass_offset_kg"
    );
    assert_eq!(
        bad(&|p| p.random_turbulence_seed = true),
        "dispersion.random_turbulence_seed"
    );
    assert_eq!(
        bad(&|p| p.release_north_m = Distribution::Normal {
            mean: Some(f64::NAN),
            sigma: 1.0
        }),
        "dispersion.release_north_m.mean"
    );
    assert_eq!(
        bad(&|p| p.geodetic_origin = Some(GeodeticOrigin {
            lat_deg: 95.0,
            lon_deg: 0.0,
            height_m: 0.0
        })),
        "dispersion.geodetic_origin.lat_deg"
    );
    DispersionParams::default().validate().unwrap();
}

#[test]
fn toml_representation_of_distributions() {
    let text = r#"
        runs = 500
        seed = 3
        target_m = [10.0, -5.0]
        release_east_m = { dist = "normal", mean = 0, sigma = 20 }
        wind_north_mps = { dist = "uniform", low = -2, high = 2.5 }
        cd_scale = { dist = "none" }
        integrator = "flight"
        geodetic_origin = { lat_deg = 47.0, lon_deg = 8.5 }
    "#;
    let p: DispersionParams = toml::from_str(text).unwrap();
    assert_eq!(p.runs, 500);
    assert_eq!(
        p.release_east_m,
        Distribution::Normal {
            mean: Some(0.0),
            sigma: 20.0
        }
    );
    assert_eq!(
        p.wind_north_mps,
        Distribution::Uniform {
            low: -2.0,
            high: 2.5
        }
    );
    // `none` switches an input off; keys left out keep the realistic defaults.
    assert!(p.cd_scale.is_none());
    assert_eq!(p.mass_offset_kg, DispersionParams::default().mass_offset_kg);
    assert_eq!(p.geodetic_origin.unwrap().height_m, 0.0);
    p.validate().unwrap();
    for bad in [
        "release_east_m = { dist = \"normal\", mean = 0, sigma = 1, low = 3 }",
        "release_east_m = { dist = \"gauss\", mean = 0, sigma = 1 }",
        "runz = 3",
    ] {
        assert!(toml::from_str::<DispersionParams>(bad).is_err(), "{bad}");
    }
    // Round trip.
    let back: DispersionParams = toml::from_str(&toml::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
}

/// Runs that do not land are kept with their inputs and status, left out of the statistics,
/// counted, and fail the dispersion beyond `max_failed_fraction`.
#[test]
fn failing_runs_are_reported_with_their_reasons() {
    let mut case = short_case();
    // 25 s of flight: releases above about 220 m are still in the air at the end.
    case.flight.max_time_s = 25.0;
    let p = DispersionParams {
        runs: 40,
        release_altitude_m: Distribution::Uniform {
            low: 0.0,
            high: 200.0,
        },
        ..DispersionParams::exact()
    };
    let r = run(&case, &p);
    eprintln!(
        "{} landed, {} failed ({} max time), fraction {:.2}",
        r.runs_landed, r.runs_failed, r.runs_max_time, r.failed_fraction
    );
    assert!(r.runs_max_time > 5 && r.runs_landed > 5, "{r:?}");
    assert_eq!(r.runs_landed + r.runs_failed, 40);
    assert_eq!(r.runs_failed, r.runs_max_time);
    assert!(r.too_many_failures);
    for rec in &r.records {
        let alt = 150.0 + rec.inputs.release_offset_m[2];
        match rec.status {
            RunStatus::Landed => {
                assert!(
                    rec.landing_m.is_some() && rec.landing_time_s.unwrap() <= 25.0,
                    "{rec:?}"
                )
            }
            RunStatus::MaxTime => {
                assert!(rec.landing_m.is_none() && alt > 200.0, "{rec:?}");
                assert_eq!(rec.end_time_s, 25.0);
                let m = paradyn_planning::failure_message(rec);
                assert!(
                    m.contains("still in the air") && m.contains("release offset"),
                    "{m}"
                );
            }
            s => panic!("unexpected status {s:?}"),
        }
    }
    // The CSV keeps every run with its status.
    let csv: Vec<String> = r.records.iter().map(|x| x.csv_fields().join(",")).collect();
    assert!(csv.iter().any(|l| l.contains(",max_time,")));
    assert_eq!(
        csv[0].split(',').count(),
        paradyn_planning::RunRecord::CSV_HEADER.split(',').count()
    );
    // A tolerant limit: the same runs pass.
    let r2 = run(
        &case,
        &DispersionParams {
            max_failed_fraction: 0.9,
            ..p
        },
    );
    assert!(!r2.too_many_failures);
    // Statistics over the physical landings only.
    assert_eq!(r.stats.as_ref().unwrap().count, r.runs_landed);
}

/// `release = "carp"`: the runs are dispersed about the CARP solution, so with no
/// uncertainty every run lands on the target.
#[test]
fn dispersion_about_the_carp_lands_on_the_target() {
    let mut case = short_case();
    case.wind.velocity_mps = [4.0, -2.0, 0.0];
    let carp = paradyn_planning::CarpParams {
        target_m: [50.0, 80.0],
        release_altitude_m: 150.0,
        ..Default::default()
    };
    let p = DispersionParams {
        runs: 4,
        release: paradyn_planning::DispersionRelease::Carp,
        ..DispersionParams::exact()
    };
    let r = paradyn_planning::run_dispersion_planned(
        &case,
        &p,
        &carp,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let s = r.stats.as_ref().unwrap();
    eprintln!("about the CARP {:?}: mean {:?}", r.carp_release_m, s.mean_m);
    assert!(r.carp_release_m.is_some());
    assert_eq!(r.target_m, Some([50.0, 80.0]));
    assert!(s.mean_miss_m.unwrap() < 1.0, "{s:?}");
}

/// The default dispersion is not empty: every documented input is uncertain, offsets about 0.
#[test]
fn the_default_dispersion_disperses_realistic_inputs() {
    let d = DispersionParams::default();
    d.validate_for(&DropCase::paper_default()).unwrap();
    for dist in [
        d.release_east_m,
        d.release_north_m,
        d.release_altitude_m,
        d.wind_east_mps,
        d.wind_north_mps,
        d.mass_offset_kg,
        d.cd_scale,
    ] {
        assert!(matches!(dist, Distribution::Normal { mean: None, sigma } if sigma > 0.0));
    }
    // A normal without a mean is centred on the neutral value: 0 for an offset, 1 for a factor.
    let n = Distribution::Normal {
        mean: None,
        sigma: 0.0,
    };
    assert_eq!(n.sample(0.0, 0.3, 0.6), 0.0);
    assert_eq!(n.sample(1.0, 0.3, 0.6), 1.0);
    let t: DispersionParams =
        toml::from_str("[cd_scale]\ndist = \"normal\"\nsigma = 0.1\n").unwrap();
    assert_eq!(
        t.cd_scale,
        Distribution::Normal {
            mean: None,
            sigma: 0.1
        }
    );
}

/// Dispersion of the wind profile: each run's mean wind (here a constant wind given by
/// direction plus a sheared table) is scaled by `k` and turned by `deg`, and the drift of a
/// drop is linear in the wind, so every run lands at the nominal drift scaled by `k` and
/// turned by `deg` (clockwise: the wind from 250 deg turned +20 deg comes from 270 deg).
#[test]
fn wind_profile_scale_and_turn_scale_and_turn_the_drift() {
    use paradyn_flight::wind::scale_rotate;
    let mut case = DropCase::paper_default();
    case.flight.initial.altitude_m = 400.0;
    case.wind.from_deg = Some(250.0);
    case.wind.speed_mps = Some(3.0);
    case.wind.profile_table = Some("table.csv".into());
    case.wind_profile = Some(paradyn_flight::WindProfile {
        altitude_m: vec![0.0, 200.0, 400.0],
        east_mps: vec![0.0, 2.0, 5.0],
        north_mps: vec![0.0, 1.0, 1.0],
    });
    let nominal = run(
        &case,
        &DispersionParams {
            runs: 1,
            ..DispersionParams::exact()
        },
    );
    let d = nominal.records[0].landing_m.unwrap();
    let len = d[0].hypot(d[1]);
    assert!(len > 150.0, "a real drift: {d:?}");
    let p = DispersionParams {
        runs: 12,
        wind_profile_scale: Distribution::Normal {
            mean: None,
            sigma: 0.2,
        },
        wind_profile_rotation_deg: Distribution::Uniform {
            low: -40.0,
            high: 40.0,
        },
        ..DispersionParams::exact()
    };
    let r = run(&case, &p);
    assert_eq!(r.runs_landed, 12);
    let (mut spread, mut worst) = (0.0f64, 0.0f64);
    for rec in &r.records {
        let (k, deg) = (rec.inputs.wind_scale, rec.inputs.wind_rotation_deg);
        spread = spread.max(deg.abs());
        let expect = scale_rotate(d, k, deg);
        let got = rec.landing_m.unwrap();
        let err = (got[0] - expect[0]).hypot(got[1] - expect[1]);
        worst = worst.max(err / len);
        assert!(
            err < 0.02 * len,
            "run {}: k {k:.3}, turn {deg:.1} deg: landed {got:?}, expected {expect:?}",
            rec.index
        );
    }
    eprintln!(
        "scaled and turned drift: worst {:.3} % of the drift",
        100.0 * worst
    );
    assert!(spread > 20.0, "the draws turn the wind: {spread}");
    // The other inputs' draws are those of a dispersion without the wind terms.
    let q = DispersionParams {
        runs: 4,
        release_east_m: Distribution::Normal {
            mean: None,
            sigma: 10.0,
        },
        ..p.clone()
    };
    let without = DispersionParams {
        wind_profile_scale: Distribution::None,
        wind_profile_rotation_deg: Distribution::None,
        ..q.clone()
    };
    for i in 0..4 {
        let (a, b) = (
            paradyn_planning::draw_inputs(&q, 1.0, i),
            paradyn_planning::draw_inputs(&without, 1.0, i),
        );
        assert_eq!(a.release_offset_m, b.release_offset_m);
        assert_eq!((b.wind_scale, b.wind_rotation_deg), (1.0, 0.0));
    }
}
