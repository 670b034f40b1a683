//! Monte Carlo landing dispersion: N drops with randomly perturbed inputs, flown in parallel,
//! and the statistics of where they land.
//!
//! # Reproducibility
//! Run `i` draws its inputs from its own generator, ChaCha8 seeded with
//! `seed_from_u64(seed)` on stream `i` (`set_stream(i)`), so a run's inputs are a pure
//! function of `(seed, i)`: results do not depend on the number of threads or on the order in
//! which rayon schedules the runs, and are collected by index. Every run draws the same
//! amount of randomness whatever is enabled (two uniforms per uncertain input in a fixed order,
//! then one `u64` for the turbulence seed, then two uniforms each for the wind scale and
//! turn), so switching one input on does not change the draws of the others.
//!
//! # Inputs drawn per run
//! Offsets (a distribution `none` means 0): release point east/north/altitude, release
//! velocity east/north/up, a constant wind offset east/north (added to `wind.velocity_mps`
//! over the whole altitude range, after the scale and turn below), the payload mass offset (the payload's inertia is scaled with
//! its mass: same shape, different density). Factors (`none` means 1): the canopy C_D scale
//! (the whole C_D column of the canopy table; C_m unchanged). With
//! `random_turbulence_seed = true` each run replaces `wind.turbulence.seed` by its own draw.
//! The mean wind profile (constant wind, shear, tabulated profile or sounding) is scaled by
//! `wind_profile_scale` (`none` = 1) and turned by `wind_profile_rotation_deg` (`none` = 0,
//! positive veers); these two are drawn after the turbulence seed.
//!
//! A normal draw uses Box-Muller, `z = sqrt(-2 ln(1 - u1)) cos(2 pi u2)`; a uniform one
//! `low + (high - low) u1`.

use crate::carp::{solve_carp, CarpParams};
use crate::case::{
    build_model, fly, integrator_check_m, release_of, scale_canopy_drag, set_release, DropCase,
    IntegratorChoice,
};
use crate::geo::{scatter_geojson, GeoLanding, GeodeticOrigin};
use crate::landing::{classify, LandingBounds, LandingStatus};
use crate::stats::ScatterStats;
use crate::PlanningError;
use paradyn_core::error::check;
use paradyn_core::InputError;
use paradyn_flight::StopReason;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// An uncertain input. TOML: `{ dist = "none" }`, `{ dist = "normal", mean = 0, sigma = 20 }`,
/// `{ dist = "uniform", low = -5, high = 5 }`; an absent key is `none`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// No uncertainty: the nominal value.
    #[default]
    None,
    /// Gaussian with `mean` and standard deviation `sigma` (>= 0).
    Normal {
        /// Mean; absent: the neutral value (0 for an offset, 1 for a factor).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mean: Option<f64>,
        /// Standard deviation, >= 0.
        sigma: f64,
    },
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound, >= low.
        high: f64,
    },
}

impl Distribution {
    /// A draw from two independent uniforms in [0, 1); `none` gives `neutral`.
    pub fn sample(&self, neutral: f64, u1: f64, u2: f64) -> f64 {
        match *self {
            Distribution::None => neutral,
            Distribution::Normal { mean, sigma } => {
                let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                mean.unwrap_or(neutral) + sigma * z
            }
            Distribution::Uniform { low, high } => low + (high - low) * u1,
        }
    }

    /// Smallest value the distribution plausibly draws (mean - 6 sigma for a normal).
    fn plausible_min(&self, neutral: f64) -> f64 {
        match *self {
            Distribution::None => neutral,
            Distribution::Normal { mean, sigma } => mean.unwrap_or(neutral) - 6.0 * sigma,
            Distribution::Uniform { low, .. } => low,
        }
    }

    /// Validate under `key`.
    pub fn validate(&self, key: &str) -> Result<(), InputError> {
        let w = |e: InputError| e.within(key);
        match *self {
            Distribution::None => Ok(()),
            Distribution::Normal { mean, sigma } => {
                if let Some(mean) = mean {
                    check::finite("mean", mean).map_err(w)?;
                }
                check::non_negative("sigma", sigma).map_err(w)
            }
            Distribution::Uniform { low, high } => {
                check::finite("low", low).map_err(w)?;
                check::finite("high", high).map_err(w)?;
                if low > high {
                    return Err(w(InputError::new(
                        "low",
                        format!("must be <= high, got low {low} > high {high}"),
                    )));
                }
                Ok(())
            }
        }
    }

    /// True for `none`.
    pub fn is_none(&self) -> bool {
        matches!(self, Distribution::None)
    }
}

/// Config section `dispersion`. Offsets are added to the nominal case; see the module doc.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DispersionParams {
    /// Number of runs. Default 1000.
    pub runs: usize,
    /// Seed of the per-run generators. Default 1.
    pub seed: u64,
    /// Target `[east, north]`, m; when given, CEPs about it are reported too. Default none.
    pub target_m: Option<[f64; 2]>,
    /// Release point offset east, m.
    pub release_east_m: Distribution,
    /// Release point offset north, m.
    pub release_north_m: Distribution,
    /// Release altitude offset, m.
    pub release_altitude_m: Distribution,
    /// Release velocity offset east, m/s.
    pub release_velocity_east_mps: Distribution,
    /// Release velocity offset north, m/s.
    pub release_velocity_north_mps: Distribution,
    /// Release velocity offset up, m/s.
    pub release_velocity_up_mps: Distribution,
    /// Constant wind offset east for the whole run, m/s.
    pub wind_east_mps: Distribution,
    /// Constant wind offset north for the whole run, m/s.
    pub wind_north_mps: Distribution,
    /// Factor on the mean wind (constant, shear and the tabulated profile or sounding) for the
    /// whole run (`none` = 1): a forecast's speed error. A normal draw below 0 is taken as 0
    /// (calm; 3e-7 of the draws at sigma 0.2).
    pub wind_profile_scale: Distribution,
    /// Turn of the mean wind, deg, in the sense of the wind direction (positive veers:
    /// from 270 to 280 deg), for the whole run (`none` = 0): a forecast's direction error.
    pub wind_profile_rotation_deg: Distribution,
    /// Give each run its own Dryden turbulence seed (needs `wind.turbulence`). Default false.
    pub random_turbulence_seed: bool,
    /// Payload mass offset, kg (inertia scales with mass).
    pub mass_offset_kg: Distribution,
    /// Factor on the canopy C_D table (`none` = 1).
    pub cd_scale: Distribution,
    /// Integrator settings: `fast` (default) or `flight`.
    pub integrator: IntegratorChoice,
    /// Geodetic position of the world origin; when given, the report carries GeoJSON.
    pub geodetic_origin: Option<GeodeticOrigin>,
    /// Vertices of each ellipse polygon in the GeoJSON. Default 72.
    pub ellipse_segments: usize,
    /// `given` (default): disperse about the release of the flight inputs; `carp`: solve the
    /// CARP (section `carp`) first and disperse about its release point, with the CEP about
    /// its target.
    pub release: DispersionRelease,
    /// What counts as a physical landing (`dispersion.landing`).
    pub landing: LandingBounds,
    /// Largest fraction of failed runs (not a physical landing) before the dispersion fails
    /// (exit code 3), in [0, 1]. Default 0.01.
    pub max_failed_fraction: f64,
}

/// `dispersion.release`: the release point the runs are dispersed about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DispersionRelease {
    /// The release of the flight inputs (`flight.initial` or `flight.release`).
    #[default]
    Given,
    /// The CARP solution for `carp.target_m`.
    Carp,
}

/// The default dispersion: realistic one-sigma errors of an unguided airdrop
/// (docs/planning.md, "Default uncertainties", gives the reasoning and sources): release point
/// 20 m east and north, release altitude 10 m, release velocity 1 m/s horizontally and
/// 0.5 m/s vertically, mean wind 1.5 m/s per component, payload mass 1 kg, canopy C_D 5 %.
impl Default for DispersionParams {
    fn default() -> Self {
        let n = |sigma: f64| Distribution::Normal { mean: None, sigma };
        Self {
            release_east_m: n(20.0),
            release_north_m: n(20.0),
            release_altitude_m: n(10.0),
            release_velocity_east_mps: n(1.0),
            release_velocity_north_mps: n(1.0),
            release_velocity_up_mps: n(0.5),
            wind_east_mps: n(1.5),
            wind_north_mps: n(1.5),
            mass_offset_kg: n(1.0),
            cd_scale: n(0.05),
            ..Self::exact()
        }
    }
}

impl DispersionParams {
    /// No uncertainty at all (every input `none`): every run is the nominal drop. A base for
    /// studies of one error source at a time.
    pub fn exact() -> Self {
        Self {
            runs: 1000,
            seed: 1,
            target_m: None,
            release_east_m: Distribution::None,
            release_north_m: Distribution::None,
            release_altitude_m: Distribution::None,
            release_velocity_east_mps: Distribution::None,
            release_velocity_north_mps: Distribution::None,
            release_velocity_up_mps: Distribution::None,
            wind_east_mps: Distribution::None,
            wind_north_mps: Distribution::None,
            wind_profile_scale: Distribution::None,
            wind_profile_rotation_deg: Distribution::None,
            random_turbulence_seed: false,
            mass_offset_kg: Distribution::None,
            cd_scale: Distribution::None,
            integrator: IntegratorChoice::Fast,
            geodetic_origin: None,
            ellipse_segments: 72,
            release: DispersionRelease::Given,
            landing: LandingBounds::default(),
            max_failed_fraction: 0.01,
        }
    }
}

impl DispersionParams {
    /// The uncertain inputs in draw order, with their keys.
    fn inputs(&self) -> [(&'static str, &Distribution); 10] {
        [
            ("release_east_m", &self.release_east_m),
            ("release_north_m", &self.release_north_m),
            ("release_altitude_m", &self.release_altitude_m),
            ("release_velocity_east_mps", &self.release_velocity_east_mps),
            (
                "release_velocity_north_mps",
                &self.release_velocity_north_mps,
            ),
            ("release_velocity_up_mps", &self.release_velocity_up_mps),
            ("wind_east_mps", &self.wind_east_mps),
            ("wind_north_mps", &self.wind_north_mps),
            ("mass_offset_kg", &self.mass_offset_kg),
            ("cd_scale", &self.cd_scale),
        ]
    }

    /// Validate on its own; keys are prefixed `dispersion.`.
    pub fn validate(&self) -> Result<(), InputError> {
        self.validate_inner().map_err(|e| e.within("dispersion"))
    }

    fn validate_inner(&self) -> Result<(), InputError> {
        if self.runs == 0 || self.runs > 10_000_000 {
            return Err(InputError::new(
                "runs",
                format!("must be within [1, 10000000], got {}", self.runs),
            ));
        }
        if let Some(t) = &self.target_m {
            check::finite_all("target_m", t)?;
        }
        for (k, d) in self.inputs() {
            d.validate(k)?;
        }
        self.wind_profile_scale.validate("wind_profile_scale")?;
        self.wind_profile_rotation_deg
            .validate("wind_profile_rotation_deg")?;
        if self.cd_scale.plausible_min(1.0) <= 0.0 {
            return Err(InputError::new(
                "cd_scale",
                "must stay positive: need low > 0 (uniform) or mean > 6 sigma (normal)",
            ));
        }
        if let Distribution::Uniform { low, .. } = self.wind_profile_scale {
            if low < 0.0 {
                return Err(InputError::new(
                    "wind_profile_scale",
                    format!("low must be >= 0 (a negative factor reverses the wind), got {low}"),
                ));
            }
        }
        if let Some(o) = &self.geodetic_origin {
            o.validate()?;
        }
        if !(8..=10_000).contains(&self.ellipse_segments) {
            return Err(InputError::new(
                "ellipse_segments",
                format!("must be within [8, 10000], got {}", self.ellipse_segments),
            ));
        }
        check::in_range("max_failed_fraction", self.max_failed_fraction, 0.0, 1.0)?;
        self.landing.validate()
    }

    /// Validate against the case it will perturb (mass stays positive, turbulence present
    /// when its seed is randomised).
    pub fn validate_for(&self, case: &DropCase) -> Result<(), InputError> {
        self.validate()?;
        let m = case.payload.mass_kg;
        if self.mass_offset_kg.plausible_min(0.0) <= -m {
            return Err(InputError::new(
                "dispersion.mass_offset_kg",
                format!("the payload mass {m} kg plus the offset must stay positive"),
            ));
        }
        if self.random_turbulence_seed && case.wind.turbulence.is_none() {
            return Err(InputError::new(
                "dispersion.random_turbulence_seed",
                "is true but `wind.turbulence` is not set",
            ));
        }
        Ok(())
    }
}

/// The inputs drawn for one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunInputs {
    /// Release point offset `[east, north, up]`, m.
    pub release_offset_m: [f64; 3],
    /// Release velocity offset `[east, north, up]`, m/s.
    pub release_velocity_offset_mps: [f64; 3],
    /// Constant wind offset `[east, north]`, m/s.
    pub wind_offset_mps: [f64; 2],
    /// Payload mass flown, kg.
    pub mass_kg: f64,
    /// Canopy C_D factor.
    pub cd_scale: f64,
    /// Turbulence seed (when randomised).
    pub turbulence_seed: Option<u64>,
    /// Factor on the mean wind.
    #[serde(default = "one")]
    pub wind_scale: f64,
    /// Turn of the mean wind, deg.
    #[serde(default)]
    pub wind_rotation_deg: f64,
}

fn one() -> f64 {
    1.0
}

/// How a run ended ([`LandingStatus`]; the name is kept for the API).
pub type RunStatus = LandingStatus;

/// One run: its index, inputs and landing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run index (0-based).
    pub index: usize,
    /// Inputs drawn.
    pub inputs: RunInputs,
    /// Outcome.
    pub status: RunStatus,
    /// Ground impact point `[east, north]`, m (also for an inverted or out-of-band
    /// impact, which the statistics leave out).
    pub landing_m: Option<[f64; 2]>,
    /// Time from release to ground impact, s.
    pub landing_time_s: Option<f64>,
    /// Canopy angle of attack at the end of the run, deg.
    pub canopy_alpha_deg: Option<f64>,
    /// Descent rate over the last 50 m before impact, m/s.
    pub descent_rate_mps: Option<f64>,
    /// Time the run ended, s.
    pub end_time_s: f64,
}

impl RunRecord {
    /// Column names of [`RunRecord::csv_fields`] (for `landings.csv`).
    pub const CSV_HEADER: &'static str = "index,status,landing_east_m,landing_north_m,\
landing_time_s,canopy_alpha_deg,descent_rate_mps,end_time_s,release_offset_east_m,release_offset_north_m,release_offset_up_m,\
release_velocity_offset_east_mps,release_velocity_offset_north_mps,\
release_velocity_offset_up_mps,wind_offset_east_mps,wind_offset_north_mps,mass_kg,cd_scale,\
turbulence_seed,wind_scale,wind_rotation_deg";

    /// The record as CSV fields (empty for absent values; floats in shortest round-trip form).
    pub fn csv_fields(&self) -> Vec<String> {
        let f = |v: f64| format!("{v:?}");
        let o = |v: Option<f64>| v.map(f).unwrap_or_default();
        let i = &self.inputs;
        vec![
            self.index.to_string(),
            self.status.name().into(),
            o(self.landing_m.map(|p| p[0])),
            o(self.landing_m.map(|p| p[1])),
            o(self.landing_time_s),
            o(self.canopy_alpha_deg),
            o(self.descent_rate_mps),
            f(self.end_time_s),
            f(i.release_offset_m[0]),
            f(i.release_offset_m[1]),
            f(i.release_offset_m[2]),
            f(i.release_velocity_offset_mps[0]),
            f(i.release_velocity_offset_mps[1]),
            f(i.release_velocity_offset_mps[2]),
            f(i.wind_offset_mps[0]),
            f(i.wind_offset_mps[1]),
            f(i.mass_kg),
            f(i.cd_scale),
            i.turbulence_seed.map(|s| s.to_string()).unwrap_or_default(),
            f(i.wind_scale),
            f(i.wind_rotation_deg),
        ]
    }
}

/// Result of [`run_dispersion`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DispersionReport {
    /// Runs requested.
    pub runs: usize,
    /// Runs flown to an end (landed, max time or diverged).
    pub runs_completed: usize,
    /// Runs that landed physically (the statistics use these).
    pub runs_landed: usize,
    /// Runs that ended without a physical landing (the four kinds below).
    pub runs_failed: usize,
    /// Runs that landed with the canopy inverted.
    pub runs_inverted: usize,
    /// Runs that landed descending outside the band of their equilibrium rate.
    pub runs_descent_rate_out_of_band: usize,
    /// Runs whose state became non-finite.
    pub runs_diverged: usize,
    /// Runs still in the air at `flight.max_time_s`.
    pub runs_max_time: usize,
    /// `runs_failed / runs_completed`.
    pub failed_fraction: f64,
    /// More than `max_failed_fraction` of the completed runs failed: the dispersion's
    /// statistics do not describe the drop (the caller exits 3).
    pub too_many_failures: bool,
    /// True when the stop flag ended the dispersion early.
    pub interrupted: bool,
    /// With `release = "carp"`: the CARP solution dispersed about (`[east, north,
    /// altitude]`, m).
    pub carp_release_m: Option<[f64; 3]>,
    /// Seed.
    pub seed: u64,
    /// Nominal release point `[east, north, altitude]`, m.
    pub nominal_release_m: [f64; 3],
    /// Target, m (when given).
    pub target_m: Option<[f64; 2]>,
    /// Statistics of the landed runs (absent when none landed).
    pub stats: Option<ScatterStats>,
    /// Every run, by index.
    pub records: Vec<RunRecord>,
    /// GeoJSON FeatureCollection (with a geodetic origin and at least one landing).
    pub geojson: Option<serde_json::Value>,
    /// With `integrator = "fast"`: landing distance of the unperturbed drop flown with the
    /// fast preset and with the `flight` settings, m (an estimate of the preset's error).
    pub integrator_check_m: Option<f64>,
}

/// Flat key figures for `summary.json` (units in the names; absent figures are null).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DispersionSummary {
    /// Runs requested.
    pub runs: usize,
    /// Runs that landed.
    pub runs_landed: usize,
    /// Runs that failed (not a physical landing).
    pub runs_failed: usize,
    /// Runs that landed inverted.
    pub runs_inverted: usize,
    /// Runs that landed outside the descent-rate band.
    pub runs_descent_rate_out_of_band: usize,
    /// Runs that diverged.
    pub runs_diverged: usize,
    /// Runs that reached the time limit in the air.
    pub runs_max_time: usize,
    /// Fraction of the completed runs that failed.
    pub failed_fraction: f64,
    /// More than `max_failed_fraction` failed.
    pub too_many_failures: bool,
    /// Interrupted by the stop flag.
    pub interrupted: bool,
    /// CARP release point dispersed about, m (with `release = "carp"`).
    pub carp_release_m: Option<[f64; 3]>,
    /// Seed.
    pub seed: u64,
    /// CEP50 about the mean point, m.
    pub cep50_m: Option<f64>,
    /// CEP90 about the mean point, m.
    pub cep90_m: Option<f64>,
    /// CEP50 about the target, m.
    pub cep50_target_m: Option<f64>,
    /// CEP90 about the target, m.
    pub cep90_target_m: Option<f64>,
    /// Mean landing point east, m.
    pub mean_east_m: Option<f64>,
    /// Mean landing point north, m.
    pub mean_north_m: Option<f64>,
    /// Mean point's distance from the target, m.
    pub mean_miss_m: Option<f64>,
    /// Covariance east-east, m^2.
    pub cov_ee_m2: Option<f64>,
    /// Covariance east-north, m^2.
    pub cov_en_m2: Option<f64>,
    /// Covariance north-north, m^2.
    pub cov_nn_m2: Option<f64>,
    /// 1-sigma ellipse semi-major axis, m (k-sigma axes are k times these).
    pub sigma1_semi_major_m: Option<f64>,
    /// 1-sigma ellipse semi-minor axis, m.
    pub sigma1_semi_minor_m: Option<f64>,
    /// Major-axis bearing, deg clockwise from north, in [0, 180).
    pub ellipse_azimuth_deg: Option<f64>,
    /// Mean time from release to landing, s.
    pub mean_landing_time_s: Option<f64>,
    /// Fast-preset error estimate on the unperturbed drop, m.
    pub integrator_check_m: Option<f64>,
}

impl DispersionReport {
    /// The flat key figures.
    pub fn summary(&self) -> DispersionSummary {
        let s = self.stats.as_ref();
        let e1 = s.and_then(|s| s.ellipses.first());
        let times: Vec<f64> = self
            .records
            .iter()
            .filter(|r| r.status.is_landed())
            .filter_map(|r| r.landing_time_s)
            .collect();
        DispersionSummary {
            runs: self.runs,
            runs_landed: self.runs_landed,
            runs_failed: self.runs_failed,
            runs_inverted: self.runs_inverted,
            runs_descent_rate_out_of_band: self.runs_descent_rate_out_of_band,
            runs_diverged: self.runs_diverged,
            runs_max_time: self.runs_max_time,
            failed_fraction: self.failed_fraction,
            too_many_failures: self.too_many_failures,
            interrupted: self.interrupted,
            carp_release_m: self.carp_release_m,
            seed: self.seed,
            cep50_m: s.map(|s| s.cep50_m),
            cep90_m: s.map(|s| s.cep90_m),
            cep50_target_m: s.and_then(|s| s.cep50_target_m),
            cep90_target_m: s.and_then(|s| s.cep90_target_m),
            mean_east_m: s.map(|s| s.mean_m[0]),
            mean_north_m: s.map(|s| s.mean_m[1]),
            mean_miss_m: s.and_then(|s| s.mean_miss_m),
            cov_ee_m2: s.map(|s| s.covariance_m2[0][0]),
            cov_en_m2: s.map(|s| s.covariance_m2[0][1]),
            cov_nn_m2: s.map(|s| s.covariance_m2[1][1]),
            sigma1_semi_major_m: e1.map(|e| e.semi_major_m),
            sigma1_semi_minor_m: e1.map(|e| e.semi_minor_m),
            ellipse_azimuth_deg: e1.map(|e| e.azimuth_deg),
            mean_landing_time_s: (!times.is_empty())
                .then(|| times.iter().sum::<f64>() / times.len() as f64),
            integrator_check_m: self.integrator_check_m,
        }
    }
}

/// The inputs of run `index` (a pure function of `seed`, `index` and the distributions).
pub fn draw_inputs(params: &DispersionParams, nominal_mass_kg: f64, index: usize) -> RunInputs {
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    rng.set_stream(index as u64);
    let mut v = [0.0f64; 10];
    for (k, (key, d)) in params.inputs().iter().enumerate() {
        let u1: f64 = rng.random();
        let u2: f64 = rng.random();
        v[k] = d.sample(if *key == "cd_scale" { 1.0 } else { 0.0 }, u1, u2);
    }
    let turb_seed = rng.next_u64();
    // Drawn after the turbulence seed so that the draws above stay those of earlier versions.
    let mut wind_draw = |d: &Distribution, neutral: f64| {
        let u1: f64 = rng.random();
        let u2: f64 = rng.random();
        d.sample(neutral, u1, u2)
    };
    let wind_scale = wind_draw(&params.wind_profile_scale, 1.0).max(0.0);
    let wind_rotation_deg = wind_draw(&params.wind_profile_rotation_deg, 0.0);
    RunInputs {
        release_offset_m: [v[0], v[1], v[2]],
        release_velocity_offset_mps: [v[3], v[4], v[5]],
        wind_offset_mps: [v[6], v[7]],
        // Floors keep a far-tail draw physical; validation makes them practically unreachable.
        mass_kg: (nominal_mass_kg + v[8]).max(1e-3 * nominal_mass_kg),
        cd_scale: v[9].max(1e-3),
        turbulence_seed: params.random_turbulence_seed.then_some(turb_seed),
        wind_scale,
        wind_rotation_deg,
    }
}

/// Fly one run with the given inputs.
fn fly_run(
    case: &DropCase,
    params: &DispersionParams,
    index: usize,
    inputs: RunInputs,
    stop: &AtomicBool,
) -> RunRecord {
    let mut rec = RunRecord {
        index,
        inputs,
        status: RunStatus::Stopped,
        landing_m: None,
        landing_time_s: None,
        canopy_alpha_deg: None,
        descent_rate_mps: None,
        end_time_s: 0.0,
    };
    if stop.load(Ordering::Relaxed) {
        return rec;
    }
    let mut payload = case.payload.clone();
    let ratio = inputs.mass_kg / payload.mass_kg;
    payload.mass_kg = inputs.mass_kg;
    payload.inertia_axial_kg_m2 *= ratio;
    payload.inertia_transverse_kg_m2 *= ratio;
    let (k, deg) = (inputs.wind_scale, inputs.wind_rotation_deg);
    let turned = k != 1.0 || deg != 0.0;
    let mut wind = if turned {
        case.wind.mean_scaled_rotated(k, deg)
    } else {
        case.wind.clone()
    };
    let profile = match &case.wind_profile {
        Some(p) if turned => Some(p.scaled_rotated(k, deg)),
        p => p.clone(),
    };
    wind.velocity_mps[0] += inputs.wind_offset_mps[0];
    wind.velocity_mps[1] += inputs.wind_offset_mps[1];
    if let (Some(s), Some(t)) = (inputs.turbulence_seed, wind.turbulence.as_mut()) {
        t.seed = s;
    }
    let canopy = scale_canopy_drag(&case.canopy_table, inputs.cd_scale);
    let model = build_model(case, &payload, canopy, &wind, profile);
    let mut flight = case.flight.clone();
    let (r0, v0) = release_of(&flight);
    let o = inputs.release_offset_m;
    let dv = inputs.release_velocity_offset_mps;
    set_release(
        &mut flight,
        [r0[0] + o[0], r0[1] + o[1]],
        (r0[2] + o[2]).max(0.0),
        [v0[0] + dv[0], v0[1] + dv[1], v0[2] + dv[2]],
    );
    let settings = params.integrator.settings(&case.flight);
    let out = fly(&model, &flight, &settings, stop);
    let c = classify(&out, &model, &params.landing);
    rec.status = c.status;
    rec.canopy_alpha_deg = c.canopy_alpha_deg;
    rec.descent_rate_mps = c.descent_rate_mps;
    rec.end_time_s = out.final_state.t;
    if out.reason == StopReason::Landed {
        rec.landing_m = out.landing_position_m;
        rec.landing_time_s = out.landing_time_s;
    }
    rec
}

/// One line on a failed run: its index, status, reason and drawn inputs (for the log).
pub fn failure_message(r: &RunRecord) -> String {
    let i = &r.inputs;
    let why = match r.status {
        RunStatus::Inverted => format!(
            "landed at t = {:.1} s with the canopy inverted (angle of attack {:.1} deg)",
            r.end_time_s,
            r.canopy_alpha_deg.unwrap_or(f64::NAN)
        ),
        RunStatus::DescentRateOutOfBand => format!(
            "landed at t = {:.1} s descending at {:.2} m/s, outside the band",
            r.end_time_s,
            r.descent_rate_mps.unwrap_or(f64::NAN)
        ),
        RunStatus::Diverged => format!("diverged at t = {:.2} s", r.end_time_s),
        RunStatus::MaxTime => format!("still in the air at t = {:.1} s", r.end_time_s),
        RunStatus::Landed | RunStatus::Stopped => r.status.name().to_string(),
    };
    format!(
        "run {}: {why}; inputs: release offset {:?} m, velocity offset {:?} m/s, wind offset \
         {:?} m/s, wind scale {:.3}, wind turn {:.1} deg, mass {:.2} kg, C_D scale {:.4}",
        r.index,
        i.release_offset_m,
        i.release_velocity_offset_mps,
        i.wind_offset_mps,
        i.wind_scale,
        i.wind_rotation_deg,
        i.mass_kg,
        i.cd_scale
    )
}

/// [`run_dispersion`] honouring `params.release`: with `carp` it first solves the CARP of
/// `case` with `carp` and disperses about its release point and velocity, with the CEP about
/// its target (unless `target_m` is given). Errors of the CARP (a nominal drop that does not
/// land physically) are returned as they are.
pub fn run_dispersion_planned(
    case: &DropCase,
    params: &DispersionParams,
    carp: &CarpParams,
    progress: &(dyn Fn(usize) + Sync),
    stop: &AtomicBool,
) -> Result<DispersionReport, PlanningError> {
    match params.release {
        DispersionRelease::Given => run_dispersion(case, params, progress, stop),
        DispersionRelease::Carp => {
            let sol = solve_carp(case, carp, &|_| {}, stop)?;
            let r = [
                sol.release_point_m[0],
                sol.release_point_m[1],
                sol.release_altitude_m,
            ];
            let about = case.with_release(r, sol.release_velocity_mps);
            let p = DispersionParams {
                target_m: params.target_m.or(Some(carp.target_m)),
                ..params.clone()
            };
            let mut rep = run_dispersion(&about, &p, progress, stop)?;
            rep.carp_release_m = Some(r);
            Ok(rep)
        }
    }
}

/// Run the dispersion of `case` (nominal release from `case.flight.initial`) in parallel on
/// the current rayon pool. `progress` is called (from worker threads) with the number of runs
/// done so far; when `stop` becomes true the remaining runs are skipped, the report says
/// `interrupted` and its statistics cover the runs that landed. Results are independent of
/// the thread count (see the module doc).
pub fn run_dispersion(
    case: &DropCase,
    params: &DispersionParams,
    progress: &(dyn Fn(usize) + Sync),
    stop: &AtomicBool,
) -> Result<DispersionReport, PlanningError> {
    case.validate()?;
    params.validate_for(case)?;
    let done = AtomicUsize::new(0);
    let records: Vec<RunRecord> = (0..params.runs)
        .into_par_iter()
        .map(|i| {
            let inputs = draw_inputs(params, case.payload.mass_kg, i);
            let r = fly_run(case, params, i, inputs, stop);
            if r.status != RunStatus::Stopped {
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            }
            r
        })
        .collect();
    let mut report = assemble(case, params, records);
    report.integrator_check_m =
        integrator_check_m(params.integrator, &case.model(), &case.flight, stop);
    Ok(report)
}

/// Statistics, summary counts and GeoJSON from the records.
fn assemble(
    case: &DropCase,
    params: &DispersionParams,
    records: Vec<RunRecord>,
) -> DispersionReport {
    let landed: Vec<&RunRecord> = records.iter().filter(|r| r.status.is_landed()).collect();
    let points: Vec<[f64; 2]> = landed.iter().filter_map(|r| r.landing_m).collect();
    let stopped = records
        .iter()
        .filter(|r| r.status == RunStatus::Stopped)
        .count();
    let stats = (!points.is_empty()).then(|| ScatterStats::of(&points, params.target_m));
    let geojson = match (&params.geodetic_origin, &stats) {
        (Some(o), Some(s)) => {
            let l: Vec<GeoLanding> = landed
                .iter()
                .map(|r| GeoLanding {
                    index: r.index,
                    position_m: r.landing_m.unwrap_or_default(),
                    time_s: r.landing_time_s.unwrap_or(f64::NAN),
                })
                .collect();
            Some(scatter_geojson(
                o,
                &l,
                s.mean_m,
                params.target_m,
                &s.ellipses,
                params.ellipse_segments,
            ))
        }
        _ => None,
    };
    let count = |st: RunStatus| records.iter().filter(|r| r.status == st).count();
    let completed = records.len() - stopped;
    let failed = completed - points.len();
    let failed_fraction = if completed > 0 {
        failed as f64 / completed as f64
    } else {
        0.0
    };
    DispersionReport {
        runs: params.runs,
        runs_completed: completed,
        runs_landed: points.len(),
        runs_failed: failed,
        runs_inverted: count(RunStatus::Inverted),
        runs_descent_rate_out_of_band: count(RunStatus::DescentRateOutOfBand),
        runs_diverged: count(RunStatus::Diverged),
        runs_max_time: count(RunStatus::MaxTime),
        failed_fraction,
        too_many_failures: failed_fraction > params.max_failed_fraction,
        interrupted: stopped > 0,
        carp_release_m: None,
        seed: params.seed,
        nominal_release_m: release_of(&case.flight).0,
        target_m: params.target_m,
        stats,
        records,
        geojson,
        integrator_check_m: None,
    }
}
