//! Config section `stability` (serde, `deny_unknown_fields`, every default documented here and
//! in docs/stability.md). `validate()` names the full dotted key `stability.<key>`.

use paradyn_core::error::check;
use paradyn_core::InputError;
use serde::{Deserialize, Serialize};

/// Time history of the lateral gust.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GustShape {
    /// MIL-F-8785C discrete gust: `V_m/2 (1 - cos(pi s / d_m))` over the ramp, then `V_m`.
    OneMinusCosine,
    /// Step to `V_m` at the onset (the ramp length is ignored).
    Step,
}

/// Config section `stability`: trim, linear models and gust response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StabilityParams {
    /// Altitude of the joint O above ground at trim, m. The air density is taken there and
    /// held uniform for the whole analysis (trim, Jacobians, gust runs). Default 500.
    pub altitude_m: f64,
    /// Lateral gust amplitudes, m/s. Default `[4, 6]` (the paper's cases, sec. 5.5).
    pub gust_amplitudes_mps: Vec<f64>,
    /// Gust shape: `one_minus_cosine` or `step`. Default `one_minus_cosine`.
    pub gust_shape: GustShape,
    /// Gust onset time after the start of the response run, s. Default 1.
    pub gust_onset_s: f64,
    /// Ramp length of the 1-cosine gust in time, s. Default 1 (used unless `gust_length_m`
    /// is set).
    pub gust_length_s: f64,
    /// Ramp length in distance, m (altitude lost into the gust layer); converted to time with
    /// the trim descent velocity. Default none.
    pub gust_length_m: Option<f64>,
    /// Hold time before the gust ramps down again (ramp-hold-ramp), s. Default none: the
    /// gust holds to the end of the run.
    pub gust_hold_s: Option<f64>,
    /// Gust direction (world ENU, horizontal, normalised here). Default `[1, 0, 0]` (blowing
    /// east). The 5DOF pitch plane is the vertical plane containing it.
    pub gust_direction: [f64; 3],
    /// Length of each gust-response run, s. Default 40.
    pub duration_s: f64,
    /// Output interval of the time series, s. Default 0.02.
    pub sample_dt_s: f64,
    /// Angle of the sensor boresight from the payload axis, deg, within [0, 90]. Default 30.
    pub boresight_deg: f64,
    /// Relative step of the central-difference Jacobian of the 9DOF model (velocities are
    /// scaled by the descent velocity, angles and rates by 1). Default 1e-6.
    pub jacobian_step: f64,
    /// Second step for the step-size check of the Jacobian. Default 1e-4.
    pub jacobian_check_step: f64,
    /// Largest accepted column-wise relative difference between the two Jacobians.
    /// Default 1e-4.
    pub jacobian_tolerance: f64,
    /// Amplitude of the small gust used for the linear-versus-nonlinear check, m/s.
    /// Default 0.5.
    pub small_gust_mps: f64,
    /// RK4 step of the linear models' time integration, s. Default 0.005.
    pub linear_dt_s: f64,
    /// Relative (and absolute) tolerance of the nonlinear Dormand-Prince runs. Default 1e-9.
    pub integrator_rtol: f64,
    /// Largest acceptable trim residual (accelerations), m/s^2 or rad/s^2. Default 1e-9.
    pub trim_tolerance: f64,
    /// Delay after the end of the gust ramp before the decay fit starts, s. Default 5.
    pub fit_delay_s: f64,
    /// Eigenvalues with modulus below this are structurally neutral (cyclic coordinates:
    /// parachute roll, payload spin angle) and left out of `max_eigen_real_part_per_s`, 1/s.
    /// Default 1e-5.
    pub neutral_threshold_per_s: f64,
    /// A nonlinear gust run whose payload tilt from the trim exceeds this has diverged: it
    /// stops there and reports `diverged` (an unstable system is a result, not a failure),
    /// deg. Default 90.
    pub max_attitude_error_deg: f64,
    /// The same when the joint's airspeed exceeds this times the trim descent velocity.
    /// Default 5.
    pub max_airspeed_ratio: f64,
}

impl Default for StabilityParams {
    fn default() -> Self {
        Self {
            altitude_m: 500.0,
            gust_amplitudes_mps: vec![4.0, 6.0],
            gust_shape: GustShape::OneMinusCosine,
            gust_onset_s: 1.0,
            gust_length_s: 1.0,
            gust_length_m: None,
            gust_hold_s: None,
            gust_direction: [1.0, 0.0, 0.0],
            duration_s: 40.0,
            sample_dt_s: 0.02,
            boresight_deg: 30.0,
            jacobian_step: 1e-6,
            jacobian_check_step: 1e-4,
            jacobian_tolerance: 1e-4,
            small_gust_mps: 0.5,
            linear_dt_s: 0.005,
            integrator_rtol: 1e-9,
            trim_tolerance: 1e-9,
            fit_delay_s: 5.0,
            neutral_threshold_per_s: 1e-5,
            max_attitude_error_deg: 90.0,
            max_airspeed_ratio: 5.0,
        }
    }
}

/// Most gust amplitudes one `stability` run takes.
pub const MAX_GUSTS: usize = 100;

impl StabilityParams {
    /// Validate; keys are prefixed `stability.`.
    pub fn validate(&self) -> Result<(), InputError> {
        self.validate_inner().map_err(|e| e.within("stability"))
    }

    fn validate_inner(&self) -> Result<(), InputError> {
        check::in_range("altitude_m", self.altitude_m, 0.0, 80_000.0)?;
        // Each amplitude is a 9DOF run of duration_s; 1e7 of them ran for minutes at 2 GB.
        if self.gust_amplitudes_mps.len() > MAX_GUSTS {
            return Err(InputError::new(
                "gust_amplitudes_mps",
                format!(
                    "{} amplitudes, at most {MAX_GUSTS} (each is a simulation of duration_s)",
                    self.gust_amplitudes_mps.len()
                ),
            ));
        }
        for (i, &a) in self.gust_amplitudes_mps.iter().enumerate() {
            check::non_negative(&format!("gust_amplitudes_mps[{i}]"), a)?;
        }
        check::non_negative("gust_onset_s", self.gust_onset_s)?;
        check::non_negative("gust_length_s", self.gust_length_s)?;
        if let Some(l) = self.gust_length_m {
            check::non_negative("gust_length_m", l)?;
        }
        if let Some(h) = self.gust_hold_s {
            check::non_negative("gust_hold_s", h)?;
        }
        check::finite_all("gust_direction", &self.gust_direction)?;
        let d = self.gust_direction;
        if d[2] != 0.0 {
            return Err(InputError::new(
                "gust_direction",
                format!(
                    "a lateral gust must be horizontal: the up component must be 0, got {}",
                    d[2]
                ),
            ));
        }
        if d[0] == 0.0 && d[1] == 0.0 {
            return Err(InputError::new(
                "gust_direction",
                "must have a non-zero horizontal component, got [0, 0, 0]",
            ));
        }
        check::positive("duration_s", self.duration_s)?;
        if self.gust_onset_s >= self.duration_s {
            return Err(InputError::new(
                "gust_onset_s",
                format!(
                    "the gust must start before the end of the run (duration_s = {}), got {}",
                    self.duration_s, self.gust_onset_s
                ),
            ));
        }
        check::in_range("sample_dt_s", self.sample_dt_s, 1e-6, self.duration_s)?;
        check::in_range(
            "max_attitude_error_deg",
            self.max_attitude_error_deg,
            1.0,
            180.0,
        )?;
        check::in_range("max_airspeed_ratio", self.max_airspeed_ratio, 1.1, 1e3)?;
        check::in_range("boresight_deg", self.boresight_deg, 0.0, 90.0)?;
        check::in_range("jacobian_step", self.jacobian_step, 1e-12, 1e-1)?;
        check::in_range("jacobian_check_step", self.jacobian_check_step, 1e-12, 1e-1)?;
        if self.jacobian_check_step == self.jacobian_step {
            return Err(InputError::new(
                "jacobian_check_step",
                "must differ from jacobian_step, or the step-size check checks nothing",
            ));
        }
        check::positive("jacobian_tolerance", self.jacobian_tolerance)?;
        check::positive("small_gust_mps", self.small_gust_mps)?;
        check::in_range("linear_dt_s", self.linear_dt_s, 1e-6, self.sample_dt_s)?;
        check::in_range("integrator_rtol", self.integrator_rtol, 1e-14, 1e-3)?;
        check::positive("trim_tolerance", self.trim_tolerance)?;
        check::non_negative("fit_delay_s", self.fit_delay_s)?;
        check::positive("neutral_threshold_per_s", self.neutral_threshold_per_s)?;
        Ok(())
    }

    /// Ramp time of the gust, s, given the trim descent velocity (for `gust_length_m`).
    pub fn ramp_s(&self, descent_velocity_mps: f64) -> f64 {
        match self.gust_shape {
            GustShape::Step => 0.0,
            GustShape::OneMinusCosine => match self.gust_length_m {
                Some(l) => l / descent_velocity_mps,
                None => self.gust_length_s,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip() {
        let p = StabilityParams::default();
        p.validate().unwrap();
        let s = serde_json::to_string(&p).unwrap();
        let back: StabilityParams = serde_json::from_str(&s).unwrap();
        assert_eq!(p, back);
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let e = serde_json::from_str::<StabilityParams>(r#"{"boresight": 30}"#).unwrap_err();
        assert!(e.to_string().contains("boresight"), "{e}");
    }
}
