//! Wind: velocity of the air (world components, m/s) as a function of time and position.
//!
//! Config section `wind`. The components add up:
//! `w(t, r) = constant + shear(z) + profile(z) + gust(t, z) + turbulence(t, z)`,
//! each one optional (all absent = still air).
//!
//! - constant: `velocity_mps` (`[east, north, up]`) or, as forecasts give it, `from_deg`
//!   (where the wind blows from, clockwise from north) and `speed_mps`;
//! - shear, power law: `V(z) = V_ref (z / z_ref)^p`; log law:
//!   `V(z) = V_ref ln(z / z0) / ln(z_ref / z0)` (zero below `z0`), horizontal, along
//!   `reference_velocity_mps`;
//! - tabulated profile (`altitude_m, east, north`), linear in altitude, held beyond the ends;
//! - discrete gust (MIL-F-8785C 1-cosine): `V = V_m/2 (1 - cos(pi s / d_m))` for
//!   `0 <= s <= d_m`, `V_m` beyond; `s` is either the time since `start_time_s` (with
//!   `duration_s` = d_m), or the altitude lost below `start_altitude_m` (with `length_m` =
//!   d_m): a descending system penetrates a horizontal gust layer, so the distance travelled
//!   into the gust is the altitude lost. With `hold` set, the gust ramps down again after the
//!   hold (ramp-hold-ramp);
//! - Dryden turbulence (MIL-F-8785C low-altitude form, lengths in feet inside the formulas):
//!   `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`, `sigma_w = 0.1 W20`,
//!   `sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`, `h` clamped to [10, 1000] ft.
//!
//! # Frozen turbulence at low airspeed
//! Taylor's frozen-turbulence hypothesis turns the spatial Dryden spectra into time spectra
//! with the airspeed V (time constant `T = L / V`). Under a canopy V is only ~9 m/s and the
//! vehicle's own airspeed is not known to a function of (t, position). paradyn therefore uses
//! time-domain shaping filters with `T_i = L_i(h_ref) / V_ref`, where `V_ref =
//! max(reference_airspeed_mps, min_airspeed_mps)` is the expected descent speed (default 9 m/s,
//! floor 1 m/s) and `h_ref` a reference altitude (default 300 m): the eddies are "frozen" in air
//! that the system sweeps at its descent rate. The filters (u: first order
//! `1/(1+Ts)`, v, w: Dryden `(1 + sqrt3 T s)/(1 + T s)^2`) are driven by ChaCha8 white noise
//! seeded by `seed`, normalised to unit variance, precomputed on a uniform grid of `dt_s` for
//! the whole run (so the field is a pure, reproducible function of time) and scaled by
//! `sigma_i(z)` at the query altitude. u maps to east, v to north, w to up. The turbulence is
//! uniform over the system (the 15 m between canopy and payload is small against L).

use paradyn_core::error::check;
use paradyn_core::units::{FOOT, KNOT};
use paradyn_core::{InputError, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Config section `wind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindParams {
    /// Constant wind `[east, north, up]`, m/s. Default `[0, 0, 0]`.
    pub velocity_mps: [f64; 3],
    /// Constant wind as a direction: where it blows from, deg clockwise from north (with
    /// `speed_mps`; instead of a horizontal `velocity_mps`).
    pub from_deg: Option<f64>,
    /// Speed of the constant wind given by `from_deg`, m/s.
    pub speed_mps: Option<f64>,
    /// Optional shear profile.
    pub shear: Option<ShearParams>,
    /// Optional tabulated profile: path of a CSV `altitude_m,wind_east_mps,wind_north_mps`,
    /// read by the caller and passed to [`WindField::new`] as a [`WindProfile`].
    pub profile_table: Option<String>,
    /// Optional sounding file (University of Wyoming text or CSV, [`crate::sounding`]): its
    /// wind levels become the tabulated profile (heights above mean sea level, made relative
    /// to `flight.ground_elevation_m`) and, with `sounding_atmosphere`, its pressure and
    /// temperature replace US76. Read by the caller; not together with `profile_table`.
    pub sounding: Option<String>,
    /// `auto` (default: `csv` for a `.csv` name, else `wyoming`), `wyoming` or `csv`.
    pub sounding_format: crate::sounding::SoundingFormat,
    /// Take density and temperature from the sounding instead of US76. Default true.
    pub sounding_atmosphere: bool,
    /// Optional discrete gust.
    pub gust: Option<GustParams>,
    /// Optional Dryden turbulence.
    pub turbulence: Option<TurbulenceParams>,
}

impl Default for WindParams {
    fn default() -> Self {
        Self {
            velocity_mps: [0.0; 3],
            from_deg: None,
            speed_mps: None,
            shear: None,
            profile_table: None,
            sounding: None,
            sounding_format: crate::sounding::SoundingFormat::Auto,
            sounding_atmosphere: true,
            gust: None,
            turbulence: None,
        }
    }
}

/// Shear law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShearLaw {
    /// `V_ref (z / z_ref)^exponent`.
    Power,
    /// `V_ref ln(z / z0) / ln(z_ref / z0)`.
    Log,
}

/// `wind.shear`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearParams {
    /// `power` or `log`.
    pub law: ShearLaw,
    /// Reference height above ground, m. Default 10.
    #[serde(default = "default_ref_height")]
    pub reference_height_m: f64,
    /// Horizontal wind `[east, north]` at the reference height, m/s (or give
    /// `reference_from_deg` and `reference_speed_mps`).
    #[serde(default)]
    pub reference_velocity_mps: [f64; 2],
    /// The reference wind as a direction: where it blows from, deg clockwise from north.
    #[serde(default)]
    pub reference_from_deg: Option<f64>,
    /// Speed of the reference wind given by `reference_from_deg`, m/s.
    #[serde(default)]
    pub reference_speed_mps: Option<f64>,
    /// Power-law exponent. Default 1/7 (neutral atmosphere over open terrain).
    #[serde(default = "default_power_exponent")]
    pub exponent: f64,
    /// Log-law roughness length, m. Default 0.03 (open flat terrain).
    #[serde(default = "default_roughness")]
    pub roughness_length_m: f64,
}

fn default_ref_height() -> f64 {
    10.0
}
fn default_power_exponent() -> f64 {
    1.0 / 7.0
}
fn default_roughness() -> f64 {
    0.03
}

/// `wind.gust`: a discrete 1-cosine gust (MIL-F-8785C), time-based or altitude-based.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustParams {
    /// Gust amplitude V_m, m/s.
    pub amplitude_mps: f64,
    /// Direction (world, normalised by the model). Default `[1, 0, 0]` (from the west, blowing
    /// east).
    #[serde(default = "default_gust_direction")]
    pub direction: [f64; 3],
    /// Horizontal direction the gust blows from, deg clockwise from north; replaces
    /// `direction` when given.
    #[serde(default)]
    pub from_deg: Option<f64>,
    /// Time form: gust starts at this time, s.
    pub start_time_s: Option<f64>,
    /// Time form: ramp duration d_m, s.
    pub duration_s: Option<f64>,
    /// Time form, ramp-hold-ramp: hold duration before ramping down, s (absent: hold forever).
    pub hold_s: Option<f64>,
    /// Space form: altitude (above ground) of the gust layer's top, m.
    pub start_altitude_m: Option<f64>,
    /// Space form: ramp length d_m (altitude lost into the layer), m.
    pub length_m: Option<f64>,
    /// Space form, ramp-hold-ramp: hold length before ramping down, m (absent: forever).
    pub hold_m: Option<f64>,
}

fn default_gust_direction() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}

/// Turbulence intensity of MIL-F-8785C (W20, wind speed at 20 ft).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceIntensity {
    /// W20 = 15 kt.
    Light,
    /// W20 = 30 kt.
    Moderate,
    /// W20 = 45 kt.
    Severe,
}

/// `wind.turbulence`: Dryden (MIL-F-8785C low-altitude form).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurbulenceParams {
    /// `light`, `moderate` or `severe`. Default `light`.
    #[serde(default = "default_intensity")]
    pub intensity: TurbulenceIntensity,
    /// Overrides the intensity's W20, kt.
    pub w20_kt: Option<f64>,
    /// Seed of the ChaCha8 noise. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Expected airspeed used for the frozen-turbulence time constants, m/s. Default 9.
    #[serde(default = "default_ref_airspeed")]
    pub reference_airspeed_mps: f64,
    /// Floor on that airspeed, m/s. Default 1.
    #[serde(default = "default_min_airspeed")]
    pub min_airspeed_mps: f64,
    /// Altitude at which the scale lengths are evaluated, m. Default 300.
    #[serde(default = "default_ref_altitude")]
    pub reference_altitude_m: f64,
    /// Time step of the precomputed series, s. Default 0.02.
    #[serde(default = "default_turb_dt")]
    pub dt_s: f64,
}

fn default_intensity() -> TurbulenceIntensity {
    TurbulenceIntensity::Light
}
fn default_seed() -> u64 {
    1
}
fn default_ref_airspeed() -> f64 {
    9.0
}
fn default_min_airspeed() -> f64 {
    1.0
}
fn default_ref_altitude() -> f64 {
    300.0
}
fn default_turb_dt() -> f64 {
    0.02
}

impl WindParams {
    /// Validate; keys are relative to the section (`wind.` is prefixed).
    pub fn validate(&self) -> Result<(), InputError> {
        self.validate_inner().map_err(|e| e.within("wind"))
    }

    fn validate_inner(&self) -> Result<(), InputError> {
        check::finite_all("velocity_mps", &self.velocity_mps)?;
        let horizontal = self.velocity_mps[0] != 0.0 || self.velocity_mps[1] != 0.0;
        polar_form(
            ("from_deg", self.from_deg),
            ("speed_mps", self.speed_mps),
            ("velocity_mps", horizontal),
        )?;
        if self.sounding.is_some() && self.profile_table.is_some() {
            return Err(InputError::new(
                "sounding",
                "give either `sounding` or `profile_table`, not both",
            ));
        }
        if let Some(p) = &self.sounding {
            if p.trim().is_empty() {
                return Err(InputError::new("sounding", "must not be empty"));
            }
        }
        if let Some(s) = &self.shear {
            let w = |e: InputError| e.within("shear");
            check::positive("reference_height_m", s.reference_height_m).map_err(w)?;
            check::finite_all("reference_velocity_mps", &s.reference_velocity_mps).map_err(w)?;
            polar_form(
                ("reference_from_deg", s.reference_from_deg),
                ("reference_speed_mps", s.reference_speed_mps),
                (
                    "reference_velocity_mps",
                    s.reference_velocity_mps != [0.0; 2],
                ),
            )
            .map_err(w)?;
            check::in_range("exponent", s.exponent, 0.0, 1.0).map_err(w)?;
            check::positive("roughness_length_m", s.roughness_length_m).map_err(w)?;
            if s.law == ShearLaw::Log && s.roughness_length_m >= s.reference_height_m {
                return Err(InputError::new(
                    "roughness_length_m",
                    "must be below reference_height_m",
                )
                .within("shear"));
            }
        }
        if let Some(p) = &self.profile_table {
            if p.trim().is_empty() {
                return Err(InputError::new("profile_table", "must not be empty"));
            }
        }
        if let Some(g) = &self.gust {
            let w = |e: InputError| e.within("gust");
            check::finite("amplitude_mps", g.amplitude_mps).map_err(w)?;
            check::finite_all("direction", &g.direction).map_err(w)?;
            if let Some(d) = g.from_deg {
                check::finite("from_deg", d).map_err(w)?;
            }
            if Vec3::from(g.direction).norm() == 0.0 {
                return Err(InputError::new("direction", "must not be zero").within("gust"));
            }
            let time = g.start_time_s.is_some() || g.duration_s.is_some() || g.hold_s.is_some();
            let space = g.start_altitude_m.is_some() || g.length_m.is_some() || g.hold_m.is_some();
            match (time, space) {
                (true, true) => {
                    return Err(InputError::new(
                        "length_m",
                        "give either the time form (start_time_s, duration_s[, hold_s]) or the \
                         altitude form (start_altitude_m, length_m[, hold_m]), not both",
                    )
                    .within("gust"))
                }
                (false, false) => {
                    return Err(InputError::new(
                        "start_time_s",
                        "missing: give start_time_s and duration_s, or start_altitude_m and \
                         length_m",
                    )
                    .within("gust"))
                }
                (true, false) => {
                    let st = g
                        .start_time_s
                        .ok_or_else(|| InputError::new("start_time_s", "missing").within("gust"))?;
                    check::non_negative("start_time_s", st).map_err(w)?;
                    let d = g
                        .duration_s
                        .ok_or_else(|| InputError::new("duration_s", "missing").within("gust"))?;
                    check::positive("duration_s", d).map_err(w)?;
                    if let Some(h) = g.hold_s {
                        check::non_negative("hold_s", h).map_err(w)?;
                    }
                }
                (false, true) => {
                    let sa = g.start_altitude_m.ok_or_else(|| {
                        InputError::new("start_altitude_m", "missing").within("gust")
                    })?;
                    check::finite("start_altitude_m", sa).map_err(w)?;
                    let d = g
                        .length_m
                        .ok_or_else(|| InputError::new("length_m", "missing").within("gust"))?;
                    check::positive("length_m", d).map_err(w)?;
                    if let Some(h) = g.hold_m {
                        check::non_negative("hold_m", h).map_err(w)?;
                    }
                }
            }
        }
        if let Some(t) = &self.turbulence {
            let w = |e: InputError| e.within("turbulence");
            if let Some(v) = t.w20_kt {
                check::non_negative("w20_kt", v).map_err(w)?;
            }
            check::positive("reference_airspeed_mps", t.reference_airspeed_mps).map_err(w)?;
            check::positive("min_airspeed_mps", t.min_airspeed_mps).map_err(w)?;
            check::positive("reference_altitude_m", t.reference_altitude_m).map_err(w)?;
            check::in_range("dt_s", t.dt_s, 1e-4, 1.0).map_err(w)?;
        }
        Ok(())
    }
}

/// Check a wind given as direction and speed: both or neither, finite, speed >= 0, and not
/// together with the vector form (`vector.1` true when that is non-zero).
fn polar_form(
    dir: (&str, Option<f64>),
    speed: (&str, Option<f64>),
    vector: (&str, bool),
) -> Result<(), InputError> {
    match (dir.1, speed.1) {
        (None, None) => Ok(()),
        (Some(_), None) => Err(InputError::new(
            speed.0,
            format!("missing: `{}` needs a speed", dir.0),
        )),
        (None, Some(_)) => Err(InputError::new(
            dir.0,
            format!("missing: `{}` needs a direction", speed.0),
        )),
        (Some(d), Some(v)) => {
            check::finite(dir.0, d)?;
            check::non_negative(speed.0, v)?;
            if vector.1 {
                return Err(InputError::new(
                    dir.0,
                    format!(
                        "give the wind either as `{}` or as `{}` and `{}`, not both",
                        vector.0, dir.0, speed.0
                    ),
                ));
            }
            Ok(())
        }
    }
}

/// `[east, north]` plus the wind from `from_deg` at `speed`, when both are given.
fn plus_polar(v: [f64; 2], from_deg: Option<f64>, speed: Option<f64>) -> [f64; 2] {
    match (from_deg, speed) {
        (Some(d), Some(s)) => {
            let [e, n] = crate::sounding::from_direction(d, s);
            [v[0] + e, v[1] + n]
        }
        _ => v,
    }
}

/// `[east, north]` scaled by `k` and turned by `deg` in the sense of the wind direction
/// (clockwise seen from above: a wind from 270 deg turned by +10 deg comes from 280 deg).
pub fn scale_rotate(v: [f64; 2], k: f64, deg: f64) -> [f64; 2] {
    let (s, c) = deg.to_radians().sin_cos();
    [k * (v[0] * c + v[1] * s), k * (v[1] * c - v[0] * s)]
}

impl WindParams {
    /// The constant wind `[east, north, up]`, m/s: `velocity_mps` plus the one given by
    /// `from_deg` and `speed_mps`.
    pub fn constant_mps(&self) -> [f64; 3] {
        let v = self.velocity_mps;
        let [e, n] = plus_polar([v[0], v[1]], self.from_deg, self.speed_mps);
        [e, n, v[2]]
    }

    /// The mean wind (the constant wind's horizontal part, the shear's reference wind) scaled
    /// by `k` and turned by `deg` ([`scale_rotate`]); gust and turbulence unchanged. The
    /// direction forms are folded into the vectors. With a tabulated profile, apply
    /// [`WindProfile::scaled_rotated`] to it as well.
    pub fn mean_scaled_rotated(&self, k: f64, deg: f64) -> Self {
        let mut w = self.clone();
        let c = self.constant_mps();
        let [e, n] = scale_rotate([c[0], c[1]], k, deg);
        w.velocity_mps = [e, n, c[2]];
        w.from_deg = None;
        w.speed_mps = None;
        if let Some(s) = w.shear.as_mut() {
            s.reference_velocity_mps = scale_rotate(s.reference_mps(), k, deg);
            s.reference_from_deg = None;
            s.reference_speed_mps = None;
        }
        w
    }
}

impl ShearParams {
    /// The reference wind `[east, north]`, m/s: `reference_velocity_mps` plus the one given by
    /// `reference_from_deg` and `reference_speed_mps`.
    pub fn reference_mps(&self) -> [f64; 2] {
        plus_polar(
            self.reference_velocity_mps,
            self.reference_from_deg,
            self.reference_speed_mps,
        )
    }
}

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

    /// Horizontal wind at altitude `z`.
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

/// Precomputed unit-variance Dryden series and the scaling data.
#[derive(Debug, Clone)]
struct Turbulence {
    w20_fps: f64,
    dt: f64,
    /// Interleaved `[u, v, w]` unit-variance samples at `k dt`.
    series: Vec<[f64; 3]>,
}

/// MIL-F-8785C low-altitude scale lengths (ft) and intensity ratios at altitude `h` ft.
fn dryden_low_altitude(h_ft: f64) -> (f64, f64, f64) {
    let h = h_ft.clamp(10.0, 1000.0);
    let c = 0.177 + 0.000823 * h;
    let l_uv = h / c.powf(1.2);
    let l_w = h;
    let sigma_ratio = 1.0 / c.powf(0.4); // sigma_u / sigma_w
    (l_uv, l_w, sigma_ratio)
}

impl Turbulence {
    fn new(p: &TurbulenceParams, duration_s: f64) -> Self {
        let w20_kt = p.w20_kt.unwrap_or(match p.intensity {
            TurbulenceIntensity::Light => 15.0,
            TurbulenceIntensity::Moderate => 30.0,
            TurbulenceIntensity::Severe => 45.0,
        });
        let w20_fps = w20_kt * KNOT / FOOT;
        let v_ref = p.reference_airspeed_mps.max(p.min_airspeed_mps) / FOOT; // ft/s
        let (l_uv, l_w, _) = dryden_low_altitude(p.reference_altitude_m / FOOT);
        let t = [l_uv / v_ref, l_uv / v_ref, l_w / v_ref];
        let dt = p.dt_s;
        let n = (duration_s.max(0.0) / dt).ceil() as usize + 2;
        let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
        let mut gauss = move || {
            // Box-Muller; 1 - u keeps the logarithm finite.
            let u1: f64 = 1.0 - rng.random::<f64>();
            let u2: f64 = rng.random::<f64>();
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        };
        // Unit-intensity white noise through 1/(1+Ts): stationary variance 1/(2T); through
        // (1+sqrt3 Ts)/(1+Ts)^2 = sqrt3/(1+Ts) + (1-sqrt3)/(1+Ts)^2: variance 1/T.
        let a: [f64; 3] = std::array::from_fn(|i| (-dt / t[i]).exp());
        let b: [f64; 3] = std::array::from_fn(|i| ((1.0 - a[i] * a[i]) / (2.0 * t[i])).sqrt());
        let mut y1 = [0.0f64; 3];
        let mut y2 = [0.0f64; 3];
        let warmup = (10.0 * t[0].max(t[2]) / dt).ceil() as usize;
        let s3 = 3.0f64.sqrt();
        let mut series = Vec::with_capacity(n);
        for k in 0..warmup + n {
            let mut out = [0.0; 3];
            for i in 0..3 {
                let y1_old = y1[i];
                y1[i] = a[i] * y1[i] + b[i] * gauss();
                y2[i] = a[i] * y2[i] + (1.0 - a[i]) * y1_old;
                out[i] = if i == 0 {
                    (2.0 * t[i]).sqrt() * y1[i]
                } else {
                    t[i].sqrt() * (s3 * y1[i] + (1.0 - s3) * y2[i])
                };
            }
            if k >= warmup {
                series.push(out);
            }
        }
        Self {
            w20_fps,
            dt,
            series,
        }
    }

    #[inline]
    fn at(&self, t: f64, z: f64) -> Vec3 {
        let s = (t.max(0.0)) / self.dt;
        let n = self.series.len();
        let i = (s.floor() as usize).min(n - 2);
        let w = (s - i as f64).clamp(0.0, 1.0);
        let (a, b) = (self.series[i], self.series[i + 1]);
        let (_, _, ratio) = dryden_low_altitude(z / FOOT);
        let sigma_w = 0.1 * self.w20_fps * FOOT; // m/s
        let sigma_uv = sigma_w * ratio;
        Vec3::new(
            sigma_uv * (a[0] + w * (b[0] - a[0])),
            sigma_uv * (a[1] + w * (b[1] - a[1])),
            sigma_w * (a[2] + w * (b[2] - a[2])),
        )
    }
}

/// Gust data prepared for evaluation.
#[derive(Debug, Clone)]
struct Gust {
    amplitude: Vec3,
    time_form: bool,
    start: f64,
    ramp: f64,
    hold: Option<f64>,
}

impl Gust {
    #[inline]
    fn at(&self, t: f64, z: f64) -> Vec3 {
        let s = if self.time_form {
            t - self.start
        } else {
            self.start - z
        };
        self.amplitude * one_minus_cosine_shape(s, self.ramp, self.hold)
    }
}

/// The MIL-F-8785C 1-cosine shape, 0 to 1 over `ramp`, then 1 (no hold) or 1 for `hold` and
/// back to 0 over another `ramp`.
#[inline]
pub fn one_minus_cosine_shape(s: f64, ramp: f64, hold: Option<f64>) -> f64 {
    use std::f64::consts::PI;
    if s <= 0.0 {
        0.0
    } else if s <= ramp {
        0.5 * (1.0 - (PI * s / ramp).cos())
    } else {
        match hold {
            None => 1.0,
            Some(h) if s <= ramp + h => 1.0,
            Some(h) if s <= 2.0 * ramp + h => 0.5 * (1.0 + (PI * (s - ramp - h) / ramp).cos()),
            Some(_) => 0.0,
        }
    }
}

/// The wind field of one run: an immutable, reproducible function of (t, position).
#[derive(Debug, Clone)]
pub struct WindField {
    constant: Vec3,
    shear: Option<ShearParams>,
    profile: Option<WindProfile>,
    gust: Option<Gust>,
    turbulence: Option<Turbulence>,
}

impl WindField {
    /// Still air.
    pub fn calm() -> Self {
        Self {
            constant: Vec3::zeros(),
            shear: None,
            profile: None,
            gust: None,
            turbulence: None,
        }
    }

    /// Build from validated params, the tabulated profile (if `params.profile_table` is set the
    /// caller parses it with [`parse_wind_profile_csv`]) and the run duration (the turbulence
    /// series is precomputed over `[0, duration_s]` and held beyond).
    pub fn new(params: &WindParams, profile: Option<WindProfile>, duration_s: f64) -> Self {
        let gust = params.gust.as_ref().map(|g| {
            let dir = match g.from_deg {
                Some(d) => {
                    let [e, n] = crate::sounding::from_direction(d, 1.0);
                    Vec3::new(e, n, 0.0)
                }
                None => Vec3::from(g.direction).normalize(),
            };
            let time_form = g.start_time_s.is_some();
            Gust {
                amplitude: dir * g.amplitude_mps,
                time_form,
                start: if time_form {
                    g.start_time_s.unwrap_or(0.0)
                } else {
                    g.start_altitude_m.unwrap_or(0.0)
                },
                ramp: if time_form {
                    g.duration_s.unwrap_or(1.0)
                } else {
                    g.length_m.unwrap_or(1.0)
                },
                hold: if time_form { g.hold_s } else { g.hold_m },
            }
        });
        Self {
            constant: Vec3::from(params.constant_mps()),
            shear: params.shear.as_ref().map(|s| ShearParams {
                reference_velocity_mps: s.reference_mps(),
                reference_from_deg: None,
                reference_speed_mps: None,
                ..s.clone()
            }),
            profile,
            gust,
            turbulence: params
                .turbulence
                .as_ref()
                .map(|t| Turbulence::new(t, duration_s)),
        }
    }

    /// Wind velocity (world, m/s) at time `t` and world position `r` (z = height above
    /// ground).
    #[inline]
    pub fn velocity(&self, t: f64, r: &Vec3) -> Vec3 {
        let z = r.z;
        let mut w = self.constant;
        if let Some(s) = &self.shear {
            let f = if z <= 0.0 {
                0.0
            } else {
                match s.law {
                    ShearLaw::Power => (z / s.reference_height_m).powf(s.exponent),
                    ShearLaw::Log => {
                        if z <= s.roughness_length_m {
                            0.0
                        } else {
                            (z / s.roughness_length_m).ln()
                                / (s.reference_height_m / s.roughness_length_m).ln()
                        }
                    }
                }
            };
            w.x += f * s.reference_velocity_mps[0];
            w.y += f * s.reference_velocity_mps[1];
        }
        if let Some(p) = &self.profile {
            let (e, n) = p.at(z);
            w.x += e;
            w.y += n;
        }
        if let Some(g) = &self.gust {
            w += g.at(t, z);
        }
        if let Some(tb) = &self.turbulence {
            w += tb.at(t, z);
        }
        w
    }

    /// True when the field is zero everywhere.
    pub fn is_calm(&self) -> bool {
        self.constant == Vec3::zeros()
            && self.shear.is_none()
            && self.profile.is_none()
            && self.gust.is_none()
            && self.turbulence.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_rotate_turns_the_from_direction() {
        use crate::sounding::from_direction;
        let v = from_direction(270.0, 10.0);
        let [e, n] = scale_rotate(v, 1.5, 10.0);
        let w = from_direction(280.0, 15.0);
        assert!(
            (e - w[0]).abs() < 1e-12 && (n - w[1]).abs() < 1e-12,
            "{e} {n} {w:?}"
        );
        let p = WindParams {
            from_deg: Some(90.0),
            speed_mps: Some(4.0),
            velocity_mps: [0.0, 0.0, 0.5],
            ..Default::default()
        };
        p.validate().unwrap();
        let q = p.mean_scaled_rotated(0.5, -90.0); // from the north at 2 m/s
        assert!(q.velocity_mps[0].abs() < 1e-12 && (q.velocity_mps[1] + 2.0).abs() < 1e-12);
        assert_eq!(q.velocity_mps[2], 0.5);
        let bad = WindParams {
            from_deg: Some(90.0),
            speed_mps: Some(4.0),
            velocity_mps: [1.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(bad.validate().unwrap_err().key, "wind.from_deg");
        let half = WindParams {
            from_deg: Some(90.0),
            ..Default::default()
        };
        assert_eq!(half.validate().unwrap_err().key, "wind.speed_mps");
    }

    #[test]
    fn one_minus_cosine_reaches_amplitude_and_holds() {
        assert_eq!(one_minus_cosine_shape(-1.0, 2.0, None), 0.0);
        assert!((one_minus_cosine_shape(1.0, 2.0, None) - 0.5).abs() < 1e-15);
        assert_eq!(one_minus_cosine_shape(5.0, 2.0, None), 1.0);
        assert_eq!(one_minus_cosine_shape(3.0, 2.0, Some(2.0)), 1.0);
        assert!((one_minus_cosine_shape(5.0, 2.0, Some(2.0)) - 0.5).abs() < 1e-15);
        assert_eq!(one_minus_cosine_shape(7.0, 2.0, Some(2.0)), 0.0);
    }

    #[test]
    fn components_add_up() {
        let p = WindParams {
            velocity_mps: [1.0, 0.0, 0.0],
            shear: Some(ShearParams {
                reference_from_deg: None,
                reference_speed_mps: None,
                law: ShearLaw::Power,
                reference_height_m: 10.0,
                reference_velocity_mps: [0.0, 2.0],
                exponent: 1.0 / 7.0,
                roughness_length_m: 0.03,
            }),
            gust: Some(GustParams {
                amplitude_mps: 4.0,
                direction: [0.0, 2.0, 0.0],
                from_deg: None,
                start_time_s: Some(10.0),
                duration_s: Some(2.0),
                hold_s: None,
                start_altitude_m: None,
                length_m: None,
                hold_m: None,
            }),
            ..Default::default()
        };
        p.validate().unwrap();
        let f = WindField::new(&p, None, 100.0);
        let w = f.velocity(20.0, &Vec3::new(0.0, 0.0, 10.0));
        assert!((w - Vec3::new(1.0, 6.0, 0.0)).norm() < 1e-12, "{w}");
        let w = f.velocity(0.0, &Vec3::new(0.0, 0.0, 1280.0));
        assert!((w.y - 2.0 * 2.0).abs() < 1e-12, "(128)^(1/7) = 2: {w}");
    }

    #[test]
    fn log_law_is_zero_at_roughness_length_and_reference_at_reference_height() {
        let p = WindParams {
            shear: Some(ShearParams {
                reference_from_deg: None,
                reference_speed_mps: None,
                law: ShearLaw::Log,
                reference_height_m: 10.0,
                reference_velocity_mps: [5.0, 0.0],
                exponent: 1.0 / 7.0,
                roughness_length_m: 0.03,
            }),
            ..Default::default()
        };
        let f = WindField::new(&p, None, 1.0);
        assert!((f.velocity(0.0, &Vec3::new(0.0, 0.0, 10.0)).x - 5.0).abs() < 1e-12);
        assert_eq!(f.velocity(0.0, &Vec3::new(0.0, 0.0, 0.02)).x, 0.0);
    }

    #[test]
    fn altitude_gust_grows_with_altitude_lost() {
        let p = WindParams {
            gust: Some(GustParams {
                amplitude_mps: 6.0,
                direction: [1.0, 0.0, 0.0],
                from_deg: None,
                start_time_s: None,
                duration_s: None,
                hold_s: None,
                start_altitude_m: Some(500.0),
                length_m: Some(20.0),
                hold_m: None,
            }),
            ..Default::default()
        };
        p.validate().unwrap();
        let f = WindField::new(&p, None, 1.0);
        assert_eq!(f.velocity(0.0, &Vec3::new(0.0, 0.0, 510.0)).x, 0.0);
        assert!((f.velocity(0.0, &Vec3::new(0.0, 0.0, 490.0)).x - 3.0).abs() < 1e-12);
        assert_eq!(f.velocity(0.0, &Vec3::new(0.0, 0.0, 100.0)).x, 6.0);
    }

    #[test]
    fn gust_with_both_forms_is_rejected_with_its_key() {
        let mut p = WindParams {
            gust: Some(GustParams {
                amplitude_mps: 6.0,
                direction: [1.0, 0.0, 0.0],
                from_deg: None,
                start_time_s: Some(1.0),
                duration_s: Some(1.0),
                hold_s: None,
                start_altitude_m: Some(500.0),
                length_m: Some(20.0),
                hold_m: None,
            }),
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().key, "wind.gust.length_m");
        p.gust.as_mut().unwrap().start_altitude_m = None;
        p.gust.as_mut().unwrap().length_m = None;
        p.gust.as_mut().unwrap().duration_s = Some(-1.0);
        assert_eq!(p.validate().unwrap_err().key, "wind.gust.duration_s");
    }

    #[test]
    fn dryden_series_is_reproducible_and_has_the_specified_intensity() {
        let tp = TurbulenceParams {
            intensity: TurbulenceIntensity::Moderate,
            w20_kt: None,
            seed: 7,
            reference_airspeed_mps: 9.0,
            min_airspeed_mps: 1.0,
            reference_altitude_m: 30.0,
            dt_s: 0.05,
        };
        let p = WindParams {
            turbulence: Some(tp),
            ..Default::default()
        };
        let a = WindField::new(&p, None, 4000.0);
        let b = WindField::new(&p, None, 4000.0);
        let r = Vec3::new(0.0, 0.0, 30.0);
        let mut sum = [0.0f64; 3];
        let n = 80_000;
        for k in 0..n {
            let t = k as f64 * 0.05;
            let wa = a.velocity(t, &r);
            assert_eq!(wa, b.velocity(t, &r));
            for i in 0..3 {
                sum[i] += wa[i] * wa[i];
            }
        }
        // sigma_w = 0.1 W20 = 3 kt at any altitude; scale length at 30 m is ~100 ft, so 4000 s
        // hold hundreds of correlation times: the sample rms is within ~10 %.
        let sigma_w = 0.1 * 30.0 * KNOT;
        let rms_w = (sum[2] / n as f64).sqrt();
        assert!((rms_w / sigma_w - 1.0).abs() < 0.12, "{rms_w} vs {sigma_w}");
        let (_, _, ratio) = dryden_low_altitude(30.0 / FOOT);
        let rms_u = (sum[0] / n as f64).sqrt();
        assert!((rms_u / (sigma_w * ratio) - 1.0).abs() < 0.15, "{rms_u}");
    }

    #[test]
    fn wind_profile_parses_and_interpolates() {
        let text = "altitude_m,wind_east_mps,wind_north_mps\n0,1,0\n100,3,-2\n";
        let p = parse_wind_profile_csv(text, "w.csv").unwrap();
        assert_eq!(p.at(50.0), (2.0, -1.0));
        assert_eq!(p.at(500.0), (3.0, -2.0));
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
