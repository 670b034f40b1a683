//! Section `wind.gust`: a discrete gust (MIL-F-8785C 1-cosine),
//! `V = V_m/2 (1 - cos(pi s / d_m))` for `0 <= s <= d_m`, `V_m` beyond. `s` is either the time
//! since `start_time_s` (with `duration_s` = d_m), or the altitude lost below
//! `start_altitude_m` (with `length_m` = d_m): a descending system penetrates a horizontal gust
//! layer, so the distance travelled into the gust is the altitude lost. With a hold, the gust
//! ramps down again after it (ramp-hold-ramp).

use super::{WindModel, WindSection};
use paradyn_core::error::check;
use paradyn_core::{InputError, Vec3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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

impl WindSection for GustParams {
    fn validate(&self) -> Result<(), InputError> {
        check::finite("amplitude_mps", self.amplitude_mps)?;
        check::finite_all("direction", &self.direction)?;
        if let Some(d) = self.from_deg {
            check::finite("from_deg", d)?;
        }
        if Vec3::from(self.direction).norm() == 0.0 {
            return Err(InputError::new("direction", "must not be zero"));
        }
        let time = self.start_time_s.is_some() || self.duration_s.is_some() || self.hold_s.is_some();
        let space =
            self.start_altitude_m.is_some() || self.length_m.is_some() || self.hold_m.is_some();
        match (time, space) {
            (true, true) => Err(InputError::new(
                "length_m",
                "give either the time form (start_time_s, duration_s[, hold_s]) or the \
                 altitude form (start_altitude_m, length_m[, hold_m]), not both",
            )),
            (false, false) => Err(InputError::new(
                "start_time_s",
                "missing: give start_time_s and duration_s, or start_altitude_m and length_m",
            )),
            (true, false) => {
                let st = self
                    .start_time_s
                    .ok_or_else(|| InputError::new("start_time_s", "missing"))?;
                check::non_negative("start_time_s", st)?;
                let d = self
                    .duration_s
                    .ok_or_else(|| InputError::new("duration_s", "missing"))?;
                check::positive("duration_s", d)?;
                if let Some(h) = self.hold_s {
                    check::non_negative("hold_s", h)?;
                }
                Ok(())
            }
            (false, true) => {
                let sa = self
                    .start_altitude_m
                    .ok_or_else(|| InputError::new("start_altitude_m", "missing"))?;
                check::finite("start_altitude_m", sa)?;
                let d = self
                    .length_m
                    .ok_or_else(|| InputError::new("length_m", "missing"))?;
                check::positive("length_m", d)?;
                if let Some(h) = self.hold_m {
                    check::non_negative("hold_m", h)?;
                }
                Ok(())
            }
        }
    }

    fn build(&self, _duration_s: f64) -> Arc<dyn WindModel> {
        let dir = match self.from_deg {
            Some(d) => {
                let [e, n] = crate::sounding::from_direction(d, 1.0);
                Vec3::new(e, n, 0.0)
            }
            None => Vec3::from(self.direction).normalize(),
        };
        let time_form = self.start_time_s.is_some();
        Arc::new(Gust {
            amplitude: dir * self.amplitude_mps,
            time_form,
            start: if time_form {
                self.start_time_s.unwrap_or(0.0)
            } else {
                self.start_altitude_m.unwrap_or(0.0)
            },
            ramp: if time_form {
                self.duration_s.unwrap_or(1.0)
            } else {
                self.length_m.unwrap_or(1.0)
            },
            hold: if time_form { self.hold_s } else { self.hold_m },
        })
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

impl WindModel for Gust {
    /// `V_m e shape(s)`, `s = t - t_start` (time form) or `z_start - z` (altitude form).
    #[inline]
    fn velocity(&self, t: f64, r: &Vec3) -> Vec3 {
        let s = if self.time_form {
            t - self.start
        } else {
            self.start - r.z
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wind::{WindField, WindParams};

    fn altitude_gust() -> GustParams {
        GustParams {
            amplitude_mps: 6.0,
            direction: [1.0, 0.0, 0.0],
            from_deg: None,
            start_time_s: None,
            duration_s: None,
            hold_s: None,
            start_altitude_m: Some(500.0),
            length_m: Some(20.0),
            hold_m: None,
        }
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
    fn altitude_gust_grows_with_altitude_lost() {
        let p = WindParams {
            gust: Some(altitude_gust()),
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
                start_time_s: Some(1.0),
                duration_s: Some(1.0),
                ..altitude_gust()
            }),
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().key, "wind.gust.length_m");
        p.gust.as_mut().unwrap().start_altitude_m = None;
        p.gust.as_mut().unwrap().length_m = None;
        p.gust.as_mut().unwrap().duration_s = Some(-1.0);
        assert_eq!(p.validate().unwrap_err().key, "wind.gust.duration_s");
        p.gust.as_mut().unwrap().duration_s = Some(1.0);
        p.gust.as_mut().unwrap().direction = [0.0; 3];
        assert_eq!(p.validate().unwrap_err().key, "wind.gust.direction");
    }
}
