//! Helpers shared by the end-to-end tests: run the binary, a fresh temporary directory, a
//! run's summary.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `paradyn` with `args` from the workspace root.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_paradyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

/// A new, empty directory `paradyn-<group>-<pid>-<name>` under the temporary directory.
pub fn tmp(group: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("paradyn-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A run directory's summary.json.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The run exited 0 (else its stderr is shown).
pub fn ok(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `paradyn COMMAND --set SET` into `dir/run` exits 2 with one line naming `needle`, and
/// creates no output directory.
pub fn expect_bad(dir: &Path, command: &str, set: &str, needle: &str) {
    let out = dir.join("run");
    let o = run(&[
        command,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        set,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(needle), "expected `{needle}` in {err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
}

/// The `.vtu` text paradyn writes for a mesh (the one VTU writer).
pub fn write_vtu(
    m: &paradyn_canopy::Mesh,
    shape: &paradyn_canopy::Shape,
    pv: &[(&str, &paradyn_canopy::Shape)],
    cs: &[(&str, &[f64])],
) -> String {
    paradyn_sim::snapshots::mesh_vtu("test.vtu", m, shape, pv, cs).unwrap()
}
