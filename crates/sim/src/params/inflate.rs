//! Config section `inflate`.

use paradyn_core::error::check;
use paradyn_core::InputError;
use serde::{Deserialize, Serialize};

use super::PayloadMode;

/// Which shape the canopy starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartShape {
    /// The folded cone of the mesh generator (the paper's initial state).
    #[default]
    Folded,
    /// The inflated design shape.
    Inflated,
}

/// Config section `inflate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InflateParams {
    /// Descent speed at line stretch, m/s (vertical). Default 30 (paper-notes.md).
    pub speed_mps: f64,
    /// Altitude of O at line stretch, m. Default 950.
    pub altitude_m: f64,
    /// How O moves: `free` (point-mass payload) or `fixed` (constant velocity). Default free.
    pub payload: PayloadMode,
    /// Starting shape. Default folded.
    pub start: StartShape,
    /// Simulated time, s. Default 1.2.
    pub t_end_s: f64,
    /// Largest coupled step, s (the fluid's CFL step is usually smaller). Default 1e-3.
    pub dt_max_s: f64,
}

impl Default for InflateParams {
    fn default() -> Self {
        Self {
            speed_mps: 30.0,
            altitude_m: 950.0,
            payload: PayloadMode::Free,
            start: StartShape::Folded,
            t_end_s: 1.2,
            dt_max_s: 1e-3,
        }
    }
}

impl InflateParams {
    /// Check every key; errors name `inflate.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("inflate");
        check::in_range("speed_mps", self.speed_mps, 0.1, 150.0).map_err(w)?;
        check::in_range("altitude_m", self.altitude_m, 0.0, 30_000.0).map_err(w)?;
        check::in_range("t_end_s", self.t_end_s, 1e-4, 60.0).map_err(w)?;
        check::in_range("dt_max_s", self.dt_max_s, 1e-7, 0.1).map_err(w)?;
        Ok(())
    }
}
