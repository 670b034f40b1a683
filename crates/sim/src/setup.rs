//! The top-level configuration (every section any command reads; each has the paper's case as
//! its default) and the assembly of the flight model from it.

use std::path::PathBuf;

use paradyn_canopy::{CanopyParams, LineParams};
use paradyn_core::InputError;
use paradyn_flight::{
    CanopyTable, FlightParams, ParachuteBody, PayloadParams, PayloadTable, WindParams,
};
use serde::{Deserialize, Serialize};

use crate::{Loaded, Validate};

/// Prefix of a table reference that names a table compiled into the binary.
pub const BUILTIN: &str = "builtin:";

/// The whole configuration. Sections a command does not use are ignored by it but still
/// validated, so one scenario file serves every command.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Canopy geometry, materials and mesh resolution.
    pub canopy: CanopyParams,
    /// Suspension lines.
    pub lines: LineParams,
    /// Rigid payload.
    pub payload: PayloadParams,
    /// Flight model: initial state, tables, integrator, deployment, inflation, apparent mass.
    pub flight: FlightParams,
    /// Wind.
    pub wind: WindParams,
    /// Record throttling and plots.
    pub output: OutputParams,
    /// `paradyn mesh` options.
    pub mesh: MeshCommandParams,
    /// `paradyn stability`: gusts, boresight, Jacobian steps.
    pub stability: paradyn_stability::StabilityParams,
    /// `paradyn carp`: target, release altitude, aircraft track.
    pub carp: paradyn_planning::CarpParams,
    /// `paradyn dispersion`: runs, seed, input distributions.
    pub dispersion: paradyn_planning::DispersionParams,
    /// Coupled (FSI) runs: the fluid box, its solver, the coupling.
    pub fsi: crate::fsi::FsiParams,
    /// `paradyn inflate`: line-stretch state, payload mode, duration.
    pub inflate: crate::inflate_cmd::InflateParams,
    /// `paradyn coeffs`: angles of attack, speed, averaging window.
    pub coeffs: crate::coeffs_cmd::CoeffsParams,
    /// `paradyn drop`: the opening model.
    pub drop: crate::drop::DropParams,
}

/// Config section `mesh` (the `paradyn mesh` command).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshCommandParams {
    /// Import this Gmsh `.msh` v4 or LS-DYNA keyword (`.k`) mesh instead of generating the DGB;
    /// relative to the config file. Default: none.
    pub import_file: Option<String>,
}

/// Config section `output`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Write PNG plots. Default true.
    pub plots: bool,
    /// Record every n-th flight sample to MCAP (`flight.sample_dt_s` sets the sample rate).
    /// Default 1.
    pub mcap_every: u32,
    /// Checkpoint interval of a `drop`, simulated seconds (`checkpoint.bin`, for
    /// `paradyn resume`); 0 writes checkpoints only on SIGINT, SIGTERM, SIGHUP and
    /// `--stop-after`. Default 30.
    pub checkpoint_interval_s: f64,
    /// Also a checkpoint after this much wall-clock time, s, in a coupled drop's coupled phase
    /// (minutes to hours per simulated second); 0: none. Default 600. Checkpoints never change
    /// the numbers, so the run stays deterministic.
    pub checkpoint_wall_interval_s: f64,
    /// Release time of a `drop`, RFC 3339 UTC (`2026-12-21T12:00:00Z`): the MCAP record's
    /// clock, so Foxglove shows real times. Default: the wall-clock time the run started (a
    /// resumed run keeps its record's).
    pub release_time_utc: Option<String>,
    /// Geodetic position of the world origin (`{ lat_deg, lon_deg, height_m }`): a `drop`
    /// then writes `/gps` (`foxglove.LocationFix`) for Foxglove's Map panel and
    /// `trajectory.kml`. Default none.
    pub geodetic_origin: Option<paradyn_planning::GeodeticOrigin>,
}

impl OutputParams {
    /// `release_time_utc` as seconds since the Unix epoch, if given.
    pub fn release_time_s(&self) -> Result<Option<u64>, InputError> {
        self.release_time_utc
            .as_deref()
            .map(paradyn_record::rundir::parse_rfc3339_utc)
            .transpose()
            .map_err(|e| InputError::new("output.release_time_utc", e))
    }
}

impl Default for OutputParams {
    fn default() -> Self {
        Self {
            plots: true,
            mcap_every: 1,
            checkpoint_interval_s: 30.0,
            checkpoint_wall_interval_s: 600.0,
            release_time_utc: None,
            geodetic_origin: None,
        }
    }
}

impl Validate for Config {
    fn validate(&self) -> Result<(), InputError> {
        self.canopy.validate()?;
        self.lines.validate()?;
        self.payload.validate()?;
        self.flight.validate()?;
        self.wind.validate()?;
        self.output.release_time_s()?;
        if let Some(o) = &self.output.geodetic_origin {
            o.validate().map_err(|e| e.within("output"))?;
        }
        if self.output.mcap_every == 0 {
            return Err(InputError::new("output.mcap_every", "must be at least 1"));
        }
        let ci = self.output.checkpoint_interval_s;
        if !(ci == 0.0 || (1e-3..=1e6).contains(&ci)) {
            return Err(InputError::new(
                "output.checkpoint_interval_s",
                format!(
                    "must be 0 (only on a stop) or within [0.001, 1e6] s, got {}",
                    paradyn_core::error::check::num(ci)
                ),
            ));
        }
        let cw = self.output.checkpoint_wall_interval_s;
        if !(cw == 0.0 || (1.0..=1e6).contains(&cw)) {
            return Err(InputError::new(
                "output.checkpoint_wall_interval_s",
                format!(
                    "must be 0 (none) or within [1, 1e6] s, got {}",
                    paradyn_core::error::check::num(cw)
                ),
            ));
        }
        self.fsi.validate()?;
        self.inflate.validate()?;
        self.coeffs.validate()?;
        self.drop.validate()?;
        // The analysis sections are checked here too, whichever command runs, so one
        // scenario file is either valid for every command or refused by each (issue 13).
        self.stability.validate()?;
        self.carp.validate()?;
        self.dispersion.validate()?;
        Ok(())
    }
}

/// Everything the table-driven flight model needs, read and checked: the same bundle the
/// planning analyses fly ([`paradyn_planning::DropCase`]).
pub type FlightInputs = paradyn_planning::DropCase;

/// Read the tables and profiles named in the configuration and assemble the flight inputs.
pub fn read_flight_inputs(loaded: &Loaded<Config>) -> Result<FlightInputs, InputError> {
    let c = &loaded.config;
    let canopy_table = match builtin_or_file(loaded, "flight.canopy_table", &c.flight.canopy_table)?
    {
        Source::Builtin(name) if name == "canopy-dgb" => CanopyTable::paper_default(),
        Source::Builtin(name) => {
            return Err(unknown_builtin("flight.canopy_table", &name, "canopy-dgb"))
        }
        Source::File(path, text) => CanopyTable::parse_csv(&text, &path.display().to_string())?,
    };
    let payload_table =
        match builtin_or_file(loaded, "flight.payload_table", &c.flight.payload_table)? {
            Source::Builtin(name) if name == "payload" => PayloadTable::paper_default(),
            Source::Builtin(name) => {
                return Err(unknown_builtin("flight.payload_table", &name, "payload"))
            }
            Source::File(path, text) => {
                PayloadTable::parse_csv(&text, &path.display().to_string())?
            }
        };
    let wind_profile = match &c.wind.profile_table {
        None => None,
        Some(p) => match builtin_or_file(loaded, "wind.profile_table", p)? {
            Source::Builtin(name) => {
                return Err(unknown_builtin("wind.profile_table", &name, "(none)"))
            }
            Source::File(path, text) => Some(paradyn_flight::parse_wind_profile_csv(
                &text,
                &path.display().to_string(),
            )?),
        },
    };
    let (wind_profile, atmosphere) = match &c.wind.sounding {
        None => (wind_profile, None),
        Some(p) => {
            let sounding = read_sounding(loaded, p)?;
            let atmosphere = match (c.wind.sounding_atmosphere, sounding.atmosphere()) {
                (false, _) if sounding.wind.is_empty() => {
                    return Err(InputError::new(
                        "wind.sounding",
                        format!(
                            "`{p}` has no wind levels and `wind.sounding_atmosphere` is false: \
                             the sounding would not be used"
                        ),
                    ))
                }
                (false, _) => None,
                (true, Some(a)) => Some(std::sync::Arc::new(a)),
                (true, None) => {
                    return Err(InputError::new(
                        "wind.sounding_atmosphere",
                        format!(
                            "is true but the sounding `{p}` has no level with pressure and \
                             temperature: set it false to keep US76"
                        ),
                    ))
                }
            };
            (
                sounding.wind_profile(c.flight.ground_elevation_m),
                atmosphere,
            )
        }
    };
    let inputs = FlightInputs {
        payload: c.payload.clone(),
        flight: c.flight.clone(),
        wind: c.wind.clone(),
        body: parachute_body(&c.canopy, &c.lines),
        canopy_table,
        payload_table,
        wind_profile,
        atmosphere,
    };
    inputs.validate()?;
    Ok(inputs)
}

/// Read and parse the sounding named by `wind.sounding`.
fn read_sounding(loaded: &Loaded<Config>, p: &str) -> Result<paradyn_flight::Sounding, InputError> {
    match builtin_or_file(loaded, "wind.sounding", p)? {
        Source::Builtin(name) => Err(unknown_builtin("wind.sounding", &name, "(none)")),
        Source::File(path, text) => paradyn_flight::Sounding::parse(
            &text,
            &path.display().to_string(),
            loaded.config.wind.sounding_format,
        ),
    }
}

/// Total real mass (payload, canopy, lines), kg.
pub fn total_mass_kg(inputs: &FlightInputs) -> f64 {
    inputs.payload.mass_kg + inputs.body.mass_kg
}

/// The parachute's rigid-body data for the flight model, from the canopy geometry: mass,
/// centre of mass and inertia about O of membrane, tapes and lines in the inflated design
/// shape; the centre of pressure at the membrane's centroid; the apparent-mass volume from the
/// inflated canopy's largest radius and its height from skirt to vent (the design shape's
/// cap, not the radius of curvature of its disk). This is the one definition of the paper's
/// parachute: `ParachuteBody::paper_default()` holds the same numbers for the default
/// configuration, which a test checks.
pub fn parachute_body(canopy: &CanopyParams, lines: &LineParams) -> ParachuteBody {
    let m = paradyn_canopy::geometry::mass_properties(canopy, lines);
    let t = m.total;
    ParachuteBody {
        nominal_diameter_m: canopy.dc(),
        reference_area_m2: canopy.nominal_area_m2(),
        mass_kg: t.mass_kg,
        inertia_o_kg_m2: t.inertia_o_body(),
        cm_distance_m: t.cm_from_o_m,
        cp_distance_m: m.membrane.cm_from_o_m,
        inflated_radius_m: canopy.inflated_radius_m(),
        inflated_height_m: canopy.inflated_height_m(),
        porosity: canopy.geometric_porosity(),
        lines_ea_n: canopy.gores as f64 * lines.modulus_pa * lines.area_m2,
        lines_damping_n_s: canopy.gores as f64 * lines.damping_n_s,
    }
}

/// Memory the machine has available now, bytes (`MemAvailable` of /proc/meminfo); `None`
/// where that is not readable.
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Most VTK snapshots one run may ask for (`output.vtk_snapshots`, `fsi.canopy_snapshots`,
/// `fsi.fluid_snapshots`).
pub const MAX_SNAPSHOTS: usize = 1000;

/// Bytes per cell of a fluid VTK snapshot, for estimates (measured 53 B on the coarse FSI
/// grid's `.vtr`), rounded up.
pub const SNAPSHOT_BYTES_PER_CELL: f64 = 56.0;

/// Largest estimated size of a run's fluid snapshots, bytes.
pub const MAX_SNAPSHOT_BYTES: f64 = 50e9;

/// Refuse more than [`MAX_SNAPSHOTS`] snapshots, or fluid snapshots of `cells` cells each
/// whose estimated total exceeds [`MAX_SNAPSHOT_BYTES`] (issue 13: an output that fills the
/// disk is refused before the run, naming `key` and the estimate).
pub fn check_snapshots(key: &str, count: usize, cells: Option<f64>) -> Result<(), InputError> {
    use paradyn_core::error::check::num;
    if count > MAX_SNAPSHOTS {
        return Err(InputError::new(
            key,
            format!("{count} snapshots; at most {MAX_SNAPSHOTS}"),
        ));
    }
    if let Some(cells) = cells {
        let bytes = count as f64 * cells * SNAPSHOT_BYTES_PER_CELL;
        if bytes > MAX_SNAPSHOT_BYTES {
            return Err(InputError::new(
                key,
                format!(
                    "{count} snapshots of {} cells would write about {} GB (at most {} GB)",
                    num(cells),
                    num((bytes / 1e9).round()),
                    num(MAX_SNAPSHOT_BYTES / 1e9)
                ),
            ));
        }
    }
    Ok(())
}

/// Refuse a run whose estimated memory `bytes` exceeds 90 % of what the machine has
/// available, naming `key` and both figures (issue 13: checked before anything is allocated
/// or the output directory exists).
pub fn check_memory(key: &str, bytes: u64) -> Result<(), InputError> {
    match available_memory_bytes() {
        Some(avail) if bytes as f64 > 0.9 * avail as f64 => Err(InputError::new(
            key,
            format!(
                "needs about {:.1} GB, more than the {:.1} GB this machine has available",
                bytes as f64 / 1e9,
                avail as f64 / 1e9
            ),
        )),
        _ => Ok(()),
    }
}

enum Source {
    Builtin(String),
    File(PathBuf, String),
}

fn builtin_or_file(loaded: &Loaded<Config>, key: &str, value: &str) -> Result<Source, InputError> {
    if let Some(name) = value.strip_prefix(BUILTIN) {
        return Ok(Source::Builtin(name.to_string()));
    }
    let path = loaded.resolve(value);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| InputError::new(key, format!("cannot read `{}`: {e}", path.display())))?;
    Ok(Source::File(path, text))
}

fn unknown_builtin(key: &str, name: &str, known: &str) -> InputError {
    InputError::new(
        key,
        format!("unknown built-in table `{BUILTIN}{name}` (known: `{BUILTIN}{known}`)"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flight crate's `ParachuteBody::paper_default()` (used by the library tests,
    /// benchmarks and planning's default case) is the parachute the CLI flies by default.
    #[test]
    fn paper_default_body_is_the_default_config_body() {
        let c = Config::default();
        let cli = parachute_body(&c.canopy, &c.lines);
        let lib = ParachuteBody::paper_default();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(1.0);
        let pairs = [
            (
                "nominal_diameter_m",
                cli.nominal_diameter_m,
                lib.nominal_diameter_m,
            ),
            (
                "reference_area_m2",
                cli.reference_area_m2,
                lib.reference_area_m2,
            ),
            ("mass_kg", cli.mass_kg, lib.mass_kg),
            (
                "inertia_axial",
                cli.inertia_o_kg_m2[0],
                lib.inertia_o_kg_m2[0],
            ),
            (
                "inertia_transverse",
                cli.inertia_o_kg_m2[1],
                lib.inertia_o_kg_m2[1],
            ),
            ("cm_distance_m", cli.cm_distance_m, lib.cm_distance_m),
            ("cp_distance_m", cli.cp_distance_m, lib.cp_distance_m),
            (
                "inflated_radius_m",
                cli.inflated_radius_m,
                lib.inflated_radius_m,
            ),
            (
                "inflated_height_m",
                cli.inflated_height_m,
                lib.inflated_height_m,
            ),
            ("porosity", cli.porosity, lib.porosity),
            ("lines_ea_n", cli.lines_ea_n, lib.lines_ea_n),
            (
                "lines_damping_n_s",
                cli.lines_damping_n_s,
                lib.lines_damping_n_s,
            ),
        ];
        let bad: Vec<String> = pairs
            .iter()
            .filter(|(_, a, b)| !close(*a, *b))
            .map(|(k, a, b)| format!("{k}: config {a:?} vs ParachuteBody::paper_default {b:?}"))
            .collect();
        assert!(bad.is_empty(), "{}", bad.join("\n"));
    }
}
