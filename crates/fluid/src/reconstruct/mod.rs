//! Reconstruction: piecewise-linear (MUSCL) face states of the primitive variables.
//!
//! [`plm`] forms the limited slopes of the cells ([`slope_row`]) and, from the cell values
//! and slopes, the left and right states of a row of faces ([`PlmFaces`]), which the
//! Riemann solvers ([`crate::rsolvers`]) take through [`FaceStates`]: a reconstruction is
//! anything that gives the states of face `i`, so replacing it does not touch the solvers.
//! [`limiters`] holds the slope limiters, one file each, behind one trait
//! ([`SlopeLimiter`]) and one registry (see there for adding a limiter).
//!
//! The states are produced per face inside the solvers' row loop rather than written to
//! rows `wl`, `wr` first (as Athena++ does): storing and re-reading them took 1.9 % more
//! instructions in the fused kernel (the blast benchmark at 32^3 under cachegrind,
//! 2026-12-22).

pub mod limiters;
pub mod plm;

pub use limiters::{slope_row, Limiter, SlopeLimiter};
pub use plm::PlmFaces;

use crate::NVAR;

/// The left and right states of a row of faces (primitive, local frame, velocities relative
/// to the grid; see [`crate::rsolvers`]), as a reconstruction produces them.
pub trait FaceStates: Copy {
    /// The same row restricted to its first `n` faces (lets the row loops drop their bounds
    /// checks).
    fn first(self, n: usize) -> Self;
    /// `(wl, wr)` of face `i`.
    fn at(&self, i: usize) -> ([f64; NVAR], [f64; NVAR]);
}
