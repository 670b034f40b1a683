//! Project automation: `cargo xtask <task>`.
//!
//! - `ci`: run `.ci/run` (formatting, lints, tests, a short drop);
//! - `mesh`: regenerate the committed default canopy meshes in `meshes/`;
//! - `regen`: `mesh`, and rewrite `solver-configs/paper-dgb.toml` from the built-in default and
//!   the generated parts of docs/fluid.md and docs/canopy.md from the module docs;
//! - `bench`: run every criterion benchmark;
//! - `samples`: write the record crate's sample MCAP, VTK and PNG files to `runs/samples/`;
//! - `validate`: run the default scenarios (`drop`, `stability`, `fluid`, `mesh`) into
//!   `runs/validate-*`; `validate fsi` also the paper-scale coupled runs whose recorded
//!   results are in docs/validation.md and docs/fsi.md (the default `inflate`, about 3 min
//!   on 2 cores, and the default `coeffs` sweep, 40-80 min), too slow for `cargo test`.

use std::path::PathBuf;
use std::process::Command;

use anyhow::{bail, Context, Result};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}

fn run(cmd: &mut Command) -> Result<()> {
    let status = cmd
        .current_dir(root())
        .status()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    if !status.success() {
        bail!("{cmd:?} failed with {status}");
    }
    Ok(())
}

fn paradyn(args: &[&str]) -> Result<()> {
    let mut c = Command::new("cargo");
    c.args(["run", "--release", "--quiet", "--"]).args(args);
    run(&mut c)
}

/// `paradyn mesh` into `meshes/`, without its `report.html` (the folder holds the committed
/// meshes and their summary, not a run to look at).
fn meshes() -> Result<()> {
    paradyn(&["mesh", "--quiet", "--force", "--out", "meshes"])?;
    let _ = std::fs::remove_file("meshes/report.html");
    Ok(())
}

fn main() -> Result<()> {
    let task = std::env::args().nth(1).unwrap_or_default();
    match task.as_str() {
        "ci" => run(Command::new("bash").arg(".ci/run")),
        "mesh" => meshes(),
        "regen" => {
            meshes()?;
            run(Command::new("cargo")
                .args(["test", "--test", "default_config", "--test", "docs"])
                .env("PARADYN_REGEN", "1"))
        }
        "bench" => run(Command::new("cargo").args(["bench", "--workspace"])),
        "samples" => {
            // The record crate's sample files (MCAP, VTK, PNG) for review in other readers
            // (Foxglove, the mcap CLI, ParaView, an image viewer), in runs/samples/.
            let dir = root().join("runs/samples");
            let mut c = Command::new("cargo");
            c.args([
                "test",
                "--package",
                "paradyn-record",
                "--lib",
                "--",
                "--ignored",
            ])
            .args(["--exact", "mcap::tests::sample_records_for_review"])
            .args([
                "vtk::tests::sample_files_for_review",
                "plot::tests::sample_plots_for_review",
            ])
            .env("PARADYN_MCAP_SAMPLES", dir.join("mcap"))
            .env("PARADYN_VTK_SAMPLES", dir.join("vtk"))
            .env("PARADYN_PLOT_SAMPLES", dir.join("plot"));
            run(&mut c)?;
            println!("samples written to {}", dir.display());
            Ok(())
        }
        "validate" => {
            let mut cmds = vec!["drop", "stability", "fluid", "mesh"];
            match std::env::args().nth(2).as_deref() {
                None => {}
                Some("fsi") => cmds.extend(["inflate", "coeffs"]),
                Some(other) => bail!("cargo xtask validate [fsi]: unknown `{other}`"),
            }
            for cmd in cmds {
                let out = format!("runs/validate-{cmd}");
                paradyn(&[cmd, "--force", "--out", &out])?;
            }
            Ok(())
        }
        _ => bail!("usage: cargo xtask <ci|mesh|regen|bench|samples|validate [fsi]>"),
    }
}
