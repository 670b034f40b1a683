//! What a step reports: the first faulty cell, extremes and the CFL number.

use crate::NVAR;
use serde::{Deserialize, Serialize};

/// What went wrong in a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellFault {
    /// A conserved value is NaN or infinite.
    NonFinite,
    /// Density <= 0.
    NegativeDensity,
    /// Pressure <= 0.
    NegativePressure,
}

/// The first faulty cell (lowest flat index) after a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CellProblem {
    /// Flat interior index.
    pub cell: usize,
    /// `(i, j, k)`.
    pub ijk: [usize; 3],
    /// Kind of fault.
    pub fault: CellFault,
    /// Density there, kg/m^3.
    pub rho: f64,
    /// Pressure there, Pa.
    pub p: f64,
}

/// What a step reports instead of failing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Step size used, s.
    pub dt_s: f64,
    /// CFL number of this step (sum over axes, from the state at its start).
    pub cfl: f64,
    /// `cfl` exceeded the configured `fluid.cfl` (by more than 1e-9 relative).
    pub cfl_violation: bool,
    /// First faulty cell after the step, if any.
    pub problem: Option<CellProblem>,
    /// Number of faulty cells after the step.
    pub bad_cells: usize,
    /// Minimum density after the step, kg/m^3.
    pub min_rho: f64,
    /// Minimum pressure after the step, Pa.
    pub min_p: f64,
}

impl StepReport {
    /// No fault and no CFL violation.
    pub fn ok(&self) -> bool {
        self.problem.is_none() && !self.cfl_violation
    }
}

/// What the per-slab passes report, combined in slab order.
#[derive(Debug, Clone, Copy)]
pub(super) struct SlabStats {
    /// Largest signal rate `sum_d (|v_d - w_d| + c) / dx_d` (primitives pass only).
    pub(super) max_rate: f64,
    /// Minimum density (checks pass only).
    pub(super) min_rho: f64,
    /// Minimum pressure (checks pass only).
    pub(super) min_p: f64,
    /// Number of faulty cells (checks pass only).
    pub(super) bad: usize,
    /// The first faulty cell: `(flat index, fault, rho, p)` (checks pass only).
    pub(super) first: Option<(usize, CellFault, f64, f64)>,
    /// Volume integrals of the conserved variables over the slab (checks pass only).
    pub(super) sums: [f64; NVAR],
}

impl Default for SlabStats {
    fn default() -> Self {
        Self {
            max_rate: 0.0,
            min_rho: f64::INFINITY,
            min_p: f64::INFINITY,
            bad: 0,
            first: None,
            sums: [0.0; NVAR],
        }
    }
}
