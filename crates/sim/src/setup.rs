//! The inputs a configuration names, read and checked: the flight model's tables, wind
//! profile and sounding ([`read_flight_inputs`]), the parachute's rigid body from the canopy
//! geometry, and mesh files. Reads [`crate::params`]; imports no command.

use std::path::PathBuf;

use paradyn_canopy::io::{read_gmsh, read_lsdyna, read_vtu};
use paradyn_canopy::{CanopyParams, LineParams, Mesh};
use paradyn_core::InputError;
use paradyn_flight::{CanopyTable, ParachuteBody, PayloadTable};

use crate::params::Config;
use crate::Loaded;

/// Prefix of a table reference that names a table compiled into the binary.
pub const BUILTIN: &str = "builtin:";

/// Everything the table-driven flight model needs, read and checked: the same bundle the
/// planning analyses fly ([`paradyn_planning::DropCase`]).
pub type FlightInputs = paradyn_planning::DropCase;

/// Read the tables and profiles named in the configuration and assemble the flight inputs.
pub fn read_flight_inputs(loaded: &Loaded<Config>) -> Result<FlightInputs, InputError> {
    let c = &loaded.config;
    let canopy_table: CanopyTable =
        read_table(loaded, "flight.canopy_table", &c.flight.canopy_table)?;
    let payload_table: PayloadTable =
        read_table(loaded, "flight.payload_table", &c.flight.payload_table)?;
    let wind_profile = match &c.wind.profile_table {
        None => None,
        Some(p) => match builtin_or_file(loaded, "wind.profile_table", p)? {
            Source::Builtin(name) => return Err(unknown_builtin("wind.profile_table", &name, &[])),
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
        Source::Builtin(name) => Err(unknown_builtin("wind.sounding", &name, &[])),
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

/// A coefficient table that can be named in the config: built in or a CSV file.
trait ConfigTable: Sized {
    /// The built-in names, the default first.
    const BUILTINS: &'static [&'static str];
    /// A built-in table by name.
    fn builtin(name: &str) -> Option<Self>;
    /// Parse CSV text; `source` names it in errors.
    fn parse(text: &str, source: &str) -> Result<Self, InputError>;
}

impl ConfigTable for CanopyTable {
    const BUILTINS: &'static [&'static str] = &paradyn_flight::tables::CANOPY_BUILTINS;
    fn builtin(name: &str) -> Option<Self> {
        CanopyTable::builtin(name)
    }
    fn parse(text: &str, source: &str) -> Result<Self, InputError> {
        CanopyTable::parse_csv(text, source)
    }
}

impl ConfigTable for PayloadTable {
    const BUILTINS: &'static [&'static str] = &paradyn_flight::tables::PAYLOAD_BUILTINS;
    fn builtin(name: &str) -> Option<Self> {
        PayloadTable::builtin(name)
    }
    fn parse(text: &str, source: &str) -> Result<Self, InputError> {
        PayloadTable::parse_csv(text, source)
    }
}

/// The table named by config key `key` (`value`: `builtin:NAME` or a CSV path).
fn read_table<T: ConfigTable>(
    loaded: &Loaded<Config>,
    key: &str,
    value: &str,
) -> Result<T, InputError> {
    match builtin_or_file(loaded, key, value)? {
        Source::Builtin(name) => {
            T::builtin(&name).ok_or_else(|| unknown_builtin(key, &name, T::BUILTINS))
        }
        Source::File(path, text) => T::parse(&text, &path.display().to_string()),
    }
}

fn unknown_builtin(key: &str, name: &str, known: &[&str]) -> InputError {
    let known = if known.is_empty() {
        "none for this key".to_string()
    } else {
        let names: Vec<String> = known.iter().map(|k| format!("`{BUILTIN}{k}`")).collect();
        format!("known: {}", names.join(", "))
    };
    InputError::new(
        key,
        format!("unknown built-in table `{BUILTIN}{name}` ({known})"),
    )
}

/// The default payload's surface for `coeffs.body` (`meshes/payload.msh`): the `payload`
/// section's cylinder of `diameter_m` and `length_m` with a conical nose of a quarter of the
/// length (the solid that the default inertia is computed for), the nose towards -z, the
/// origin at the centre of mass (half the length from the nose, as the flight model places
/// it), 32 nodes around and 17 rings on the cylinder; with the paper's six wrap-around fins
/// ([`PAYLOAD_FINS`]).
pub fn payload_mesh(p: &paradyn_flight::PayloadParams) -> Mesh {
    let body = paradyn_canopy::payload_body(
        p.length_m,
        p.diameter_m,
        0.25 * p.length_m,
        0.5 * p.length_m,
        32,
        17,
    );
    let f = PAYLOAD_FINS;
    let fins = paradyn_canopy::wrap_around_fins(
        0.5 * p.diameter_m,
        f.chord_diameters * p.diameter_m,
        360.0 / f.count as f64,
        0.5 * p.length_m,
        f.count,
        f.arc_cells,
        f.chord_cells,
    );
    paradyn_canopy::merged(body, &fins)
}

/// The default payload's fins (the paper: "six wrap-around fins", no dimensions given; these
/// are assumptions, docs/flight-dynamics.md): `count` open curved sheets at the base, each an
/// arc of the body radius over `360 / count` deg (the fin stowed covers its share of the
/// circumference), `chord_diameters` body diameters long with the trailing edge at the base,
/// uncanted. Deployed, a fin reaches `0.93` radii beyond the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadFins {
    /// Fins.
    pub count: usize,
    /// Chord in body diameters.
    pub chord_diameters: f64,
    /// Mesh cells along the arc.
    pub arc_cells: usize,
    /// Mesh cells along the chord.
    pub chord_cells: usize,
}

/// Six fins one diameter long (see [`PayloadFins`]).
pub const PAYLOAD_FINS: PayloadFins = PayloadFins {
    count: 6,
    chord_diameters: 1.0,
    arc_cells: 6,
    chord_cells: 6,
};

/// Read a mesh file by its extension: Gmsh `.msh`, VTK `.vtu` (ASCII) or LS-DYNA
/// `.k`/`.key`/`.dyn`, checked ([`paradyn_canopy::Mesh::check`]); `key` is the config key
/// that named it (in the messages of an unreadable file or an unknown extension). Returns the
/// file's name as shown in messages and the mesh.
pub fn read_mesh_file(key: &str, path: &std::path::Path) -> Result<(String, Mesh), InputError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(key, format!("cannot read `{name}`: {e}")))?;
    let mesh = if name.ends_with(".msh") {
        read_gmsh(&text, &name)?
    } else if name.ends_with(".vtu") {
        read_vtu(&text, &name)?
    } else if name.ends_with(".k") || name.ends_with(".key") || name.ends_with(".dyn") {
        read_lsdyna(&text, &name)?
    } else {
        return Err(InputError::new(
            key,
            format!(
                "`{name}`: expected a Gmsh `.msh`, VTK `.vtu` or LS-DYNA `.k`/`.key`/`.dyn` file"
            ),
        ));
    };
    mesh.check().map_err(|r| InputError::new(name.clone(), r))?;
    Ok((name, mesh))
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
