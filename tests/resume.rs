//! Checkpoints and `paradyn resume` (issue 12): a paused and resumed drop is bit-identical to
//! an uninterrupted one (trajectory, summary, MCAP topics), in the 9DOF phase and in the
//! deployment phase; a corrupted, truncated or foreign checkpoint, an edited config and a
//! finished run are refused with exit 2, leaving the run's outputs untouched.

mod common;
use common::run;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

fn tmp(name: &str) -> PathBuf {
    common::tmp("resume", name)
}

fn code(o: &Output) -> Option<i32> {
    o.status.code()
}

/// summary.json without its wall time (which differs between any two runs).
fn summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

fn topic_csv(mcap: &Path, topic: &str) -> String {
    let o = run(&["inspect", mcap.to_str().unwrap(), "--topic", topic, "--csv"]);
    common::ok(&o);
    String::from_utf8(o.stdout).unwrap()
}

/// Every file of a directory with its bytes.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

/// Run `drop` (with `extra` args) uninterrupted into `a`, paused at `pause_s` into `b` and
/// resumed; the two must agree bit for bit.
/// Both runs of a comparison on the same clock (the default is the wall clock at the start).
const SAME_CLOCK: [&str; 2] = ["--set", "output.release_time_utc=\"2026-12-21T12:00:00Z\""];

fn paused_and_resumed_equals_uninterrupted(name: &str, extra: &[&str], pause_s: &str) {
    let d = tmp(name);
    let (a, b) = (d.join("a"), d.join("b"));
    let extra = [extra, &SAME_CLOCK[..]].concat();
    let extra = extra.as_slice();
    let mut args = vec!["drop", "--quiet", "--out", a.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = run(&args);
    common::ok(&o);
    let mut args = vec![
        "drop",
        "--quiet",
        "--out",
        b.to_str().unwrap(),
        "--stop-after",
        pause_s,
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(code(&o), Some(130), "{err}");
    assert!(err.contains("paradyn resume"), "{err}");
    assert!(b.join("checkpoint.bin").is_file());
    // The paused run's summary says it stopped.
    assert_eq!(summary(&b)["stop_reason"]["reason"], "stopped");
    let o = run(&["resume", b.to_str().unwrap(), "--quiet"]);
    common::ok(&o);
    assert_eq!(
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap()
    );
    assert_eq!(summary(&a), summary(&b));
    assert_eq!(summary(&b)["stop_reason"]["reason"], "landed");
    for topic in ["/flight/state", "/flight/aero", "/tf"] {
        assert_eq!(
            topic_csv(&a.join("run.mcap"), topic),
            topic_csv(&b.join("run.mcap"), topic),
            "{topic}"
        );
    }
    // A finished run keeps no checkpoint, nor the record it was rebuilt from.
    assert!(!b.join("checkpoint.bin").exists());
    assert!(!b.join("run.mcap.resume").exists());
}

#[test]
fn a_paused_table_drop_resumes_bit_identically() {
    paused_and_resumed_equals_uninterrupted(
        "table",
        &["--set", "output.checkpoint_interval_s=7"],
        "40",
    );
}

#[test]
fn an_aircraft_release_resumes_bit_identically_in_both_phases() {
    let cfg = ["--config", "solver-configs/paper-aircraft-release.toml"];
    // In the 9DOF phase, and in the deployment phase (flown again from release).
    paused_and_resumed_equals_uninterrupted("release-9dof", &cfg, "20");
    paused_and_resumed_equals_uninterrupted("release-deploy", &cfg, "0.5");
}

#[test]
fn bad_checkpoints_and_edited_configs_are_refused_with_exit_2() {
    let d = tmp("bad");
    let b = d.join("b");
    let o = run(&[
        "drop",
        "--quiet",
        "--out",
        b.to_str().unwrap(),
        "--stop-after",
        "30",
    ]);
    assert_eq!(code(&o), Some(130));
    let ck = b.join("checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();
    let refused = |needle: &str| {
        let before = contents(&b);
        let o = run(&["resume", b.to_str().unwrap(), "--quiet"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(code(&o), Some(2), "{err}");
        assert!(err.contains(needle), "expected `{needle}` in {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert_eq!(before, contents(&b), "the outputs changed");
    };
    // A flipped byte in the payload.
    let mut bad = good.clone();
    let k = bad.len() - 100;
    bad[k] ^= 0x55;
    std::fs::write(&ck, &bad).unwrap();
    refused("CRC mismatch");
    // Truncated.
    std::fs::write(&ck, &good[..good.len() / 2]).unwrap();
    refused("truncated");
    // Not a checkpoint.
    std::fs::write(&ck, b"hello").unwrap();
    refused("not a paradyn checkpoint");
    // The config edited after the checkpoint.
    std::fs::write(&ck, &good).unwrap();
    let cfg = b.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, text.replace("mass_kg = 100.0", "mass_kg = 120.0")).unwrap();
    refused("config.toml has changed");
    std::fs::write(&cfg, &text).unwrap();
    // Restored, it resumes; then there is nothing left to resume.
    let o = run(&["resume", b.to_str().unwrap(), "--quiet"]);
    common::ok(&o);
    refused("no checkpoint");
    // Not a run directory; a command that does not write checkpoints.
    let o = run(&["resume", d.to_str().unwrap()]);
    assert_eq!(code(&o), Some(2));
    let o = run(&[
        "mesh",
        "--quiet",
        "--out",
        d.join("m").to_str().unwrap(),
        "--stop-after",
        "1",
    ]);
    assert_eq!(code(&o), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--stop-after"));
}

/// A run killed outright (SIGKILL: no handler, no finished files, its lock left behind)
/// resumes from its last periodic checkpoint to the same result bit for bit (issue 12): the
/// record up to the checkpoint is read from `run.mcap.partial`, the stale lock (its process is
/// gone) is replaced.
#[test]
fn a_killed_run_resumes_from_its_periodic_checkpoint() {
    let d = tmp("killed");
    let (a, b) = (d.join("a"), d.join("b"));
    // Slow on purpose (fixed 20 us RK4 steps: about 5 s), checkpoints every 2 s simulated.
    let extra = [
        "--set",
        "flight.initial.altitude_m=300",
        "--set",
        "flight.integrator.method=\"rk4\"",
        "--set",
        "flight.integrator.dt_s=0.00002",
        "--set",
        "output.checkpoint_interval_s=2",
    ];
    let mut args = vec!["drop", "--quiet", "--out", a.to_str().unwrap()];
    args.extend_from_slice(&extra);
    common::ok(&run(&args));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_paradyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["drop", "--quiet", "--out", b.to_str().unwrap()])
        .args(extra)
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !b.join("checkpoint.bin").exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // Past the first checkpoint, before the end.
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !b.join("summary.json").exists(),
        "the run finished before it was killed: make it slower"
    );
    assert!(b.join("run.mcap.partial").exists() && !b.join("run.mcap").exists());
    let o = run(&["resume", b.to_str().unwrap(), "--quiet"]);
    common::ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no longer exists"));
    assert_eq!(
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap()
    );
    assert_eq!(summary(&a), summary(&b));
    for topic in ["/flight/state", "/flight/aero"] {
        assert_eq!(
            topic_csv(&a.join("run.mcap"), topic),
            topic_csv(&b.join("run.mcap"), topic),
            "{topic}"
        );
    }
    assert!(!b.join("run.mcap.partial").exists() && !b.join(".paradyn-run.lock").exists());
}

/// The coarse coupled case: a hybrid drop from 100 m.
const COARSE_HYBRID_100M: [&str; 8] = [
    "--config",
    "solver-configs/fsi-coarse.toml",
    "--set",
    "flight.fidelity=\"hybrid\"",
    "--set",
    "flight.initial.altitude_m=100",
    SAME_CLOCK[0],
    SAME_CLOCK[1],
];

/// The coupled drop's checks: `summary.json` without the wall times.
fn coupled_summary(dir: &Path) -> serde_json::Value {
    let mut v = summary(dir);
    v.as_object_mut().unwrap().remove("fsi_wall_time_s");
    v
}

/// The coupled drop's outputs agree bit for bit with an uninterrupted run's.
fn same_coupled_outputs(a: &Path, b: &Path) {
    for f in ["trajectory.csv", "inflation.csv", "canopy.pvd"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
    assert_eq!(coupled_summary(a), coupled_summary(b));
    assert_eq!(coupled_summary(b)["stop_reason"]["reason"], "landed");
    for topic in ["/flight/state", "/flight/aero", "/tf", "/fsi/state"] {
        assert_eq!(
            topic_csv(&a.join("run.mcap"), topic),
            topic_csv(&b.join("run.mcap"), topic),
            "{topic}"
        );
    }
    assert!(!b.join("checkpoint.bin").exists() && !b.join("run.mcap.resume").exists());
}

/// A coupled (hybrid) drop paused in its coupled phase, resumed and paused again after the
/// hand-off, resumed to landing, and one interrupted by SIGINT in its coupled phase and
/// resumed, both give the uninterrupted run's trajectory, coupled-phase table, summary and
/// MCAP topics bit for bit (issue 12). Coarse: 100 m, 0.6 s coupled (about 1,400 steps).
#[test]
fn a_coupled_drop_resumes_bit_identically_in_each_phase() {
    let d = tmp("coupled");
    let (a, b, c) = (d.join("a"), d.join("b"), d.join("c"));
    let mut extra = COARSE_HYBRID_100M.to_vec();
    extra.extend([
        "--set",
        "drop.max_coupled_s=0.6",
        "--set",
        "flight.canopy_table=\"canopy-dgb-fsi-coarse.csv\"",
    ]);
    let drop = |out: &Path, more: &[&str]| {
        let mut args = vec!["drop", "--quiet", "--out", out.to_str().unwrap()];
        args.extend_from_slice(&extra);
        args.extend_from_slice(more);
        run(&args)
    };
    common::ok(&drop(&a, &[]));
    let s = summary(&a);
    let (t_ls, t_ho) = (
        s["fsi_start_time_s"].as_f64().unwrap(),
        s["handoff_time_s"].as_f64().unwrap(),
    );
    // Paused in the coupled phase, then after the hand-off.
    let t1 = format!("{}", 0.5 * (t_ls + t_ho));
    let o = drop(&b, &["--stop-after", &t1]);
    assert_eq!(
        code(&o),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(b.join("checkpoint.bin").is_file());
    assert_eq!(summary(&b)["stop_reason"]["reason"], "stopped");
    let t2 = format!("{}", t_ho + 1.0);
    let o = run(&[
        "resume",
        b.to_str().unwrap(),
        "--quiet",
        "--stop-after",
        &t2,
    ]);
    assert_eq!(
        code(&o),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = run(&["resume", b.to_str().unwrap(), "--quiet"]);
    common::ok(&o);
    same_coupled_outputs(&a, &b);
    // SIGINT in the coupled phase (its table is being written): a checkpoint, exit 130.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_paradyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["drop", "--quiet", "--out", c.to_str().unwrap()])
        .args(&extra)
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !c.join("inflation.csv.partial").exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let stopped = summary(&c);
    assert_eq!(stopped["stop_reason"]["reason"], "stopped");
    assert!(
        stopped["handoff_time_s"].is_null(),
        "interrupted after the hand-off: make the wait shorter"
    );
    assert!(c.join("checkpoint.bin").is_file());
    let o = run(&["resume", c.to_str().unwrap(), "--quiet"]);
    common::ok(&o);
    same_coupled_outputs(&a, &c);
    // SIGKILL in the coupled phase after a wall-clock checkpoint (every second here; the
    // setting changes when checkpoints are written, never the numbers).
    let k = d.join("k");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_paradyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["drop", "--quiet", "--out", k.to_str().unwrap()])
        .args(&extra)
        .args(["--set", "output.checkpoint_wall_interval_s=1"])
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !k.join("checkpoint.bin").exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !k.join("summary.json").exists(),
        "the run finished before it was killed"
    );
    assert!(k.join("run.mcap.partial").exists());
    common::ok(&run(&["resume", k.to_str().unwrap(), "--quiet"]));
    same_coupled_outputs(&a, &k);
}

/// A drop that diverges keeps its last good state (issue 12): the table model's last finite
/// sample, or the coupled phase's state at most 100 coupled steps before the fault, is
/// written as `checkpoint.bin` and the message says so; resuming from it reaches the same
/// fault (exit 3) and rewrites the same trajectory, coupled-phase table, summary and MCAP
/// topics as the run that diverged. The table case is a 0.5 s RK4 step beyond the swing
/// mode's stability limit; the coupled case an ambient pressure of 1 Pa at the same density
/// (sound speed 1 m/s, so the inflating canopy drives the air to negative pressure at step
/// 1,869, coarse grid).
#[test]
fn a_diverged_drop_checkpoints_its_last_good_state_and_resumes_into_the_same_fault() {
    let table = [
        "--set",
        "flight.integrator.method=\"rk4\"",
        "--set",
        "flight.integrator.dt_s=0.5",
        "--set",
        "flight.sample_dt_s=0.5",
        "--set",
        "flight.initial.payload_rate_rad_s=[0,30,0]",
    ];
    let mut coupled = COARSE_HYBRID_100M.to_vec();
    coupled.extend(["--set", "fsi.ambient_pressure_pa=1"]);
    for (name, extra) in [("table", &table[..]), ("coupled", &coupled[..])] {
        let a = tmp(&format!("diverged-{name}")).join("run");
        let mut args = vec!["drop", "--quiet", "--out", a.to_str().unwrap()];
        args.extend(extra);
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(code(&o), Some(3), "{name}: {err}");
        assert!(
            err.contains("before the fault, is in checkpoint.bin"),
            "{name}: {err}"
        );
        assert!(a.join("checkpoint.bin").exists(), "{name}");
        let files = ["trajectory.csv", "inflation.csv"];
        let before: Vec<Option<Vec<u8>>> = files
            .iter()
            .map(|f| std::fs::read(a.join(f)).ok())
            .collect();
        let topics = if name == "coupled" {
            &["/flight/state", "/flight/aero", "/tf", "/fsi/state"][..]
        } else {
            &["/flight/state", "/flight/aero", "/tf"][..]
        };
        let topics_before: Vec<String> = topics
            .iter()
            .map(|t| topic_csv(&a.join("run.mcap"), t))
            .collect();
        let s_before = coupled_summary(&a);
        // The table model stops as non-finite; the coupled phase reports its fault.
        assert!(
            s_before["stop_reason"]["reason"] == "non_finite" || s_before["diverged"] == true,
            "{name}: {s_before}"
        );

        let o = run(&["resume", a.to_str().unwrap(), "--quiet"]);
        let err2 = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(code(&o), Some(3), "{name}: {err2}");
        let fault = |e: &str| e.split("; the state at").next().unwrap_or("").to_string();
        assert_eq!(fault(&err2), fault(&err), "{name}: the same fault");
        for (f, b) in files.iter().zip(&before) {
            assert!(std::fs::read(a.join(f)).ok() == *b, "{name}: {f} differs");
        }
        assert_eq!(coupled_summary(&a), s_before, "{name}");
        for (t, b) in topics.iter().zip(&topics_before) {
            assert_eq!(&topic_csv(&a.join("run.mcap"), t), b, "{name}: {t}");
        }
    }
}
