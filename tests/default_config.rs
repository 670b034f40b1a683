//! `solver-configs/paper-dgb.toml` holds exactly the built-in default configuration, and the
//! shipped CSV tables are the built-in ones. Regenerate with `PARADYN_REGEN=1 cargo test --test
//! default_config` (or `cargo xtask regen`).

use std::path::Path;

use paradyn_sim::Config;

const HEADER: &str = "\
# The paper's case (Ma et al. 2016): 24-gore DGB, Dc = 7.5 m, released at 1000 m.
# This file holds exactly the built-in default of every command (a test checks it);
# values the paper does not give are documented assumptions (docs/config.md).
# Regenerate: PARADYN_REGEN=1 cargo test --test default_config
";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn paper_dgb_toml_is_the_builtin_default() {
    let path = root().join("solver-configs/paper-dgb.toml");
    let expected = format!("{HEADER}\n{}", toml::to_string(&Config::default()).unwrap());
    if std::env::var_os("PARADYN_REGEN").is_some() {
        std::fs::write(&path, &expected).unwrap();
    }
    let text = std::fs::read_to_string(&path).expect("solver-configs/paper-dgb.toml exists");
    let parsed: Config = toml::from_str(&text).expect("paper-dgb.toml parses");
    assert!(
        parsed == Config::default(),
        "solver-configs/paper-dgb.toml is stale; regenerate with PARADYN_REGEN=1 cargo test --test default_config"
    );
}

#[test]
fn shipped_tables_are_the_builtin_tables() {
    let canopy = std::fs::read_to_string(root().join("solver-configs/canopy-dgb.csv")).unwrap();
    let payload = std::fs::read_to_string(root().join("solver-configs/payload.csv")).unwrap();
    let fsi = std::fs::read_to_string(root().join("solver-configs/canopy-dgb-fsi.csv")).unwrap();
    let c = paradyn_flight::CanopyTable::parse_csv(&canopy, "canopy-dgb.csv").unwrap();
    let f = paradyn_flight::CanopyTable::parse_csv(&fsi, "canopy-dgb-fsi.csv").unwrap();
    let p = paradyn_flight::PayloadTable::parse_csv(&payload, "payload.csv").unwrap();
    assert!(c == paradyn_flight::CanopyTable::synthetic());
    assert!(f == paradyn_flight::CanopyTable::paper_default());
    assert!(p == paradyn_flight::PayloadTable::synthetic());
}

#[test]
fn the_shipped_fsi_cases_parse_and_validate() {
    use paradyn_sim::Validate;
    for name in [
        "fsi-coarse.toml",
        "fsi-refined.toml",
        "fsi-small-box.toml",
        "cube-coeffs.toml",
        "payload-coeffs.toml",
        "payload-roll.toml",
    ] {
        let text = std::fs::read_to_string(root().join("solver-configs").join(name)).unwrap();
        let c: Config = toml::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        c.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_ne!(c, Config::default(), "{name} changes something");
    }
}

/// The numeric rows of a shipped table (comments and the header left out).
fn table_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("alpha"))
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// The FSI-derived payload tables that ship are valid `flight.payload_table`s with their odd
/// columns 0 at 0 deg; the finned one (`builtin:payload-fsi`, compiled in) is the file, covers
/// 0-180 deg, pushes against the cross flow (C_y > 0) and is restoring towards nose first
/// (C_m < 0) at every angle between, and its slope at 0 deg lies between the Barrowman and the
/// Pitts-Nielsen-Kaattari estimates' C_m and within the 10-cell grid's measured excess of
/// the latter (docs/validation.md: C_y 5.44 / 7.22 per rad, C_m -1.63 / -3.85 per rad; the
/// 10-cell grid gives 37 % / 24 % more than its 10 / 20-cell extrapolation at 5 deg).
#[test]
fn the_shipped_fsi_payload_tables_parse_and_the_finned_one_is_restoring() {
    for name in ["payload-finless-fsi.csv", "payload-fsi.csv"] {
        let text = std::fs::read_to_string(root().join("solver-configs").join(name)).unwrap();
        let t = paradyn_flight::PayloadTable::parse_csv(&text, name).unwrap();
        let c0 = t.eval(0.0);
        assert!(c0.cx > 0.0 && c0.cy == 0.0 && c0.cm == 0.0, "{name}");
    }
    let name = "payload-fsi.csv";
    let text = std::fs::read_to_string(root().join("solver-configs").join(name)).unwrap();
    assert_eq!(text, paradyn_flight::tables::FSI_PAYLOAD_CSV);
    let rows = table_rows(&text);
    assert!(
        rows.len() >= 12 && rows.last().unwrap()[0] == 180.0,
        "{rows:?}"
    );
    assert!(
        rows[1..rows.len() - 1]
            .iter()
            .all(|r| r[2] > 0.0 && r[3] < 0.0),
        "C_y > 0, C_m < 0: {rows:?}"
    );
    let t = paradyn_flight::PayloadTable::fsi();
    let a = 5f64.to_radians();
    let (cy, cm) = (t.eval(a).cy / a, t.eval(a).cm / a);
    assert!(cy > 7.22 && cy < 7.22 * 1.5, "C_y slope {cy} per rad");
    assert!(cm < -1.63 && cm > -3.85 * 1.5, "C_m slope {cm} per rad");
}

/// The FSI-derived canopy table that ships (not the default) is a valid
/// `flight.canopy_table`: C_m(0) = 0 and restoring at every angle it gives.
#[test]
fn the_shipped_fsi_canopy_table_parses_and_is_restoring() {
    let name = "canopy-dgb-fsi.csv";
    let text = std::fs::read_to_string(root().join("solver-configs").join(name)).unwrap();
    let t = paradyn_flight::CanopyTable::parse_csv(&text, name).unwrap();
    let rows = table_rows(&text);
    // 0-60 deg (the 90 deg run of 2026-12-24 lost its canopy from the grid: left out, the
    // flight model extends the table).
    assert!(
        rows.len() >= 6 && rows.last().unwrap()[0] >= 60.0,
        "0-60 deg: {rows:?}"
    );
    assert_eq!((rows[0][0], rows[0][2]), (0.0, 0.0));
    assert!(rows[1..].iter().all(|r| r[2] < 0.0), "restoring: {rows:?}");
    assert!(t.eval(0.0).cd > 0.5);
}
