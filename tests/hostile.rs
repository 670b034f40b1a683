//! The hostile-input suite (issue 13): one table of inputs that once exhausted the machine,
//! crashed, were accepted silently or gave a confusing message. Each row states its exit
//! code and what its one-line message must name (the key, or the file and line); a refused
//! run (exit 2) must leave no output directory. The per-key property tests beside it are in
//! `crates/sim/tests/config_defaults.rs`; clobbering, locking, signals and `inspect` on
//! damaged records in `tests/cli.rs`. docs/validation.md records the totals.

mod common;

use std::path::Path;

use common::{run, tmp};

/// One hostile input.
struct Row {
    /// What is tried.
    what: &'static str,
    /// The arguments after `paradyn`; `--quiet --out DIR` is added unless `out` is false.
    args: Vec<String>,
    /// Whether the suite adds `--out` (rows that test `--out` itself, and `inspect`, do not).
    out: bool,
    /// Expected exit code.
    code: i32,
    /// Text the message must contain.
    needle: String,
    /// A command-line usage error: clap's message, with its usage lines, not one line.
    usage: bool,
}

fn row(what: &'static str, args: &[&str], code: i32, needle: &str) -> Row {
    Row {
        what,
        args: args.iter().map(|s| s.to_string()).collect(),
        out: args[0] != "inspect",
        code,
        needle: needle.to_string(),
        usage: false,
    }
}

/// A Gmsh v4.1 file with one triangle on three nodes (the third at `third`), its `$Nodes`
/// block claiming `claimed` nodes, and the `$Elements` section if `elements`.
fn gmsh(dir: &Path, name: &str, claimed: &str, third: &str, elements: bool) -> String {
    let mut text = format!(
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 3 1 3\n2 1 0 {claimed}\n1\n2\n3\n\
         0 0 0\n1 0 0\n{third}\n$EndNodes\n"
    );
    if elements {
        text.push_str("$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 3\n$EndElements\n");
    }
    write(dir, name, &text)
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn import(mesh: &str) -> String {
    format!("mesh.import_file=\"{mesh}\"")
}

fn canopy_table(path: &str) -> String {
    format!("flight.canopy_table=\"{path}\"")
}

/// The rows, with the files they need written into `d`.
fn rows(d: &Path) -> Vec<Row> {
    let sod = "solver-configs/verification/sod-x.toml";
    let blast = "solver-configs/verification/blast-3d.toml";
    let coarse = "solver-configs/fsi-coarse.toml";
    let table = |name: &str, body: &str| write(d, name, &format!("alpha_deg,cd,cl,cm_cp\n{body}"));
    let one = canopy_table(&table("one.csv", "0,0.62,0,0\n"));
    let neg = canopy_table(&table("neg.csv", "0,-0.62,0,0\n10,0.6,0,0\n"));
    let big = canopy_table(&table("big.csv", "0,1e300,0,0\n10,0.6,0,0\n"));
    let bom = canopy_table(&write(
        d,
        "bom.csv",
        "\u{feff}alpha_deg,cd,cm\n0,0.62,0\n10,0.65,-0.1\n",
    ));
    let header = import(&gmsh(d, "header.msh", "4000000000000", "0 1 0", true));
    let zero = import(&gmsh(d, "zero.msh", "3", "2 0 0", true));
    let far = import(&gmsh(d, "far.msh", "3", "0 1e300 0", true));
    let bare = import(&gmsh(d, "bare.msh", "3", "0 1 0", false));
    let k = import(&write(
        d,
        "zero.k",
        "*KEYWORD\n*NODE\n1, 0.0, 0.0, 0.0\n2, 1.0, 0.0, 0.0\n3, 2.0, 0.0, 0.0\n\
         *ELEMENT_SHELL\n1, 1, 1, 2, 3, 3\n*END\n",
    ));
    let gusts = write(
        d,
        "gusts.toml",
        &format!(
            "[stability]\ngust_amplitudes_mps = [{}]\n",
            vec!["1.0"; 101].join(", ")
        ),
    );
    let broken = write(
        d,
        "broken.toml",
        "[payload]\nmass_kg = 100\nlength_m = = 2\n",
    );
    let long = format!("payload.mass_kg={}", "a".repeat(100_000));
    let body = "coeffs.body={ mesh = \"/nonexistent/body.msh\", reference_area_m2 = 1.0, \
                reference_length_m = 1.0 }";
    let mut rows = vec![
        // Resources: sizes are checked before anything is allocated or written.
        row(
            "1e9 fluid cells per axis",
            &["fluid", "--config", sod, "--set", "fluid.cells=1000000000"],
            2,
            "fluid.cells: 1e27 cells",
        ),
        row(
            "1e5 transverse cells",
            &[
                "fluid",
                "--config",
                sod,
                "--set",
                "problem.transverse_cells=100000",
            ],
            2,
            "problem.transverse_cells: 2e12 cells",
        ),
        row(
            "2000^3 blast cells",
            &[
                "fluid",
                "--config",
                blast,
                "--set",
                "fluid.cells=[2000,2000,2000]",
            ],
            2,
            "fluid.cells: 8e9 cells",
        ),
        row(
            "2000^3 FSI cells",
            &[
                "inflate",
                "--config",
                coarse,
                "--set",
                "fsi.fluid.cells=[2000,2000,2000]",
            ],
            2,
            "fsi.fluid.cells: 8e9 cells",
        ),
        row(
            "a Gmsh $Nodes header claiming 4e12 nodes",
            &["mesh", "--set", &header],
            2,
            "header.msh:13",
        ),
        row(
            "1e-9 s flight samples",
            &["drop", "--set", "flight.sample_dt_s=1e-9"],
            2,
            "flight.sample_dt_s: 6e11 samples",
        ),
        row(
            "100000 threads",
            &["dispersion", "--threads", "100000"],
            2,
            "--threads",
        ),
        row(
            "1e8 canopy snapshots",
            &[
                "inflate",
                "--config",
                coarse,
                "--set",
                "fsi.canopy_snapshots=100000000",
            ],
            2,
            "fsi.canopy_snapshots: 100000000 snapshots; at most 1000",
        ),
        row(
            "1000 snapshots of a 1.1e6-cell FSI grid",
            &[
                "inflate",
                "--set",
                "fsi.fluid_snapshots=1000",
                "--set",
                "fsi.fluid.cells=[90,90,136]",
                "--set",
                "fsi.fluid.stretch.uniform_cells=[64,64,116]",
            ],
            2,
            "fsi.fluid_snapshots: 1000 snapshots of 1101600 cells would write about 62 GB",
        ),
        row(
            "1e8 fluid snapshots",
            &[
                "fluid",
                "--config",
                sod,
                "--set",
                "output.vtk_snapshots=100000000",
            ],
            2,
            "output.vtk_snapshots: 100000000 snapshots",
        ),
        row(
            "a canopy mesh of every division at its largest",
            &[
                "mesh",
                "--set",
                "canopy.gores=1000",
                "--set",
                "canopy.mesh.hoop_divisions=1000",
                "--set",
                "canopy.mesh.disk_radial_divisions=1000",
            ],
            2,
            "canopy.mesh: gores x hoop_divisions",
        ),
        row(
            "101 gust amplitudes",
            &["stability", "--config", &gusts],
            2,
            "stability.gust_amplitudes_mps",
        ),
        // Inputs that were accepted.
        row(
            "a --set value going on after a line break",
            &[
                "drop",
                "--set",
                "payload.mass_kg=120\n[wind]\nvelocity_mps=[40,0,0]",
            ],
            2,
            "payload.mass_kg: the --set value must be one line",
        ),
        row(
            "a 1e300 kg payload",
            &["drop", "--set", "payload.mass_kg=1e300"],
            2,
            "payload.mass_kg: must be within [0.001, 100000], got 1e300",
        ),
        row("a one-row table", &["drop", "--set", &one], 2, "one.csv:2"),
        row(
            "a negative C_D",
            &["drop", "--set", &neg],
            2,
            "neg.csv:2: column `cd`",
        ),
        row(
            "a 1e300 C_D",
            &["drop", "--set", &big],
            2,
            "big.csv:2: column `cd`",
        ),
        row(
            "the payload's centre 1e6 m below O",
            &["drop", "--set", "payload.cm_offset_m=1e6"],
            2,
            "flight.initial.altitude_m: the payload's nose starts at",
        ),
        row(
            "a start 0.5 m above the ground",
            &["drop", "--set", "flight.initial.altitude_m=0.5"],
            2,
            "flight.initial.altitude_m",
        ),
        row(
            "a Gmsh zero-area triangle",
            &["mesh", "--set", &zero],
            2,
            "zero.msh:17: triangle on nodes 1 2 3 has zero area",
        ),
        row(
            "a Gmsh coordinate of 1e300",
            &["mesh", "--set", &far],
            2,
            "far.msh:9: node 3",
        ),
        row(
            "Gmsh nodes and no elements",
            &["mesh", "--set", &bare],
            2,
            "bare.msh: 3 nodes and no elements",
        ),
        row(
            "an LS-DYNA zero-area triangle",
            &["mesh", "--set", &k],
            2,
            "zero.k:7: triangle on nodes 1 2 3 has zero area",
        ),
        row(
            "a missing coeffs.body mesh",
            &["coeffs", "--set", body],
            2,
            "coeffs.body.mesh",
        ),
        Row {
            usage: true,
            ..row(
                "inspect --topic without --csv",
                &["inspect", "/nonexistent.mcap", "--topic", "/flight/state"],
                2,
                "the following required arguments were not provided:\n  --csv",
            )
        },
        // Messages: one rule for key paths, human text.
        row(
            "an out-of-range number",
            &["drop", "--set", "wind.velocity_mps=[1e400,0,0]"],
            2,
            "wind.velocity_mps: `[1e400,0,0]` is not a valid TOML value",
        ),
        row(
            "a wind key (was wind.wind.*)",
            &["drop", "--set", "wind.velocity_mps=[nan,0,0]"],
            2,
            "error: wind.velocity_mps: component 0",
        ),
        row(
            "a coupling key (was coupling.*)",
            &["drop", "--set", "fsi.coupling.penalty_factor=-1"],
            2,
            "error: fsi.coupling.penalty_factor:",
        ),
        row(
            "a stability key on drop (was not checked)",
            &["drop", "--set", "stability.gust_amplitudes_mps=[-1]"],
            2,
            "stability.gust_amplitudes_mps[0]",
        ),
        row(
            "a carp key on drop (was not checked)",
            &["drop", "--set", "carp.tolerance_m=nan"],
            2,
            "carp.tolerance_m",
        ),
        row(
            "a field of a tagged distribution (named its table)",
            &["drop", "--set", "dispersion.cd_scale.sigma=\"wide\""],
            2,
            "dispersion.cd_scale.sigma: invalid type",
        ),
        row(
            "a porosity field (named its table)",
            &["drop", "--set", "fsi.coupling.porosity.velocity_mps=\"x\""],
            2,
            "fsi.coupling.porosity.velocity_mps",
        ),
        row(
            "a 100 kB value",
            &["drop", "--set", &long],
            2,
            "(100000 characters)",
        ),
        row(
            "malformed TOML",
            &["drop", "--config", &broken],
            2,
            "broken.toml:3",
        ),
        row(
            "a misspelt key",
            &["drop", "--set", "payload.mas_kg=1"],
            2,
            "mas_kg",
        ),
        // Accepted as it should be: a table with a UTF-8 byte-order mark, with clean warnings.
        row(
            "a table with a byte-order mark",
            &[
                "drop",
                "--set",
                "flight.initial.altitude_m=120",
                "--set",
                &bom,
            ],
            0,
            "flight.canopy_table",
        ),
    ];
    // Outputs: an unwritable --out is refused before the run (as root, a chmod-ed directory
    // stays writable, so these use a read-only pseudo file system and a path under a file).
    for (what, out) in [
        ("--out on a read-only file system", "/sys/paradyn-hostile"),
        ("--out under a file", "/dev/null/run"),
    ] {
        let mut r = row(what, &["drop", "--quiet", "--out", out], 2, "--out");
        r.out = false;
        rows.push(r);
    }
    rows
}

#[test]
fn hostile_inputs_are_refused_cleanly() {
    let d = tmp("hostile", "suite");
    let rows = rows(&d);
    let mut failed = Vec::new();
    for (k, r) in rows.iter().enumerate() {
        let out = d.join(format!("row-{k}"));
        let mut args: Vec<&str> = r.args.iter().map(String::as_str).collect();
        let out_s = out.display().to_string();
        if r.out {
            args.extend(["--quiet", "--out", &out_s]);
        }
        let o = run(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        let mut why = Vec::new();
        if o.status.code() != Some(r.code) {
            why.push(format!("exit {:?}, expected {}", o.status.code(), r.code));
        }
        if !err.contains(&r.needle) {
            why.push(format!("message lacks `{}`", r.needle));
        }
        if r.code == 2 && !r.usage {
            if err.trim().lines().count() != 1 {
                why.push("not one line".into());
            }
            if err.len() > 400 {
                why.push(format!("{} bytes of message", err.len()));
            }
            if r.out && out.exists() {
                why.push("left an output directory".into());
            }
        }
        if !r.usage && err.contains("  ") {
            why.push("a run of spaces in the message".into());
        }
        if !why.is_empty() {
            let shown: String = err.chars().take(300).collect();
            failed.push(format!("{}: {} -- {shown}", r.what, why.join("; ")));
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} hostile inputs mishandled:\n{}",
        failed.len(),
        rows.len(),
        failed.join("\n")
    );
    assert!(rows.len() >= 30, "{} rows", rows.len());
}
