//! Config section `coeffs` (with `coeffs.body`).

use paradyn_core::error::check;
use paradyn_core::InputError;
use serde::{Deserialize, Serialize};

/// Config section `coeffs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoeffsParams {
    /// Angles of attack, deg, each in [-90, 90] (with `body`: [-180, 180], tail first beyond
    /// 90), increasing. Default [0, 10, 20, 30, 45, 60, 90]: the flight table's range (a tumbling or swinging system meets large angles; the
    /// flight model mirrors negative angles and extends beyond 90 deg).
    pub alpha_deg: Vec<f64>,
    /// Speed of the system relative to the air, m/s. Default 30: the coefficients of a
    /// bluff canopy hardly depend on the Reynolds number, and the acoustic time-step limit
    /// makes the steady-descent speed (about 9 m/s) three times dearer per flow-through.
    pub speed_mps: f64,
    /// Altitude, m. Default 950.
    pub altitude_m: f64,
    /// Longest simulated time per angle, s: a run that has not settled by then is averaged
    /// over its last window and reported `settled = false`. Default 3.0 (12 flow-through
    /// times D0 / V: the flexible canopy's wake settles slowly, its C_D halving its distance
    /// to the steady value every 0.5 s with the plain flux; docs/fsi.md, "Steady
    /// coefficients").
    pub t_end_s: f64,
    /// Earliest start of the averaging window, s (the impulsive start's transient before it
    /// is never averaged). Default 0.3.
    pub average_from_s: f64,
    /// Length of the averaging window, s. Default 0.2 (0.8 D0 of travel at 30 m/s).
    pub window_s: f64,
    /// Settled: the means of C_D over the last two windows differ by at most this fraction of
    /// C_D and the change still to come (extrapolated from a geometric decay of the means over
    /// the run's thirds since `average_from_s`) is as small; the same for C_m and C_L, against
    /// the same fraction of C_D. Default 0.01. 0 runs every angle to `t_end_s`.
    pub settle_tolerance: f64,
    /// Batches of the batch-means uncertainty over the averaging window. Default 5.
    pub batches: usize,
    /// Largest coupled step, s. Default 1e-3.
    pub dt_max_s: f64,
    /// The flexible canopy is held rigid in its start shape until this time, s, then
    /// released to `hold`: the impulsive start's pressure pulses (`rho c V`, 11 kPa at
    /// 30 m/s, against a dynamic pressure of 500 Pa) meet a rigid canopy, and the fabric
    /// takes over an established flow with its inside pressurised, as coupled parachute
    /// studies start from a rigid canopy's flow field. The flexible canopy's averaging
    /// starts at the later of this and `average_from_s`. Below `t_end_s` for the flexible
    /// canopy; not used by `rigid` or `body` runs. Default 0.2 (6 m of travel, 1.2 canopy
    /// diameters).
    pub release_s: f64,
    /// How the flexible canopy keeps its attitude once released: `"attitude"` (O held and
    /// the canopy's rigid rotation about O removed from the node velocities after every
    /// coupled step, so the reaction to the aerodynamic moment is spread over the canopy's
    /// mass and the fabric deforms freely) or `"vent"` (O and the vent ring held, the
    /// procedure before 2026-12-23: the reaction concentrates at the vent and folds the
    /// band from about 20 deg) or `"position"` (as `"attitude"`, and the canopy's mean
    /// translation relative to O removed too, so slack lines cannot let it come towards O at
    /// large angles). Default `"attitude"`.
    pub hold: CoeffsHold,
    /// Run at this Mach number instead of the atmosphere's (`speed_mps` over its speed of
    /// sound, 0.088 at the defaults): the ambient pressure is lowered to
    /// `rho V^2 / (gamma M^2)` at the same density, so the dynamic pressure and the Reynolds
    /// number stay and the acoustic time step grows with `1 / M`. In (0, 0.6]. Default none.
    pub mach: Option<f64>,
    /// Hold the canopy rigid in its inflated design shape (every node fixed, moving with the
    /// system): the rigid-body procedure of the validation ladder, which separates the
    /// fluid's and the coupling's part of the drag from the fabric's deformation. Default
    /// false (the flexible canopy).
    pub rigid: bool,
    /// The flexible canopy's start shape: `"relaxed"` (the design shape brought to rest
    /// under a uniform pressure jump of the dynamic pressure `rho V^2 / 2`, O held:
    /// `crate::fsi::relaxed_shape`) or `"design"` (the generator's inflated shape as it is,
    /// which is far from equilibrium and springs when released). The rigid canopy
    /// (`rigid = true`) always holds the design shape. Default `"relaxed"`.
    pub start_shape: CoeffsStart,
    /// A rigid body instead of the canopy (`{ mesh = "FILE", reference_area_m2 = A,
    /// reference_length_m = L }`): the same procedure on the mesh's triangles, held rigid,
    /// the moment about the mesh origin; writes `payload-coefficients.csv`
    /// (`crate::commands::coeffs`, its `body` module). Default none (the canopy).
    pub body: Option<BodyParams>,
}

impl Default for CoeffsParams {
    fn default() -> Self {
        Self {
            alpha_deg: vec![0.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0],
            speed_mps: 30.0,
            altitude_m: 950.0,
            t_end_s: 3.0,
            average_from_s: 0.3,
            window_s: 0.2,
            settle_tolerance: 0.01,
            batches: 5,
            dt_max_s: 1e-3,
            release_s: 0.2,
            hold: CoeffsHold::Attitude,
            mach: None,
            rigid: false,
            start_shape: CoeffsStart::Relaxed,
            body: None,
        }
    }
}

impl CoeffsParams {
    /// Check every key; errors name `coeffs.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("coeffs");
        if self.alpha_deg.is_empty() {
            return Err(InputError::new(
                "coeffs.alpha_deg",
                "needs at least one angle",
            ));
        }
        // A body may fly tail first (run turned, `coeffs::body`); a canopy's table stops at 90.
        let reach = if self.body.is_some() { 180.0 } else { 90.0 };
        for (i, a) in self.alpha_deg.iter().enumerate() {
            check::in_range(&format!("alpha_deg[{i}]"), *a, -reach, reach).map_err(w)?;
            if i > 0 && self.alpha_deg[i - 1].partial_cmp(a) != Some(std::cmp::Ordering::Less) {
                return Err(InputError::new(
                    "coeffs.alpha_deg",
                    format!("must increase; entry {i} ({a}) does not"),
                ));
            }
        }
        check::in_range("speed_mps", self.speed_mps, 0.1, 150.0).map_err(w)?;
        check::in_range("altitude_m", self.altitude_m, 0.0, 30_000.0).map_err(w)?;
        check::in_range("t_end_s", self.t_end_s, 1e-4, 60.0).map_err(w)?;
        check::in_range("dt_max_s", self.dt_max_s, 1e-7, 0.1).map_err(w)?;
        if !(self.average_from_s >= 0.0 && self.average_from_s < self.t_end_s) {
            return Err(InputError::new(
                "coeffs.average_from_s",
                format!(
                    "must be in [0, t_end_s = {}), got {}",
                    self.t_end_s, self.average_from_s
                ),
            ));
        }
        let span = self.t_end_s - self.average_from_s;
        if !(self.window_s > 0.0 && self.window_s <= span * (1.0 + 1e-9)) {
            return Err(InputError::new(
                "coeffs.window_s",
                format!(
                    "must be in (0, t_end_s - average_from_s = {span}], got {}",
                    self.window_s
                ),
            ));
        }
        // The release applies to the flexible canopy only.
        let flexible = self.body.is_none() && !self.rigid;
        if !(self.release_s >= 0.0 && (!flexible || self.release_s < self.t_end_s)) {
            return Err(InputError::new(
                "coeffs.release_s",
                format!(
                    "must be in [0, t_end_s = {}), got {}",
                    self.t_end_s, self.release_s
                ),
            ));
        }
        check::in_range("settle_tolerance", self.settle_tolerance, 0.0, 1.0).map_err(w)?;
        if let Some(m) = self.mach {
            check::in_range("mach", m, 1e-3, 0.6).map_err(w)?;
        }
        if let Some(b) = &self.body {
            b.validate()?;
        }
        if !(2..=1000).contains(&self.batches) {
            return Err(InputError::new(
                "coeffs.batches",
                format!("must be within [2, 1000], got {}", self.batches),
            ));
        }
        Ok(())
    }
}

/// `coeffs.start_shape`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoeffsStart {
    /// The design shape relaxed under the dynamic pressure.
    Relaxed,
    /// The design shape.
    Design,
}

/// `coeffs.hold`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoeffsHold {
    /// O held, the canopy's rigid rotation about O removed.
    Attitude,
    /// O and the vent ring held.
    Vent,
    /// As `attitude`, and the canopy's mean translation relative to O removed too (a sting
    /// holding its place as well as its attitude, the fabric free to deform): the lines
    /// carry no compression, so beyond about 50 deg the attitude alone lets the canopy come
    /// down its slack lines towards O (docs/fsi.md, "The flexible canopy in the tunnel").
    Position,
}

/// Config section `coeffs.body`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyParams {
    /// Surface mesh: Gmsh `.msh` (4.x ASCII), VTK `.vtu` (ASCII) or LS-DYNA `.k`/`.key`/
    /// `.dyn`. Its triangles are the body (closed or open); line elements are ignored.
    /// Relative to the config file's directory. Required.
    pub mesh: String,
    /// Reference area of the coefficients, m^2 (e.g. `pi d^2 / 4` of a payload). Required.
    pub reference_area_m2: f64,
    /// Reference length of the moment coefficient, m (e.g. a payload's diameter). Required.
    pub reference_length_m: f64,
    /// Roll rate p of the body about the mesh's z axis through its origin (the axis the box
    /// is laid along), rad/s, positive right-handed about the direction of travel at
    /// `alpha = 0` (-z): the flight model's roll rate about the payload's x axis. The body
    /// turns rigidly at this rate through the run and the rolling moment's coefficient
    /// `C_l` with it gives the roll-damping derivative `C_lp = C_l / (p L / 2 V)` (where `C_l`
    /// at `p = 0` vanishes: fins without cant). Default 0.
    #[serde(default)]
    pub roll_rate_rad_s: f64,
}

impl BodyParams {
    /// Check the numbers; errors name `coeffs.body.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("body").within("coeffs");
        check::in_range("reference_area_m2", self.reference_area_m2, 1e-8, 1e6).map_err(w)?;
        check::in_range("reference_length_m", self.reference_length_m, 1e-4, 1e3).map_err(w)?;
        check::in_range("roll_rate_rad_s", self.roll_rate_rad_s, -1e4, 1e4).map_err(w)?;
        Ok(())
    }
}
