//! Limits checked before a run: memory and snapshot output size (issue 13).

use paradyn_core::InputError;

/// Memory the machine has available now, bytes (`MemAvailable` of /proc/meminfo); `None`
/// where that is not readable.
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Most VTK snapshots one run may ask for (`output.vtk_snapshots`, `fsi.canopy_snapshots`,
/// `fsi.fluid_snapshots`).
pub const MAX_SNAPSHOTS: usize = 1000;

/// Bytes per cell of a fluid VTK snapshot, for estimates (measured 53 B on the coarse FSI
/// grid's `.vtr`), rounded up.
pub const SNAPSHOT_BYTES_PER_CELL: f64 = 56.0;

/// Largest estimated size of a run's fluid snapshots, bytes.
pub const MAX_SNAPSHOT_BYTES: f64 = 50e9;

/// Refuse more than [`MAX_SNAPSHOTS`] snapshots, or fluid snapshots of `cells` cells each
/// whose estimated total exceeds [`MAX_SNAPSHOT_BYTES`] (issue 13: an output that fills the
/// disk is refused before the run, naming `key` and the estimate).
pub fn check_snapshots(key: &str, count: usize, cells: Option<f64>) -> Result<(), InputError> {
    use paradyn_core::error::check::num;
    if count > MAX_SNAPSHOTS {
        return Err(InputError::new(
            key,
            format!("{count} snapshots; at most {MAX_SNAPSHOTS}"),
        ));
    }
    if let Some(cells) = cells {
        let bytes = count as f64 * cells * SNAPSHOT_BYTES_PER_CELL;
        if bytes > MAX_SNAPSHOT_BYTES {
            return Err(InputError::new(
                key,
                format!(
                    "{count} snapshots of {} cells would write about {} GB (at most {} GB)",
                    num(cells),
                    num((bytes / 1e9).round()),
                    num(MAX_SNAPSHOT_BYTES / 1e9)
                ),
            ));
        }
    }
    Ok(())
}

/// Refuse a run whose estimated memory `bytes` exceeds 90 % of what the machine has
/// available, naming `key` and both figures (issue 13: checked before anything is allocated
/// or the output directory exists).
pub fn check_memory(key: &str, bytes: u64) -> Result<(), InputError> {
    match available_memory_bytes() {
        Some(avail) if bytes as f64 > 0.9 * avail as f64 => Err(InputError::new(
            key,
            format!(
                "needs about {:.1} GB, more than the {:.1} GB this machine has available",
                bytes as f64 / 1e9,
                avail as f64 / 1e9
            ),
        )),
        _ => Ok(()),
    }
}
