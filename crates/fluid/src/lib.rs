//! paradyn-fluid: the ALE Eulerian finite-volume air solver of paradyn.
//!
//! A 3D structured grid of hexahedral cells (uniform, optionally stretched towards the far
//! field) translating with a prescribed uniform velocity `w(t)` that follows the parachute
//! joint; ideal-gas compressible Euler equations (optionally laminar Navier-Stokes) in
//! finite-volume form, second-order MUSCL-Hancock with van Leer limited primitive slopes and
//! an HLLC flux (optional Thornber low-Mach correction). See [`hydro`] for the scheme.
//!
//! Layout (Athena++-like): [`params`] the `[fluid]` section, [`grid`] geometry, [`state`]
//! conserved state / sources / diagnostics, [`reconstruct`] limited slopes and the left/right
//! face states (one file per slope limiter in [`reconstruct::limiters`]), [`rsolvers`] one
//! file per Riemann solver taking those states, [`bvals`] ghost cells, [`hydro`] the stepper
//! (one file per pass: primitives, predictor, positivity, fused flux kernel, viscosity, final
//! sources and checks, AVX2 dispatch, sampling), [`walls`] embedded walls, [`sponge`] the
//! absorbing layer, [`problems`] verification setups and the driver, [`output`] flat arrays
//! for the record crate. Variables are indexed by name: [`IDN`], [`IM1`]..[`IM3`], [`IEN`]
//! (conserved) and [`IDN`], [`IVX`]..[`IVZ`], [`IPR`] (primitive).
//!
//! # Extending
//! Adding a Riemann solver, say Roe's: write `src/rsolvers/roe.rs` with
//! `pub struct Roe;` and `impl RiemannFlux for Roe { fn flux(gamma, l, r) -> [f64; NVAR] }`
//! (the flux through one face from its left and right primitive states in the face's frame;
//! [`rsolvers::RiemannFlux`]), then add one line (under its doc comment) to the
//! `riemann_solvers!` registry in `src/rsolvers/mod.rs`:
//! ```text
//!     /// Roe (1981) with the Harten entropy fix.
//!     Roe => roe::Roe,
//! ```
//! That declares the module, adds `RiemannSolver::Roe` (config: `riemann_solver = "roe"`)
//! and its dispatch; the row loop, the low-Mach correction and the grid-velocity transform
//! are shared and the solver never sees the reconstruction.
//!
//! Adding a slope limiter, say superbee: write `src/reconstruct/limiters/superbee.rs` with
//! `pub struct Superbee;` and `impl SlopeLimiter for Superbee { fn slope(a, b) -> f64 }`
//! (`phi(a, b)` of the backward and forward differences, written with selects so the row
//! loops vectorise; [`reconstruct::SlopeLimiter`]), then add one line (under its doc comment)
//! to the `limiters!` registry in `src/reconstruct/limiters/mod.rs`:
//! ```text
//!     /// Roe's superbee: the least dissipative TVD limiter.
//!     Superbee => superbee::Superbee,
//! ```
//! That declares the module, adds `Limiter::Superbee` (config: `limiter = "superbee"`) and
//! its dispatch in [`reconstruct::slope_row`].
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
