//! Tidy test: the crate dependency invariants of docs/architecture.md, checked against the
//! crates' Cargo.toml files and sources.

use std::collections::BTreeSet;
use std::path::Path;

fn deps(crate_dir: &str) -> BTreeSet<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(crate_dir)
        .join("Cargo.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let mut out = BTreeSet::new();
    for section in ["dependencies", "build-dependencies"] {
        if let Some(t) = doc.get(section).and_then(|v| v.as_table()) {
            out.extend(t.keys().cloned());
        }
    }
    out
}

fn paradyn_deps(crate_dir: &str) -> BTreeSet<String> {
    deps(crate_dir)
        .into_iter()
        .filter(|d| d.starts_with("paradyn-"))
        .collect()
}

fn set(xs: &[&str]) -> BTreeSet<String> {
    xs.iter().map(|s| s.to_string()).collect()
}

/// Crates that a physics crate must never depend on (CLI, terminal, file formats).
const IO_CRATES: &[&str] = &[
    "clap",
    "indicatif",
    "ctrlc",
    "mcap",
    "plotters",
    "anyhow",
    "toml",
];

#[test]
fn core_depends_on_no_paradyn_crate() {
    assert!(paradyn_deps("crates/core").is_empty());
}

#[test]
fn physics_crates_depend_only_on_core() {
    for c in ["crates/fluid", "crates/canopy", "crates/flight"] {
        assert_eq!(
            paradyn_deps(c),
            set(&["paradyn-core"]),
            "Architecture Invariant broken by {c}"
        );
        for io in IO_CRATES {
            assert!(!deps(c).contains(*io), "{c} must not depend on {io}");
        }
    }
}

#[test]
fn coupling_depends_on_fluid_canopy_and_core_only() {
    assert_eq!(
        paradyn_deps("crates/coupling"),
        set(&["paradyn-canopy", "paradyn-core", "paradyn-fluid"])
    );
    for io in IO_CRATES {
        assert!(!deps("crates/coupling").contains(*io));
    }
}

#[test]
fn analysis_crates_depend_on_flight_and_core_only() {
    for c in ["crates/stability", "crates/planning"] {
        assert_eq!(
            paradyn_deps(c),
            set(&["paradyn-core", "paradyn-flight"]),
            "{c}"
        );
        for io in IO_CRATES {
            assert!(!deps(c).contains(*io), "{c} must not depend on {io}");
        }
    }
}

#[test]
fn only_the_root_package_parses_command_lines() {
    for c in [
        "crates/core",
        "crates/fluid",
        "crates/canopy",
        "crates/coupling",
        "crates/flight",
        "crates/sim",
        "crates/record",
    ] {
        assert!(
            !deps(c).contains("clap"),
            "{c} must not parse command lines"
        );
        assert!(
            !deps(c).contains("indicatif"),
            "{c} must not draw on the terminal"
        );
    }
    assert!(deps(".").contains("clap"));
}

#[test]
fn only_record_writes_file_formats() {
    for c in [
        "crates/core",
        "crates/fluid",
        "crates/canopy",
        "crates/coupling",
        "crates/flight",
        "crates/sim",
    ] {
        assert!(
            !deps(c).contains("mcap") && !deps(c).contains("plotters"),
            "{c} writes formats itself"
        );
    }
}

/// Physics crates do no file or terminal I/O outside their tests.
#[test]
fn physics_sources_do_no_io() {
    for c in [
        "crates/core",
        "crates/fluid",
        "crates/canopy",
        "crates/coupling",
        "crates/flight",
        "crates/stability",
        "crates/planning",
    ] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(c).join("src");
        let mut stack = vec![dir];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let p = entry.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                    continue;
                }
                if p.extension().and_then(|e| e.to_str()) != Some("rs") {
                    continue;
                }
                let text = std::fs::read_to_string(&p).unwrap();
                let code = text.split("#[cfg(test)]").next().unwrap();
                for bad in [
                    "std::fs",
                    "File::",
                    "println!",
                    "eprintln!",
                    "std::io::stdout",
                    "std::io::stdin",
                ] {
                    assert!(
                        !code.contains(bad),
                        "{} uses {bad} outside tests",
                        p.display()
                    );
                }
            }
        }
    }
}

/// The sources of a folder, recursively: (path relative to the folder, text).
fn sources(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p
                    .strip_prefix(dir)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                out.push((rel, std::fs::read_to_string(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The command of a file under crates/sim/src/commands (`drop` for `drop.rs` and
/// `drop/coupled.rs`); `None` for the registry (`mod.rs`).
fn command_of(rel: &str) -> Option<&str> {
    if rel == "mod.rs" {
        return None;
    }
    Some(rel.split('/').next().unwrap().trim_end_matches(".rs"))
}

/// Paths of sim modules a source names (`crate::x::...`, `super::x` is the own command).
fn crate_paths(text: &str) -> Vec<String> {
    // Code only: doc links name modules without importing them.
    let code: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    let text = code.as_str();
    let mut out = Vec::new();
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + "crate::".len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        out.push(name);
    }
    // `use crate::{a, b::c}` names several.
    for (i, _) in text.match_indices("crate::{") {
        let rest = &text[i + "crate::{".len()..];
        let inner = &rest[..rest.find('}').unwrap_or(rest.len())];
        out.extend(inner.split(',').map(|s| s.trim().to_string()));
    }
    out
}

/// A command module imports no other command module, and nothing outside `commands` imports
/// one: what two commands share lives outside `commands` (issue 14: drop imported
/// inflate_cmd, planning_cmd imported drop, fsi_out imported fluid_cmd).
#[test]
fn no_command_module_imports_another() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/sim/src");
    let mut bad = Vec::new();
    for (rel, text) in sources(&src.join("commands")) {
        let Some(own) = command_of(&rel) else {
            continue;
        };
        for p in crate_paths(&text) {
            if let Some(rest) = p.strip_prefix("commands::") {
                let other = rest.split("::").next().unwrap();
                if other != own {
                    bad.push(format!("commands/{rel} imports commands::{other}"));
                }
            }
        }
        if text.contains("super::super::") {
            bad.push(format!(
                "commands/{rel} reaches past its command with super::super"
            ));
        }
    }
    for (rel, text) in sources(&src) {
        if rel.starts_with("commands/") || rel == "lib.rs" {
            continue;
        }
        for p in crate_paths(&text) {
            if p.starts_with("commands::") && rel != "api.rs" && rel != "scenario.rs" {
                bad.push(format!("{rel} (not a command) imports {p}"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The configuration types import no command and no input assembly (issue 14: setup.rs
/// imported the parameter structs of four commands, which imported it back).
#[test]
fn the_configuration_imports_no_command() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/sim/src/params");
    let mut bad = Vec::new();
    for (rel, text) in sources(&src) {
        for p in crate_paths(&text) {
            let head = p.split("::").next().unwrap().to_string();
            if !["params", "Validate", "config", "Loaded"].contains(&head.as_str()) {
                bad.push(format!("params/{rel} imports crate::{p}"));
            }
        }
    }
    let setup = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/sim/src/setup.rs"),
    )
    .unwrap();
    for p in crate_paths(&setup) {
        let head = p.split("::").next().unwrap();
        if !["params", "Loaded", "config", "Validate"].contains(&head) {
            bad.push(format!("setup.rs imports crate::{p}"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// Every command is registered once, in the registry, and the binary names none itself:
/// adding a command is one file plus one line in crates/sim/src/commands/mod.rs.
#[test]
fn commands_are_registered_in_one_place() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let main = std::fs::read_to_string(root.join("src/main.rs")).unwrap();
    let registry = std::fs::read_to_string(root.join("crates/sim/src/commands/mod.rs")).unwrap();
    let mut bad = Vec::new();
    for (rel, text) in sources(&root.join("crates/sim/src/commands")) {
        for (i, _) in text.match_indices("impl Scenario for ") {
            let name: String = text[i + "impl Scenario for ".len()..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let module = rel.split('/').next().unwrap().trim_end_matches(".rs");
            let line = registry
                .lines()
                .filter(|l| l.trim_start().starts_with(&format!("{module} =>")))
                .filter(|l| l.contains(&name))
                .count();
            if line != 1 {
                bad.push(format!(
                    "{name} (commands/{rel}) is not registered once in ALL"
                ));
            }
            if main.contains(&name) {
                bad.push(format!("src/main.rs names {name}"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
