//! Section `wind.turbulence`: Dryden turbulence (MIL-F-8785C low-altitude form, lengths in
//! feet inside the formulas): `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`,
//! `sigma_w = 0.1 W20`, `sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4`, `h` clamped
//! to [10, 1000] ft.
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

use super::{WindModel, WindSection};
use paradyn_core::error::check;
use paradyn_core::units::{FOOT, KNOT};
use paradyn_core::{InputError, Vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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

impl WindSection for TurbulenceParams {
    fn validate(&self) -> Result<(), InputError> {
        if let Some(v) = self.w20_kt {
            check::non_negative("w20_kt", v)?;
        }
        check::positive("reference_airspeed_mps", self.reference_airspeed_mps)?;
        check::positive("min_airspeed_mps", self.min_airspeed_mps)?;
        check::positive("reference_altitude_m", self.reference_altitude_m)?;
        check::in_range("dt_s", self.dt_s, 1e-4, 1.0)
    }

    fn build(&self, duration_s: f64) -> Arc<dyn WindModel> {
        Arc::new(Turbulence::new(self, duration_s))
    }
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
    /// The series over `[0, duration_s]` (held beyond).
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
}

impl WindModel for Turbulence {
    /// The series interpolated linearly at `t`, scaled by `sigma_uv(z)` (east, north) and
    /// `sigma_w` (up).
    #[inline]
    fn velocity(&self, t: f64, r: &Vec3) -> Vec3 {
        let s = (t.max(0.0)) / self.dt;
        let n = self.series.len();
        let i = (s.floor() as usize).min(n - 2);
        let w = (s - i as f64).clamp(0.0, 1.0);
        let (a, b) = (self.series[i], self.series[i + 1]);
        let (_, _, ratio) = dryden_low_altitude(r.z / FOOT);
        let sigma_w = 0.1 * self.w20_fps * FOOT; // m/s
        let sigma_uv = sigma_w * ratio;
        Vec3::new(
            sigma_uv * (a[0] + w * (b[0] - a[0])),
            sigma_uv * (a[1] + w * (b[1] - a[1])),
            sigma_w * (a[2] + w * (b[2] - a[2])),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wind::{WindField, WindParams};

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
}
