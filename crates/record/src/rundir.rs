//! The run output directory: "Every run writes into DIR (default
//! `runs/<command>-<UTC timestamp>`)".
//!
//! [`RunDir::create`] accepts a directory that does not exist yet (it is created with its
//! parents), an existing empty directory, and an existing non-empty one: re-running into the
//! same `--out` overwrites the files the run writes and leaves the others alone. It fails
//! clearly if the path exists and is not a directory. Because the command-line contract wants
//! no partial output directory on bad input, [`RunDir::discard`] removes the directory again,
//! but only if this `RunDir` created it.

use crate::{Error, Result};
use serde::Serialize;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// Formats a time as a compact UTC timestamp `YYYYMMDDTHHMMSSZ` (ISO 8601 basic format).
/// Times before 1970 are clamped to the epoch.
pub fn utc_timestamp(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (y, m, d, hh, mm, ss) = utc_fields(secs);
    format!("{y:04}{m:02}{d:02}T{hh:02}{mm:02}{ss:02}Z")
}

/// Formats seconds since the Unix epoch as RFC 3339 UTC, `YYYY-MM-DDTHH:MM:SSZ`.
pub fn rfc3339_utc(secs: u64) -> String {
    let (y, m, d, hh, mm, ss) = utc_fields(secs);
    format!("{y:04}-{m:02}-{d:02}T{hh:02}:{mm:02}:{ss:02}Z")
}

/// Year, month, day, hour, minute, second (UTC) of seconds since the Unix epoch.
fn utc_fields(secs: u64) -> (i64, u32, u32, u64, u64, u64) {
    let (days, rem) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    (y, m, d, rem / 3600, rem % 3600 / 60, rem % 60)
}

/// Parses an RFC 3339 UTC time `YYYY-MM-DDTHH:MM:SSZ` (seconds since the Unix epoch; years
/// 1970 to 2105, whole seconds, `Z` or `+00:00`).
pub fn parse_rfc3339_utc(s: &str) -> Result<u64, String> {
    let bad = || format!("`{s}` is not an RFC 3339 UTC time like 2026-12-21T12:00:00Z");
    let t = s.trim();
    let body = t
        .strip_suffix('Z')
        .or_else(|| t.strip_suffix("+00:00"))
        .ok_or_else(bad)?;
    let (date, time) = body.split_once(['T', ' ']).ok_or_else(bad)?;
    let num = |v: &str, lo: i64, hi: i64| -> Result<i64, String> {
        let n: i64 = v.parse().map_err(|_| bad())?;
        if (lo..=hi).contains(&n) && !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()) {
            Ok(n)
        } else {
            Err(bad())
        }
    };
    let d: Vec<&str> = date.split('-').collect();
    let c: Vec<&str> = time.split(':').collect();
    if d.len() != 3 || c.len() != 3 {
        return Err(bad());
    }
    let (y, mo, da) = (num(d[0], 1970, 2105)?, num(d[1], 1, 12)?, num(d[2], 1, 31)?);
    let (h, mi, se) = (num(c[0], 0, 23)?, num(c[1], 0, 59)?, num(c[2], 0, 60)?);
    let days = days_from_civil(y, mo as u32, da as u32);
    if civil_from_days(days) != (y, mo as u32, da as u32) {
        return Err(format!("`{s}`: no such date"));
    }
    Ok((days * 86_400 + h * 3600 + mi * 60 + se) as u64)
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y.rem_euclid(400);
    let mp = i64::from(if m > 2 { m - 3 } else { m + 9 });
    let doy = (153 * mp + 2) / 5 + i64::from(d) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Proleptic Gregorian date from days since 1970-01-01 (H. Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
    let mp = (5 * doy + 2) / 153; // [0, 11]
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32; // [1, 31]
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32; // [1, 12]
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// The default output directory of `command` started at `t`: `runs/<command>-<timestamp>`.
pub fn default_dir(command: &str, t: SystemTime) -> PathBuf {
    PathBuf::from("runs").join(format!("{command}-{}", utc_timestamp(t)))
}

/// Writes `bytes` to `path` via a temporary file in the same directory and a rename, so
/// readers see either the old file or the complete new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::InvalidInput(format!("{}: not a file path", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = fs::File::create(&tmp).map_err(Error::io(&tmp))?;
        f.write_all(bytes).map_err(Error::io(&tmp))?;
        f.sync_data().map_err(Error::io(&tmp))?;
        fs::rename(&tmp, path).map_err(Error::io(path))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Where a streamed file (a CSV or MCAP written row by row) is written until it is complete:
/// `NAME.partial` beside `path`. Its writer renames it to `path` when it finishes, so a file
/// under its final name is always a whole one; a run killed outright leaves `NAME.partial`
/// (which `paradyn resume` reads).
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    path.with_file_name(name)
}

/// A run's output directory.
#[derive(Debug, Clone)]
pub struct RunDir {
    root: PathBuf,
    created: bool,
}

impl RunDir {
    /// Opens `dir` for writing, creating it (and its parents) if needed. See the module
    /// documentation for what is accepted.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self> {
        let root = dir.as_ref().to_path_buf();
        match fs::metadata(&root) {
            Ok(m) if m.is_dir() => Ok(RunDir {
                root,
                created: false,
            }),
            Ok(_) => Err(Error::Io {
                path: root,
                source: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "output path exists and is not a directory",
                ),
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                fs::create_dir_all(&root).map_err(Error::io(&root))?;
                Ok(RunDir {
                    root,
                    created: true,
                })
            }
            Err(e) => Err(Error::Io {
                path: root,
                source: e,
            }),
        }
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `DIR/name`.
    pub fn path(&self, name: impl AsRef<Path>) -> PathBuf {
        self.root.join(name)
    }

    /// True if [`create`](Self::create) made the directory (it did not exist before).
    pub fn created(&self) -> bool {
        self.created
    }

    /// Writes `value` as pretty JSON (with a final newline) to `DIR/name`, atomically.
    /// Non-finite floats become `null`.
    pub fn write_json<T: Serialize + ?Sized>(&self, name: &str, value: &T) -> Result<PathBuf> {
        let mut bytes = serde_json::to_vec_pretty(value)?;
        bytes.push(b'\n');
        let path = self.path(name);
        write_atomic(&path, &bytes)?;
        Ok(path)
    }

    /// Writes `text` to `DIR/name`, atomically.
    pub fn write_text(&self, name: &str, text: &str) -> Result<PathBuf> {
        let path = self.path(name);
        write_atomic(&path, text.as_bytes())?;
        Ok(path)
    }

    /// Creates the subdirectory `DIR/name` (e.g. `vtk`) and returns its path.
    pub fn subdir(&self, name: &str) -> Result<PathBuf> {
        let path = self.path(name);
        fs::create_dir_all(&path).map_err(Error::io(&path))?;
        Ok(path)
    }

    /// Removes the directory and everything in it if this `RunDir` created it (bad input
    /// detected after creation: the contract wants no partial output directory). A directory
    /// that existed before is left alone. Returns whether it removed anything.
    pub fn discard(self) -> Result<bool> {
        if !self.created {
            return Ok(false);
        }
        fs::remove_dir_all(&self.root).map_err(Error::io(&self.root))?;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn at(secs: u64) -> String {
        utc_timestamp(UNIX_EPOCH + Duration::from_secs(secs))
    }

    #[test]
    fn rfc3339_round_trips_and_refuses_malformed_times() {
        // 2026-12-21T12:00:00Z = 1_797_854_400 s (20808 days since 1970 plus 12 h).
        assert_eq!(parse_rfc3339_utc("2026-12-21T12:00:00Z"), Ok(1_797_854_400));
        assert_eq!(rfc3339_utc(1_797_854_400), "2026-12-21T12:00:00Z");
        assert_eq!(parse_rfc3339_utc("1970-01-01T00:00:00+00:00"), Ok(0));
        assert_eq!(parse_rfc3339_utc("2024-02-29T23:59:59Z"), Ok(1_709_251_199));
        for s in 0..2000u64 {
            let t = s * 86_399 * 24;
            assert_eq!(parse_rfc3339_utc(&rfc3339_utc(t)), Ok(t));
        }
        for bad in [
            "2026-12-21",
            "2026-12-21T12:00:00",
            "2026-13-01T00:00:00Z",
            "2025-02-29T00:00:00Z",
            "2026-12-21T24:00:00Z",
            "2026-12-21T12:00:00+01:00",
            "1969-12-31T23:59:59Z",
            "2026-1a-21T12:00:00Z",
        ] {
            assert!(parse_rfc3339_utc(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn timestamps_match_known_dates() {
        assert_eq!(at(0), "19700101T000000Z");
        // 2000-02-29 12:34:56 UTC (leap day of a century leap year).
        assert_eq!(at(951_827_696), "20000229T123456Z");
        // 2026-12-13 07:38:51 UTC.
        assert_eq!(at(1_797_147_531), "20261213T073851Z");
        // Last second of 2100 (not a leap year).
        assert_eq!(at(4_133_980_799), "21001231T235959Z");
        assert_eq!(
            utc_timestamp(UNIX_EPOCH - Duration::from_secs(5)),
            "19700101T000000Z"
        );
    }

    #[test]
    fn civil_dates_are_consecutive_over_four_centuries() {
        // Walk day by day and check each date follows the previous one.
        let mut prev = civil_from_days(-1);
        for z in 0..146_097 {
            let cur = civil_from_days(z);
            let (y, m, d) = prev;
            let leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
            let len = [
                31,
                if leap { 29 } else { 28 },
                31,
                30,
                31,
                30,
                31,
                31,
                30,
                31,
                30,
                31,
            ][(m - 1) as usize];
            let next = if d < len {
                (y, m, d + 1)
            } else if m < 12 {
                (y, m + 1, 1)
            } else {
                (y + 1, 1, 1)
            };
            assert_eq!(cur, next, "day {z}");
            prev = cur;
        }
    }

    #[test]
    fn default_dir_layout() {
        let d = default_dir("drop", UNIX_EPOCH);
        assert_eq!(d, Path::new("runs/drop-19700101T000000Z"));
    }

    #[test]
    fn create_write_and_discard() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("a/b/run");
        let rd = RunDir::create(&dir).unwrap();
        assert!(rd.created());
        let mut m = std::collections::BTreeMap::new();
        m.insert("landing_speed_mps", 7.5);
        let p = rd.write_json("summary.json", &m).unwrap();
        let text = fs::read_to_string(&p).unwrap();
        assert_eq!(text, "{\n  \"landing_speed_mps\": 7.5\n}\n");
        rd.write_text("config.toml", "a = 1\n").unwrap();
        // No temporary files left behind.
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");

        // Reopening an existing, non-empty directory is allowed and does not own it.
        let again = RunDir::create(&dir).unwrap();
        assert!(!again.created());
        assert!(!again.discard().unwrap());
        assert!(dir.exists());
        assert!(rd.discard().unwrap());
        assert!(!dir.exists());
    }

    #[test]
    fn a_file_in_the_way_is_a_clear_error() {
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("out");
        fs::write(&f, "x").unwrap();
        let e = RunDir::create(&f).unwrap_err().to_string();
        assert!(e.contains("not a directory") && e.contains("out"), "{e}");
    }
}
