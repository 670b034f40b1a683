//! Config section `drop`.

use paradyn_core::InputError;
use serde::{Deserialize, Serialize};

/// Config section `drop`: the coupled phase of `flight.fidelity = "hybrid"` and `"fsi"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DropParams {
    /// `hybrid` hands over to the table model once the canopy's drag coefficient (on the
    /// airspeed of O) is statistically steady: its means over the last two windows of this
    /// length, both after the peak line force, differ by at most `handoff_tolerance` of it.
    /// Default 0.2 s.
    pub handoff_window_s: f64,
    /// See `handoff_window_s`. Default 0.03 (the flexible canopy's drag fluctuates by about
    /// 15 % from step to step).
    pub handoff_tolerance: f64,
    /// `hybrid`: the longest coupled phase, s; the table model takes over then, steady or
    /// not (`handoff_steady = false` in the summary). Default 3.
    pub max_coupled_s: f64,
}

impl Default for DropParams {
    fn default() -> Self {
        Self {
            handoff_window_s: 0.2,
            handoff_tolerance: 0.03,
            max_coupled_s: 3.0,
        }
    }
}

impl DropParams {
    /// Check every key; errors name `drop.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        use paradyn_core::error::check;
        let w = |e: InputError| e.within("drop");
        check::in_range("handoff_window_s", self.handoff_window_s, 1e-3, 10.0).map_err(w)?;
        check::in_range("handoff_tolerance", self.handoff_tolerance, 0.0, 1.0).map_err(w)?;
        check::in_range("max_coupled_s", self.max_coupled_s, 1e-3, 600.0).map_err(w)?;
        Ok(())
    }
}
