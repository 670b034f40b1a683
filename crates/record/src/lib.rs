//! paradyn-record: everything in paradyn that writes files.
//!
//! Architecture invariant: this is the only crate that writes files. The physics crates hand
//! it plain data (slices, serde structs); it never depends on them.
//!
//! Modules:
//! - [`mcap`]: the run record `run.mcap` (JSON channels with JSON Schema, Foxglove well-known
//!   types, config as metadata), its reader for `paradyn inspect`, and CSV export of a topic;
//! - [`csv`]: small CSV tables with round-trip float formatting;
//! - [`plot`]: PNG line and scatter plots with an embedded font (no system fonts needed);
//! - [`vtk`]: VTK XML ImageData / UnstructuredGrid files and `.pvd` time series;
//! - [`checkpoint`]: bincode checkpoints with a magic header and a format version;
//! - [`kml`]: KML for Google Earth from a GeoJSON FeatureCollection;
//! - [`report`]: the one-page HTML report of a run;
//! - [`rundir`]: the run output directory, atomic JSON/text writes, UTC timestamps.

pub mod checkpoint;
pub mod csv;
mod error;
pub mod kml;
pub mod mcap;
pub mod plot;
pub mod report;
pub mod rundir;
pub mod vtk;

pub use error::{Error, Result};
