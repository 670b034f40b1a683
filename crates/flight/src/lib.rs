//! paradyn-flight: atmosphere (US76), wind (constant, shear, profile, 1-cosine gust, Dryden
//! turbulence), aerodynamic coefficient tables, and the 9DOF parachute-payload model of the
//! source paper (sec. 3.1, re-derived) with its integrators.
//!
//! Architecture Invariant: depends only on paradyn-core and numeric crates; no file or
//! terminal I/O (tables and profiles are parsed from text the caller has read).
//!
//! Quick start: [`run_default_drop`] flies the paper's case from 1000 m to landing.

pub mod atmosphere;
pub mod deploy;
pub mod integrate;
pub mod linear;
pub mod loads;
pub mod model;
pub mod opening;
pub mod params;
pub mod sounding;
pub mod tables;
pub mod wind;

pub use deploy::DeploymentReport;
pub use integrate::{
    simulate, simulate_from, simulate_resumed, simulate_with, step, Control, Integration, Outcome,
    RunSettings, Sample, StepReport, StopReason,
};
pub use loads::{AeroInput, BodyLoads, LoadModel, NoLoads, TableLoads};
pub use model::{AirDensity, Diagnostics, Model, State};
pub use params::{Fidelity, FlightParams, ParachuteBody, PayloadParams};
pub use sounding::{Sounding, SoundingAtmosphere, SoundingFormat};
pub use tables::{CanopyTable, PayloadTable};
pub use wind::{parse_wind_profile_csv, WindField, WindParams, WindProfile};

/// The inputs of the paper's default case from built-in defaults (tables compiled in): the
/// table loads, payload, flight section and parachute body that [`default_model`] assembles.
pub fn default_inputs() -> (TableLoads, PayloadParams, FlightParams, ParachuteBody) {
    let flight = FlightParams::default();
    let payload = PayloadParams::default();
    let body = ParachuteBody::paper_default();
    let loads = TableLoads::new(
        CanopyTable::paper_default(),
        PayloadTable::paper_default(),
        &body,
        &payload,
        &flight,
    );
    (loads, payload, flight, body)
}

/// The paper's default case, assembled from built-in defaults (tables compiled in).
pub fn default_model() -> (Model<TableLoads>, FlightParams) {
    let (loads, payload, flight, body) = default_inputs();
    let wind = WindField::new(&WindParams::default(), None, flight.max_time_s);
    (Model::new(loads, wind, &payload, &flight, &body), flight)
}

/// Fly the paper's default drop (1000 m, release at rest, still air) to landing.
pub fn run_default_drop() -> Outcome {
    let (model, flight) = default_model();
    simulate(&model, &flight, |_| Control::Continue)
}
