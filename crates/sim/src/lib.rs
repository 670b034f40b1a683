//! paradyn-sim: the integration loop and the scenarios behind each command (drop, fluid,
//! mesh, stability, ...). It composes the physics crates and writes through `record`; it never
//! parses command lines and never prints: progress and messages go through [`RunContext`].
//!
//! Layout (docs/architecture.md, "Adding a command"):
//! - [`params`]: the configuration types, one file per command section; imports no command;
//! - [`setup`]: the inputs read from the configuration (tables, soundings, meshes);
//! - [`commands`]: one file (or folder) per command and the one registry of them; a command
//!   module imports no other command module (tests/architecture.rs);
//! - shared machinery the commands use: [`fsi`] and [`fsi_loop`] (the coupled system and its
//!   time loop), [`fsi_out`] and [`flight_out`] (their records), [`snapshots`], [`scene`],
//!   [`checkpoint`], [`recorder`] (the MCAP record's open / log / finish sequence).

pub mod api;
pub mod checkpoint;
pub mod commands;
pub mod config;
pub mod context;
pub mod flight_out;
pub mod fsi;
pub mod fsi_loop;
pub mod fsi_out;
pub mod params;
pub mod recorder;
pub mod scenario;
pub mod scene;
pub mod setup;
pub mod snapshots;

pub use config::{ConfigSource, Loaded, Validate};
pub use context::{Progress, RunContext, SimError};
pub use params::Config;
pub use scenario::Scenario;
