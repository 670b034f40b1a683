//! Run a command programmatically, as the `paradyn` binary does (the Python bindings use
//! this): load and validate the configuration, read the inputs, create the output directory,
//! write `config.toml`, run, and return `summary.json`'s content. Differences from the binary:
//! no progress bar and no terminal output, the caller owns the interrupt flag, and the output
//! directory must be new or empty (no `--force`, no lock file).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use paradyn_core::InputError;

use crate::scenario::Host;
use crate::{commands, ConfigSource, RunContext, SimError};

/// The commands [`run_command`] runs (those of the binary but `resume` and `inspect`).
pub fn commands() -> Vec<&'static str> {
    commands::names()
}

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
    let Some(cmd) = commands::find(command) else {
        return Err(InputError::new(
            "command",
            format!(
                "unknown command `{command}`; known: {}",
                commands::names().join(", ")
            ),
        )
        .into());
    };
    let mut host = EmptyDir {
        out_dir: out_dir.to_path_buf(),
        interrupt,
    };
    Ok(cmd.launch(src, &mut host)?.summary)
}

/// Outputs into a new or empty directory, quietly.
struct EmptyDir {
    out_dir: PathBuf,
    interrupt: Arc<AtomicBool>,
}

impl Host for EmptyDir {
    fn open(
        &mut self,
        _command: &'static str,
        resolved_toml: &str,
        _checkpoints: bool,
    ) -> Result<RunContext, SimError> {
        let out_dir = &self.out_dir;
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
        write_config(out_dir, resolved_toml)?;
        Ok(RunContext {
            interrupt: self.interrupt.clone(),
            ..RunContext::quiet(out_dir)
        })
    }
}

/// Write `config.toml` (the resolved configuration) into `out_dir`.
pub fn write_config(out_dir: &Path, resolved_toml: &str) -> Result<(), SimError> {
    let config = out_dir.join("config.toml");
    std::fs::write(&config, resolved_toml)
        .map_err(|e| SimError::Output(format!("cannot write {}: {e}", config.display())))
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
