//! Weather as planners get it: a radiosonde sounding (pressure, temperature, dew point and
//! wind against height above mean sea level) read from the University of Wyoming text format
//! or a plain CSV, turned into the wind profile and the atmosphere of a run.
//!
//! # Formats
//! - **Wyoming** (`TEXT:LIST` of weather.uwyo.edu, saved as text or as the HTML page): the
//!   header line names the columns (`PRES HGHT TEMP DWPT ... DRCT SKNT|SPED ...`), each seven
//!   characters wide, right-aligned, with units hPa, m (above mean sea level), deg C, deg
//!   (wind from, clockwise from north) and knots (`SKNT`) or m/s (`SPED`). A blank field is a
//!   missing value. The data end at a blank line, `</PRE>` or "Station information". Extra
//!   columns (`FRPT`, `RELI`, ...) are ignored.
//! - **CSV**: a header naming the columns, in any order: `height_m` (above mean sea level),
//!   `pressure_hpa` or `pressure_pa`, `temperature_c` or `temperature_k`, optionally
//!   `dewpoint_c`, `wind_from_deg` and `wind_speed_mps` or `wind_speed_kt`. An empty field is
//!   a missing value; `#` lines are comments.
//!
//! A row's thermodynamic data are used when it has pressure and temperature, its wind when it
//! has direction and speed; a row with neither (Wyoming lists mandatory levels below the
//! ground with a height only) is skipped. The heights of the rows used must not decrease (a
//! row at the height of the previous one is a duplicate report and is skipped).
//!
//! # Atmosphere
//! Between levels the temperature (virtual temperature when the dew point is given) is linear
//! in height and the pressure follows the hydrostatic equation of that linear profile, i.e.
//! `ln p` is interpolated with the exact layer integral `ln(p/p_i) = -g0/(R Gamma)
//! ln(T/T_i)` (`Gamma` the layer's lapse; `-g0 dz/(R T_i)` when isothermal). Beyond the
//! levels the air is isothermal at the end temperature (hydrostatic). Density is
//! `p / (R T_v)`: water vapour makes moist air lighter by `1 + 0.61 q`, about 1 % in warm
//! humid air; the virtual temperature is `T (1 + r / eps) / (1 + r)` with the mixing ratio
//! `r = eps e / (p - e)` and the vapour pressure from the dew point (Bolton 1980,
//! `e = 6.112 exp(17.67 Td / (Td + 243.5))` hPa, `eps = 0.622`).
//!
//! # Wind
//! Direction `d` is where the wind blows from, clockwise from north; the wind vector is
//! `east = -V sin d`, `north = -V cos d` ([`from_direction`]). The profile is linear in height
//! between the levels and held beyond them (as [`WindProfile`]).

use crate::atmosphere::AtmosphereState;
use crate::wind::WindProfile;
use paradyn_core::units::{G0, KNOT, R_AIR};
use paradyn_core::InputError;
use serde::{Deserialize, Serialize};

/// Ratio of the gas constants of dry air and water vapour.
const EPS: f64 = 0.622;

/// The horizontal wind vector `[east, north]` of a wind from `from_deg` (clockwise from north,
/// the meteorological convention) at `speed`.
pub fn from_direction(from_deg: f64, speed: f64) -> [f64; 2] {
    let d = from_deg.to_radians();
    [-speed * d.sin(), -speed * d.cos()]
}

/// Which parser reads a sounding file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SoundingFormat {
    /// `csv` when the file name ends in `.csv`, else `wyoming`.
    #[default]
    Auto,
    /// University of Wyoming `TEXT:LIST`.
    Wyoming,
    /// Plain CSV with named columns.
    Csv,
}

/// One thermodynamic level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThermoLevel {
    /// Height above mean sea level, m.
    pub height_m: f64,
    /// Pressure, Pa.
    pub pressure_pa: f64,
    /// Temperature, K.
    pub temperature_k: f64,
    /// Dew point, K, if reported.
    pub dewpoint_k: Option<f64>,
}

impl ThermoLevel {
    /// Virtual temperature, K (the temperature itself without a dew point).
    pub fn virtual_temperature_k(&self) -> f64 {
        match self.dewpoint_k {
            None => self.temperature_k,
            Some(td) => {
                let tdc = td - 273.15;
                let e = 100.0 * 6.112 * (17.67 * tdc / (tdc + 243.5)).exp();
                let r = EPS * e / (self.pressure_pa - e).max(1.0);
                self.temperature_k * (1.0 + r / EPS) / (1.0 + r)
            }
        }
    }
}

/// One wind level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindLevel {
    /// Height above mean sea level, m.
    pub height_m: f64,
    /// Direction the wind blows from, deg clockwise from north.
    pub from_deg: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
}

/// A parsed sounding: its thermodynamic and wind levels, each sorted by height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sounding {
    /// Where it was read from (for messages).
    pub source: String,
    /// Levels with pressure and temperature.
    pub thermo: Vec<ThermoLevel>,
    /// Levels with wind.
    pub wind: Vec<WindLevel>,
}

/// One raw row: height and the optional quantities (SI units).
#[derive(Default)]
struct Row {
    line: usize,
    height_m: f64,
    pressure_pa: Option<f64>,
    temperature_k: Option<f64>,
    dewpoint_k: Option<f64>,
    from_deg: Option<f64>,
    speed_mps: Option<f64>,
}

fn key(source: &str, line: usize) -> String {
    format!("{source}:{line}")
}

fn number(source: &str, line: usize, column: &str, s: &str) -> Result<Option<f64>, InputError> {
    let s = s.trim();
    if s.is_empty() {
        return Ok(None);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(InputError::new(
            key(source, line),
            format!("column `{column}`: `{s}` is not a finite number"),
        )),
    }
}

impl Sounding {
    /// Parse `text` (read from `source`, a path used for messages and the `auto` format).
    pub fn parse(text: &str, source: &str, format: SoundingFormat) -> Result<Self, InputError> {
        let csv = match format {
            SoundingFormat::Auto => source.to_ascii_lowercase().ends_with(".csv"),
            SoundingFormat::Csv => true,
            SoundingFormat::Wyoming => false,
        };
        if csv {
            Self::parse_csv(text, source)
        } else {
            Self::parse_wyoming(text, source)
        }
    }

    /// Parse the University of Wyoming `TEXT:LIST` format (plain text or the HTML page).
    pub fn parse_wyoming(text: &str, source: &str) -> Result<Self, InputError> {
        let text = crate::tables::strip_bom(text);
        let lines: Vec<&str> = text.lines().collect();
        let Some(hi) = lines.iter().position(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.first() == Some(&"PRES") && w.contains(&"HGHT")
        }) else {
            return Err(InputError::new(
                key(source, 1),
                "no Wyoming header line (`PRES   HGHT   TEMP ...`) found: is this a \
                 University of Wyoming TEXT:LIST sounding? (a CSV needs `sounding_format = \
                 \"csv\"` or a `.csv` name)",
            ));
        };
        let header = lines[hi];
        let ncol = header.len().div_ceil(7);
        let names: Vec<String> = (0..ncol)
            .map(|k| {
                header
                    .get(7 * k..(7 * k + 7).min(header.len()))
                    .unwrap_or("")
                    .trim()
                    .to_string()
            })
            .collect();
        let col = |n: &str| names.iter().position(|c| c == n);
        let need = |n: &str| {
            col(n).ok_or_else(|| {
                InputError::new(
                    key(source, hi + 1),
                    format!("the Wyoming header has no `{n}` column (columns: {names:?})"),
                )
            })
        };
        let (c_p, c_h, c_t) = (need("PRES")?, need("HGHT")?, need("TEMP")?);
        let c_td = col("DWPT");
        let c_d = col("DRCT");
        let (c_s, speed_factor) = match (col("SKNT"), col("SPED")) {
            (Some(c), _) => (Some(c), KNOT),
            (None, Some(c)) => (Some(c), 1.0),
            (None, None) => (None, 1.0),
        };
        // Skip the units line and the dashes after the header.
        let mut i = hi + 1;
        while i < lines.len()
            && (lines[i].trim().starts_with('-') || lines[i].contains("hPa"))
            && i <= hi + 3
        {
            i += 1;
        }
        let mut rows = Vec::new();
        for (n, l) in lines.iter().enumerate().skip(i) {
            let t = l.trim();
            if t.is_empty()
                || t.starts_with('<')
                || t.starts_with("Station")
                || t.starts_with("---")
            {
                break;
            }
            let field = |c: usize| l.get(7 * c..(7 * c + 7).min(l.len())).unwrap_or("");
            let ln = n + 1;
            let get = |c: Option<usize>, name: &str| match c {
                Some(c) => number(source, ln, name, field(c)),
                None => Ok(None),
            };
            let Some(h) = get(Some(c_h), "HGHT")? else {
                continue; // a level without height is of no use
            };
            rows.push(Row {
                line: ln,
                height_m: h,
                pressure_pa: get(Some(c_p), "PRES")?.map(|v| 100.0 * v),
                temperature_k: get(Some(c_t), "TEMP")?.map(|v| v + 273.15),
                dewpoint_k: get(c_td, "DWPT")?.map(|v| v + 273.15),
                from_deg: get(c_d, "DRCT")?,
                speed_mps: get(c_s, "SKNT/SPED")?.map(|v| v * speed_factor),
            });
        }
        Self::from_rows(rows, source, hi + 2)
    }

    /// Parse the plain CSV format.
    pub fn parse_csv(text: &str, source: &str) -> Result<Self, InputError> {
        let mut lines = crate::tables::data_lines(text);
        let Some((hl, h)) = lines.next() else {
            return Err(InputError::new(
                key(source, 1),
                "empty sounding: expected a header line",
            ));
        };
        let names: Vec<&str> = h.split(',').map(str::trim).collect();
        const KNOWN: [&str; 10] = [
            "height_m",
            "pressure_hpa",
            "pressure_pa",
            "temperature_c",
            "temperature_k",
            "dewpoint_c",
            "wind_from_deg",
            "wind_speed_mps",
            "wind_speed_kt",
            "",
        ];
        if let Some(bad) = names.iter().find(|n| !KNOWN[..9].contains(n)) {
            return Err(InputError::new(
                key(source, hl),
                format!("unknown column `{bad}`; known: {}", KNOWN[..9].join(", ")),
            ));
        }
        let col = |n: &str| names.iter().position(|c| *c == n);
        let one_of = |a: &str, b: &str| -> Result<Option<(usize, bool)>, InputError> {
            match (col(a), col(b)) {
                (Some(_), Some(_)) => Err(InputError::new(
                    key(source, hl),
                    format!("give `{a}` or `{b}`, not both"),
                )),
                (Some(c), None) => Ok(Some((c, true))),
                (None, Some(c)) => Ok(Some((c, false))),
                (None, None) => Ok(None),
            }
        };
        let Some(c_h) = col("height_m") else {
            return Err(InputError::new(
                key(source, hl),
                "missing column `height_m` (above mean sea level)",
            ));
        };
        let c_p = one_of("pressure_hpa", "pressure_pa")?;
        let c_t = one_of("temperature_c", "temperature_k")?;
        let c_s = one_of("wind_speed_mps", "wind_speed_kt")?;
        let c_d = col("wind_from_deg");
        let c_td = col("dewpoint_c");
        if c_p.is_some() != c_t.is_some() {
            return Err(InputError::new(
                key(source, hl),
                "give both a pressure and a temperature column, or neither",
            ));
        }
        if c_s.is_some() != c_d.is_some() {
            return Err(InputError::new(
                key(source, hl),
                "give both `wind_from_deg` and a wind speed column, or neither",
            ));
        }
        let mut rows = Vec::new();
        let mut last = hl;
        for (ln, l) in lines {
            last = ln;
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != names.len() {
                return Err(InputError::new(
                    key(source, ln),
                    format!("expected {} columns, got {}", names.len(), f.len()),
                ));
            }
            let get = |c: Option<usize>| match c {
                Some(c) => number(source, ln, names[c], f[c]),
                None => Ok(None),
            };
            let Some(h) = get(Some(c_h))? else {
                return Err(InputError::new(key(source, ln), "`height_m` is empty"));
            };
            let scaled = |c: Option<(usize, bool)>, a: fn(f64) -> f64, b: fn(f64) -> f64| {
                Ok::<_, InputError>(match c {
                    Some((c, first)) => get(Some(c))?.map(if first { a } else { b }),
                    None => None,
                })
            };
            rows.push(Row {
                line: ln,
                height_m: h,
                pressure_pa: scaled(c_p, |v| 100.0 * v, |v| v)?,
                temperature_k: scaled(c_t, |v| v + 273.15, |v| v)?,
                dewpoint_k: get(c_td)?.map(|v| v + 273.15),
                from_deg: get(c_d)?,
                speed_mps: scaled(c_s, |v| v, |v| v * KNOT)?,
            });
        }
        Self::from_rows(rows, source, last + 1)
    }

    fn from_rows(rows: Vec<Row>, source: &str, end_line: usize) -> Result<Self, InputError> {
        let mut s = Self {
            source: source.to_string(),
            thermo: Vec::new(),
            wind: Vec::new(),
        };
        let mut prev: Option<f64> = None;
        for r in rows {
            let e = |m: String| InputError::new(key(source, r.line), m);
            let thermo = r.pressure_pa.is_some() && r.temperature_k.is_some();
            let wind = r.from_deg.is_some() && r.speed_mps.is_some();
            if !thermo && !wind {
                // E.g. Wyoming's mandatory levels below the ground: a height only.
                continue;
            }
            if let Some(p) = prev {
                if r.height_m < p {
                    return Err(e(format!(
                        "height must not decrease: {} m after {p} m",
                        r.height_m
                    )));
                }
                if r.height_m == p {
                    continue;
                }
            }
            prev = Some(r.height_m);
            if let (Some(p), Some(t)) = (r.pressure_pa, r.temperature_k) {
                if p <= 0.0 {
                    return Err(e(format!("pressure must be positive, got {p} Pa")));
                }
                if t <= 0.0 {
                    return Err(e(format!(
                        "temperature must be above absolute zero, got {t} K"
                    )));
                }
                if let Some(td) = r.dewpoint_k {
                    if td <= 0.0 || td > t + 0.05 {
                        return Err(e(format!(
                            "dew point {:.2} C is above the temperature {:.2} C",
                            td - 273.15,
                            t - 273.15
                        )));
                    }
                }
                s.thermo.push(ThermoLevel {
                    height_m: r.height_m,
                    pressure_pa: p,
                    temperature_k: t,
                    dewpoint_k: r.dewpoint_k,
                });
            }
            if let (Some(d), Some(v)) = (r.from_deg, r.speed_mps) {
                if v < 0.0 {
                    return Err(e(format!("wind speed must be >= 0, got {v}")));
                }
                s.wind.push(WindLevel {
                    height_m: r.height_m,
                    from_deg: d,
                    speed_mps: v,
                });
            }
        }
        if s.thermo.is_empty() && s.wind.is_empty() {
            return Err(InputError::new(
                key(source, end_line),
                "the sounding has no level with pressure and temperature or with wind",
            ));
        }
        Ok(s)
    }

    /// The wind profile against height above a ground at `ground_elevation_m` (above mean sea
    /// level); `None` without wind levels.
    pub fn wind_profile(&self, ground_elevation_m: f64) -> Option<WindProfile> {
        if self.wind.is_empty() {
            return None;
        }
        let mut p = WindProfile {
            altitude_m: Vec::with_capacity(self.wind.len()),
            east_mps: Vec::with_capacity(self.wind.len()),
            north_mps: Vec::with_capacity(self.wind.len()),
        };
        for w in &self.wind {
            let [e, n] = from_direction(w.from_deg, w.speed_mps);
            p.altitude_m.push(w.height_m - ground_elevation_m);
            p.east_mps.push(e);
            p.north_mps.push(n);
        }
        Some(p)
    }

    /// The atmosphere of the thermodynamic levels; `None` without them.
    pub fn atmosphere(&self) -> Option<SoundingAtmosphere> {
        if self.thermo.is_empty() {
            return None;
        }
        Some(SoundingAtmosphere {
            height_m: self.thermo.iter().map(|l| l.height_m).collect(),
            temperature_k: self.thermo.iter().map(|l| l.temperature_k).collect(),
            virtual_temperature_k: self
                .thermo
                .iter()
                .map(ThermoLevel::virtual_temperature_k)
                .collect(),
            pressure_pa: self.thermo.iter().map(|l| l.pressure_pa).collect(),
        })
    }
}

/// The atmosphere of a sounding (see the module docs): the thermodynamic levels, queried by
/// geometric height above mean sea level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SoundingAtmosphere {
    /// Heights above mean sea level, m, increasing.
    pub height_m: Vec<f64>,
    /// Temperatures, K.
    pub temperature_k: Vec<f64>,
    /// Virtual temperatures, K.
    pub virtual_temperature_k: Vec<f64>,
    /// Pressures as reported, Pa.
    pub pressure_pa: Vec<f64>,
}

impl SoundingAtmosphere {
    /// `(T, T_v, p)` at height `h_m` above mean sea level.
    fn tp(&self, h_m: f64) -> (f64, f64, f64) {
        let x = &self.height_m;
        let n = x.len();
        // Hydrostatic pressure from level i with a linear virtual temperature of lapse g.
        let hydro = |i: usize, tv: f64, lapse: f64| {
            let tv_i = self.virtual_temperature_k[i];
            let dz = h_m - x[i];
            let ratio = if lapse.abs() * dz.abs() < 1e-9 * tv_i {
                (-G0 * dz / (R_AIR * tv_i)).exp()
            } else {
                (tv / tv_i).powf(-G0 / (R_AIR * lapse))
            };
            self.pressure_pa[i] * ratio
        };
        if n == 1 || h_m <= x[0] || h_m >= x[n - 1] {
            let i = if n == 1 || h_m <= x[0] { 0 } else { n - 1 };
            let tv = self.virtual_temperature_k[i];
            return (self.temperature_k[i], tv, hydro(i, tv, 0.0));
        }
        let j = x.partition_point(|&v| v <= h_m);
        let i = j - 1;
        let w = (h_m - x[i]) / (x[j] - x[i]);
        let lerp = |v: &[f64]| v[i] + w * (v[j] - v[i]);
        let t = lerp(&self.temperature_k);
        let tv = lerp(&self.virtual_temperature_k);
        let lapse = (self.virtual_temperature_k[j] - self.virtual_temperature_k[i]) / (x[j] - x[i]);
        // The layer integral from the lower level; blended with the one from the upper level
        // so that the reported pressures are met at both ends (they are not exactly
        // hydrostatic with the reported temperatures).
        let from_lower = hydro(i, tv, lapse);
        let from_upper = hydro(j, tv, lapse);
        let p = (from_lower.ln() * (1.0 - w) + from_upper.ln() * w).exp();
        (t, tv, p)
    }

    /// Density only, kg/m^3, at height `h_m` above mean sea level.
    #[inline]
    pub fn density(&self, h_m: f64) -> f64 {
        let (_, tv, p) = self.tp(h_m);
        p / (R_AIR * tv)
    }

    /// Full state at height `h_m` above mean sea level (speed of sound and viscosity of dry
    /// air at the temperature).
    pub fn state(&self, h_m: f64) -> AtmosphereState {
        let (t, tv, p) = self.tp(h_m);
        AtmosphereState::of_air(t, p, p / (R_AIR * tv))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::us76;

    const WYOMING: &str = "\
72493 OAK Oakland Int Observations at 12Z 21 Dec 2026

-----------------------------------------------------------------------------
   PRES   HGHT   TEMP   DWPT   RELH   MIXR   DRCT   SKNT   THTA   THTE   THTV
    hPa     m      C      C      %    g/kg    deg   knot     K      K      K 
-----------------------------------------------------------------------------
 1000.0     94                                                               
 1017.0      3   12.2    8.2     77   6.69    120      4  284.0  302.8  285.2
 1000.0    143   11.0    7.4     79   6.45    135      8  284.2  302.3  285.3
  925.0    800    7.6    1.6     66   4.55    225     20  287.3  300.6  288.1
  850.0   1500    4.2   -8.8     38   2.24    270     35  290.9  297.9  291.3
Station information and sounding indices
                         Station identifier: OAK
";

    #[test]
    fn wyoming_columns_units_and_missing_fields() {
        let s = Sounding::parse_wyoming(WYOMING, "oak.txt").unwrap();
        // The 1000 hPa row without data (at 94 m, out of order) is skipped.
        assert_eq!(s.thermo.len(), 4);
        assert_eq!(s.wind.len(), 4);
        assert_eq!(s.thermo[0].height_m, 3.0);
        assert!((s.thermo[0].pressure_pa - 101_700.0).abs() < 1e-9);
        assert!((s.thermo[0].temperature_k - 285.35).abs() < 1e-9);
        assert!((s.wind[3].speed_mps - 35.0 * KNOT).abs() < 1e-12);
        // 270 deg: from the west, blowing east.
        let p = s.wind_profile(3.0).unwrap();
        assert_eq!(p.altitude_m[0], 0.0);
        assert!((p.east_mps[3] - 35.0 * KNOT).abs() < 1e-12);
        assert!(p.north_mps[3].abs() < 1e-12);
    }

    #[test]
    fn from_direction_is_the_meteorological_convention() {
        let [e, n] = from_direction(0.0, 10.0); // from the north, blowing south
        assert!(e.abs() < 1e-12 && (n + 10.0).abs() < 1e-12);
        let [e, n] = from_direction(90.0, 10.0); // from the east, blowing west
        assert!((e + 10.0).abs() < 1e-12 && n.abs() < 1e-12);
        let [e, n] = from_direction(225.0, 2f64.sqrt()); // from the south-west
        assert!((e - 1.0).abs() < 1e-12 && (n - 1.0).abs() < 1e-12);
    }

    /// A sounding sampled from US76 reproduces US76 between its levels: the hydrostatic
    /// layer integral is exact for a linear temperature (US76 is linear in geopotential
    /// height, so the check allows the 0.1 % geometric/geopotential difference at 3 km).
    #[test]
    fn atmosphere_between_levels_is_hydrostatic() {
        let levels = [0.0, 1000.0, 2500.0, 4000.0];
        let mut csv = String::from("height_m,pressure_pa,temperature_k\n");
        for h in levels {
            let a = us76(h);
            csv += &format!("{h},{},{}\n", a.pressure_pa, a.temperature_k);
        }
        let atm = Sounding::parse_csv(&csv, "us76.csv")
            .unwrap()
            .atmosphere()
            .unwrap();
        for h in [0.0, 400.0, 1000.0, 1750.0, 3100.0, 4000.0] {
            let (a, b) = (atm.state(h), us76(h));
            assert!(
                ((a.pressure_pa - b.pressure_pa) / b.pressure_pa).abs() < 2e-4,
                "{h}: {} vs {}",
                a.pressure_pa,
                b.pressure_pa
            );
            assert!(
                ((a.density_kg_m3 - b.density_kg_m3) / b.density_kg_m3).abs() < 1e-3,
                "{h}"
            );
        }
        // Above the top: isothermal hydrostatic, p falls by exp(-g dz / (R T)).
        let top = atm.state(4000.0);
        let up = atm.state(5000.0);
        let expect = top.pressure_pa * (-G0 * 1000.0 / (R_AIR * top.temperature_k)).exp();
        assert!(((up.pressure_pa - expect) / expect).abs() < 1e-12);
        assert_eq!(up.temperature_k, top.temperature_k);
    }

    #[test]
    fn moist_air_is_lighter() {
        let dry = "height_m,pressure_hpa,temperature_c\n0,1000,30\n";
        let wet = "height_m,pressure_hpa,temperature_c,dewpoint_c\n0,1000,30,25\n";
        let d = Sounding::parse_csv(dry, "d.csv")
            .unwrap()
            .atmosphere()
            .unwrap();
        let w = Sounding::parse_csv(wet, "w.csv")
            .unwrap()
            .atmosphere()
            .unwrap();
        let (rd, rw) = (d.density(0.0), w.density(0.0));
        assert!((rd - 100_000.0 / (R_AIR * 303.15)).abs() < 1e-12);
        // e(25 C) = 31.7 hPa, r = 0.0204, T_v/T = 1.0124.
        let ratio = rd / rw;
        assert!((ratio - 1.0124).abs() < 5e-4, "{ratio}");
    }

    #[test]
    fn csv_knots_and_errors_name_the_line() {
        let s = Sounding::parse_csv(
            "# a comment\nheight_m,wind_from_deg,wind_speed_kt\n100,270,10\n200,,\n300,180,20\n",
            "w.csv",
        )
        .unwrap();
        assert_eq!(s.wind.len(), 2);
        assert!((s.wind[0].speed_mps - 10.0 * KNOT).abs() < 1e-12);
        assert!(s.thermo.is_empty());
        let bad = |t: &str| Sounding::parse_csv(t, "b.csv").unwrap_err();
        let e = bad("height_m,wind_from_deg,wind_speed_mps\n100,270,x\n");
        assert_eq!(e.key, "b.csv:2");
        assert!(e.reason.contains("wind_speed_mps"), "{}", e.reason);
        let e = bad("height_m,wind_from_deg,wind_speed_mps\n100,270,1\n50,270,1\n");
        assert_eq!(e.key, "b.csv:3");
        let e = bad("height_m,speed\n1,2\n");
        assert!(e.reason.contains("unknown column `speed`"), "{}", e.reason);
        let e = bad("height_m,wind_speed_mps,wind_speed_kt,wind_from_deg\n");
        assert!(e.reason.contains("not both"), "{}", e.reason);
        let e = bad("height_m,wind_from_deg\n");
        assert!(e.reason.contains("or neither"), "{}", e.reason);
        let e = bad("height_m,pressure_hpa,temperature_c,dewpoint_c\n0,1000,10,12\n");
        assert!(e.reason.contains("dew point"), "{}", e.reason);
        let e = Sounding::parse_wyoming("just text\n", "x.txt").unwrap_err();
        assert!(e.reason.contains("Wyoming header"), "{}", e.reason);
    }

    #[test]
    fn wyoming_html_page_and_sped_column() {
        let page = "<HTML><BODY>\n<H2>82332 SBMN Manaus</H2>\n<PRE>\n\
-----------------------------------------------------------------------------\n\
   PRES   HGHT   TEMP   DWPT   RELH   MIXR   DRCT   SPED   THTA   THTE   THTV\n\
    hPa      m      C      C      %   g/kg    deg    m/s      K      K      K\n\
-----------------------------------------------------------------------------\n\
 1005.9     85   29.2   25.4     80  20.70    100    0.5  301.8  363.3  305.6\n\
  925.0    828   23.9   18.9     74  15.03     68    8.7  303.7  348.6  306.4\n\
</PRE>\n";
        let s = Sounding::parse_wyoming(page, "m.html").unwrap();
        assert_eq!(s.thermo.len(), 2);
        assert_eq!(s.wind[1].speed_mps, 8.7);
        assert_eq!(s.thermo[1].dewpoint_k, Some(18.9 + 273.15));
    }
}
