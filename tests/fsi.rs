//! End-to-end tests of the coupled (FSI) commands `inflate` and `coeffs` on the coarse case
//! `solver-configs/fsi-coarse.toml`.

mod common;
use common::summary;
use common::{ok, run};
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    common::tmp("fsi", name)
}

const COARSE: &str = "solver-configs/fsi-coarse.toml";

#[test]
fn inflation_from_the_folded_cone_opens_decelerates_and_is_thread_independent() {
    let d = tmp("inflate");
    let (a, b) = (d.join("t1"), d.join("t2"));
    for (dir, t) in [(&a, "1"), (&b, "2")] {
        let o = run(&[
            "inflate",
            "--config",
            COARSE,
            "--quiet",
            "--threads",
            t,
            "--out",
            dir.to_str().unwrap(),
        ]);
        ok(&o);
    }
    let s = summary(&a);
    let f = |k: &str| {
        s[k].as_f64()
            .unwrap_or_else(|| panic!("{k} missing in {s}"))
    };
    eprintln!("{s}");
    // The folded cone opens: projected area from under 1 m^2 to the inflated canopy's
    // (the design shape projects about 18 m^2 of the 44 m^2 nominal area).
    assert!(f("initial_projected_area_m2") < 1.0);
    assert!(f("steady_projected_area_m2") > 12.0 && f("steady_projected_area_m2") < 30.0);
    assert!(
        f("fill_time_s") > 0.1 && f("fill_time_s") < 0.8,
        "fill time {}",
        f("fill_time_s")
    );
    // The payload is decelerated from line stretch towards the steady descent (9-10 m/s
    // with the table model; the coarse FSI drag is higher, see docs/fsi.md).
    assert!(f("final_speed_mps") < 0.6 * f("line_stretch_speed_mps"));
    assert!(f("final_speed_mps") > 3.0);
    // Peak line force during opening exceeds the final drag (an opening shock).
    assert!(f("peak_line_force_n") > f("steady_drag_area_m2") * 0.5 * 1.1 * 10.0f64.powi(2));
    assert!(
        f("max_penetration_over_cell") < 0.5,
        "penetration {}",
        f("max_penetration_over_cell")
    );
    assert_eq!(s["diverged"], false);
    // The Pflanz reference is evaluated on the run's own fill: a growth exponent of order
    // one to a few, a finite mass, and a line-load factor below the infinite-mass 1.
    let n = f("area_growth_exponent");
    assert!(n > 0.3 && n < 10.0, "n {n}");
    assert!(f("system_mass_kg") > 100.0 && f("ballistic_parameter") > 0.0);
    let (x1, x1_line) = (
        f("pflanz_opening_load_factor"),
        f("pflanz_line_load_factor"),
    );
    assert!(x1 > 0.0 && x1 <= 1.0 && x1_line < x1, "{x1} {x1_line}");
    for name in [
        "inflation.csv",
        "run.mcap",
        "config.toml",
        "canopy.pvd",
        "fluid.pvd",
        "projected_area.png",
    ] {
        assert!(a.join(name).exists(), "{name}");
    }
    // Canopy snapshots carry the wrinkle field as cell data.
    let vtu = std::fs::read_to_string(a.join("vtk/canopy_0000.vtu")).unwrap();
    for name in ["Name=\"wrinkle_state\"", "Name=\"wrinkle_direction\""] {
        assert!(vtu.contains(name), "{name} missing in the canopy snapshot");
    }
    // The record's 3D scene: the deforming FEM mesh at each canopy snapshot, in `world`.
    let bytes = std::fs::read(a.join("run.mcap")).unwrap();
    let scenes: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/scene")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    let snapshots = std::fs::read_dir(a.join("vtk"))
        .unwrap()
        .filter(|e| {
            let n = e.as_ref().unwrap().file_name();
            n.to_string_lossy().starts_with("canopy_")
        })
        .count();
    assert_eq!(
        scenes.len(),
        snapshots,
        "one /scene update per canopy snapshot"
    );
    let fem = &scenes[0]["entities"][0];
    assert_eq!(
        (fem["id"].as_str(), fem["frame_id"].as_str()),
        (Some("canopy_fem"), Some("world"))
    );
    let tri = &fem["triangles"][0];
    let np = tri["points"].as_array().unwrap().len();
    assert!(
        np > 1000 && vtu.contains(&format!("NumberOfPoints=\"{np}\"")),
        "{np} points"
    );
    let rows = std::fs::read_to_string(a.join("inflation.csv")).unwrap();
    assert!(rows.lines().count() > 100);
    // Same config, 1 and 2 threads: identical numbers.
    assert_eq!(
        rows,
        std::fs::read_to_string(b.join("inflation.csv")).unwrap()
    );
}

/// `paradyn <command>` on the coarse case into `out` with `--set` overrides.
fn coarse(command: &str, out: &std::path::Path, sets: &[&str]) -> std::process::Output {
    let mut args = vec![
        command,
        "--config",
        COARSE,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    run(&args)
}

/// `paradyn coeffs` on the coarse case into `out` with `--set` overrides; must succeed.
fn coarse_coeffs(out: &std::path::Path, sets: &[&str]) {
    ok(&coarse("coeffs", out, sets));
}

#[test]
fn coefficients_are_mirror_symmetric_and_feed_the_flight_model() {
    let d = tmp("coeffs");
    let out = d.join("run");
    coarse_coeffs(
        &out,
        &[
            "coeffs.alpha_deg=[-10,0,10]",
            "coeffs.t_end_s=0.3",
            "coeffs.average_from_s=0.2",
            "coeffs.window_s=0.1",
            "coeffs.rigid=true",
        ],
    );
    let s = summary(&out);
    let v = |k: &str| -> Vec<f64> {
        s[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (cd, cm) = (v("cd"), v("cm"));
    eprintln!("cd {cd:?} cm {cm:?}");
    // The rigid canopy, the grid and the embedded interface are mirror-symmetric about x = 0:
    // C_D even and C_m odd in alpha to round-off, not to 1 % (measured: 1e-15). The flexible
    // canopy's flapping amplifies round-off into 2-5 % over a 0.3 s run (docs/fsi.md).
    assert_eq!(s["coupling_method"], "embedded");
    assert!((cd[0] - cd[2]).abs() < 1e-9 * cd[1], "C_D {cd:?}");
    assert!((cm[0] + cm[2]).abs() < 1e-9 * cm[2].abs(), "C_m {cm:?}");
    assert!(cm[1].abs() < 1e-9 * cm[2].abs(), "C_m(0) {cm:?}");
    // Restoring: C_m < 0 for alpha > 0.
    assert!(cm[2] < 0.0 && s["statically_stable"] == true);
    // The table it writes is a valid `flight.canopy_table`: angles 0 and 10 only, the -10 deg
    // run mirrored into 10 deg, the odd columns 0 at 0 deg exactly; the flight model reads
    // from it the measured C_D, minus the tunnel's C_L (its lift axis is the other way) and
    // the measured moment about O.
    let table = out.join("canopy-coefficients.csv");
    let text = std::fs::read_to_string(&table).unwrap();
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 3, "{text}");
    assert_eq!(rows[0], "alpha_deg,cd,cl,cm_cp");
    assert!(
        rows[1].starts_with("0.0,") && rows[1].ends_with(",0.0,0.0"),
        "{text}"
    );
    let cl = v("cl");
    let parsed = paradyn_flight::CanopyTable::parse_csv(&text, "coeffs table").unwrap();
    let (_, payload, flight, mut body) = paradyn_flight::default_inputs();
    body.cp_distance_m = s["canopy_cp_distance_m"].as_f64().unwrap();
    let a10 = 10f64.to_radians();
    let e = parsed.eval(a10);
    let loads = paradyn_flight::TableLoads::new(
        parsed,
        paradyn_flight::PayloadTable::paper_default(),
        &body,
        &payload,
        &flight,
    );
    assert!((e.cd - 0.5 * (cd[0] + cd[2])).abs() < 1e-12, "{text}");
    assert!((e.cl + 0.5 * (cl[2] - cl[0])).abs() < 1e-12, "{text}");
    let cm_o = loads.canopy_cm_about_o(a10);
    assert!(
        (cm_o - 0.5 * (cm[2] - cm[0])).abs() < 1e-12,
        "{cm_o} {cm:?}"
    );
    assert_eq!(s["settled"].as_array().unwrap().len(), 3);
    // Every run kept walls on the grid in every step of its window.
    assert!(
        s["uncoupled"]
            .as_array()
            .unwrap()
            .iter()
            .all(|u| u == false),
        "{s}"
    );
    // The open canopy stayed in the box and at its distance from O (the lines taut): its
    // fabric's centroid within a few per cent of where it started.
    for (out, reach) in v("outside_box_fraction")
        .iter()
        .zip(v("canopy_reach_ratio"))
    {
        assert_eq!(*out, 0.0, "{s}");
        assert!((reach - 1.0).abs() < 0.05, "reach {reach}: {s}");
    }
    let drop = d.join("drop");
    let o = run(&[
        "drop",
        "--quiet",
        "--out",
        drop.to_str().unwrap(),
        "--set",
        "flight.initial.altitude_m=120",
        "--set",
        &format!("flight.canopy_table=\"{}\"", table.display()),
    ]);
    ok(&o);
}

/// One coarse flexible `coeffs` run at 20 deg (0.7 s) with extra settings: the mean
/// projected area over its window and its C_D.
fn flexible_at_20_deg(name: &str, extra: &[&str]) -> (f64, f64) {
    let out = tmp(name).join("run");
    let mut sets = vec![
        "coeffs.alpha_deg=[20]",
        "coeffs.t_end_s=0.7",
        "coeffs.window_s=0.2",
    ];
    sets.extend_from_slice(extra);
    coarse_coeffs(&out, &sets);
    let text = std::fs::read_to_string(out.join("coefficients.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let col = |k: &str| row[head.iter().position(|h| *h == k).unwrap()];
    (col("projected_area_m2"), col("cd"))
}

/// The flexible canopy at 20 deg under the embedded coupling: started from the design shape,
/// released at once and held at its vent ring (the procedure before 2026-12-23), it folds to
/// a few per cent of its area (measured: 0.70 m^2 of 16 at 1.5 s); with the default start
/// (relaxed shape, held rigid for 0.2 s, then only its attitude held) it stays open. The
/// open canopy's C_D on this grid is 0.73 with the plain HLLC flux and 0.57 with `coeffs`'
/// default Thornber low-Mach fix; the folded one's 0.06-0.07: the bounds sit between.
#[test]
fn the_flexible_canopy_stays_open_at_20_deg() {
    let (a, cd) = flexible_at_20_deg("open-20", &[]);
    eprintln!("default: projected area {a:.2} m2, C_D {cd:.3}");
    // Relaxed design shape: 17.2 m^2 (fsi::relaxed_shape's test).
    assert!(a > 14.0 && cd > 0.45, "area {a}, C_D {cd}");
    let (a, cd) = flexible_at_20_deg(
        "folds-20",
        &[
            "coeffs.start_shape=\"design\"",
            "coeffs.release_s=0",
            "coeffs.hold=\"vent\"",
        ],
    );
    eprintln!("old procedure: projected area {a:.2} m2, C_D {cd:.3}");
    assert!(a < 8.0 && cd < 0.3, "area {a}, C_D {cd}");
}

fn expect_bad(command: &str, set: &str, needle: &str) {
    let d = tmp(&format!("bad-{command}-{}", needle.replace('.', "-")));
    common::expect_bad(&d, command, set, needle);
}

#[test]
fn bad_fsi_inputs_exit_2_naming_the_key() {
    expect_bad("inflate", "inflate.speed_mps=-3", "inflate.speed_mps");
    expect_bad(
        "inflate",
        "fsi.fluid.length_m=[1,1,1]",
        "fsi.fluid.length_m",
    );
    expect_bad("inflate", "fsi.lateral_dc=0.1", "fsi.lateral_dc");
    expect_bad("coeffs", "coeffs.alpha_deg=[10,0]", "coeffs.alpha_deg");
    expect_bad("coeffs", "coeffs.average_from_s=5", "coeffs.average_from_s");
    expect_bad("coeffs", "coeffs.window_s=2.8", "coeffs.window_s");
    expect_bad("coeffs", "coeffs.batches=1", "coeffs.batches");
    expect_bad("coeffs", "coeffs.mach=0.9", "coeffs.mach");
    expect_bad("coeffs", "coeffs.release_s=3.5", "coeffs.release_s");
    expect_bad("coeffs", "coeffs.hold=\"sideways\"", "coeffs.hold");
    expect_bad(
        "coeffs",
        "coeffs.start_shape=\"flat\"",
        "coeffs.start_shape",
    );
    expect_bad(
        "inflate",
        "fsi.ambient_pressure_pa=-5",
        "fsi.ambient_pressure_pa",
    );
    expect_bad(
        "inflate",
        "fsi.handover_area_ratio=0",
        "fsi.handover_area_ratio",
    );
    // A hand-over means nothing to the wind tunnel's open canopy: refused, not ignored.
    expect_bad(
        "coeffs",
        "fsi.handover_area_ratio=0.5",
        "fsi.handover_area_ratio",
    );
    let o = coarse(
        "inflate",
        &tmp("bad-handover-embedded"),
        &[
            "fsi.handover_area_ratio=0.5",
            "fsi.coupling.method=\"embedded\"",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("fsi.handover_area_ratio"));
}

/// `fsi.handover_area_ratio`: the penalty coupling hands over to the embedded interface at
/// the first step that starts with the projected area at the ratio times the design
/// shape's (`design_projected_area_m2`, checked against an `inflate.start = "inflated"`
/// run's area after its first step), and the run is bit-identical to the penalty run until
/// then.
#[test]
fn the_penalty_coupling_hands_over_to_the_embedded_one_at_the_area_asked() {
    let d = tmp("handover");
    let go = |name: &str, sets: &[&str]| {
        let out = d.join(name);
        let mut all = vec![
            "fsi.record_every_steps=1",
            "fsi.canopy_snapshots=0",
            "fsi.fluid_snapshots=0",
            "output.plots=false",
        ];
        all.extend_from_slice(sets);
        ok(&coarse("inflate", &out, &all));
        out
    };
    let design = go(
        "design",
        &["inflate.start=\"inflated\"", "inflate.t_end_s=0.002"],
    );
    let sets = ["inflate.t_end_s=0.5"];
    let penalty = go("penalty", &sets);
    let handed = go(
        "handover",
        &["inflate.t_end_s=0.5", "fsi.handover_area_ratio=0.5"],
    );
    let s = summary(&handed);
    let a_design = s["design_projected_area_m2"].as_f64().unwrap();
    // The design shape, released unloaded, springs back by a few per cent in its first step.
    let a_first = summary(&design)["initial_projected_area_m2"]
        .as_f64()
        .unwrap();
    assert!(
        (a_first - a_design).abs() < 0.05 * a_design,
        "{a_first} {a_design}"
    );
    let t_h = s["handover_t_s"].as_f64().expect("no hand-over");
    assert!(summary(&penalty)["handover_t_s"].is_null());
    let rows = |dir: &std::path::Path| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join("inflation.csv"))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (p, h) = (rows(&penalty), rows(&handed));
    // Column 9 is the projected area; the row ending at t_h is the state the switch saw.
    let k = h
        .iter()
        .position(|r| r[0] == t_h)
        .expect("no row at the hand-over");
    let thr = 0.5 * a_design;
    assert!(
        h[k][9] >= thr && h[k - 1][9] < thr,
        "{} {} {thr}",
        h[k - 1][9],
        h[k][9]
    );
    assert!(t_h > 0.1 && t_h < 0.5, "hand-over at {t_h} s");
    // Identical up to and including the hand-over row, different after it.
    assert_eq!(p[..=k], h[..=k]);
    assert_ne!(p[k + 1], h[k + 1]);
}

#[test]
fn a_drop_with_the_coupled_opening_lands_with_a_continuous_trajectory() {
    let d = tmp("drop");
    let out = d.join("run");
    let o = run(&[
        "drop",
        "--config",
        COARSE,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "flight.fidelity=\"hybrid\"",
        "--set",
        "flight.initial.altitude_m=300",
        "--set",
        "drop.max_coupled_s=0.6",
    ]);
    ok(&o);
    let s = summary(&out);
    eprintln!("{s}");
    assert_eq!(s["landed"], true);
    assert_eq!(s["fidelity"], "hybrid");
    let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k} missing"));
    // The coupled phase starts at the first flight sample after line stretch (0.1 s apart)
    // and lasts at most drop.max_coupled_s; the hand-off ends it.
    assert!(f("fsi_start_time_s") >= f("line_stretch_time_s"));
    assert!(f("fsi_start_time_s") - f("line_stretch_time_s") <= 0.1 + 1e-9);
    assert!(f("fsi_end_time_s") - f("fsi_start_time_s") <= 0.6 + 1e-9);
    assert_eq!(f("handoff_time_s"), f("fsi_end_time_s"));
    for k in [
        "inflation_time_s",
        "peak_opening_force_n",
        "steady_descent_velocity_mps",
    ] {
        assert!(f(k) > 0.0, "{k}");
    }
    assert!(f("landing_time_s") > f("fsi_end_time_s"));
    // The opening load is the coupled phase's peak.
    assert!(
        (f("max_line_load_n") - f("fsi_peak_line_force_n")).abs() < 1e-9 * f("max_line_load_n")
    );
    // The trajectory runs through all three phases without a jump: time increasing, and
    // no step in altitude larger than the fall in its time step (at under 40 m/s).
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (it, iz) = (
        head.iter().position(|h| *h == "t_s").unwrap(),
        head.iter().position(|h| *h == "z_m").unwrap(),
    );
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (c[it], c[iz])
        })
        .collect();
    let coupled = rows
        .iter()
        .filter(|r| r.0 > f("fsi_start_time_s") && r.0 < f("fsi_end_time_s"))
        .count();
    assert!(coupled > 50, "coupled-phase rows: {coupled}");
    for w in rows.windows(2) {
        assert!(w[1].0 > w[0].0, "time not increasing at {:?}", w);
        assert!(
            (w[1].1 - w[0].1).abs() <= 40.0 * (w[1].0 - w[0].0) + 1e-9,
            "jump at {:?}",
            w
        );
    }
    assert!(out.join("inflation.csv").exists() && out.join("canopy.pvd").exists());
    // Hybrid against table (issue 12): after the hand-off the table model flies on, so steady
    // descent and landing time agree within 3 % with the table drop of the same case (from
    // 300 m the coupled opening, stronger than the table's, puts the landing 0.6 s later).
    let table = d.join("table");
    ok(&run(&[
        "drop",
        "--config",
        COARSE,
        "--quiet",
        "--out",
        table.to_str().unwrap(),
        "--set",
        "flight.initial.altitude_m=300",
    ]));
    let t = summary(&table);
    for k in ["steady_descent_velocity_mps", "landing_time_s"] {
        let (a, b) = (f(k), t[k].as_f64().unwrap());
        assert!((a / b - 1.0).abs() < 0.03, "{k}: hybrid {a}, table {b}");
    }
}

/// The columns `names` of a run's trajectory.csv, row by row.
fn trajectory(dir: &std::path::Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| head.iter().position(|h| h == n).unwrap())
        .collect();
    lines
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            idx.iter().map(|&i| c[i]).collect()
        })
        .collect()
}

/// Released with a horizontal velocity, the parachute and the payload turn during the
/// coupled phase (issue 12: both attitudes used to be frozen there, the parachute vertical),
/// and the hand-off to the table model is continuous in attitude, rates and velocity.
#[test]
fn a_hybrid_drop_turns_in_the_coupled_phase_and_hands_off_continuously() {
    let out = tmp("hybrid-sideways").join("run");
    ok(&run(&[
        "drop",
        "--config",
        COARSE,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "flight.fidelity=\"hybrid\"",
        "--set",
        "flight.initial.altitude_m=150",
        "--set",
        "flight.initial.velocity_mps=[20,0,0]",
        "--set",
        "drop.max_coupled_s=0.6",
        // Samples as dense after the hand-off as the coupled rows before it: the payload swings
        // at 7 rad/s (its own mode, 0.9 s period), 16 deg in the default 0.1 s.
        "--set",
        "flight.sample_dt_s=0.005",
    ]));
    let s = summary(&out);
    assert_eq!(s["landed"], true, "{s}");
    let (t0, t1) = (
        s["fsi_start_time_s"].as_f64().unwrap(),
        s["handoff_time_s"].as_f64().unwrap(),
    );
    let rows = trajectory(
        &out,
        &[
            "t_s",
            "parachute_pitch_deg",
            "payload_pitch_deg",
            "parachute_q_rad_s",
            "vx_mps",
            "vz_mps",
        ],
    );
    let coupled: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] > t0 && r[0] <= t1).collect();
    let span = |k: usize| {
        let v: Vec<f64> = coupled.iter().map(|r| r[k]).collect();
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    assert!(span(1) > 5.0, "parachute pitch spans {} deg", span(1));
    assert!(span(2) > 5.0, "payload pitch spans {} deg", span(2));
    // The hand-off: the last coupled row and the first table-model row after it.
    let k = rows.iter().position(|r| r[0] > t1).unwrap();
    let (a, b) = (&rows[k - 1], &rows[k]);
    let dt = b[0] - a[0];
    let q = a[3].abs().max(b[3].abs()).to_degrees();
    assert!(
        (b[1] - a[1]).abs() <= q * dt + 2.0,
        "parachute pitch {} -> {} over {dt} s",
        a[1],
        b[1]
    );
    assert!(
        (b[2] - a[2]).abs() <= 10.0,
        "payload pitch {} -> {}",
        a[2],
        b[2]
    );
    for j in [4, 5] {
        assert!(
            (b[j] - a[j]).abs() <= 20.0 * dt + 0.5,
            "velocity {} -> {}",
            a[j],
            b[j]
        );
    }
}

/// `flight.fidelity = "fsi"` stays coupled to the ground: a low release, about 4 s of coupled
/// descent after line stretch (issue 12; the grid follows the system the whole way).
#[test]
fn an_fsi_drop_is_coupled_to_landing() {
    let out = tmp("fsi-landing").join("run");
    ok(&run(&[
        "drop",
        "--config",
        COARSE,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "flight.fidelity=\"fsi\"",
        "--set",
        "flight.initial.altitude_m=100",
    ]));
    let s = summary(&out);
    assert_eq!(s["landed"], true, "{s}");
    assert_eq!(s["fidelity"], "fsi");
    assert!(s["handoff_time_s"].is_null());
    let f = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {s}"));
    assert!((f("landing_time_s") - f("fsi_end_time_s")).abs() < 1e-3);
    // Opened and slowed: within the physical-landing band (0.5-2 times the equilibrium rate).
    let v = f("steady_descent_velocity_mps");
    assert!(
        v > 0.0 && v < 2.0 * f("equilibrium_descent_velocity_mps"),
        "{v}"
    );
    let rows = trajectory(&out, &["t_s", "z_m"]);
    let last = rows.last().unwrap();
    // The last row is the coupled phase's, within a coupled step or a recorded row of the
    // ground (nose about 1.2 m below O).
    assert!(last[1] < 3.0 && last[1] > -1.0, "last altitude {}", last[1]);
    // The same drop as hybrid, flying after the hand-off the coarse case's own coupled table
    // (`coeffs` on this grid and coupling): the two agree within 5 % (issue 12).
    let hybrid = tmp("fsi-landing").join("hybrid");
    ok(&run(&[
        "drop",
        "--config",
        COARSE,
        "--quiet",
        "--out",
        hybrid.to_str().unwrap(),
        "--set",
        "flight.fidelity=\"hybrid\"",
        "--set",
        "flight.initial.altitude_m=100",
        "--set",
        "drop.max_coupled_s=0.6",
        "--set",
        "flight.canopy_table=\"canopy-dgb-fsi-coarse.csv\"",
    ]));
    let h = summary(&hybrid);
    for k in ["landing_time_s", "steady_descent_velocity_mps"] {
        let (a, b) = (f(k), h[k].as_f64().unwrap());
        eprintln!("{k}: fsi {a}, hybrid {b}");
        assert!((b / a - 1.0).abs() < 0.05, "{k}: fsi {a}, hybrid {b}");
    }
}

/// An interrupted inflation says so and leaves its steady figures empty (issue 13: it used to
/// report a steady C_D over an unfinished run).
#[test]
fn an_interrupted_inflation_is_marked_and_has_no_steady_figures() {
    let d = tmp("inflate-int").join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_paradyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["inflate", "--config", COARSE, "--quiet", "--out"])
        .arg(&d)
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !d.join("run.mcap.partial").exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let s = summary(&d);
    assert_eq!(s["interrupted"], true, "{s}");
    assert!(s["t_end_s"].as_f64().unwrap() < 0.8);
    for k in [
        "steady_cd",
        "steady_drag_area_m2",
        "fill_time_s",
        "opening_load_factor",
    ] {
        assert!(s[k].is_null(), "{k} = {}", s[k]);
    }
    assert_eq!(s["coupling_method"], "penalty");
}

/// At 90 deg the flow has no component along the canopy axis to keep the lines taut: with
/// only the attitude held the flexible canopy comes down its slack lines towards O (its
/// fabric's centroid at about half its starting distance after 1 s on the coarse case; on
/// the default case it leaves the box by 1.55 s), and `coeffs.hold = "position"` holds its
/// place too, so it stays where it started and coupled to the air (docs/fsi.md).
#[test]
fn the_position_hold_keeps_a_canopy_at_90_deg_in_place() {
    let d = tmp("hold90");
    let reach = |hold: &str| -> (f64, f64, bool) {
        let out = d.join(hold);
        coarse_coeffs(
            &out,
            &[
                "coeffs.alpha_deg=[90]",
                "coeffs.mach=0.15",
                "coeffs.t_end_s=1.0",
                &format!("coeffs.hold=\"{hold}\""),
            ],
        );
        let s = summary(&out);
        let f = |k: &str| s[k][0].as_f64().unwrap();
        (
            f("canopy_reach_ratio"),
            f("outside_box_fraction"),
            s["uncoupled"][0].as_bool().unwrap(),
        )
    };
    let (slack, _, _) = reach("attitude");
    let (held, outside, uncoupled) = reach("position");
    eprintln!("90 deg, reach: attitude held {slack:.3}, position held {held:.3}");
    assert!(slack < 0.9, "attitude: {slack}");
    assert!(
        held > 0.95 && outside == 0.0 && !uncoupled,
        "position: {held} {outside}"
    );
}
