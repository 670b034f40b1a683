//! Structural solver knobs (`canopy.solver`): read by [`crate::fem::Structure::new`] and
//! embedded in [`crate::CanopyParams`], a module of their own so that neither the solver nor the
//! canopy configuration depends on the other.

use paradyn_core::error::check;
use paradyn_core::InputResult;
use serde::{Deserialize, Serialize};

/// Solver knobs (`canopy.solver`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverParams {
    /// Fraction of the stable step used. Default 0.9.
    pub dt_safety: f64,
    /// Subcycle the fast cables (suspension lines). Default true.
    pub subcycle_lines: bool,
    /// Tension-field wrinkling: the fabric law relaxed so that it carries no compression
    /// (taut, wrinkled or slack; [`crate::material::wrinkling`]). Default true.
    pub wrinkling: bool,
    /// Mass-proportional damping a, 1/s (force -a m v). Default 0.
    pub mass_damping_per_s: f64,
    /// Mass scaling target step, s; none (default) disables mass scaling.
    pub mass_scaling_dt_s: Option<f64>,
}

impl Default for SolverParams {
    fn default() -> Self {
        Self {
            dt_safety: 0.9,
            subcycle_lines: true,
            wrinkling: true,
            mass_damping_per_s: 0.0,
            mass_scaling_dt_s: None,
        }
    }
}

impl SolverParams {
    /// Validate; keys are relative.
    pub fn validate(&self) -> InputResult {
        check::in_range("dt_safety", self.dt_safety, 1e-3, 1.0)?;
        check::non_negative("mass_damping_per_s", self.mass_damping_per_s)?;
        if let Some(t) = self.mass_scaling_dt_s {
            check::positive("mass_scaling_dt_s", t)?;
        }
        Ok(())
    }
}
