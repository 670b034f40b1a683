//! Run a command programmatically, as the `paradyn` binary does (the Python bindings use
//! this): load and validate the configuration, read the inputs, create the output directory,
//! write `config.toml`, run, and return `summary.json`'s content. Differences from the binary:
//! no progress bar and no terminal output, the caller owns the interrupt flag, and the output
//! directory must be new or empty (no `--force`, no lock file).

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use paradyn_core::InputError;

use crate::{config, ConfigSource, RunContext, Scenario, SimError};

/// The commands [`run_command`] runs (those of the binary but `resume` and `inspect`).
pub const COMMANDS: [&str; 8] = [
    "drop",
    "inflate",
    "coeffs",
    "fluid",
    "mesh",
    "stability",
    "carp",
    "dispersion",
];

/// Run `command` with the configuration `src` into `out_dir` (created if absent; an existing
/// non-empty directory is refused, key `out`). Setting `interrupt` stops the run as Ctrl-C
/// does: outputs finalised, [`SimError::Interrupted`]. Bad input returns
/// [`SimError::Input`] naming the key before anything is written.
pub fn run_command(
    command: &str,
    src: &ConfigSource,
    out_dir: &Path,
    interrupt: Arc<AtomicBool>,
) -> Result<serde_json::Value, SimError> {
    use crate::{coeffs_cmd, drop, fluid_cmd, inflate_cmd, mesh_cmd, planning_cmd, stability_cmd};
    match command {
        "drop" => run_as::<drop::DropScenario>(command, src, out_dir, interrupt),
        "inflate" => run_as::<inflate_cmd::InflateScenario>(command, src, out_dir, interrupt),
        "coeffs" => run_as::<coeffs_cmd::CoeffsScenario>(command, src, out_dir, interrupt),
        "fluid" => run_as::<fluid_cmd::FluidScenario>(command, src, out_dir, interrupt),
        "mesh" => run_as::<mesh_cmd::MeshScenario>(command, src, out_dir, interrupt),
        "stability" => run_as::<stability_cmd::StabilityScenario>(command, src, out_dir, interrupt),
        "carp" => run_as::<planning_cmd::CarpScenario>(command, src, out_dir, interrupt),
        "dispersion" => {
            run_as::<planning_cmd::DispersionScenario>(command, src, out_dir, interrupt)
        }
        other => Err(InputError::new(
            "command",
            format!("unknown command `{other}`; known: {}", COMMANDS.join(", ")),
        )
        .into()),
    }
}

fn run_as<S: Scenario>(
    command: &str,
    src: &ConfigSource,
    out_dir: &Path,
    interrupt: Arc<AtomicBool>,
) -> Result<serde_json::Value, SimError> {
    let loaded = config::load::<S::Config>(src)?;
    let prepared = S::prepare(&loaded)?;
    if let Ok(mut entries) = std::fs::read_dir(out_dir) {
        if entries.next().is_some() {
            return Err(InputError::new(
                "out",
                format!(
                    "{} is not empty; choose a new or empty directory",
                    out_dir.display()
                ),
            )
            .into());
        }
    }
    paradyn_record::rundir::RunDir::create(out_dir)
        .map_err(|e| InputError::new("out", e.to_string()))?;
    let config = out_dir.join("config.toml");
    std::fs::write(&config, &loaded.resolved_toml)
        .map_err(|e| SimError::Output(format!("{}: {e}", config.display())))?;
    let ctx = RunContext {
        interrupt,
        ..RunContext::quiet(out_dir)
    };
    let summary = S::run(prepared, &loaded, &ctx)?;
    write_report(out_dir, command, &summary, &loaded.resolved_toml)?;
    Ok(summary)
}

/// Write `report.html` of a finished run of `command` in `out_dir`
/// ([`paradyn_record::report`]).
pub fn write_report(
    out_dir: &Path,
    command: &str,
    summary: &serde_json::Value,
    config_toml: &str,
) -> Result<(), SimError> {
    let name = out_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    paradyn_record::report::write(
        out_dir,
        &format!("paradyn {command}: {name}"),
        command,
        summary,
        config_toml,
    )
    .map_err(|e| SimError::Output(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_a_drop_and_refuses_bad_input_before_writing() {
        let dir = std::env::temp_dir().join(format!("paradyn-api-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let src = |sets: &[&str]| ConfigSource {
            file: None,
            sets: sets.iter().map(|s| s.to_string()).collect(),
        };
        let stop = Arc::new(AtomicBool::new(false));
        let e = run_command("drop", &src(&["payload.mass_kg=-1"]), &dir, stop.clone());
        match e {
            Err(SimError::Input(e)) => assert_eq!(e.key, "payload.mass_kg"),
            other => panic!("{other:?}"),
        }
        assert!(!dir.exists(), "bad input wrote {}", dir.display());
        let s = run_command(
            "drop",
            &src(&["flight.initial.altitude_m=120"]),
            &dir,
            stop.clone(),
        )
        .unwrap();
        assert!(s["landing_time_s"].as_f64().unwrap() > 0.0);
        assert!(dir.join("trajectory.csv").is_file() && dir.join("config.toml").is_file());
        let again = run_command("drop", &src(&[]), &dir, stop.clone()).unwrap_err();
        assert_eq!(again.exit_code(), 2);
        let unknown = run_command("resume", &src(&[]), &dir, stop).unwrap_err();
        assert!(unknown.to_string().contains("unknown command"), "{unknown}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
