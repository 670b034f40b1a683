//! Inputs of the flight model: the config sections `payload` and `flight` (serde,
//! `deny_unknown_fields`, `validate()` naming the full dotted key) and [`ParachuteBody`], the
//! parachute's mass properties and geometry, which the caller fills from the canopy geometry
//! (not a config section). Every default is the paper's case or a documented assumption
//! (docs/flight-dynamics.md, "Assumed defaults").

use paradyn_core::error::check;
use paradyn_core::units::G0;
use paradyn_core::{InputError, Vec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Config section `payload`: the rigid payload (paper: cone + cylinder + six wrap-around fins;
/// no numbers given, so every default is an assumption).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadParams {
    /// Mass, kg. Default 100.
    pub mass_kg: f64,
    /// Moment of inertia about the symmetry axis through the payload cm, kg m^2. Default 1.08
    /// (uniform solid: 0.9 m cylinder + 0.3 m cone, 0.3 m diameter, 100 kg).
    pub inertia_axial_kg_m2: f64,
    /// Moment of inertia about a transverse axis through the payload cm, kg m^2. Default 9.13
    /// (same solid).
    pub inertia_transverse_kg_m2: f64,
    /// Overall length, m. Default 1.2.
    pub length_m: f64,
    /// Body diameter d (reference length; S_b = pi d^2 / 4), m. Default 0.3.
    pub diameter_m: f64,
    /// Distance of the payload cm from the joint O along the payload axis, m. Default 0.6.
    pub cm_offset_m: f64,
    /// Roll-driving moment coefficient C_l0 (fin cant), on q S_b d. Default 1.5.
    pub roll_moment_coefficient: f64,
    /// Roll-damping derivative C_lp, per unit p d / (2 V). Default -6. With C_l0 it sets the
    /// steady spin p = -2 C_l0 V / (C_lp d): 2.3 rev/s at 8.7 m/s, reached with a time constant
    /// of about 10 s.
    pub roll_damping_derivative: f64,
    /// Pitch-damping derivative C_mq, per unit q d / (2 V), about the payload cm. Default -10.
    pub pitch_damping_derivative: f64,
}

impl Default for PayloadParams {
    fn default() -> Self {
        let (ia, it) = cylinder_cone_inertia(100.0, 1.2, 0.3, 0.3);
        Self {
            mass_kg: 100.0,
            inertia_axial_kg_m2: round_to(ia, 0.01),
            inertia_transverse_kg_m2: round_to(it, 0.01),
            length_m: 1.2,
            diameter_m: 0.3,
            cm_offset_m: 0.6,
            roll_moment_coefficient: 1.5,
            roll_damping_derivative: -6.0,
            pitch_damping_derivative: -10.0,
        }
    }
}

fn round_to(x: f64, q: f64) -> f64 {
    (x / q).round() * q
}

/// Axial and transverse inertia about the cm of a uniform solid cylinder with a conical nose
/// of length `cone`, total `length`, diameter `d` and mass `m`.
pub fn cylinder_cone_inertia(m: f64, length: f64, cone: f64, d: f64) -> (f64, f64) {
    let r = d / 2.0;
    let lc = length - cone;
    let v_cyl = PI * r * r * lc;
    let v_cone = PI * r * r * cone / 3.0;
    let m_cyl = m * v_cyl / (v_cyl + v_cone);
    let m_cone = m - m_cyl;
    let x_cyl = lc / 2.0;
    let x_cone = lc + cone / 4.0; // cone cm is h/4 from its base
    let x_cm = (m_cyl * x_cyl + m_cone * x_cone) / m;
    let axial = 0.5 * m_cyl * r * r + 0.3 * m_cone * r * r;
    let trans = m_cyl * (3.0 * r * r + lc * lc) / 12.0
        + m_cyl * (x_cyl - x_cm).powi(2)
        + m_cone * (3.0 * r * r / 20.0 + 3.0 * cone * cone / 80.0)
        + m_cone * (x_cone - x_cm).powi(2);
    (axial, trans)
}

impl PayloadParams {
    /// Validate; keys are prefixed `payload.`.
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("payload");
        // Heavy airdrop platforms are about 20 t; 1e300 overflowed the state at t = 0.
        check::in_range("mass_kg", self.mass_kg, 1e-3, 1e5).map_err(w)?;
        check::positive("inertia_axial_kg_m2", self.inertia_axial_kg_m2).map_err(w)?;
        check::positive("inertia_transverse_kg_m2", self.inertia_transverse_kg_m2).map_err(w)?;
        if self.inertia_axial_kg_m2 > 2.0 * self.inertia_transverse_kg_m2 {
            return Err(w(InputError::new(
                "inertia_axial_kg_m2",
                format!(
                    "{} exceeds twice the transverse inertia {}: no rigid body has that",
                    self.inertia_axial_kg_m2, self.inertia_transverse_kg_m2
                ),
            )));
        }
        check::positive("length_m", self.length_m).map_err(w)?;
        check::positive("diameter_m", self.diameter_m).map_err(w)?;
        check::non_negative("cm_offset_m", self.cm_offset_m).map_err(w)?;
        check::finite("roll_moment_coefficient", self.roll_moment_coefficient).map_err(w)?;
        check::finite("roll_damping_derivative", self.roll_damping_derivative).map_err(w)?;
        check::finite("pitch_damping_derivative", self.pitch_damping_derivative).map_err(w)?;
        Ok(())
    }

    /// Reference area S_b = pi d^2 / 4, m^2.
    pub fn reference_area_m2(&self) -> f64 {
        PI * self.diameter_m * self.diameter_m / 4.0
    }

    /// Distance from O to the nose (the lowest point when hanging): cm offset + half length.
    pub fn nose_distance_m(&self) -> f64 {
        self.cm_offset_m + 0.5 * self.length_m
    }
}

/// `flight.initial`: the state at release (t = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialParams {
    /// Altitude of the joint O above ground, m. Default 1000 (paper: airship at ~1 km).
    pub altitude_m: f64,
    /// Horizontal position of O `[east, north]`, m. Default `[0, 0]`.
    pub position_m: [f64; 2],
    /// Velocity of O (world, ENU), m/s. Default `[0, 0, 0]` (release from a hovering airship).
    pub velocity_mps: [f64; 3],
    /// Parachute Euler angles `[roll, pitch, yaw]`, deg, relative to the descent frame
    /// (paradyn_core::frames). Default zero (hanging straight above O).
    pub parachute_euler_deg: [f64; 3],
    /// Payload Euler angles `[roll, pitch, yaw]`, deg. Default zero (nose down).
    pub payload_euler_deg: [f64; 3],
    /// Parachute angular velocity, body components, rad/s. Default zero.
    pub parachute_rate_rad_s: [f64; 3],
    /// Payload angular velocity, body components, rad/s. Default zero.
    pub payload_rate_rad_s: [f64; 3],
}

impl Default for InitialParams {
    fn default() -> Self {
        Self {
            altitude_m: 1000.0,
            position_m: [0.0; 2],
            velocity_mps: [0.0; 3],
            parachute_euler_deg: [0.0; 3],
            payload_euler_deg: [0.0; 3],
            parachute_rate_rad_s: [0.0; 3],
            payload_rate_rad_s: [0.0; 3],
        }
    }
}

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorMethod {
    /// Classical fixed-step Runge-Kutta 4 (`dt_s`).
    Rk4,
    /// Adaptive Dormand-Prince 5(4) (`rtol`, `atol`, `dt_max_s`).
    Dopri5,
}

/// `flight.integrator`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorParams {
    /// `rk4` or `dopri5`. Default `dopri5`.
    pub method: IntegratorMethod,
    /// RK4 step, s. Default 0.01.
    pub dt_s: f64,
    /// Dopri5 relative tolerance. Default 1e-7.
    pub rtol: f64,
    /// Dopri5 absolute tolerance. Default 1e-7.
    pub atol: f64,
    /// Dopri5 largest step, s. Default 0.5.
    pub dt_max_s: f64,
    /// Dopri5 first step, s. Default 1e-3.
    pub dt_initial_s: f64,
}

impl Default for IntegratorParams {
    fn default() -> Self {
        Self {
            method: IntegratorMethod::Dopri5,
            dt_s: 0.01,
            rtol: 1e-7,
            atol: 1e-7,
            dt_max_s: 0.5,
            dt_initial_s: 1e-3,
        }
    }
}

/// `flight.deployment`: line stretch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeploymentParams {
    /// Line stretch happens when the airspeed of O first reaches this, m/s. Default 30
    /// (paper-notes suggestion).
    pub line_stretch_speed_mps: f64,
    /// If set, line stretch happens at this time instead, s.
    pub line_stretch_time_s: Option<f64>,
    /// Drag area C_D S of the packed parachute before line stretch, m^2. Default 0.1.
    pub packed_drag_area_m2: f64,
    /// Static line from the aircraft's anchor to the deployment bag, m (release with
    /// `deployment = "static_line"`). Default 4.6 (a 15 ft static line).
    pub static_line_length_m: f64,
    /// Drag area of the pilot chute that extracts the pack (release with
    /// `deployment = "pilot_chute"`), m^2. Default 1.0 (a 1.2 m pilot chute).
    pub pilot_chute_drag_area_m2: f64,
}

impl Default for DeploymentParams {
    fn default() -> Self {
        Self {
            line_stretch_speed_mps: 30.0,
            line_stretch_time_s: None,
            packed_drag_area_m2: 0.1,
            static_line_length_m: 4.6,
            pilot_chute_drag_area_m2: 1.0,
        }
    }
}

/// How the parachute leaves the payload after release from an aircraft.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Deployment {
    /// The bag stays tied to the aircraft by the static line; the falling payload pulls the
    /// lines and then the canopy out of it.
    StaticLine,
    /// A pilot chute pulls the pack away from the payload along the relative wind.
    PilotChute,
}

/// `flight.release`: release from an aircraft in level flight. When given it replaces the
/// position, velocity and attitudes of `flight.initial` (the low-level form) and the
/// parachute deploys as [`Deployment`] says (crate::deploy); line stretch then comes from the
/// deployment, not from `deployment.line_stretch_speed_mps`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReleaseParams {
    /// Aircraft ground speed, m/s. Default 65 (a transport aircraft's drop speed).
    pub ground_speed_mps: f64,
    /// Aircraft heading, deg clockwise from north. Default 90 (flying east).
    pub heading_deg: f64,
    /// Release altitude above ground, m. Default 1000.
    pub altitude_m: f64,
    /// Release point `[east, north]`, m. Default `[0, 0]`.
    pub position_m: [f64; 2],
    /// `static_line` or `pilot_chute`. Default `static_line`.
    pub deployment: Deployment,
}

impl Default for ReleaseParams {
    fn default() -> Self {
        Self {
            ground_speed_mps: 65.0,
            heading_deg: 90.0,
            altitude_m: 1000.0,
            position_m: [0.0; 2],
            deployment: Deployment::StaticLine,
        }
    }
}

impl ReleaseParams {
    /// The aircraft's velocity (world, ENU), m/s.
    pub fn velocity(&self) -> Vec3 {
        let h = self.heading_deg.to_radians();
        Vec3::new(h.sin(), h.cos(), 0.0) * self.ground_speed_mps
    }

    /// The release point (world), m.
    pub fn position(&self) -> Vec3 {
        Vec3::new(self.position_m[0], self.position_m[1], self.altitude_m)
    }

    /// Validate; keys are prefixed `release.`.
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("release");
        check::in_range("ground_speed_mps", self.ground_speed_mps, 0.0, 200.0).map_err(w)?;
        check::in_range("heading_deg", self.heading_deg, -360.0, 360.0).map_err(w)?;
        check::in_range("altitude_m", self.altitude_m, 0.0, 20_000.0).map_err(w)?;
        for (k, v) in self.position_m.iter().enumerate() {
            check::finite(&format!("position_m[{k}]"), *v).map_err(w)?;
        }
        Ok(())
    }
}

/// `flight.inflation`: after line stretch at t_ls the canopy's drag area, moment and apparent
/// mass grow as `f = ((t - t_ls) / t_f)^n`, capped at 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InflationParams {
    /// Fill time t_f, s. Default 0.83 (the paper's full inflation time).
    pub fill_time_s: f64,
    /// Exponent n. Default 2 (drag area growing with the square of time, a common fit for
    /// unreefed canopies in Knacke's semi-empirical method).
    pub exponent: f64,
}

impl Default for InflationParams {
    fn default() -> Self {
        Self {
            fill_time_s: 0.83,
            exponent: 2.0,
        }
    }
}

/// Apparent-mass model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ApparentMassModel {
    /// No apparent mass (unless overridden by value).
    None,
    /// Knacke/RocketPy axial coefficient and the potential-flow analogues below.
    Knacke,
}

/// `flight.apparent_mass`. Knacke model (air density rho at the canopy cm, inflated radius R,
/// height H, geometric porosity lam):
/// - `a11 = k_a rho (2/3) pi R^2 H`, `k_a = 1.068 (1 - 1.465 lam - 0.25975 lam^2 + 1.2626 lam^3)`
///   (Knacke NWC TP 6575, as used by RocketPy);
/// - `a33 = 0.5 rho (2/3) pi R^2 H`: the sphere's potential-flow coefficient 1/2 (Lamb,
///   Hydrodynamics, art. 92) applied to the canopy's enclosed volume;
/// - `a44 = 0`: potential flow exerts no torque on a body of revolution spinning about its
///   axis (Newman, Marine Hydrodynamics, sec. 4.13);
/// - `a66 = (16/45) rho R^5`: a circular disk rotating about a diameter (Lamb, art. 108).
///
/// Each is overridable by a constant value (kg or kg m^2, then independent of density).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApparentMassParams {
    /// `knacke` or `none`. Default `knacke`.
    pub model: ApparentMassModel,
    /// Override of a11 (axial), kg.
    pub a11_kg: Option<f64>,
    /// Override of a33 (transverse), kg.
    pub a33_kg: Option<f64>,
    /// Override of a44 (roll), kg m^2.
    pub a44_kg_m2: Option<f64>,
    /// Override of a66 (pitch/yaw about the canopy cm), kg m^2.
    pub a66_kg_m2: Option<f64>,
    /// Include the Munk moment `-u x (A u)` of the Kirchhoff equations. Default true: with it
    /// the apparent-mass terms conserve the kinetic energy of body and air (Kirchhoff's
    /// identity); without it the `Omega x (A u)` force is kept alone and exchanges energy with
    /// nothing (docs/flight-dynamics.md). Switching it off is for comparison with models that
    /// fold the steady Munk moment into a measured C_m.
    pub munk_moment: bool,
}

impl Default for ApparentMassParams {
    fn default() -> Self {
        Self {
            model: ApparentMassModel::Knacke,
            a11_kg: None,
            a33_kg: None,
            a44_kg_m2: None,
            a66_kg_m2: None,
            munk_moment: true,
        }
    }
}

/// How `paradyn drop` computes the canopy's loads (config `flight.fidelity`; the planning
/// analyses always fly the table model).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fidelity {
    /// The 9DOF model with coefficient tables from release to landing (fast).
    #[default]
    Table,
    /// Coupled canopy-air (FSI) from line stretch until the canopy's drag coefficient is
    /// statistically steady, then the table model from the coupled state.
    Hybrid,
    /// Coupled from line stretch to landing, the fluid grid following the system.
    Fsi,
}

/// Config section `flight`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlightParams {
    /// How `drop` computes the canopy's loads: `table`, `hybrid` or `fsi` (docs/fsi.md).
    /// Default `table`.
    pub fidelity: Fidelity,
    /// Initial state (the low-level form of the release; replaced by `release` when given).
    pub initial: InitialParams,
    /// Release from an aircraft with a deployment phase. Default: none (start from
    /// `initial`, line stretch at `deployment.line_stretch_speed_mps`).
    pub release: Option<ReleaseParams>,
    /// Canopy coefficient table: a CSV path (resolved and read by the caller) or a built-in
    /// table name. Default `builtin:canopy-dgb-fsi` (the FSI-derived table,
    /// `solver-configs/canopy-dgb-fsi.csv`); `builtin:canopy-dgb` is the synthetic one
    /// (`solver-configs/canopy-dgb.csv`).
    pub canopy_table: String,
    /// Payload coefficient table (path or built-in name). Default `builtin:payload-fsi` (the
    /// finned payload in the FSI wind tunnel; `builtin:payload` is the synthetic table).
    pub payload_table: String,
    /// Integrator.
    pub integrator: IntegratorParams,
    /// Line stretch.
    pub deployment: DeploymentParams,
    /// Canopy inflation.
    pub inflation: InflationParams,
    /// Apparent mass.
    pub apparent_mass: ApparentMassParams,
    /// Canopy pitch-damping derivative C_mq about O, per unit q Dc / (2 V), on q S0 Dc.
    /// Default -0.05.
    pub canopy_pitch_damping_derivative: f64,
    /// Gravity, m/s^2. Default 9.80665.
    pub gravity_mps2: f64,
    /// Elevation of the ground above mean sea level (atmosphere lookup), m. Default 0.
    pub ground_elevation_m: f64,
    /// Stop the run at this time if it has not landed, s. Default 600.
    pub max_time_s: f64,
    /// Output sample interval, s. Default 0.1.
    pub sample_dt_s: f64,
}

impl FlightParams {
    /// Altitude of O at release: `release.altitude_m` when released from an aircraft, else
    /// `initial.altitude_m`, m.
    pub fn release_altitude_m(&self) -> f64 {
        self.release
            .map_or(self.initial.altitude_m, |r| r.altitude_m)
    }
}

impl Default for FlightParams {
    fn default() -> Self {
        Self {
            fidelity: Fidelity::Table,
            initial: InitialParams::default(),
            release: None,
            canopy_table: "builtin:canopy-dgb-fsi".into(),
            payload_table: "builtin:payload-fsi".into(),
            integrator: IntegratorParams::default(),
            deployment: DeploymentParams::default(),
            inflation: InflationParams::default(),
            apparent_mass: ApparentMassParams::default(),
            canopy_pitch_damping_derivative: -0.05,
            gravity_mps2: G0,
            ground_elevation_m: 0.0,
            max_time_s: 600.0,
            sample_dt_s: 0.1,
        }
    }
}

impl FlightParams {
    /// Validate; keys are prefixed `flight.`.
    pub fn validate(&self) -> Result<(), InputError> {
        self.validate_inner().map_err(|e| e.within("flight"))
    }

    fn validate_inner(&self) -> Result<(), InputError> {
        let i = &self.initial;
        let wi = |e: InputError| e.within("initial");
        check::in_range("altitude_m", i.altitude_m, 0.0, 80_000.0).map_err(wi)?;
        check::finite_all("position_m", &i.position_m).map_err(wi)?;
        check::finite_all("velocity_mps", &i.velocity_mps).map_err(wi)?;
        check::finite_all("parachute_euler_deg", &i.parachute_euler_deg).map_err(wi)?;
        check::finite_all("payload_euler_deg", &i.payload_euler_deg).map_err(wi)?;
        check::finite_all("parachute_rate_rad_s", &i.parachute_rate_rad_s).map_err(wi)?;
        check::finite_all("payload_rate_rad_s", &i.payload_rate_rad_s).map_err(wi)?;
        if self.canopy_table.trim().is_empty() {
            return Err(InputError::new("canopy_table", "must name a CSV table"));
        }
        if self.payload_table.trim().is_empty() {
            return Err(InputError::new("payload_table", "must name a CSV table"));
        }
        let g = &self.integrator;
        let wg = |e: InputError| e.within("integrator");
        check::in_range("dt_s", g.dt_s, 1e-7, 1.0).map_err(wg)?;
        check::in_range("rtol", g.rtol, 1e-14, 0.1).map_err(wg)?;
        check::in_range("atol", g.atol, 1e-14, 1.0).map_err(wg)?;
        check::in_range("dt_max_s", g.dt_max_s, 1e-6, 10.0).map_err(wg)?;
        check::in_range("dt_initial_s", g.dt_initial_s, 1e-9, g.dt_max_s).map_err(wg)?;
        let d = &self.deployment;
        let wd = |e: InputError| e.within("deployment");
        check::positive("line_stretch_speed_mps", d.line_stretch_speed_mps).map_err(wd)?;
        if let Some(t) = d.line_stretch_time_s {
            check::non_negative("line_stretch_time_s", t).map_err(wd)?;
        }
        check::non_negative("packed_drag_area_m2", d.packed_drag_area_m2).map_err(wd)?;
        check::in_range("static_line_length_m", d.static_line_length_m, 0.0, 100.0).map_err(wd)?;
        check::in_range(
            "pilot_chute_drag_area_m2",
            d.pilot_chute_drag_area_m2,
            0.0,
            100.0,
        )
        .map_err(wd)?;
        if let Some(r) = &self.release {
            r.validate()?;
        }
        let f = &self.inflation;
        let wf = |e: InputError| e.within("inflation");
        check::positive("fill_time_s", f.fill_time_s).map_err(wf)?;
        check::in_range("exponent", f.exponent, 0.1, 10.0).map_err(wf)?;
        let a = &self.apparent_mass;
        let wa = |e: InputError| e.within("apparent_mass");
        for (k, v) in [
            ("a11_kg", a.a11_kg),
            ("a33_kg", a.a33_kg),
            ("a44_kg_m2", a.a44_kg_m2),
            ("a66_kg_m2", a.a66_kg_m2),
        ] {
            if let Some(v) = v {
                check::non_negative(k, v).map_err(wa)?;
            }
        }
        check::in_range(
            "canopy_pitch_damping_derivative",
            self.canopy_pitch_damping_derivative,
            -1e3,
            0.0,
        )?;
        check::non_negative("gravity_mps2", self.gravity_mps2)?;
        check::in_range(
            "ground_elevation_m",
            self.ground_elevation_m,
            -500.0,
            9000.0,
        )?;
        check::positive("max_time_s", self.max_time_s)?;
        check::positive("sample_dt_s", self.sample_dt_s)?;
        // The record: about 2.7 kB per sample (MCAP and CSV of the default drop); 1e-9 s
        // wrote 12.7 GB in 120 s (issue 13).
        let samples = self.max_time_s / self.sample_dt_s;
        if samples > MAX_SAMPLES {
            return Err(InputError::new(
                "sample_dt_s",
                format!(
                    "{} samples over max_time_s = {} s would write about {} GB (at most {} \
                     samples)",
                    check::num(samples.round()),
                    self.max_time_s,
                    check::num((samples * 2.7e3 / 1e9).round()),
                    check::num(MAX_SAMPLES)
                ),
            ));
        }
        Ok(())
    }
}

/// Most recorded samples a run may ask for (`max_time_s / sample_dt_s`): about 2.7 GB.
pub const MAX_SAMPLES: f64 = 1e6;

/// Mass properties and geometry of the parachute (canopy + suspension lines) as one rigid
/// body hinged at O. Not a config section: the caller fills it from the canopy geometry.
/// Body axes as in paradyn_core::frames (x from the apex towards O).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParachuteBody {
    /// Nominal (construct) diameter Dc, m (reference length of C_m).
    pub nominal_diameter_m: f64,
    /// Reference area S0 = pi Dc^2 / 4, m^2.
    pub reference_area_m2: f64,
    /// Real mass of canopy and lines, kg (0 when an FSI structure carries it).
    pub mass_kg: f64,
    /// Principal moments of inertia about O in body axes `[axial, transverse, transverse]`,
    /// kg m^2 (0 when an FSI structure carries them).
    pub inertia_o_kg_m2: [f64; 3],
    /// Distance of the real-mass cm (canopy, tapes and lines) from O along -x, m.
    pub cm_distance_m: f64,
    /// Distance of the canopy's centre of pressure from O along -x, m: the canopy's centroid,
    /// where its aerodynamic force acts, where its airspeed, angle of attack and dynamic
    /// pressure are taken and where its apparent mass is attached.
    pub cp_distance_m: f64,
    /// Inflated canopy radius R for apparent mass, m.
    pub inflated_radius_m: f64,
    /// Inflated canopy height H for apparent mass, m (H = R: hemisphere).
    pub inflated_height_m: f64,
    /// Geometric porosity lam (vent + gap area over S0).
    pub porosity: f64,
    /// Axial stiffness E A of all suspension lines together, N (the deployment's snatch).
    pub lines_ea_n: f64,
    /// Damping C of all lines together, N s (`T = EA eps + C deps/dt` while taut).
    pub lines_damping_n_s: f64,
}

impl ParachuteBody {
    /// The paper's DGB as the default configuration builds it from the canopy geometry
    /// (`sim::setup::parachute_body` on the default `canopy` and `lines` sections: Table 2's
    /// membrane, tapes and lines integrated over the inflated design shape; Dc 7.5 m, 24 gores,
    /// lines 1.713 Dc). The flight crate cannot see the canopy crate, so the numbers are cached
    /// here; a test in paradyn-sim checks that they equal the computed ones to 1e-9, so the
    /// library's tests, benchmarks and planning's default case fly the CLI's parachute.
    /// The mass (49.1 kg, 19 kg of it Table 2's 1 mm x 20 mm tapes) is several times a real
    /// 7.5 m DGB's; `solver-configs/realistic-dgb.toml` carries sourced fabric and line data.
    pub fn paper_default() -> Self {
        let dc: f64 = 7.5;
        Self {
            nominal_diameter_m: dc,
            reference_area_m2: PI * dc * dc / 4.0,
            mass_kg: 49.06982565323737,
            inertia_o_kg_m2: [198.7581596840845, 8485.956427806228, 8485.956427806228],
            cm_distance_m: 12.708240878774733,
            cp_distance_m: 13.820865525584463,
            inflated_radius_m: 2.4511111707377213,
            inflated_height_m: 2.228991774186751,
            porosity: 0.12857604,
            lines_ea_n: 24.0 * 1.2e12 * 4e-6,
            lines_damping_n_s: 24.0 * 5.0,
        }
    }

    /// The same geometry with zero real mass and inertia: the mode for an FSI canopy whose
    /// finite-element structure carries the canopy mass, so it is not counted twice. The model
    /// then takes the parachute's attitude and rates as given (kinematic) and applies the
    /// canopy loads supplied by the load model at O.
    pub fn massless(&self) -> Self {
        Self {
            mass_kg: 0.0,
            inertia_o_kg_m2: [0.0; 3],
            ..*self
        }
    }

    /// True when the body carries no real mass or inertia.
    pub fn is_massless(&self) -> bool {
        self.mass_kg == 0.0 && self.inertia_o_kg_m2.iter().all(|&v| v == 0.0)
    }

    /// Validate; keys are prefixed `parachute.` (the caller's geometry, not a config section).
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("parachute");
        check::positive("nominal_diameter_m", self.nominal_diameter_m).map_err(w)?;
        check::positive("reference_area_m2", self.reference_area_m2).map_err(w)?;
        check::non_negative("mass_kg", self.mass_kg).map_err(w)?;
        for (k, v) in self.inertia_o_kg_m2.iter().enumerate() {
            check::non_negative(&format!("inertia_o_kg_m2[{k}]"), *v).map_err(w)?;
        }
        check::non_negative("cm_distance_m", self.cm_distance_m).map_err(w)?;
        check::non_negative("cp_distance_m", self.cp_distance_m).map_err(w)?;
        check::non_negative("inflated_radius_m", self.inflated_radius_m).map_err(w)?;
        check::non_negative("inflated_height_m", self.inflated_height_m).map_err(w)?;
        check::in_range("porosity", self.porosity, 0.0, 0.6).map_err(w)?;
        check::non_negative("lines_ea_n", self.lines_ea_n).map_err(w)?;
        check::non_negative("lines_damping_n_s", self.lines_damping_n_s).map_err(w)?;
        // Inertia about O must at least hold the point mass at the cm (parallel axis).
        let min_t = self.mass_kg * self.cm_distance_m * self.cm_distance_m;
        if self.inertia_o_kg_m2[1] < min_t * (1.0 - 1e-12)
            || self.inertia_o_kg_m2[2] < min_t * (1.0 - 1e-12)
        {
            return Err(w(InputError::new(
                "inertia_o_kg_m2",
                format!("transverse inertia about O must be >= m d^2 = {min_t}"),
            )));
        }
        Ok(())
    }
}

/// Apparent masses at one instant (fully inflated values times the inflation fraction are
/// applied by the model).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ApparentMass {
    /// Axial, kg.
    pub a11: f64,
    /// Transverse, kg.
    pub a33: f64,
    /// Roll, kg m^2.
    pub a44: f64,
    /// Pitch/yaw about the canopy cm, kg m^2.
    pub a66: f64,
}

/// Knacke's axial apparent-mass coefficient `k_a(lam)`.
pub fn knacke_ka(porosity: f64) -> f64 {
    let l = porosity;
    1.068 * (1.0 - 1.465 * l - 0.25975 * l * l + 1.2626 * l * l * l)
}

impl ApparentMassParams {
    /// Fully inflated apparent masses at air density `rho`.
    pub fn at_density(&self, body: &ParachuteBody, rho: f64) -> ApparentMass {
        let r = body.inflated_radius_m;
        let vol = 2.0 / 3.0 * PI * r * r * body.inflated_height_m;
        let base = match self.model {
            ApparentMassModel::None => ApparentMass::default(),
            ApparentMassModel::Knacke => ApparentMass {
                a11: knacke_ka(body.porosity) * rho * vol,
                a33: 0.5 * rho * vol,
                a44: 0.0,
                a66: 16.0 / 45.0 * rho * r.powi(5),
            },
        };
        ApparentMass {
            a11: self.a11_kg.unwrap_or(base.a11),
            a33: self.a33_kg.unwrap_or(base.a33),
            a44: self.a44_kg_m2.unwrap_or(base.a44),
            a66: self.a66_kg_m2.unwrap_or(base.a66),
        }
    }

    /// True when every apparent mass is zero at any density.
    pub fn is_off(&self) -> bool {
        let z = |o: Option<f64>| o.is_none_or(|v| v == 0.0);
        self.model == ApparentMassModel::None
            && z(self.a11_kg)
            && z(self.a33_kg)
            && z(self.a44_kg_m2)
            && z(self.a66_kg_m2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate() {
        PayloadParams::default().validate().unwrap();
        FlightParams::default().validate().unwrap();
        ParachuteBody::paper_default().validate().unwrap();
    }

    #[test]
    fn payload_inertia_of_the_default_solid() {
        let p = PayloadParams::default();
        assert!((p.inertia_axial_kg_m2 - 1.08).abs() < 1e-9);
        assert!((p.inertia_transverse_kg_m2 - 9.13).abs() < 1e-9);
    }

    #[test]
    fn paper_parachute_mass_properties() {
        let b = ParachuteBody::paper_default();
        assert!((b.mass_kg - 49.07).abs() < 0.01, "{}", b.mass_kg);
        assert!((b.reference_area_m2 - 44.18).abs() < 0.01);
        assert!(b.cm_distance_m > 12.0 && b.cm_distance_m < 15.1);
        assert!(b.massless().is_massless());
    }

    #[test]
    fn knacke_coefficient_at_the_paper_porosity() {
        assert!((knacke_ka(0.0) - 1.068).abs() < 1e-15);
        let k = knacke_ka(0.128);
        assert!((k - 0.866).abs() < 1e-3, "{k}");
    }
}
