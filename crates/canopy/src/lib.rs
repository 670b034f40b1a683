//! paradyn-canopy: disk-gap-band canopy geometry and meshes, and the explicit membrane + cable
//! finite-element structure that the FSI coupling drives.
//!
//! - [`geometry`]: the `canopy` and `lines` config sections, analytic areas, masses and mass
//!   properties of the DGB (what the 9DOF model needs); [`frame`]: the mesh-to-body frame map;
//! - [`material`]: the membrane laws behind one trait ([`material::MembraneMaterial`]) with
//!   their wrinkling, liner and damping layers, and the tension-only cable law; [`solver`]: the
//!   solver knobs (`canopy.solver`);
//! - [`mesh`]: the generic triangle + two-node [`Mesh`] and the generated DGB [`CanopyMesh`]
//!   (reference, inflated and folded shapes; node sets; part ids; summary);
//! - [`fem`]: the explicit structure ([`Structure`], [`State`], [`Workspace`], [`Loads`],
//!   [`StepInput`] -> [`StepReport`]): CST fabric membranes with wrinkling, tension-only cables,
//!   lumped masses, central differences, subcycled lines, deterministic rayon assembly (the
//!   DGB's from its configuration: [`Structure::dgb`]);
//! - [`body`]: closed rigid-body surfaces (the cylinder-and-cone payload, a box);
//! - [`io`]: Gmsh `.msh` 4.x, LS-DYNA keyword and ASCII VTK `.vtu` readers (`&str` in,
//!   `source:line` errors out), Gmsh, LS-DYNA and VTK `.vtu` writers (return `String`).
//!
//! A typical use: `CanopyParams::validate`, `CanopyMesh::generate`, `Structure::dgb`,
//! `State::placed(&mesh.folded, ..)`, `Structure::start`, then per coupled step fill [`Loads`]
//! and call [`Structure::step`] with the payload's attachment motion.
//!
//! Architecture Invariant: this crate depends only on `paradyn-core` and numeric crates and does
//! no file or terminal I/O (parsers take `&str`, writers return `String`).

pub mod frame;
pub use frame::{body_to_mesh, mesh_to_body, mesh_to_body_matrix};
pub mod material;
pub use material::{FabricParams, TapeParams};
pub mod solver;
pub use solver::SolverParams;
pub mod geometry;
pub use geometry::{
    mass_properties, CanopyParams, LineParams, MassProperties, MeshParams, ParachuteMass,
};
pub mod mesh;
pub use mesh::{
    circular_membrane, icosphere, part, rectangle, triangle_cross, CanopyMesh, Mesh, MeshSummary,
    Shape,
};
pub mod fem;
pub use fem::{
    Loads, PartMaterial, PartMaterials, State, StepInput, StepReport, Structure, Workspace,
};
pub mod body;
mod dgb;
pub use body::{box_body, merged, payload_body, wrap_around_fins};
pub mod io;
pub use io::{read_gmsh, read_lsdyna, read_vtu, write_gmsh, write_lsdyna, MeshError};
