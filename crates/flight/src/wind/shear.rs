//! Section `wind.shear`: a horizontal wind growing with height along the reference wind
//! `V_ref` (given at `z_ref`). Power law `V(z) = V_ref (z / z_ref)^p`; log law
//! `V(z) = V_ref ln(z / z0) / ln(z_ref / z0)`, zero at and below the roughness length `z0`;
//! both zero at and below the ground.

use super::{plus_polar, polar_form, WindModel, WindSection};
use paradyn_core::error::check;
use paradyn_core::{InputError, Vec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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

impl WindSection for ShearParams {
    fn validate(&self) -> Result<(), InputError> {
        check::positive("reference_height_m", self.reference_height_m)?;
        check::finite_all("reference_velocity_mps", &self.reference_velocity_mps)?;
        polar_form(
            ("reference_from_deg", self.reference_from_deg),
            ("reference_speed_mps", self.reference_speed_mps),
            (
                "reference_velocity_mps",
                self.reference_velocity_mps != [0.0; 2],
            ),
        )?;
        check::in_range("exponent", self.exponent, 0.0, 1.0)?;
        check::positive("roughness_length_m", self.roughness_length_m)?;
        if self.law == ShearLaw::Log && self.roughness_length_m >= self.reference_height_m {
            return Err(InputError::new(
                "roughness_length_m",
                "must be below reference_height_m",
            ));
        }
        Ok(())
    }

    fn build(&self, _duration_s: f64) -> Arc<dyn WindModel> {
        Arc::new(Shear {
            law: self.law,
            reference_height_m: self.reference_height_m,
            exponent: self.exponent,
            roughness_length_m: self.roughness_length_m,
            reference_mps: self.reference_mps(),
        })
    }
}

/// The shear of a run, the reference wind's direction forms folded in.
#[derive(Debug, Clone)]
struct Shear {
    law: ShearLaw,
    reference_height_m: f64,
    exponent: f64,
    roughness_length_m: f64,
    reference_mps: [f64; 2],
}

impl Shear {
    /// `V(z) / V_ref`.
    #[inline]
    fn factor(&self, z: f64) -> f64 {
        if z <= 0.0 {
            return 0.0;
        }
        match self.law {
            ShearLaw::Power => (z / self.reference_height_m).powf(self.exponent),
            ShearLaw::Log => {
                if z <= self.roughness_length_m {
                    0.0
                } else {
                    (z / self.roughness_length_m).ln()
                        / (self.reference_height_m / self.roughness_length_m).ln()
                }
            }
        }
    }
}

impl WindModel for Shear {
    #[inline]
    fn velocity(&self, _t: f64, r: &Vec3) -> Vec3 {
        let f = self.factor(r.z);
        Vec3::new(f * self.reference_mps[0], f * self.reference_mps[1], 0.0)
    }

    /// Horizontal: adds east and north only.
    #[inline]
    fn add_to(&self, _t: f64, r: &Vec3, w: &mut Vec3) {
        let f = self.factor(r.z);
        w.x += f * self.reference_mps[0];
        w.y += f * self.reference_mps[1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wind::{WindField, WindParams};

    fn shear(law: ShearLaw, reference_velocity_mps: [f64; 2]) -> ShearParams {
        ShearParams {
            law,
            reference_height_m: 10.0,
            reference_velocity_mps,
            reference_from_deg: None,
            reference_speed_mps: None,
            exponent: 1.0 / 7.0,
            roughness_length_m: 0.03,
        }
    }

    #[test]
    fn power_law_at_128_reference_heights_is_twice_the_reference() {
        let p = WindParams {
            shear: Some(shear(ShearLaw::Power, [0.0, 2.0])),
            ..Default::default()
        };
        p.validate().unwrap();
        let f = WindField::new(&p, None, 1.0);
        let w = f.velocity(0.0, &Vec3::new(0.0, 0.0, 1280.0));
        assert!((w.y - 2.0 * 2.0).abs() < 1e-12, "(128)^(1/7) = 2: {w}");
        assert_eq!(f.velocity(0.0, &Vec3::new(0.0, 0.0, 10.0)).y, 2.0);
        assert_eq!(f.velocity(0.0, &Vec3::new(0.0, 0.0, -1.0)), Vec3::zeros());
    }

    #[test]
    fn log_law_is_zero_at_roughness_length_and_reference_at_reference_height() {
        let p = WindParams {
            shear: Some(shear(ShearLaw::Log, [5.0, 0.0])),
            ..Default::default()
        };
        let f = WindField::new(&p, None, 1.0);
        assert!((f.velocity(0.0, &Vec3::new(0.0, 0.0, 10.0)).x - 5.0).abs() < 1e-12);
        assert_eq!(f.velocity(0.0, &Vec3::new(0.0, 0.0, 0.02)).x, 0.0);
    }

    #[test]
    fn log_law_roughness_above_reference_is_rejected_with_its_key() {
        let mut s = shear(ShearLaw::Log, [5.0, 0.0]);
        s.roughness_length_m = 20.0;
        let p = WindParams {
            shear: Some(s),
            ..Default::default()
        };
        assert_eq!(
            p.validate().unwrap_err().key,
            "wind.shear.roughness_length_m"
        );
    }
}
