//! paradyn-fluid: the ALE Eulerian finite-volume air solver of paradyn.
//!
//! A 3D structured grid of hexahedral cells (uniform, optionally stretched towards the far
//! field) translating with a prescribed uniform velocity `w(t)` that follows the parachute
//! joint; ideal-gas compressible Euler equations (optionally laminar Navier-Stokes) in
//! finite-volume form, second-order MUSCL-Hancock with van Leer limited primitive slopes and
//! an HLLC flux (optional Thornber low-Mach correction). See [`hydro`] for the scheme.
//!
//! Layout (Athena++-like): [`params`] the `[fluid]` section, [`grid`] geometry, [`state`]
//! conserved state / sources / diagnostics, [`reconstruct`] slopes, [`rsolvers`] one file per
//! Riemann solver, [`bvals`] ghost cells, [`hydro`] the stepper, [`problems`] verification
//! setups and the driver, [`output`] flat arrays for the record crate.
//!
//! Architecture Invariant: depends only on `paradyn-core` and numeric crates; no file or
//! terminal I/O.
//!
//! Quick use (the coupling's view):
//! ```
//! use paradyn_fluid::{Ambient, Fluid, Params};
//! let params = Params { cells: paradyn_fluid::Cells::Each([8, 8, 8]), ..Params::default() };
//! let mut fluid = Fluid::new(&params, Ambient::still(1.225, 101325.0), [0.0; 3]).unwrap();
//! let w = [0.0, 0.0, -5.0];
//! let dt = fluid.stable_dt(w);
//! fluid.sources_mut().clear();
//! let report = fluid.step(dt, w);
//! assert!(report.ok());
//! ```

// Index loops over several parallel structure-of-arrays slices read better than zipped
// iterators and vectorise the same.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, which must count as a fault.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bvals;
pub mod grid;
pub mod hydro;
pub mod output;
pub mod params;
pub mod problems;
pub mod reconstruct;
pub mod rsolvers;
pub mod sponge;
pub mod state;
mod util;
pub mod walls;

/// Number of conserved (and primitive) variables.
pub const NVAR: usize = 5;
/// Density.
pub const IDN: usize = 0;
/// Momentum density along x (primitive: velocity x).
pub const IM1: usize = 1;
/// Momentum density along y.
pub const IM2: usize = 2;
/// Momentum density along z.
pub const IM3: usize = 3;
/// Total energy density (primitive: pressure).
pub const IEN: usize = 4;
/// Primitive velocity x (same slot as [`IM1`]).
pub const IVX: usize = 1;
/// Primitive velocity y.
pub const IVY: usize = 2;
/// Primitive velocity z.
pub const IVZ: usize = 3;
/// Primitive pressure (same slot as [`IEN`]).
pub const IPR: usize = 4;

pub use grid::{Axis, Grid, NGHOST};
pub use hydro::{sample, sample_cells, trilinear_cells, CellFault, CellProblem, Fluid, StepReport};
pub use output::{cell_fields, CellFields};
pub use params::{
    Boundaries, Boundary, Cells, Integrator, Limiter, LowMachFix, Params, RiemannSolver, Stretch,
    Viscosity,
};
pub use problems::{
    lineout, run_problem, setup, Flow, Problem, ProblemAxis, ProblemConfig, RiemannState,
    RunReport, Setup,
};
pub use sponge::Sponge;
pub use state::{cons_to_prim, prim_to_cons, Ambient, Diagnostics, Sample, Sources, State};
pub use walls::{piston_pressure, Wall, WallFlux};
