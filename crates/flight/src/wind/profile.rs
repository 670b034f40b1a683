//! The tabulated profile: horizontal wind against altitude above ground, linear in altitude,
//! held beyond the ends. From `wind.profile_table` (a CSV `altitude_m, wind_east_mps,
//! wind_north_mps`, [`parse_wind_profile_csv`]) or from the wind levels of `wind.sounding`
//! ([`crate::Sounding::wind_profile`]); either way the caller parses it and passes it to
//! [`super::WindField::new`].

use super::{scale_rotate, WindModel};
use paradyn_core::{InputError, Vec3};
use serde::{Deserialize, Serialize};

/// Tabulated horizontal wind against altitude (above ground), linear interpolation, held
/// constant beyond the ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindProfile {
    /// Altitudes, m, strictly increasing.
    pub altitude_m: Vec<f64>,
    /// East components, m/s.
    pub east_mps: Vec<f64>,
    /// North components, m/s.
    pub north_mps: Vec<f64>,
}

impl WindProfile {
    /// Every level's wind scaled by `k` and turned by `deg` ([`scale_rotate`]).
    pub fn scaled_rotated(&self, k: f64, deg: f64) -> Self {
        let mut p = self.clone();
        for i in 0..p.altitude_m.len() {
            let [e, n] = scale_rotate([p.east_mps[i], p.north_mps[i]], k, deg);
            p.east_mps[i] = e;
            p.north_mps[i] = n;
        }
        p
    }

    /// Horizontal wind at altitude `z`: `w_i + (z - z_i) / (z_{i+1} - z_i) (w_{i+1} - w_i)`
    /// for `z_i <= z < z_{i+1}`.
    #[inline]
    pub fn at(&self, z: f64) -> (f64, f64) {
        let x = &self.altitude_m;
        let n = x.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        if n == 1 || z <= x[0] {
            return (self.east_mps[0], self.north_mps[0]);
        }
        if z >= x[n - 1] {
            return (self.east_mps[n - 1], self.north_mps[n - 1]);
        }
        let j = x.partition_point(|&v| v <= z);
        let i = j - 1;
        let w = (z - x[i]) / (x[i + 1] - x[i]);
        (
            self.east_mps[i] + w * (self.east_mps[i + 1] - self.east_mps[i]),
            self.north_mps[i] + w * (self.north_mps[i + 1] - self.north_mps[i]),
        )
    }
}

impl WindModel for WindProfile {
    #[inline]
    fn velocity(&self, _t: f64, r: &Vec3) -> Vec3 {
        let (e, n) = self.at(r.z);
        Vec3::new(e, n, 0.0)
    }

    /// Horizontal: adds east and north only.
    #[inline]
    fn add_to(&self, _t: f64, r: &Vec3, w: &mut Vec3) {
        let (e, n) = self.at(r.z);
        w.x += e;
        w.y += n;
    }
}

/// Parse a wind profile CSV with header `altitude_m,wind_east_mps,wind_north_mps`. Blank
/// lines and `#` comments are skipped; errors are keyed `source:line`.
pub fn parse_wind_profile_csv(text: &str, source: &str) -> Result<WindProfile, InputError> {
    const HEADER: [&str; 3] = ["altitude_m", "wind_east_mps", "wind_north_mps"];
    let e = |line: usize, r: String| InputError::new(format!("{source}:{line}"), r);
    let mut lines = crate::tables::data_lines(text);
    let Some((hl, h)) = lines.next() else {
        return Err(e(1, "empty wind profile: expected a header line".into()));
    };
    let got: Vec<&str> = h.split(',').map(str::trim).collect();
    if got != HEADER {
        return Err(e(
            hl,
            format!("header must be `{}`, got `{h}`", HEADER.join(",")),
        ));
    }
    let mut p = WindProfile {
        altitude_m: Vec::new(),
        east_mps: Vec::new(),
        north_mps: Vec::new(),
    };
    let mut last = hl;
    for (ln, l) in lines {
        last = ln;
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 3 {
            return Err(e(ln, format!("expected 3 columns, got {}", f.len())));
        }
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = f[k].parse::<f64>().map_err(|_| {
                e(
                    ln,
                    format!("column `{}`: `{}` is not a number", HEADER[k], f[k]),
                )
            })?;
            if !v[k].is_finite() {
                return Err(e(ln, format!("column `{}` must be finite", HEADER[k])));
            }
        }
        if let Some(&prev) = p.altitude_m.last() {
            if v[0] <= prev {
                return Err(e(
                    ln,
                    format!("altitude_m must increase strictly: {} after {prev}", v[0]),
                ));
            }
        }
        p.altitude_m.push(v[0]);
        p.east_mps.push(v[1]);
        p.north_mps.push(v[2]);
    }
    if p.altitude_m.is_empty() {
        return Err(e(last + 1, "wind profile has no data rows".into()));
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wind_profile_parses_and_interpolates() {
        let text = "altitude_m,wind_east_mps,wind_north_mps\n0,1,0\n100,3,-2\n";
        let p = parse_wind_profile_csv(text, "w.csv").unwrap();
        assert_eq!(p.at(50.0), (2.0, -1.0));
        assert_eq!(p.at(500.0), (3.0, -2.0));
        assert_eq!(p.at(-5.0), (1.0, 0.0));
        let bad = "altitude_m,wind_east_mps,wind_north_mps\n0,1,0\n0,3,-2\n";
        assert_eq!(
            parse_wind_profile_csv(bad, "w.csv").unwrap_err().key,
            "w.csv:3"
        );
        let bad = "altitude,e,n\n0,1,0\n";
        assert_eq!(
            parse_wind_profile_csv(bad, "w.csv").unwrap_err().key,
            "w.csv:1"
        );
        let bad = "altitude_m,wind_east_mps,wind_north_mps\n0,1\n";
        assert_eq!(
            parse_wind_profile_csv(bad, "w.csv").unwrap_err().key,
            "w.csv:2"
        );
    }
}
