//! One table-driven drop: the flight model's inputs bundled ([`DropCase`]), the integrator
//! choice of the planning analyses ([`IntegratorChoice`]) and [`fly`], which runs one drop
//! from a given release state and honours a stop flag.

use paradyn_core::InputError;
use paradyn_flight::params::{IntegratorMethod, IntegratorParams};
use paradyn_flight::{
    simulate_with, CanopyTable, Control, FlightParams, Model, Outcome, ParachuteBody,
    PayloadParams, PayloadTable, RunSettings, TableLoads, WindField, WindParams, WindProfile,
};
use paradyn_flight::{AirDensity, SoundingAtmosphere};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Everything one table-driven 9DOF drop needs, parsed by the caller (this crate does no I/O):
/// the config sections `flight`, `payload`, `wind`, the parachute geometry, the two
/// coefficient tables and, when `wind.profile_table` is set, the parsed wind profile.
/// `flight.initial` holds the nominal release state (CARP overrides its position, altitude
/// and, for a moving aircraft, velocity).
#[derive(Debug, Clone)]
pub struct DropCase {
    /// Section `flight`.
    pub flight: FlightParams,
    /// Section `payload`.
    pub payload: PayloadParams,
    /// Parachute mass properties and geometry.
    pub body: ParachuteBody,
    /// Canopy table (`alpha_deg,cd,cm`).
    pub canopy_table: CanopyTable,
    /// Payload table (`alpha_deg,cx,cy,cm`).
    pub payload_table: PayloadTable,
    /// Section `wind`.
    pub wind: WindParams,
    /// Parsed `wind.profile_table`, or the wind levels of `wind.sounding`, if any.
    pub wind_profile: Option<WindProfile>,
    /// The atmosphere of `wind.sounding` (with `wind.sounding_atmosphere`); `None`: US76.
    pub atmosphere: Option<Arc<SoundingAtmosphere>>,
}

impl DropCase {
    /// The paper's default case (built-in tables, still air, release at rest from 1000 m).
    pub fn paper_default() -> Self {
        Self {
            flight: FlightParams::default(),
            payload: PayloadParams::default(),
            body: ParachuteBody::paper_default(),
            canopy_table: CanopyTable::paper_default(),
            payload_table: PayloadTable::paper_default(),
            wind: WindParams::default(),
            wind_profile: None,
            atmosphere: None,
        }
    }

    /// Validate every section (keys `flight.`, `payload.`, `parachute.`, `wind.`).
    pub fn validate(&self) -> Result<(), InputError> {
        self.flight.validate()?;
        self.payload.validate()?;
        self.body.validate()?;
        self.wind.validate()?;
        if self.wind.profile_table.is_some() && self.wind_profile.is_none() {
            return Err(InputError::new(
                "wind.profile_table",
                "is set but no parsed profile was passed with it",
            ));
        }
        if self.wind.sounding.is_some() && self.wind_profile.is_none() && self.atmosphere.is_none()
        {
            return Err(InputError::new(
                "wind.sounding",
                "is set but neither its wind profile nor its atmosphere was passed with it",
            ));
        }
        self.check_start_above_ground()
    }

    /// The payload's nose must start above the ground (a start at or below it "lands" at
    /// t = 0 after no step): from `flight.initial`, or at the aircraft's release altitude.
    fn check_start_above_ground(&self) -> Result<(), InputError> {
        let (key, mut initial) = match &self.flight.release {
            None => ("flight.initial.altitude_m", self.flight.initial.clone()),
            Some(r) => {
                let mut i = self.flight.initial.clone();
                i.altitude_m = r.altitude_m;
                ("flight.release.altitude_m", i)
            }
        };
        initial.velocity_mps = [0.0; 3];
        let m = self.model();
        let nose = m.nose_altitude(&m.initial_state(&initial).y);
        if nose <= 0.0 {
            return Err(InputError::new(
                key,
                format!(
                    "the payload's nose starts at {nose:.3} m, at or below the ground ({} m \
                     for the joint O, payload cm {} m below it): start higher",
                    initial.altitude_m, self.payload.cm_offset_m
                ),
            ));
        }
        Ok(())
    }

    /// The model of this case with the nominal inputs.
    pub fn model(&self) -> Model<TableLoads> {
        build_model(
            self,
            &self.payload,
            self.canopy_table.clone(),
            &self.wind,
            self.wind_profile.clone(),
        )
    }

    /// A copy released at `position_m` (`[east, north, altitude]`) with velocity
    /// `velocity_mps` (world ENU), e.g. the CARP solution.
    pub fn with_release(&self, position_m: [f64; 3], velocity_mps: [f64; 3]) -> Self {
        let mut c = self.clone();
        set_release(
            &mut c.flight,
            [position_m[0], position_m[1]],
            position_m[2],
            velocity_mps,
        );
        c
    }
}

/// Assemble a model from a case with some inputs replaced (dispersion runs).
pub(crate) fn build_model(
    case: &DropCase,
    payload: &PayloadParams,
    canopy: CanopyTable,
    wind: &WindParams,
    profile: Option<WindProfile>,
) -> Model<TableLoads> {
    let loads = TableLoads::new(
        canopy,
        case.payload_table.clone(),
        &case.body,
        payload,
        &case.flight,
    );
    let field = WindField::new(wind, profile, case.flight.max_time_s);
    let mut model = Model::new(loads, field, payload, &case.flight, &case.body);
    if let Some(a) = &case.atmosphere {
        model.air = AirDensity::Sounding {
            ground_elevation_m: case.flight.ground_elevation_m,
            atmosphere: Arc::clone(a),
        };
    }
    model
}

/// The canopy table with its C_D column scaled by `k` (lift and moment unchanged).
pub fn scale_canopy_drag(table: &CanopyTable, k: f64) -> CanopyTable {
    table.scaled_drag(k)
}

/// Which integrator settings the planning analyses fly with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorChoice {
    /// [`fast_settings`]: RK4 with a fixed 0.05 s step, measured to land within 0.31 m of the
    /// tight-tolerance answer on a 1000 m drop with 865 m of wind drift (docs/planning.md).
    #[default]
    Fast,
    /// Exactly `flight.integrator`, `flight.sample_dt_s` (the reference).
    Flight,
}

/// Interval at which a run checks the stop flag, s of simulated time. Steps are clipped to
/// these instants, so it also caps the step size.
pub const STOP_CHECK_INTERVAL_S: f64 = 2.0;

/// Step of the fast preset, s.
pub const FAST_RK4_DT_S: f64 = 0.05;

/// The fast preset: classical RK4 with a fixed step of [`FAST_RK4_DT_S`] = 0.05 s, stop-flag
/// checks every [`STOP_CHECK_INTERVAL_S`]. Measured on a 1000 m drop of the paper's case in a
/// sheared profile (865 m of drift): 8.8k right-hand sides against 50k for the `flight`
/// defaults (dopri5 1e-7), landing 0.31 m from a dopri5 1e-10 reference (docs/planning.md).
/// dopri5 needs rtol 2e-4 (10.7k right-hand sides) for the same accuracy: its error norm
/// includes the quaternion of the payload spinning at ~2.3 rev/s, which caps its steps near
/// 0.06 s however loose the position tolerance. RK4 on that case goes unstable near
/// dt = 0.1 s, so 0.05 s keeps a margin of two; a run that diverges anyway is reported, not
/// hidden.
///
/// A release from an aircraft (`flight.release`) is flown with dopri5 at rtol 1e-6 instead:
/// its hand-over after the snatch starts the 9DOF model with the lines stretched and the
/// canopy opening at aircraft speed, a transient that the fixed 0.05 s step does not survive.
pub fn fast_settings(flight: &FlightParams) -> RunSettings {
    let integrator = if flight.release.is_some() {
        IntegratorParams {
            method: IntegratorMethod::Dopri5,
            rtol: 1e-6,
            atol: 1e-6,
            ..flight.integrator
        }
    } else {
        IntegratorParams {
            method: IntegratorMethod::Rk4,
            dt_s: FAST_RK4_DT_S,
            ..flight.integrator
        }
    };
    RunSettings {
        integrator,
        max_time_s: flight.max_time_s,
        sample_dt_s: STOP_CHECK_INTERVAL_S,
        stop_at_ground: true,
    }
}

impl IntegratorChoice {
    /// Run settings for `flight`.
    pub fn settings(self, flight: &FlightParams) -> RunSettings {
        match self {
            IntegratorChoice::Fast => fast_settings(flight),
            IntegratorChoice::Flight => RunSettings::from_params(flight),
        }
    }
}

/// Fly one drop of `model` from `flight.initial` (or, with `flight.release`, from the
/// aircraft through the deployment phase), stopping early when `stop` becomes true.
pub fn fly(
    model: &Model<TableLoads>,
    flight: &FlightParams,
    settings: &RunSettings,
    stop: &AtomicBool,
) -> Outcome {
    simulate_with(model, flight, settings, |_| {
        if stop.load(Ordering::Relaxed) {
            Control::Stop
        } else {
            Control::Continue
        }
    })
}

/// Move the release of `flight` to `position_m` (`[east, north]`) at `altitude_m` with the
/// release velocity `velocity_mps` (world ENU): the 9DOF initial state and, when
/// `flight.release` is set, the aircraft's release point, altitude, ground speed and heading
/// (from the horizontal velocity; an aircraft release has no vertical velocity, so the third
/// component is used by the 9DOF start only).
pub fn set_release(
    flight: &mut FlightParams,
    position_m: [f64; 2],
    altitude_m: f64,
    velocity_mps: [f64; 3],
) {
    let i = &mut flight.initial;
    i.position_m = position_m;
    i.altitude_m = altitude_m;
    i.velocity_mps = velocity_mps;
    if let Some(r) = flight.release.as_mut() {
        r.position_m = position_m;
        r.altitude_m = altitude_m;
        let (e, n) = (velocity_mps[0], velocity_mps[1]);
        r.ground_speed_mps = e.hypot(n);
        if r.ground_speed_mps > 0.0 {
            r.heading_deg = e.atan2(n).to_degrees().rem_euclid(360.0);
        }
    }
}

/// The release point `[east, north, altitude]` and velocity of `flight`: the aircraft's with
/// `flight.release`, else `flight.initial`'s.
pub fn release_of(flight: &FlightParams) -> ([f64; 3], [f64; 3]) {
    match &flight.release {
        Some(r) => {
            let v = r.velocity();
            (
                [r.position_m[0], r.position_m[1], r.altitude_m],
                [v.x, v.y, v.z],
            )
        }
        None => {
            let i = &flight.initial;
            (
                [i.position_m[0], i.position_m[1], i.altitude_m],
                i.velocity_mps,
            )
        }
    }
}

/// With the `fast` preset: the distance between the landing points of one drop (`model`
/// from `flight.initial`) flown with the preset and with the `flight` settings, m. A cheap
/// guard against a case where the fixed step is too long (None for `flight`, when either drop
/// does not land, or when stopped).
pub fn integrator_check_m(
    choice: IntegratorChoice,
    model: &Model<TableLoads>,
    flight: &FlightParams,
    stop: &AtomicBool,
) -> Option<f64> {
    if choice != IntegratorChoice::Fast {
        return None;
    }
    let a = fly(model, flight, &fast_settings(flight), stop).landing_position_m?;
    let b = fly(model, flight, &RunSettings::from_params(flight), stop).landing_position_m?;
    Some((a[0] - b[0]).hypot(a[1] - b[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_drag_table_scales_cd_only() {
        let t = CanopyTable::paper_default();
        let s = scale_canopy_drag(&t, 1.1);
        for deg in [-80.0, -27.5, 0.0, 3.0, 12.5, 44.0, 89.0f64] {
            let a = deg.to_radians();
            let (c0, c1) = (t.eval(a), s.eval(a));
            assert!((c1.cd - 1.1 * c0.cd).abs() < 1e-12, "{deg}: {c0:?} {c1:?}");
            assert!((c1.cm - c0.cm).abs() < 1e-12);
        }
        let c = scale_canopy_drag(&CanopyTable::constant(0.5), 2.0);
        assert!((c.eval(0.3).cd - 1.0).abs() < 1e-15);
        assert_eq!(scale_canopy_drag(&t, 1.0), t);
    }

    #[test]
    fn default_case_validates() {
        DropCase::paper_default().validate().unwrap();
        let mut c = DropCase::paper_default();
        c.wind.profile_table = Some("w.csv".into());
        assert_eq!(c.validate().unwrap_err().key, "wind.profile_table");
    }
}
