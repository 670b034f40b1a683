//! End-to-end tests of the `paradyn` binary: the command-line and output contract.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_paradyn"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("paradyn-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// A short drop: released at 120 m so a test run takes well under a second.
const SHORT: &[&str] = &["--set", "flight.initial.altitude_m=120", "--quiet"];

/// Runs `command` with extra arguments, expecting exit code 2, one message naming `needle`,
/// and no output directory.
fn expect_bad(command: &str, extra: &[&str], needle: &str) {
    // Tests run in parallel: every call gets a directory of its own.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = tmp(&format!("bad-{n}"));
    let out = dir.join("run");
    let mut args = vec![command, "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{command} {extra:?}: stderr {err}"
    );
    assert!(
        err.contains(needle),
        "{command} {extra:?}: expected `{needle}` in: {err}"
    );
    assert_eq!(
        err.trim().lines().count(),
        1,
        "one clear message, got: {err}"
    );
    assert!(
        !out.exists(),
        "bad input must not create the output directory"
    );
}

/// [`expect_bad`] for `paradyn drop`.
fn expect_bad_input(extra: &[&str], needle: &str) {
    expect_bad("drop", extra, needle);
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_values_name_their_key() {
    expect_bad_input(&["--set", "payload.mass_kg=-5"], "payload.mass_kg");
    expect_bad_input(
        &["--set", "canopy.nominal_diameter_m=0"],
        "canopy.nominal_diameter_m",
    );
    expect_bad_input(&["--set", "payload.mass_kg=nan"], "payload.mass_kg");
    expect_bad_input(
        &["--set", "flight.initial.altitude_m=-10"],
        "flight.initial.altitude_m",
    );
    expect_bad_input(&["--set", "payload.mass_kg=\"heavy\""], "payload.mass_kg");
    expect_bad_input(&["--set", "wind.velocity_mps=[1,2]"], "wind.velocity_mps");
}

#[test]
fn unknown_keys_and_malformed_overrides_are_rejected() {
    expect_bad_input(&["--set", "payload.mas_kg=1"], "mas_kg");
    expect_bad_input(&["--set", "payloadmass"], "--set");
    expect_bad_input(&["--set", "nosuchsection.x=1"], "nosuchsection");
}

#[test]
fn unreadable_and_malformed_files_are_rejected() {
    let d = tmp("files");
    expect_bad_input(
        &["--config", "/nonexistent/paradyn.toml"],
        "/nonexistent/paradyn.toml",
    );
    let cfg = write(
        &d,
        "broken.toml",
        "[payload]\nmass_kg = 100\nlength_m = = 2\n",
    );
    expect_bad_input(&["--config", &cfg], "broken.toml:3");
    expect_bad_input(
        &["--set", "flight.canopy_table=/nonexistent/table.csv"],
        "flight.canopy_table",
    );
    let header = write(&d, "header.csv", "alpha,cd,cm\n0,0.6,0\n10,0.62,-0.1\n");
    expect_bad_input(
        &["--set", &format!("flight.canopy_table={header}")],
        "header.csv:1",
    );
    let order = write(
        &d,
        "order.csv",
        "alpha_deg,cd,cm\n0,0.62,0\n20,0.7,-0.2\n10,0.65,-0.1\n",
    );
    expect_bad_input(
        &["--set", &format!("flight.canopy_table={order}")],
        "order.csv:4",
    );
    let nan = write(&d, "nan.csv", "alpha_deg,cd,cm\n0,0.62,0\n10,nan,-0.1\n");
    expect_bad_input(
        &["--set", &format!("flight.canopy_table={nan}")],
        "nan.csv:3",
    );
    let cols = write(&d, "cols.csv", "alpha_deg,cx,cy,cm\n0,0.3,0\n");
    expect_bad_input(
        &["--set", &format!("flight.payload_table={cols}")],
        "cols.csv:2",
    );
}

#[test]
fn bad_command_line_exits_2() {
    assert_eq!(run(&["fly"]).status.code(), Some(2));
    assert_eq!(
        run(&["drop", "--threads", "0", "--quiet"]).status.code(),
        Some(2)
    );
    // A start at or below the ground is refused (it "landed" at t = 0 after no step).
    for set in ["flight.initial.altitude_m=0.5", "payload.cm_offset_m=2000"] {
        let o = run(&["drop", "--quiet", "--set", set]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(
            err.contains("flight.initial.altitude_m") || err.contains("cm_offset_m"),
            "{err}"
        );
    }
    // More than 4 threads per core is refused before anything runs (issue 13: 100000 hung).
    let o = run(&["drop", "--threads", "100000", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads"));
    assert_eq!(run(&["drop", "--bogus"]).status.code(), Some(2));
    let o = run(&["inspect", "/nonexistent.mcap"]);
    assert_eq!(o.status.code(), Some(2));
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn drop_writes_the_contracted_outputs() {
    let d = tmp("drop").join("run");
    let mut args = vec!["drop", "--out", d.to_str().unwrap()];
    args.extend_from_slice(SHORT);
    let o = run(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "run.mcap",
        "summary.json",
        "config.toml",
        "trajectory.csv",
        "altitude.png",
        "vertical_velocity.png",
        "lateral_displacement.png",
        "euler_parachute.png",
        "euler_payload.png",
    ] {
        assert!(
            d.join(f).metadata().map(|m| m.len() > 0).unwrap_or(false),
            "missing {f}"
        );
    }
    let s = summary(&d);
    for k in [
        "landing_time_s",
        "landing_position_m",
        "steady_descent_velocity_mps",
        "total_mass_kg",
        "reference_area_m2",
        "max_line_load_n",
        "steps",
        "wall_time_s",
    ] {
        assert!(!s[k].is_null(), "summary.json lacks {k}: {s}");
    }
    assert_eq!(s["landed"], true);
    assert!(
        (s["reference_area_m2"].as_f64().unwrap() - std::f64::consts::PI * 7.5f64.powi(2) / 4.0)
            .abs()
            < 1e-9
    );
    // The resolved config reproduces the run: feeding it back gives the same numbers.
    let d2 = tmp("drop-again").join("run");
    let cfg = d.join("config.toml");
    let o = run(&[
        "drop",
        "--quiet",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        d2.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(d.join("trajectory.csv")).unwrap(),
        std::fs::read(d2.join("trajectory.csv")).unwrap(),
        "the resolved config.toml must reproduce the run bit for bit"
    );
    // inspect lists the channels; --csv exports a topic.
    let mcap = d.join("run.mcap");
    let o = run(&["inspect", mcap.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for t in ["/flight/state", "/flight/aero", "/tf", "/log"] {
        assert!(text.contains(t), "inspect lacks {t}: {text}");
    }
    let o = run(&[
        "inspect",
        mcap.to_str().unwrap(),
        "--topic",
        "/flight/state",
        "--csv",
    ]);
    assert!(o.status.success());
    let csv = String::from_utf8_lossy(&o.stdout);
    assert!(csv.lines().next().unwrap().contains("altitude_m"));
    assert!(csv.lines().count() > 10);
    let o = run(&[
        "inspect",
        mcap.to_str().unwrap(),
        "--topic",
        "/nope",
        "--csv",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn same_config_gives_bit_identical_outputs() {
    let a = tmp("det-a").join("run");
    let b = tmp("det-b").join("run");
    for (d, threads) in [(&a, "1"), (&b, "2")] {
        let mut args = vec!["drop", "--out", d.to_str().unwrap(), "--threads", threads];
        args.extend_from_slice(SHORT);
        args.extend_from_slice(&[
            "--set",
            "wind.turbulence.intensity=\"moderate\"",
            "--set",
            "wind.turbulence.seed=7",
        ]);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap()
    );
    let (mut sa, mut sb) = (summary(&a), summary(&b));
    sa["wall_time_s"] = 0.into();
    sb["wall_time_s"] = 0.into();
    assert_eq!(sa, sb);
}

#[cfg(unix)]
/// SIGINT, SIGTERM and SIGHUP all finish the outputs (issue 13: TERM and HUP used to leave a
/// truncated MCAP and no summary).
#[test]
fn ctrl_c_finalises_the_outputs_and_exits_130() {
    for sig in ["INT", "TERM", "HUP"] {
        interrupted_run_finalises(sig);
    }
}

fn interrupted_run_finalises(sig: &str) {
    let d = tmp(&format!("sig{sig}")).join("run");
    // A deliberately slow run: fixed tiny RK4 steps.
    let mut child = bin()
        .args([
            "drop",
            "--quiet",
            "--out",
            d.to_str().unwrap(),
            "--set",
            "flight.integrator.method=\"rk4\"",
            "--set",
            "flight.integrator.dt_s=0.000005",
        ])
        .spawn()
        .unwrap();
    // Wait until the run has started writing.
    let t0 = std::time::Instant::now();
    while !d.join("run.mcap.partial").exists() && t0.elapsed().as_secs() < 30 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args([&format!("-{sig}"), &pid])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "SIG{sig}");
    let o = run(&["inspect", d.join("run.mcap").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    assert!(text.contains("finished"), "{text}");
    let s = summary(&d);
    assert_eq!(s["landed"], false);
    assert!(d.join("trajectory.csv").exists());
}

#[test]
fn stability_writes_its_outputs_and_rejects_bad_keys() {
    let d = tmp("stab").join("run");
    let o = run(&[
        "stability",
        "--quiet",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "stability.duration_s=15",
        "--set",
        "output.plots=false",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "summary.json",
        "stability.json",
        "gust_response.csv",
        "run.mcap",
        "config.toml",
    ] {
        assert!(d.join(f).exists(), "missing {f}");
    }
    let s = summary(&d);
    for k in [
        "trim_descent_velocity_mps",
        "trim_roll_rate_rad_s",
        "a_sys_per_s",
        "a_sys_mode",
        "slowest_pitch_decay_per_s",
        "statically_stable",
        "stable",
        "max_eigen_real_part_per_s",
    ] {
        assert!(!s[k].is_null(), "summary lacks {k}");
    }
    assert_eq!(s["statically_stable"], true);
    assert_eq!(s["stable"], true);
    assert!(s["max_eigen_real_part_per_s"].as_f64().unwrap() < 0.0);
    for (set, key) in [
        ("stability.boresight_deg=95", "stability.boresight_deg"),
        ("stability.gust_length_s=-1", "stability.gust_length_s"),
    ] {
        expect_bad("stability", &["--set", set], key);
    }
}

#[test]
fn carp_lands_the_solution_on_the_target() {
    let d = tmp("carp").join("run");
    let o = run(&[
        "carp",
        "--quiet",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "carp.release_altitude_m=150",
        "--set",
        "carp.target_m=[30,-20]",
        "--set",
        "wind.velocity_mps=[3,1,0]",
        "--set",
        "output.plots=false",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&d);
    assert_eq!(s["converged"], true);
    assert!(s["miss_m"].as_f64().unwrap() < 1.0, "{s}");
    // The recorded re-flight of the solution (flight integrator settings) also lands on target.
    let l = s["recorded_flight_landing_m"].as_array().unwrap();
    let miss = (l[0].as_f64().unwrap() - 30.0).hypot(l[1].as_f64().unwrap() + 20.0);
    assert!(miss < 1.0, "re-flown miss {miss} m");
    assert!(
        d.join("run.mcap").exists()
            && d.join("trajectory.csv").exists()
            && d.join("carp.json").exists()
    );
    expect_bad(
        "carp",
        &["--set", "carp.tolerance_m=-1"],
        "carp.tolerance_m",
    );
}

#[test]
fn dispersion_is_reproducible_across_thread_counts() {
    let mut sums = Vec::new();
    for threads in ["1", "2"] {
        let d = tmp(&format!("disp-{threads}")).join("run");
        let o = run(&[
            "dispersion",
            "--quiet",
            "--threads",
            threads,
            "--out",
            d.to_str().unwrap(),
            "--set",
            "dispersion.runs=40",
            "--set",
            "flight.initial.altitude_m=150",
            "--set",
            "dispersion.release_east_m={dist=\"normal\",mean=0,sigma=15}",
            "--set",
            "dispersion.wind_north_mps={dist=\"uniform\",low=-1,high=1}",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for f in ["landings.csv", "landings.png", "summary.json", "run.mcap"] {
            assert!(d.join(f).exists(), "missing {f}");
        }
        let mut s = summary(&d);
        for k in ["runs", "cep50_m", "cep90_m"] {
            assert!(!s[k].is_null(), "summary lacks {k}");
        }
        s["wall_time_s"] = 0.into();
        s["threads"] = 0.into();
        sums.push((s, std::fs::read(d.join("landings.csv")).unwrap()));
    }
    assert_eq!(sums[0].0, sums[1].0);
    assert_eq!(
        sums[0].1, sums[1].1,
        "landings.csv must not depend on the thread count"
    );
    expect_bad(
        "dispersion",
        &["--set", "dispersion.runs=0"],
        "dispersion.runs",
    );
}

#[test]
fn a_diverging_solver_exits_3_with_finalised_outputs() {
    // RK4 with a 0.5 s step (steps end on every sample, so the sample interval too) is far
    // beyond the stability limit of the payload's swing mode (about 8 rad/s), here excited by
    // an initial tumble.
    let d = tmp("diverge").join("run");
    let o = drop_with(
        &d,
        &[
            "flight.integrator.method=\"rk4\"",
            "flight.integrator.dt_s=0.5",
            "flight.sample_dt_s=0.5",
            "flight.initial.payload_rate_rad_s=[0,30,0]",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("non-finite"),
        "the diagnostic says what happened: {err}"
    );
    let s = summary(&d);
    assert_eq!(s["landed"], false);
    let o = run(&["inspect", d.join("run.mcap").to_str().unwrap()]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("finished"));
}

/// `paradyn drop --quiet --out DIR --set KEY=VALUE ...`.
fn drop_with(dir: &Path, sets: &[&str]) -> Output {
    let mut args = vec!["drop", "--quiet", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    run(&args)
}

#[test]
fn a_drop_that_does_not_land_exits_3_and_says_why() {
    let d = tmp("maxtime").join("run");
    let o = drop_with(&d, &["flight.max_time_s=20"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("did not land"), "{err}");
    assert!(!err.contains("NaN"), "{err}");
    let s = summary(&d);
    assert_eq!(s["landing_status"], "max_time");
    assert_eq!(s["landed"], false);
    // The default drop lands physically.
    let d = tmp("lands").join("run");
    let o = drop_with(&d, &["flight.initial.altitude_m=200"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(summary(&d)["landing_status"], "landed");
}

#[test]
fn mesh_import_checks_the_file() {
    let d = tmp("mesh");
    let good = d.join("good");
    let o = run(&[
        "mesh",
        "--quiet",
        "--out",
        good.to_str().unwrap(),
        "--set",
        "canopy.mesh.disk_radial_divisions=4",
        "--set",
        "canopy.mesh.band_divisions=2",
        "--set",
        "canopy.mesh.hoop_divisions=2",
        "--set",
        "canopy.mesh.line_divisions=4",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&good);
    assert_eq!(s["source"], "generated");
    // Round trip: the generated reference mesh imports with the same counts.
    let back = d.join("back");
    let msh = good.join("reference.msh");
    let o = run(&[
        "mesh",
        "--quiet",
        "--out",
        back.to_str().unwrap(),
        "--set",
        &format!("mesh.import_file=\"{}\"", msh.display()),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = summary(&back);
    for k in ["nodes", "triangles", "segments"] {
        assert_eq!(s[k], t[k], "{k}");
    }
    // A keyword file with a malformed node line is rejected with its line number.
    let k = write(
        &d,
        "bad.k",
        "*KEYWORD\n*NODE\n1, 0.0, 0.0, 0.0\n2, 1.0, zero, 0.0\n*END\n",
    );
    expect_bad(
        "mesh",
        &["--set", &format!("mesh.import_file=\"{k}\"")],
        "bad.k:4",
    );
}

#[test]
fn a_stretched_fluid_grid_gets_rectilinear_vtk_snapshots() {
    let d = tmp("vtr");
    let out = d.join("run");
    let o = run(&[
        "fluid",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--config",
        "solver-configs/verification/blast-3d.toml",
        "--set",
        "fluid.cells=[12,10,8]",
        "--set",
        "fluid.stretch={ratio=1.1,uniform_cells=[6,4,4]}",
        "--set",
        "problem.steps=3",
        "--set",
        "output.vtk_snapshots=2",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let pvd = std::fs::read_to_string(out.join("fluid.pvd")).unwrap();
    assert_eq!(pvd.matches(".vtr").count(), 2, "{pvd}");
    let vtr = std::fs::read_to_string(out.join("vtk/fluid_0000.vtr")).unwrap();
    assert!(vtr.contains("<RectilinearGrid WholeExtent=\"0 12 0 10 0 8\">"));
    assert!(vtr.contains("<Coordinates>"));
}

/// `--out` never mixes two runs (issue 13): a directory holding a run is refused unless
/// `--force`, which replaces the run whole; `--force` never empties a directory that is not a
/// run; a directory another run holds locked is refused.
#[test]
fn out_refuses_a_previous_run_unless_forced() {
    let d = tmp("clobber").join("run");
    let first = run(&[&["drop", "--out", d.to_str().unwrap()], SHORT].concat());
    assert!(first.status.success());
    std::fs::write(d.join("stale.txt"), "from an earlier run").unwrap();
    let again = run(&[&["drop", "--out", d.to_str().unwrap()], SHORT].concat());
    assert_eq!(again.status.code(), Some(2));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("--out") && err.contains("--force"), "{err}");
    assert!(
        d.join("stale.txt").exists(),
        "a refused run touches nothing"
    );
    let forced = run(&[&["drop", "--force", "--out", d.to_str().unwrap()], SHORT].concat());
    assert!(
        forced.status.success(),
        "{}",
        String::from_utf8_lossy(&forced.stderr)
    );
    assert!(
        !d.join("stale.txt").exists(),
        "the previous run is replaced whole"
    );
    assert!(d.join("summary.json").exists() && !d.join(".paradyn-run.lock").exists());
    // Not a run: --force refuses to empty it.
    let other = tmp("clobber-other");
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let o = run(&[
        &["drop", "--force", "--out", other.to_str().unwrap()],
        SHORT,
    ]
    .concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a paradyn run"));
    assert!(other.join("notes.txt").exists());
    // Locked by another run.
    let locked = tmp("clobber-locked");
    std::fs::write(locked.join(".paradyn-run.lock"), "").unwrap();
    let o = run(&[
        &["drop", "--force", "--out", locked.to_str().unwrap()],
        SHORT,
    ]
    .concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another run"));
}

/// `inspect --topic` needs `--csv` (it was silently ignored), and `inspect --csv | head` and
/// `inspect | head` end quietly with exit 0 when the reader closes the pipe (issue 13).
#[test]
fn inspect_topic_needs_csv_and_survives_a_closed_pipe() {
    let d = tmp("inspect-pipe").join("run");
    // The default drop: its CSV (about 450 kB) is far more than a pipe holds.
    assert!(run(&["drop", "--quiet", "--out", d.to_str().unwrap()])
        .status
        .success());
    let mcap = d.join("run.mcap");
    let o = run(&[
        "inspect",
        mcap.to_str().unwrap(),
        "--topic",
        "/flight/state",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--csv"));
    let mut child = bin()
        .args([
            "inspect",
            mcap.to_str().unwrap(),
            "--topic",
            "/flight/state",
            "--csv",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Read;
        let mut out = child.stdout.take().unwrap();
        let mut buf = [0u8; 64];
        out.read_exact(&mut buf).unwrap();
        // Dropping `out` closes the pipe, as `head` does.
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The summary into a pipe whose reader has already gone (`| head -1` after its line):
    // `true` exits at once, the summary is written half a second later (it panicked with
    // "failed printing to stdout: Broken pipe", exit 101).
    let rc = d.join("inspect-rc");
    let script = format!(
        "{{ sleep 0.5; '{}' inspect '{}' 2>'{}'; echo $? >'{}'; }} | true",
        env!("CARGO_BIN_EXE_paradyn"),
        mcap.display(),
        d.join("inspect-err").display(),
        rc.display()
    );
    let sh = Command::new("sh").args(["-c", &script]).output().unwrap();
    assert!(sh.status.success());
    assert_eq!(std::fs::read_to_string(&rc).unwrap().trim(), "0");
    assert_eq!(std::fs::read_to_string(d.join("inspect-err")).unwrap(), "");
}

/// A run's `config.toml` replays it bit for bit from another directory, also when its
/// tables were given by relative paths (issue 13: the paths were written as given).
#[test]
fn config_toml_replays_the_run_from_anywhere() {
    let d = tmp("replay");
    let cfgdir = d.join("case");
    std::fs::create_dir_all(&cfgdir).unwrap();
    let table = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("solver-configs/canopy-dgb.csv"),
    )
    .unwrap();
    std::fs::write(cfgdir.join("my-canopy.csv"), table).unwrap();
    std::fs::write(
        cfgdir.join("case.toml"),
        "[flight]\ncanopy_table = \"my-canopy.csv\"\n[flight.initial]\naltitude_m = 150.0\n",
    )
    .unwrap();
    let first = d.join("first");
    let o = run(&[
        "drop",
        "--quiet",
        "--config",
        cfgdir.join("case.toml").to_str().unwrap(),
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resolved = std::fs::read_to_string(first.join("config.toml")).unwrap();
    assert!(
        !resolved.contains("\"my-canopy.csv\""),
        "relative path kept: {resolved}"
    );
    // Replay from another working directory.
    let again = d.join("again");
    let o = bin()
        .current_dir(std::env::temp_dir())
        .args(["drop", "--quiet", "--config"])
        .arg(first.join("config.toml"))
        .arg("--out")
        .arg(&again)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["trajectory.csv", "config.toml"] {
        assert_eq!(
            std::fs::read(first.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let (mut a, mut b) = (summary(&first), summary(&again));
    for s in [&mut a, &mut b] {
        s.as_object_mut().unwrap().remove("wall_time_s");
    }
    assert_eq!(a, b);
}

/// A flipped byte in an MCAP is "corrupt (CRC)" and exits 2 unless `--lenient`; a file cut
/// short (a killed run) is a state: `inspect` exits 0, `--csv` exports the rows before the end
/// with a warning (issue 13).
#[test]
fn inspect_tells_a_corrupt_record_from_a_truncated_one() {
    let d = tmp("inspect-damage");
    let r = d.join("run");
    assert!(run(&["drop", "--quiet", "--out", r.to_str().unwrap()])
        .status
        .success());
    let good = std::fs::read(r.join("run.mcap")).unwrap();
    let mut flipped = good.clone();
    let k = good.len() / 3;
    flipped[k] ^= 0x40;
    let (flip, cut) = (d.join("flip.mcap"), d.join("cut.mcap"));
    std::fs::write(&flip, &flipped).unwrap();
    std::fs::write(&cut, &good[..good.len() / 2]).unwrap();
    let inspect = |f: &Path, extra: &[&str]| {
        let mut a = vec!["inspect", f.to_str().unwrap()];
        a.extend_from_slice(extra);
        run(&a)
    };
    let csv = ["--topic", "/flight/state", "--csv"];
    let o = inspect(&flip, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stdout).contains("state: corrupt"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("CRC") && err.contains("--lenient"), "{err}");
    assert_eq!(inspect(&flip, &["--lenient"]).status.code(), Some(0));
    let o = inspect(&flip, &csv);
    assert_eq!(o.status.code(), Some(2));
    let o = inspect(&flip, &[&csv[..], &["--lenient"]].concat());
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("partial"));
    let o = inspect(&cut, &[]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("state: truncated"));
    let o = inspect(&cut, &csv);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("partial"));
    assert!(o.stdout.len() > 1000);
}

/// `dispersion` with a geodetic origin writes `landings.kml` for Google Earth: valid XML in
/// the KML 2.2 namespace, one placemark per landing plus the mean, the target and the three
/// sigma ellipses, each landing at the longitude and latitude of its GeoJSON point.
#[test]
fn dispersion_writes_kml_with_the_documented_placemarks() {
    let d = tmp("kml").join("run");
    let o = run(&[
        "dispersion",
        "--quiet",
        "--out",
        d.to_str().unwrap(),
        "--set",
        "dispersion.runs=12",
        "--set",
        "dispersion.geodetic_origin={lat_deg=47.0,lon_deg=8.5}",
        "--set",
        "dispersion.target_m=[30.0,-20.0]",
        "--set",
        "dispersion.wind_east_mps={dist=\"normal\",mean=0,sigma=1}",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&d);
    let landed = s["runs_landed"].as_u64().unwrap() as usize;
    let text = std::fs::read_to_string(d.join("landings.kml")).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ns = "http://www.opengis.net/kml/2.2";
    assert_eq!(doc.root_element().tag_name().namespace(), Some(ns));
    let names: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name((ns, "Placemark")))
        .map(|p| {
            p.children()
                .find(|c| c.has_tag_name((ns, "name")))
                .and_then(|c| c.text())
                .unwrap_or("")
                .to_string()
        })
        .collect();
    assert_eq!(names.len(), landed + 5, "{names:?}");
    assert_eq!(
        names.iter().filter(|n| n.starts_with("landing ")).count(),
        landed
    );
    for want in [
        "mean",
        "target",
        "1.0 sigma ellipse",
        "2.0 sigma ellipse",
        "3.0 sigma ellipse",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} in {names:?}");
    }
    // The first landing's coordinates are the GeoJSON's, in KML's lon,lat order.
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("landings.geojson")).unwrap())
            .unwrap();
    let c = &g["features"][0]["geometry"]["coordinates"];
    let first = doc
        .descendants()
        .find(|n| n.has_tag_name((ns, "coordinates")))
        .and_then(|n| n.text())
        .unwrap();
    let v: Vec<f64> = first.split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(v, [c[0].as_f64().unwrap(), c[1].as_f64().unwrap()]);
    assert!(
        (v[0] - 8.5).abs() < 0.01 && (v[1] - 47.0).abs() < 0.01,
        "{v:?}"
    );
}

/// The levels of `tests/data/sounding-wyoming.txt` as read off the file by hand: height above
/// mean sea level (m), wind from (deg), speed (kt).
const SOUNDING_WIND: [(f64, f64, f64); 8] = [
    (402.0, 180.0, 5.0),
    (557.0, 195.0, 9.0),
    (778.0, 215.0, 15.0),
    (1004.0, 232.0, 21.0),
    (1472.0, 248.0, 27.0),
    (1961.0, 258.0, 31.0),
    (2475.0, 264.0, 34.0),
    (3016.0, 270.0, 37.0),
];

/// `[east, north]` wind of [`SOUNDING_WIND`] at `h` m above mean sea level, linear between
/// the levels and held beyond them.
fn sounding_wind_at(h: f64) -> [f64; 2] {
    let vec = |(_, d, s): (f64, f64, f64)| {
        let (d, s) = (d.to_radians(), s * 1852.0 / 3600.0);
        [-s * d.sin(), -s * d.cos()]
    };
    let l = &SOUNDING_WIND;
    if h <= l[0].0 {
        return vec(l[0]);
    }
    for w in l.windows(2) {
        if h <= w[1].0 {
            let (a, b) = (vec(w[0]), vec(w[1]));
            let f = (h - w[0].0) / (w[1].0 - w[0].0);
            return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
        }
    }
    vec(l[l.len() - 1])
}

/// `(t, z)` of a run's trajectory.csv.
fn time_and_height(dir: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (it, iz) = (
        head.iter().position(|c| *c == "t_s").unwrap(),
        head.iter().position(|c| *c == "z_m").unwrap(),
    );
    lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (f[it], f[iz])
        })
        .collect()
}

/// A sounding drives the drop: the drift matches the integral of the sounding's wind over the
/// still-air descent, `int w(z(t)) dt`, computed here from the file's levels read by hand
/// (from-direction, knots, heights above mean sea level over a drop zone at 402 m). The
/// Wyoming file and its CSV twin land at the same point.
#[test]
fn a_sounding_drives_a_drift_that_matches_the_integral_of_its_wind() {
    let base = tmp("sounding");
    let ground = "flight.ground_elevation_m=402";
    // Still air in the sounding's atmosphere: its thermodynamic columns only.
    let csv = std::fs::read_to_string("tests/data/sounding.csv").unwrap();
    let thermo: String = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    let thermo = write(&base, "thermo.csv", &thermo);
    let still = base.join("still");
    let o = drop_with(&still, &[&format!("wind.sounding=\"{thermo}\""), ground]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tz = time_and_height(&still);
    let mut hand = [0.0; 2];
    for w in tz.windows(2) {
        let (a, b) = (
            sounding_wind_at(w[0].1.max(0.0) + 402.0),
            sounding_wind_at(w[1].1.max(0.0) + 402.0),
        );
        let dt = w[1].0 - w[0].0;
        hand[0] += 0.5 * (a[0] + b[0]) * dt;
        hand[1] += 0.5 * (a[1] + b[1]) * dt;
    }
    let norm = (hand[0] * hand[0] + hand[1] * hand[1]).sqrt();
    assert!(norm > 500.0, "a real drift to test against: {hand:?}");
    let mut landed = Vec::new();
    for (name, file) in [
        ("wyoming", "tests/data/sounding-wyoming.txt"),
        ("csv", "tests/data/sounding.csv"),
    ] {
        let d = base.join(name);
        let o = drop_with(&d, &[&format!("wind.sounding=\"{file}\""), ground]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let p = summary(&d)["landing_position_m"].clone();
        let p = [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()];
        let miss = ((p[0] - hand[0]).powi(2) + (p[1] - hand[1]).powi(2)).sqrt();
        assert!(
            miss < 0.05 * norm,
            "{name}: landed at {p:?}, the integral gives {hand:?} ({:.1} %)",
            100.0 * miss / norm
        );
        landed.push(p);
    }
    let gap =
        ((landed[0][0] - landed[1][0]).powi(2) + (landed[0][1] - landed[1][1]).powi(2)).sqrt();
    assert!(gap < 1e-3 * norm, "the two formats land {gap} m apart");
}

/// The atmosphere comes from the sounding: in two isothermal soundings of the same surface
/// pressure at 280 K and 350 K the steady descent rate (v ~ rho^-1/2 ~ T^1/2) differs by
/// sqrt(350 / 280) = 1.1180; without `wind.sounding_atmosphere` both fly US76.
#[test]
fn a_sounding_atmosphere_sets_the_descent_rate() {
    let base = tmp("sounding-atmosphere");
    let rate = |t_k: u32, atmosphere: bool| {
        let f = write(
            &base,
            &format!("iso{t_k}.csv"),
            &format!(
                "height_m,pressure_pa,temperature_k,wind_from_deg,wind_speed_mps\n\
                 0,101325,{t_k},0,0\n"
            ),
        );
        let d = base.join(format!("run{t_k}-{atmosphere}"));
        let o = drop_with(
            &d,
            &[
                &format!("wind.sounding=\"{f}\""),
                &format!("wind.sounding_atmosphere={atmosphere}"),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        summary(&d)["steady_descent_velocity_mps"].as_f64().unwrap()
    };
    let ratio = rate(350, true) / rate(280, true);
    assert!((ratio - 1.25f64.sqrt()).abs() < 2e-3, "{ratio}");
    assert_eq!(rate(350, false), rate(280, false));
    // A sounding without thermodynamic levels cannot give the atmosphere; one without wind
    // levels and without its atmosphere would be unused.
    let t = write(
        &base,
        "thermo.csv",
        "height_m,pressure_pa,temperature_k\n0,101325,300\n",
    );
    expect_bad_input(
        &[
            "--set",
            &format!("wind.sounding=\"{t}\""),
            "--set",
            "wind.sounding_atmosphere=false",
        ],
        "has no wind levels",
    );
    let w = write(
        &base,
        "wind.csv",
        "height_m,wind_from_deg,wind_speed_mps\n0,270,5\n",
    );
    expect_bad_input(
        &["--set", &format!("wind.sounding=\"{w}\"")],
        "wind.sounding_atmosphere",
    );
    let bad = write(
        &base,
        "bad.csv",
        "height_m,wind_from_deg,wind_speed_mps\n0,270,fast\n",
    );
    expect_bad_input(&["--set", &format!("wind.sounding=\"{bad}\"")], "bad.csv:2");
    expect_bad_input(
        &["--set", "wind.from_deg=270", "--set", "wind.speed_mps=-1"],
        "wind.speed_mps",
    );
}

/// Every message of `topic` in the MCAP file at `path`: (log time ns, JSON).
fn mcap_messages(path: &Path, topic: &str) -> Vec<(u64, serde_json::Value)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, serde_json::from_slice(&m.data).unwrap()))
        .collect()
}

/// Foxglove's 3D and Map panels: `/tf` has distinct frames for the joint, the parachute's and
/// the payload's centres of mass; `/scene` carries the documented entities with every field
/// of the `foxglove.SceneUpdate` schema; `/gps` the payload's position; log times are on the
/// configured release time; `trajectory.kml` holds the path, release and landing.
#[test]
fn a_drop_record_carries_the_scene_frames_and_a_real_clock() {
    let d = tmp("scene").join("run");
    let o = drop_with(
        &d,
        &[
            "flight.initial.altitude_m=120",
            "output.release_time_utc=\"2026-12-21T12:00:00Z\"",
            "output.geodetic_origin={lat_deg=35.0,lon_deg=-79.0,height_m=100.0}",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mcap = d.join("run.mcap");
    let s = paradyn_record::mcap::inspect(&mcap).unwrap();
    for (topic, schema) in [
        ("/scene", "foxglove.SceneUpdate"),
        ("/gps", "foxglove.LocationFix"),
        ("/tf", "foxglove.FrameTransform"),
    ] {
        assert_eq!(s.channel(topic).unwrap().schema_name, schema, "{topic}");
    }
    let epoch_ns = 1_797_854_400u64 * 1_000_000_000;
    assert_eq!(
        s.start_ns,
        Some(epoch_ns),
        "the record starts at the release time"
    );
    // Frames at release: hanging vertically, the parachute's cm 12.71 m above O, the
    // payload's 0.6 m below.
    let tf = mcap_messages(&mcap, "/tf");
    let at0: Vec<&serde_json::Value> = tf
        .iter()
        .filter(|(t, _)| *t == epoch_ns)
        .map(|(_, m)| m)
        .collect();
    let z = |child: &str| {
        let m = at0.iter().find(|m| m["child_frame_id"] == child).unwrap();
        assert_eq!(m["timestamp"]["sec"], 1_797_854_400u64);
        assert_eq!(m["parent_frame_id"], "world");
        m["translation"]["z"].as_f64().unwrap()
    };
    assert_eq!(z("joint"), 120.0);
    assert!(
        (z("parachute") - 120.0 - 12.708).abs() < 0.01,
        "{}",
        z("parachute")
    );
    assert!((z("payload") - 119.4).abs() < 1e-9, "{}", z("payload"));
    // The scene: the entities, each with every field the schema lists.
    let schema: serde_json::Value =
        serde_json::from_str(paradyn_record::mcap::foxglove::SCENE_UPDATE.json_schema).unwrap();
    let fields = schema["properties"]["entities"]["items"]["properties"]
        .as_object()
        .unwrap();
    let scene = mcap_messages(&mcap, "/scene");
    let (t0, first) = &scene[0];
    assert_eq!(*t0, epoch_ns);
    let entities = first["entities"].as_array().unwrap();
    let by_id = |id: &str| entities.iter().find(|e| e["id"] == id).unwrap();
    for e in entities {
        for f in fields.keys() {
            assert!(!e[f].is_null(), "entity {} lacks `{f}`", e["id"]);
        }
    }
    let canopy = by_id("canopy");
    assert_eq!(canopy["frame_id"], "parachute");
    assert_eq!(canopy["frame_locked"], true);
    let tri = &canopy["triangles"][0];
    let (np, ni) = (
        tri["points"].as_array().unwrap().len(),
        tri["indices"].as_array().unwrap().len(),
    );
    assert!(
        np > 100 && ni % 3 == 0 && ni > 3 * 100,
        "{np} points, {ni} indices"
    );
    assert!(tri["indices"]
        .as_array()
        .unwrap()
        .iter()
        .all(|i| (i.as_u64().unwrap() as usize) < np));
    assert_eq!(by_id("rigging")["lines"][0]["type"], 2);
    let cube = &by_id("payload")["cubes"][0]["size"];
    assert_eq!(
        (cube["x"].as_f64(), cube["y"].as_f64()),
        (Some(1.2), Some(0.3))
    );
    let track = by_id("trajectory");
    assert_eq!(
        (track["frame_id"].as_str(), &track["lines"][0]["type"]),
        (Some("world"), &0.into())
    );
    let last = &scene.last().unwrap().1["entities"];
    let strip = last
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == "trajectory")
        .unwrap()["lines"][0]["points"]
        .as_array()
        .unwrap()
        .len();
    assert!(strip > 5, "the trajectory grows: {strip} points");
    // GPS: the payload over the origin at release, ellipsoidal height 100 + 119.4 m.
    let gps = mcap_messages(&mcap, "/gps");
    let g = &gps[0].1;
    assert!((g["latitude"].as_f64().unwrap() - 35.0).abs() < 1e-9);
    assert!((g["longitude"].as_f64().unwrap() + 79.0).abs() < 1e-9);
    assert!((g["altitude"].as_f64().unwrap() - 219.4).abs() < 1e-6);
    assert_eq!(
        gps.len(),
        s.channel("/flight/state").unwrap().message_count as usize
    );
    // The CSV export gives times since release again.
    let o = run(&[
        "inspect",
        mcap.to_str().unwrap(),
        "--topic",
        "/gps",
        "--csv",
    ]);
    let csv = String::from_utf8_lossy(&o.stdout);
    assert!(
        csv.lines().nth(1).unwrap().starts_with("0.0,"),
        "{csv:.200}"
    );
    // KML of the trajectory.
    let kml = std::fs::read_to_string(d.join("trajectory.kml")).unwrap();
    let doc = roxmltree::Document::parse(&kml).unwrap();
    let names: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Placemark"))
        .filter_map(|p| p.children().find(|c| c.has_tag_name("name")))
        .filter_map(|n| n.text())
        .collect();
    assert_eq!(names, ["path", "release", "landing"]);
    // The Foxglove layout of docs/ names topics and fields this record has.
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("docs/foxglove-layout.json").unwrap())
            .unwrap();
    let panels = layout["configById"].as_object().unwrap();
    let mut checked = 0;
    for (id, p) in panels {
        for path in p["paths"].as_array().into_iter().flatten() {
            let v = path["value"].as_str().unwrap();
            let (topic, field) = v.split_once('.').unwrap();
            let field = field.split('[').next().unwrap();
            let msg = &mcap_messages(&mcap, topic)[0].1;
            assert!(!msg[field].is_null(), "{id}: {v} is not in the record");
            checked += 1;
        }
        for k in ["followTopic", "topicToRender"] {
            if let Some(t) = p[k].as_str() {
                assert!(s.channel(t).is_some(), "{id}: {t}");
                checked += 1;
            }
        }
        for t in p["topics"]
            .as_object()
            .into_iter()
            .flatten()
            .map(|(t, _)| t)
        {
            assert!(s.channel(t).is_some(), "{id}: {t}");
            checked += 1;
        }
    }
    assert!(checked >= 8, "{checked}");
    expect_bad_input(
        &["--set", "output.release_time_utc=\"21 Dec 2026\""],
        "output.release_time_utc",
    );
}

/// The headless browser of this machine, if any.
fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// `report.html` opens in a real browser: headless Chromium renders it, decodes every plot
/// and reports no script or resource error (the page's own counters, read from the rendered
/// DOM). `.ci/run` installs Chromium and sets `PARADYN_REQUIRE_CHROMIUM`, so there the test
/// cannot be skipped.
#[test]
fn the_report_renders_in_headless_chromium() {
    let d = tmp("report").join("run");
    let o = drop_with(&d, &["flight.initial.altitude_m=120"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = d.join("report.html");
    let text = std::fs::read_to_string(&report).unwrap();
    let opt = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(&text, opt).unwrap();
    let imgs = doc.descendants().filter(|n| n.has_tag_name("img")).count();
    assert_eq!(imgs, 6, "the drop's six plots");
    assert!(text.contains("landing_time_s") && text.contains("[flight"));
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("PARADYN_REQUIRE_CHROMIUM").is_none(),
            "PARADYN_REQUIRE_CHROMIUM is set but no Chromium was found"
        );
        eprintln!("skipped the browser check: no chromium on this machine");
        return;
    };
    let profile = d.parent().unwrap().join("chromium-profile");
    let o = Command::new("timeout")
        .arg("120")
        .arg(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=10000",
            &format!("--user-data-dir={}", profile.display()),
            "--dump-dom",
        ])
        .arg(format!("file://{}", report.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dom = String::from_utf8_lossy(&o.stdout);
    let body = dom
        .split("<body")
        .nth(1)
        .and_then(|b| b.split('>').next())
        .unwrap_or_else(|| panic!("no <body> in the rendered DOM: {dom:.300}"));
    for (attr, want) in [
        ("data-plots-loaded", "6"),
        ("data-plots-failed", "0"),
        ("data-errors", "0"),
    ] {
        assert!(
            body.contains(&format!("{attr}=\"{want}\"")),
            "{attr} should be {want}: <body{body}>"
        );
    }
    assert!(dom.contains("landing_time_s"));
}

/// Every plot that `drop`, `dispersion`, `carp`, `stability` and `fluid` write has readable
/// axes: at least three tick labels on each, all distinct, none "-0" (issue 15: the symmetric
/// drop's Euler angles and lateral displacement and the default dispersion's landings read
/// "0.0 / -0.0" on every tick). The labels come from the plots as drawn
/// (`PARADYN_PLOT_AUDIT`, paradyn_record::plot). `coeffs` is covered by tests/fsi.rs's runs
/// only through its PNGs, not here (a coupled run).
#[test]
fn every_plot_of_every_command_has_readable_axes() {
    let base = tmp("plot-audit");
    let log = base.join("audit.jsonl");
    let runs: [(&str, &[&str]); 5] = [
        ("drop", &["--set", "flight.initial.altitude_m=150"]),
        (
            "dispersion",
            &[
                "--set",
                "dispersion.runs=12",
                "--set",
                "flight.initial.altitude_m=150",
            ],
        ),
        ("carp", &["--set", "carp.release_altitude_m=300"]),
        ("stability", &[]),
        ("fluid", &[]),
    ];
    for (cmd, extra) in runs {
        let out = base.join(cmd);
        let o = bin()
            .env("PARADYN_PLOT_AUDIT", &log)
            .args([cmd, "--quiet", "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let text = std::fs::read_to_string(&log).unwrap();
    let mut files = Vec::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let file = v["file"].as_str().unwrap().to_string();
        for axis in ["x", "y"] {
            let t: Vec<&str> = v[axis]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s.as_str().unwrap())
                .collect();
            let distinct: std::collections::BTreeSet<&&str> = t.iter().collect();
            assert!(
                t.len() >= 3 && distinct.len() == t.len(),
                "{file}: {axis} ticks {t:?}"
            );
            assert!(
                t.iter()
                    .all(|l| !(l.starts_with("-0") && l.parse::<f64>() == Ok(0.0))),
                "{file}: {axis} ticks {t:?}"
            );
        }
        files.push(file);
    }
    for want in [
        "drop/euler_parachute.png",
        "drop/lateral_displacement.png",
        "drop/euler_payload.png",
        "dispersion/landings.png",
        "fluid/lineout_rho.png",
    ] {
        assert!(
            files.iter().any(|f| f.ends_with(want)),
            "{want} not audited: {files:?}"
        );
    }
    assert!(files.len() >= 15, "{} plots audited", files.len());
}
