//! The configuration: every section any command reads, each with the paper's case as its
//! default, and the checks on it. Commands and the input assembly ([`crate::setup`]) read these
//! types; this module imports no command.

use paradyn_canopy::{CanopyParams, LineParams};
use paradyn_core::InputError;
use paradyn_flight::{FlightParams, PayloadParams, WindParams};
use serde::{Deserialize, Serialize};

use crate::Validate;

pub mod coeffs;
pub mod drop;
pub mod fluid;
pub mod fsi;
pub mod inflate;
pub mod limits;

pub use coeffs::{BodyParams, CoeffsHold, CoeffsParams, CoeffsStart};
pub use drop::DropParams;
pub use fluid::{FluidConfig, FluidOutput};
pub use fsi::{FsiParams, PayloadMode};
pub use inflate::{InflateParams, StartShape};

/// The whole configuration. Sections a command does not use are ignored by it but still
/// validated, so one scenario file serves every command.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Canopy geometry, materials and mesh resolution.
    pub canopy: CanopyParams,
    /// Suspension lines.
    pub lines: LineParams,
    /// Rigid payload.
    pub payload: PayloadParams,
    /// Flight model: initial state, tables, integrator, deployment, inflation, apparent mass.
    pub flight: FlightParams,
    /// Wind.
    pub wind: WindParams,
    /// Record throttling and plots.
    pub output: OutputParams,
    /// `paradyn mesh` options.
    pub mesh: MeshCommandParams,
    /// `paradyn stability`: gusts, boresight, Jacobian steps.
    pub stability: paradyn_stability::StabilityParams,
    /// `paradyn carp`: target, release altitude, aircraft track.
    pub carp: paradyn_planning::CarpParams,
    /// `paradyn dispersion`: runs, seed, input distributions.
    pub dispersion: paradyn_planning::DispersionParams,
    /// Coupled (FSI) runs: the fluid box, its solver, the coupling.
    pub fsi: FsiParams,
    /// `paradyn inflate`: line-stretch state, payload mode, duration.
    pub inflate: InflateParams,
    /// `paradyn coeffs`: angles of attack, speed, averaging window.
    pub coeffs: CoeffsParams,
    /// `paradyn drop`: the opening model.
    pub drop: DropParams,
}

/// Config section `mesh` (the `paradyn mesh` command).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshCommandParams {
    /// Import this Gmsh `.msh` v4 or LS-DYNA keyword (`.k`) mesh instead of generating the DGB;
    /// relative to the config file. Default: none.
    pub import_file: Option<String>,
}

/// Config section `output`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputParams {
    /// Write PNG plots. Default true.
    pub plots: bool,
    /// Record every n-th flight sample to MCAP (`flight.sample_dt_s` sets the sample rate).
    /// Default 1.
    pub mcap_every: u32,
    /// Checkpoint interval of a `drop`, simulated seconds (`checkpoint.bin`, for
    /// `paradyn resume`); 0 writes checkpoints only on SIGINT, SIGTERM, SIGHUP and
    /// `--stop-after`. Default 30.
    pub checkpoint_interval_s: f64,
    /// Also a checkpoint after this much wall-clock time, s, in a coupled drop's coupled phase
    /// (minutes to hours per simulated second); 0: none. Default 600. Checkpoints never change
    /// the numbers, so the run stays deterministic.
    pub checkpoint_wall_interval_s: f64,
    /// Release time of a `drop`, RFC 3339 UTC (`2026-12-21T12:00:00Z`): the MCAP record's
    /// clock, so Foxglove shows real times. Default: the wall-clock time the run started (a
    /// resumed run keeps its record's).
    pub release_time_utc: Option<String>,
    /// Geodetic position of the world origin (`{ lat_deg, lon_deg, height_m }`): a `drop`
    /// then writes `/gps` (`foxglove.LocationFix`) for Foxglove's Map panel and
    /// `trajectory.kml`. Default none.
    pub geodetic_origin: Option<paradyn_planning::GeodeticOrigin>,
}

impl OutputParams {
    /// `release_time_utc` as seconds since the Unix epoch, if given.
    pub fn release_time_s(&self) -> Result<Option<u64>, InputError> {
        self.release_time_utc
            .as_deref()
            .map(paradyn_record::rundir::parse_rfc3339_utc)
            .transpose()
            .map_err(|e| InputError::new("output.release_time_utc", e))
    }
}

impl Default for OutputParams {
    fn default() -> Self {
        Self {
            plots: true,
            mcap_every: 1,
            checkpoint_interval_s: 30.0,
            checkpoint_wall_interval_s: 600.0,
            release_time_utc: None,
            geodetic_origin: None,
        }
    }
}

impl Validate for Config {
    fn validate(&self) -> Result<(), InputError> {
        self.canopy.validate()?;
        self.lines.validate()?;
        self.payload.validate()?;
        self.flight.validate()?;
        self.wind.validate()?;
        self.output.release_time_s()?;
        if let Some(o) = &self.output.geodetic_origin {
            o.validate().map_err(|e| e.within("output"))?;
        }
        if self.output.mcap_every == 0 {
            return Err(InputError::new("output.mcap_every", "must be at least 1"));
        }
        let ci = self.output.checkpoint_interval_s;
        if !(ci == 0.0 || (1e-3..=1e6).contains(&ci)) {
            return Err(InputError::new(
                "output.checkpoint_interval_s",
                format!(
                    "must be 0 (only on a stop) or within [0.001, 1e6] s, got {}",
                    paradyn_core::error::check::num(ci)
                ),
            ));
        }
        let cw = self.output.checkpoint_wall_interval_s;
        if !(cw == 0.0 || (1.0..=1e6).contains(&cw)) {
            return Err(InputError::new(
                "output.checkpoint_wall_interval_s",
                format!(
                    "must be 0 (none) or within [1, 1e6] s, got {}",
                    paradyn_core::error::check::num(cw)
                ),
            ));
        }
        self.fsi.validate()?;
        self.inflate.validate()?;
        self.coeffs.validate()?;
        self.drop.validate()?;
        // The analysis sections are checked here too, whichever command runs, so one
        // scenario file is either valid for every command or refused by each (issue 13).
        self.stability.validate()?;
        self.carp.validate()?;
        self.dispersion.validate()?;
        Ok(())
    }
}
