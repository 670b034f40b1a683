//! `paradyn mesh`: the DGB canopy's three shapes (stress-free reference, inflated design,
//! folded cone) as VTK `.vtu` and Gmsh `.msh` v4.1, with counts, areas and the geometric
//! porosity; or, with `mesh.import_file`, an imported Gmsh / VTK / LS-DYNA mesh checked and
//! converted.

use paradyn_canopy::io::write_gmsh;
use paradyn_canopy::{CanopyMesh, Mesh};
use paradyn_core::InputError;
use serde::Serialize;

use crate::params::Config;
use crate::snapshots::mesh_vtu;
use crate::setup::{payload_mesh, read_mesh_file};
use crate::{Loaded, RunContext, Scenario, SimError};

/// `summary.json` of `paradyn mesh` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct MeshSummary {
    /// `generated`, or the imported file's name.
    pub source: String,
    /// Nodes.
    pub nodes: usize,
    /// Triangles.
    pub triangles: usize,
    /// Two-node elements (lines and tapes).
    pub segments: usize,
    /// Membrane area of the mesh as written, m^2.
    pub cloth_area_m2: f64,
    /// The generated DGB's figures (none for an imported mesh).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub generated: Option<GeneratedMesh>,
}

/// The figures of a generated DGB mesh.
#[derive(Debug, Clone, Serialize)]
pub struct GeneratedMesh {
    /// Line elements.
    pub line_elements: usize,
    /// Tape elements.
    pub tape_elements: usize,
    /// Nominal area S0, m^2.
    pub nominal_area_m2: f64,
    /// Disk area, m^2.
    pub disk_area_m2: f64,
    /// Band area, m^2.
    pub band_area_m2: f64,
    /// Vent area, m^2.
    pub vent_area_m2: f64,
    /// Gap area, m^2.
    pub gap_area_m2: f64,
    /// Geometric porosity of the mesh (open area over total).
    pub geometric_porosity: f64,
    /// Geometric porosity by the design formula.
    pub geometric_porosity_formula: f64,
    /// Suspension line length, m.
    pub line_length_m: f64,
    /// Canopy mass, kg.
    pub canopy_mass_kg: f64,
    /// Lines mass, kg.
    pub lines_mass_kg: f64,
    /// Triangles of the payload's surface mesh.
    pub payload_triangles: usize,
}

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

impl Scenario for MeshScenario {
    const NAME: &'static str = "mesh";
    const ABOUT: &'static str =
        "Generate the DGB canopy meshes (reference, inflated, folded) as VTK and Gmsh.";
    type Summary = MeshSummary;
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
    ) -> Result<MeshSummary, SimError> {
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
                        &mesh_vtu(&format!("{name}.vtu"), &cm.mesh, shape, &[], &[])?,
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
                    &mesh_vtu("payload.vtu", &payload, &payload.nodes, &[], &[])?,
                )?;
                write(ctx, "payload.msh", &write_gmsh(&payload))?;
                let s = cm.summary(canopy.nominal_area_m2());
                MeshSummary {
                    source: "generated".into(),
                    nodes: s.nodes,
                    triangles: s.triangles,
                    segments: s.segments,
                    cloth_area_m2: cm.mesh.area(&cm.mesh.nodes, None),
                    generated: Some(GeneratedMesh {
                        line_elements: s.line_elements,
                        tape_elements: s.tape_elements,
                        nominal_area_m2: canopy.nominal_area_m2(),
                        disk_area_m2: s.disk_area_m2,
                        band_area_m2: s.band_area_m2,
                        vent_area_m2: s.vent_area_m2,
                        gap_area_m2: s.gap_area_m2,
                        geometric_porosity: s.geometric_porosity,
                        geometric_porosity_formula: canopy.geometric_porosity(),
                        line_length_m: s.line_length_m,
                        canopy_mass_kg: canopy.canopy_mass_kg(),
                        lines_mass_kg: loaded.config.lines.lines_mass_kg(canopy),
                        payload_triangles: payload.triangles.len(),
                    }),
                }
            }
            MeshJob::Imported(name, mesh) => {
                write(
                    ctx,
                    "imported.vtu",
                    &mesh_vtu("imported.vtu", &mesh, &mesh.nodes, &[], &[])?,
                )?;
                write(ctx, "imported.msh", &write_gmsh(&mesh))?;
                MeshSummary {
                    source: name,
                    nodes: mesh.nodes.len(),
                    triangles: mesh.triangles.len(),
                    segments: mesh.segments.len(),
                    cloth_area_m2: mesh.area(&mesh.nodes, None),
                    generated: None,
                }
            }
        };
        ctx.write_json("summary.json", &summary)?;
        Ok(summary)
    }

    fn describe(s: &MeshSummary) -> String {
        let mut out = format!(
            "mesh ({}): {} nodes, {} triangles, {} two-node elements",
            s.source, s.nodes, s.triangles, s.segments
        );
        if let Some(g) = &s.generated {
            out += &format!(
                " ({} line, {} tape)\nnominal area S0 {:.3} m2, cloth {:.3} m2, geometric porosity {:.2} % (formula {:.2} %), line length {:.3} m",
                g.line_elements,
                g.tape_elements,
                g.nominal_area_m2,
                s.cloth_area_m2,
                100.0 * g.geometric_porosity,
                100.0 * g.geometric_porosity_formula,
                g.line_length_m,
            );
        }
        out
    }
}
