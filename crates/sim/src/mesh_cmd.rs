//! `paradyn mesh`: the DGB canopy's three shapes (stress-free reference, inflated design,
//! folded cone) as VTK `.vtu` and Gmsh `.msh` v4.1, with counts, areas and the geometric
//! porosity; or, with `mesh.import_file`, an imported Gmsh / VTK / LS-DYNA mesh checked and
//! converted.

use paradyn_canopy::io::{read_gmsh, read_lsdyna, read_vtu, write_gmsh, write_vtu};
use paradyn_canopy::{CanopyMesh, Mesh};
use paradyn_core::InputError;
use serde_json::json;

use crate::setup::Config;
use crate::{Loaded, RunContext, Scenario, SimError};

/// The mesh scenario.
pub struct MeshScenario;

/// What `prepare` produced: a generated canopy or an imported mesh.
pub enum MeshJob {
    /// The generated DGB.
    Generated(Box<CanopyMesh>),
    /// An imported mesh (file name, mesh).
    Imported(String, Mesh),
}

fn write(ctx: &RunContext, name: &str, text: &str) -> Result<(), SimError> {
    paradyn_record::rundir::write_atomic(&ctx.path(name), text.as_bytes())
        .map_err(|e| SimError::Output(e.to_string()))
}

/// The default payload's surface for `coeffs.body` (`meshes/payload.msh`): the `payload`
/// section's cylinder of `diameter_m` and `length_m` with a conical nose of a quarter of the
/// length (the solid that the default inertia is computed for), the nose towards -z, the
/// origin at the centre of mass (half the length from the nose, as the flight model places
/// it), 32 nodes around and 17 rings on the cylinder.
pub fn payload_mesh(p: &paradyn_flight::PayloadParams) -> Mesh {
    paradyn_canopy::payload_body(
        p.length_m,
        p.diameter_m,
        0.25 * p.length_m,
        0.5 * p.length_m,
        32,
        17,
    )
}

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

impl Scenario for MeshScenario {
    type Config = Config;
    type Prepared = MeshJob;

    fn prepare(loaded: &Loaded<Config>) -> Result<MeshJob, InputError> {
        let c = &loaded.config;
        match &c.mesh.import_file {
            None => Ok(MeshJob::Generated(Box::new(CanopyMesh::generate(
                &c.canopy, &c.lines,
            )))),
            Some(f) => {
                let (name, mesh) = read_mesh_file("mesh.import_file", &loaded.resolve(f))?;
                Ok(MeshJob::Imported(name, mesh))
            }
        }
    }

    fn run(
        job: MeshJob,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<serde_json::Value, SimError> {
        let canopy = &loaded.config.canopy;
        let summary = match job {
            MeshJob::Generated(cm) => {
                for (name, shape) in [
                    ("reference", &cm.mesh.nodes),
                    ("inflated", &cm.inflated),
                    ("folded", &cm.folded),
                ] {
                    write(
                        ctx,
                        &format!("{name}.vtu"),
                        &write_vtu(&cm.mesh, shape, &[], &[]),
                    )?;
                    write(
                        ctx,
                        &format!("{name}.msh"),
                        &write_gmsh(&cm.with_shape(shape)),
                    )?;
                }
                let payload = payload_mesh(&loaded.config.payload);
                write(
                    ctx,
                    "payload.vtu",
                    &write_vtu(&payload, &payload.nodes, &[], &[]),
                )?;
                write(ctx, "payload.msh", &write_gmsh(&payload))?;
                let s = cm.summary(canopy.nominal_area_m2());
                json!({
                    "source": "generated",
                    "nodes": s.nodes,
                    "triangles": s.triangles,
                    "segments": s.segments,
                    "line_elements": s.line_elements,
                    "tape_elements": s.tape_elements,
                    "nominal_area_m2": canopy.nominal_area_m2(),
                    "disk_area_m2": s.disk_area_m2,
                    "band_area_m2": s.band_area_m2,
                    "cloth_area_m2": cm.mesh.area(&cm.mesh.nodes, None),
                    "vent_area_m2": s.vent_area_m2,
                    "gap_area_m2": s.gap_area_m2,
                    "geometric_porosity": s.geometric_porosity,
                    "geometric_porosity_formula": canopy.geometric_porosity(),
                    "line_length_m": s.line_length_m,
                    "canopy_mass_kg": canopy.canopy_mass_kg(),
                    "lines_mass_kg": loaded.config.lines.lines_mass_kg(canopy),
                    "payload_triangles": payload.triangles.len(),
                })
            }
            MeshJob::Imported(name, mesh) => {
                write(
                    ctx,
                    "imported.vtu",
                    &write_vtu(&mesh, &mesh.nodes, &[], &[]),
                )?;
                write(ctx, "imported.msh", &write_gmsh(&mesh))?;
                json!({
                    "source": name,
                    "nodes": mesh.nodes.len(),
                    "triangles": mesh.triangles.len(),
                    "segments": mesh.segments.len(),
                    "cloth_area_m2": mesh.area(&mesh.nodes, None),
                })
            }
        };
        ctx.write_json("summary.json", &summary)?;
        Ok(summary)
    }

    fn describe(s: &serde_json::Value) -> String {
        let mut out = format!(
            "mesh ({}): {} nodes, {} triangles, {} two-node elements",
            s["source"].as_str().unwrap_or("?"),
            s["nodes"],
            s["triangles"],
            s["segments"]
        );
        if s["source"] == "generated" {
            out += &format!(
                " ({} line, {} tape)\nnominal area S0 {:.3} m2, cloth {:.3} m2, geometric porosity {:.2} % (formula {:.2} %), line length {:.3} m",
                s["line_elements"],
                s["tape_elements"],
                s["nominal_area_m2"].as_f64().unwrap_or(f64::NAN),
                s["cloth_area_m2"].as_f64().unwrap_or(f64::NAN),
                100.0 * s["geometric_porosity"].as_f64().unwrap_or(f64::NAN),
                100.0 * s["geometric_porosity_formula"].as_f64().unwrap_or(f64::NAN),
                s["line_length_m"].as_f64().unwrap_or(f64::NAN),
            );
        }
        out
    }
}
