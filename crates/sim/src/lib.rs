//! paradyn-sim: the integration loop and the scenarios behind each command (drop, fluid,
//! mesh, stability, ...). It composes the physics crates and writes through `record`; it never
//! parses command lines and never prints: progress and messages go through [`RunContext`].

pub mod api;
pub mod checkpoint;
pub mod config;
pub mod context;

pub use config::{ConfigSource, Loaded, Validate};
pub use context::{Progress, RunContext, SimError};
pub mod scenario;
pub use scenario::Scenario;
pub mod drop;
pub mod setup;
pub use setup::Config;
pub mod coeffs_body;
pub mod coeffs_cmd;
pub mod fluid_cmd;
pub mod fsi;
pub mod fsi_out;
pub mod inflate_cmd;
pub mod mesh_cmd;
pub mod planning_cmd;
pub mod scene;
pub mod stability_cmd;
