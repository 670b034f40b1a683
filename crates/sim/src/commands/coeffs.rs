//! `paradyn coeffs`: canopy drag and pitching-moment coefficients against angle of attack
//! from coupled runs (the paper's Fig. 11), written as a table the flight model reads.
//!
//! Each angle is a wind-tunnel run: the system moves at `speed_mps` in the direction at
//! `alpha` from the canopy axis ([`FsiSystem::velocity_direction`]), and the grid with it.
//! The flexible canopy starts from the design shape relaxed under the dynamic pressure
//! (`start_shape`, [`crate::fsi::relaxed_shape`]: the design shape itself is far from
//! equilibrium), is held rigid while the impulsive start's transient passes (`release_s`)
//! and is then free but for the confluence point O and its attitude (`hold`: the canopy's
//! rigid rotation about O is removed after every step, [`FsiSystem::hold_attitude`]; or the
//! vent ring held, the earlier procedure, which folds the band from about 20 deg). The
//! rigid canopy (`rigid`) holds the design shape throughout. The aerodynamic force
//! is the sum of the coupling forces on the canopy and the moment is taken about O. Each run
//! goes on until the loads are statistically steady ([`is_settled`]: the last two windows of
//! `window_s` agree within `settle_tolerance` and so does the change still to come,
//! extrapolated from a geometric decay of the means over the thirds of the run since
//! `average_from_s`; checked every quarter window) or `t_end_s`, and is averaged over its last window,
//! with a batch-means standard error and the extrapolated drift still to come:
//! - `C_D = D / (q S0)`, `D` the force component against the velocity;
//! - `C_L = L / (q S0)`, `L` the component along `(cos alpha, 0, sin alpha)`, normal to the
//!   velocity in the plane of the angle;
//! - `C_m = M_y / (q S0 Dc)` about the axis along which alpha grows (world y): the flight
//!   table's convention, so a restoring canopy has `C_m < 0` for `alpha > 0`.
//!
//! Outputs: `canopy-coefficients.csv` (`alpha_deg,cd,cl,cm_cp`, the measured force and the
//! measured moment about O as the flight model reads them, [`flight_table_rows`]; readable
//! as `flight.canopy_table`), `coefficients.csv` (per angle: means, standard deviations over the
//! window, projected area), `history.csv` and `run.mcap` (`/fsi/state` for every run, times
//! offset run after run), canopy snapshots at the end of each run, PNG plots of C_D and C_m.
//!
//! The coupling is the embedded sharp interface unless `fsi.coupling.method` says otherwise:
//! the open canopy is resolved by the grid, and the penalty method's cell-wide blocking
//! over-predicts the drag (docs/fsi.md). The fluid runs with Thornber's low-Mach fix unless
//! `fsi.fluid.low_mach_fix` says otherwise (the runs are steady flows at Mach 0.09).

use paradyn_canopy::CanopyMesh;
use paradyn_core::error::check::num;
use paradyn_core::InputError;
use paradyn_record::csv::CsvWriter;
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::plot::Series;
use serde::Serialize;

/// The coupling method `coeffs` uses: the config's, else the embedded interface.
fn coupling_method(cfg: &Config) -> paradyn_coupling::Method {
    cfg.fsi
        .coupling
        .method_or(paradyn_coupling::Method::Embedded)
}

/// The low-Mach correction `coeffs` uses: the config's, else Thornber's. The wind-tunnel
/// runs are steady flows at Mach 0.09, where the Godunov flux's O(1/M) excess dissipation
/// thickens the wake: C_D(0) of the flexible default canopy is 0.68 without the fix, still
/// falling at 3 s, and 0.626 with it, settled at 2.2 s (the paper's 0.62); the flat disc
/// moves from +8.6 % to +2.6 % of its reference and the cup from +1.7 % to -3.0 % (docs/fsi.md,
/// "Mach number and the low-Mach fix").
fn low_mach_fix(cfg: &Config) -> paradyn_fluid::LowMachFix {
    cfg.fsi
        .fluid
        .low_mach_fix_or(paradyn_fluid::LowMachFix::Thornber)
}

mod body;

use crate::fsi::FsiSystem;
use crate::fsi_out::{FsiRecorder, FsiRow};
use crate::params::{CoeffsHold, CoeffsStart, Config};
use crate::params::PayloadMode;
use crate::setup::{read_flight_inputs, FlightInputs};
use crate::{Loaded, RunContext, Scenario, SimError};
use body::{payload_rows, Body, BodyTunnel};

/// `summary.json` of `paradyn coeffs` (docs/outputs.md): one entry per angle in each list.
#[derive(Debug, Clone, Serialize)]
pub struct CoeffsSummary {
    /// Angles run.
    pub angles: usize,
    /// Angles of attack, deg.
    pub alpha_deg: Vec<f64>,
    /// Drag coefficient.
    pub cd: Vec<f64>,
    /// Moment coefficient about O.
    pub cm: Vec<f64>,
    /// Lift coefficient.
    pub cl: Vec<f64>,
    /// Axial force coefficient.
    pub cx: Vec<f64>,
    /// Normal force coefficient.
    pub cy: Vec<f64>,
    /// Rolling-moment coefficient about -z (`C_l`, on the moment's references).
    pub c_roll: Vec<f64>,
    /// Batch-means uncertainty of `c_roll`.
    pub c_roll_uncertainty: Vec<f64>,
    /// The rigid body of a `coeffs.body` sweep (null for the canopy).
    pub body: Option<BodySummary>,
    /// The canopy's centre of pressure from O (the flight model's `cp_distance_m`), m: the
    /// point `canopy-coefficients.csv`'s couple is about (null for a `coeffs.body` sweep).
    pub canopy_cp_distance_m: Option<f64>,
    /// Batch-means uncertainty of `cd`.
    pub cd_uncertainty: Vec<f64>,
    /// Batch-means uncertainty of `cm`.
    pub cm_uncertainty: Vec<f64>,
    /// C_D's change still to come at the end of each run, from `cd` to the steady value
    /// extrapolated from the run's thirds (NaN: still drifting without decaying, or too
    /// short).
    pub cd_drift: Vec<f64>,
    /// The same for `cm`.
    pub cm_drift: Vec<f64>,
    /// Whether each run's coefficients settled.
    pub settled: Vec<bool>,
    /// Whether some step of each run's window coupled no point (its loads an artefact, the
    /// angle left out of the table).
    pub uncoupled: Vec<bool>,
    /// The largest fraction of the canopy's fabric nodes outside the fluid box in each run's
    /// window (0 for a body): above 0 the air missed part of the canopy (blown out of the
    /// tunnel) and the angle is left out of the table.
    pub outside_box_fraction: Vec<f64>,
    /// The smallest distance of the fabric's centroid from O in each run's window over its
    /// distance at the start (NaN for a body): well below 1 the lines went slack and the
    /// canopy came towards O (it is then not a canopy held at that angle; logged, kept).
    pub canopy_reach_ratio: Vec<f64>,
    /// Each run's averaging window, s.
    pub averaging_window_s: Vec<[f64; 2]>,
    /// `cd` at 0 deg (NaN if not run).
    pub cd_alpha0: f64,
    /// `cm` at 0 deg.
    pub cm_alpha0: f64,
    /// Slope of `cm` from 0 deg to the next angle, per rad (NaN without 0 deg and a larger
    /// angle).
    pub dcm_dalpha_per_rad: f64,
    /// That slope is negative.
    pub statically_stable: bool,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// The coupling method.
    pub coupling_method: paradyn_coupling::Method,
    /// The fluid's low-Mach correction (`fsi.fluid.low_mach_fix`; `coeffs` defaults to
    /// `thornber`).
    pub low_mach_fix: paradyn_fluid::LowMachFix,
    /// The canopy was held rigid.
    pub rigid: bool,
    /// The flexible canopy's start shape from the design shape's relaxation under the
    /// dynamic pressure (`coeffs.start_shape = "relaxed"`; null otherwise).
    pub start_relaxation: Option<crate::fsi::Relaxation>,
    /// Mach number of the runs.
    pub mach: f64,
    /// Wall time, s.
    pub wall_time_s: f64,
    /// A run diverged.
    pub diverged: bool,
}

/// The body of a `coeffs.body` sweep.
#[derive(Debug, Clone, Serialize)]
pub struct BodySummary {
    /// The mesh file.
    pub mesh: String,
    /// Its triangles.
    pub triangles: usize,
    /// Reference area, m^2.
    pub reference_area_m2: f64,
    /// Reference length, m.
    pub reference_length_m: f64,
    /// Roll rate p about -z, rad/s.
    pub roll_rate_rad_s: f64,
    /// The reduced roll rate `p L / (2 V)`.
    pub reduced_roll_rate: f64,
    /// The roll-damping derivative at each angle, `C_l / (p L / 2 V)`: `C_lp` where `C_l`
    /// vanishes without roll (uncanted fins); null when `p = 0`.
    pub roll_damping_derivative: Option<Vec<f64>>,
}

/// The coefficient scenario.
pub struct CoeffsScenario;

/// What `prepare` read and checked.
pub struct CoeffsRun {
    inputs: FlightInputs,
    model: Model,
}

/// What is in the tunnel.
pub enum Model {
    /// The canopy from the `canopy` and `lines` sections.
    Canopy(Box<CanopyMesh>),
    /// A rigid body from `coeffs.body`.
    Body(Box<Body>),
}

/// The released flexible canopy's hold after every coupled step, as `coeffs.hold` says (the
/// vent ring's hold is in the held nodes instead).
fn apply_hold(sys: &mut FsiSystem, hold: CoeffsHold) {
    sys.hold_attitude = hold != CoeffsHold::Vent;
    sys.hold_position = hold == CoeffsHold::Position;
}

/// One angle's tunnel: the canopy's coupled system or a rigid body.
enum Tunnel {
    Canopy {
        sys: Box<FsiSystem>,
        alpha_deg: f64,
        /// Pending release (`coeffs.release_s`): its time and the nodes held after it.
        release: Option<(f64, Vec<u32>)>,
        /// After the release, hold it as `coeffs.hold` says ([`apply_hold`]).
        hold: CoeffsHold,
    },
    Body(Box<BodyTunnel>),
}

impl Tunnel {
    fn fluid(&self) -> &paradyn_fluid::Fluid {
        match self {
            Tunnel::Canopy { sys, .. } => &sys.fluid,
            Tunnel::Body(b) => &b.fluid,
        }
    }

    fn time_s(&self) -> f64 {
        self.fluid().state().t_s
    }

    /// The canopy's fabric outside the box (fraction) and its centroid's distance from O, m
    /// ([`FsiSystem::membrane_placement`]); none for a body (it moves with the grid).
    fn placement(&self) -> Option<(f64, f64)> {
        match self {
            Tunnel::Canopy { sys, .. } => Some(sys.membrane_placement()),
            Tunnel::Body(_) => None,
        }
    }

    /// One coupled step: the row (coefficients on the references `s`, `l`) or the fault.
    fn step(&mut self, dt_max: f64, s: f64, l: f64) -> Result<FsiRow, String> {
        match self {
            Tunnel::Canopy {
                sys,
                alpha_deg,
                release,
                hold,
            } => {
                if let Some((at, keep)) = release {
                    if sys.time_s() >= *at - 1e-12 {
                        sys.release(keep);
                        apply_hold(sys, *hold);
                        *release = None;
                    }
                }
                let r = sys.step(dt_max);
                match r.fault {
                    Some(f) => Err(format!(
                        "{f} at t = {:.6} s (fluid cell {:?}, structure node {:?})",
                        r.t_s, r.fluid_problem, r.structure_node
                    )),
                    None => Ok(FsiRow::of(sys, &r, *alpha_deg, s, l)),
                }
            }
            Tunnel::Body(b) => b.step(dt_max),
        }
    }

    /// The end-of-run snapshots the `fsi` section asks for.
    fn snapshots(
        &self,
        cfg: &Config,
        ctx: &RunContext,
        rec: &mut FsiRecorder,
        k: usize,
    ) -> Result<(), SimError> {
        if cfg.fsi.canopy_snapshots > 0 {
            match self {
                Tunnel::Canopy { sys, .. } => rec.canopy_snapshot(ctx, sys)?,
                // `vtk/` exists: the recorder made it.
                Tunnel::Body(b) => paradyn_record::rundir::write_atomic(
                    &ctx.path("vtk").join(format!("body_{k:04}.vtu")),
                    b.surface_vtu()?.as_bytes(),
                )?,
            }
        }
        if cfg.fsi.fluid_snapshots > 0 {
            rec.fluid_snapshot(ctx, self.fluid())?;
        }
        Ok(())
    }
}

/// Averages of one angle's run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct AngleResult {
    /// Angle of attack, deg.
    pub alpha_deg: f64,
    /// Mean C_D over the window.
    pub cd: f64,
    /// Mean C_L over the window.
    pub cl: f64,
    /// Mean C_m about O over the window.
    pub cm: f64,
    /// Mean axial force coefficient `F_z / (q S)` (along +z, against the travel at alpha = 0).
    pub cx: f64,
    /// Mean normal force coefficient `-F_x / (q S)` (against the cross-flow velocity).
    pub cy: f64,
    /// Mean rolling-moment coefficient `C_l = -M_z / (q S L)` about -z (the canopy's or the
    /// body's axis, positive right-handed about the travel at alpha = 0).
    pub c_roll: f64,
    /// Standard error of the mean C_l (batch means).
    pub c_roll_uncertainty: f64,
    /// Standard deviation of C_D over the window.
    pub cd_std: f64,
    /// Standard deviation of C_m over the window.
    pub cm_std: f64,
    /// Mean projected area, m^2.
    pub projected_area_m2: f64,
    /// Coupled steps.
    pub steps: usize,
    /// Standard error of the mean C_D over the window (batch means).
    pub cd_uncertainty: f64,
    /// Standard error of the mean C_m.
    pub cm_uncertainty: f64,
    /// C_D's change still to come at the end of the run, from `cd` to the steady value
    /// extrapolated from the run's thirds ([`drift_at`]; NaN when it still drifts without
    /// decaying or the run is too short).
    pub cd_drift: f64,
    /// The same for C_m.
    pub cm_drift: f64,
    /// The loads settled ([`is_settled`] within `settle_tolerance`).
    pub settled: bool,
    /// Start and end of the averaging window, s.
    pub window_start_s: f64,
    /// End of the averaging window (the end of the run), s.
    pub window_end_s: f64,
    /// The fewest points the coupling held in any step of the window (the embedded
    /// coupling's walls, the penalty's coupled nodes); 0 means the surface touched the air
    /// nowhere in some step: a canopy folded within a cell crosses no grid face, so the
    /// embedded coupling sees nothing and the loads are an artefact (docs/fsi.md).
    pub min_coupled_points: f64,
    /// The largest fraction of the canopy's fabric nodes outside the fluid box in any step of
    /// the window (0 for a body).
    pub outside_box_fraction: f64,
    /// The smallest distance of the fabric's centroid from O in the window over its distance
    /// at the start (NaN for a body).
    pub canopy_reach_ratio: f64,
}

/// What is wrong with a run ([`AngleResult::caveat`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Caveat {
    /// Part of the canopy left the fluid box (left out of the table).
    LeftBox,
    /// The surface coupled no point in some step (left out of the table).
    Uncoupled,
    /// The canopy came towards O on slack lines (kept, noted).
    Slack,
}

/// Below this [`AngleResult::canopy_reach_ratio`] the canopy has come towards O (its lines
/// slack): logged as a warning.
pub const COLLAPSED_REACH: f64 = 0.9;

impl AngleResult {
    /// Part of the canopy left the fluid box in some step of the window: the air missed it
    /// and the loads are not the canopy's (left out of the table).
    pub fn left_box(&self) -> bool {
        self.outside_box_fraction > 0.0
    }

    /// Left out of the tables: [`AngleResult::uncoupled`] or [`AngleResult::left_box`].
    pub fn unusable(&self) -> bool {
        self.uncoupled() || self.left_box()
    }

    /// What the run's warning and the table's comment say about it, in order of precedence:
    /// left the box, uncoupled (both left out), the canopy on slack lines (kept), or nothing.
    pub fn caveat(&self) -> Option<Caveat> {
        if self.left_box() {
            Some(Caveat::LeftBox)
        } else if self.uncoupled() {
            Some(Caveat::Uncoupled)
        } else if self.canopy_reach_ratio < COLLAPSED_REACH {
            Some(Caveat::Slack)
        } else {
            None
        }
    }

    /// Some step of the averaging window coupled no point ([`AngleResult::min_coupled_points`]
    /// is 0): the run's coefficients are not the surface's and are left out of the table.
    pub fn uncoupled(&self) -> bool {
        self.min_coupled_points <= 0.0
    }
}

/// Mean and standard deviation.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    (m, var.sqrt())
}

/// Mean of the samples `y` at times `t` in `[a, b)`, or NaN when there are none.
fn window_mean(t: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
    let (lo, hi) = (t.partition_point(|&x| x < a), t.partition_point(|&x| x < b));
    if hi <= lo {
        return f64::NAN;
    }
    y[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
}

/// The standard error of the mean of `y` over `[a, b]` by batch means: the window split into
/// `batches` equal spans, the standard deviation of their means over `sqrt(batches - 1)`
/// (the batches are taken as independent; with correlation longer than a batch it is low).
pub fn batch_means_error(t: &[f64], y: &[f64], a: f64, b: f64, batches: usize) -> f64 {
    let h = (b - a) / batches as f64;
    let m: Vec<f64> = (0..batches)
        .map(|k| window_mean(t, y, a + k as f64 * h, a + (k + 1) as f64 * h))
        .filter(|v| v.is_finite())
        .collect();
    if m.len() < 2 {
        return f64::NAN;
    }
    let (_, sd) = mean_std(&m);
    // mean_std divides by n: the sample standard deviation of the mean is sd / sqrt(n - 1).
    sd / ((m.len() - 1) as f64).sqrt()
}

/// The change still to come of a quantity whose means over three successive windows are
/// `m1, m2, m3` (oldest first), if it approaches its steady value geometrically (a
/// first-order decay, as a wake settling behind the canopy): with the increments
/// `d1 = m2 - m1`, `d2 = m3 - m2` of one sign and shrinking, `r = d2 / d1` and the rest of the
/// series `d2 r / (1 - r)` (Aitken's extrapolation); 0 when the increments change sign (noise,
/// or an oscillation about a mean the windows already hold); NaN when they have one sign and
/// do not shrink (still drifting: no estimate).
pub fn remaining_drift(m1: f64, m2: f64, m3: f64) -> f64 {
    let (d1, d2) = (m2 - m1, m3 - m2);
    if d1 * d2 <= 0.0 {
        0.0
    } else if d2.abs() < d1.abs() {
        let r = d2 / d1;
        d2 * r / (1.0 - r)
    } else {
        f64::NAN
    }
}

/// The means over the three windows of length `w` ending at `now`, oldest first.
fn three_windows(t: &[f64], y: &[f64], now: f64, w: f64) -> [f64; 3] {
    [
        window_mean(t, y, now - 3.0 * w, now - 2.0 * w),
        window_mean(t, y, now - 2.0 * w, now - w),
        window_mean(t, y, now - w, now + 1e-12),
    ]
}

/// The change still to come of `y` from its mean over the last window of length `w` (the
/// reported value) to the steady value extrapolated at `now`: the last third of
/// `[from, now]` plus [`remaining_drift`] of the means over the three thirds (windows that
/// grow with the run, so a decay slower than the averaging window is seen above the noise);
/// NaN before `now - from` reaches `3 w` or without an estimate.
pub fn drift_at(t: &[f64], y: &[f64], now: f64, from: f64, w: f64) -> f64 {
    if now - 3.0 * w < from - 1e-12 {
        return f64::NAN;
    }
    let [m1, m2, m3] = three_windows(t, y, now, (now - from) / 3.0);
    m3 + remaining_drift(m1, m2, m3) - window_mean(t, y, now - w, now + 1e-12)
}

/// Settled at time `now` (at least `3 w` after `from`): for C_D and each of `others` (C_m
/// and C_L, and a rolling body's C_l), the
/// last two windows of length `w` agree within `tol |C_D|`, and so does the change still to
/// come, extrapolated ([`remaining_drift`]) from the means over the thirds of `[from, now]`;
/// where those increments change sign (an oscillation, or noise), the thirds must agree
/// themselves. Comparing successive short windows alone is fooled by a decay slower than
/// the window (a flexible canopy's wake: successive 0.2 s windows within 1 % while C_D is
/// still 3 % from its steady value).
pub fn is_settled(
    t: &[f64],
    cd: &[f64],
    others: &[&[f64]],
    now: f64,
    from: f64,
    w: f64,
    tol: f64,
) -> bool {
    if now - 3.0 * w < from - 1e-12 {
        return false;
    }
    let scale = tol * three_windows(t, cd, now, w)[2].abs();
    let third = (now - from) / 3.0;
    std::iter::once(cd).chain(others.iter().copied()).all(|y| {
        let [_, a, b] = three_windows(t, y, now, w);
        let [m1, m2, m3] = three_windows(t, y, now, third);
        let (d1, d2) = (m2 - m1, m3 - m2);
        let later = if d1 * d2 <= 0.0 {
            d1.abs().max(d2.abs())
        } else {
            remaining_drift(m1, m2, m3).abs()
        };
        // NaN (a growing drift) fails the comparison.
        (b - a).abs() <= scale && later <= scale
    })
}

/// One angle's wind-tunnel run (see the module docs); every step is averaged in the window,
/// every `record_every_steps`-th recorded with times offset by `t_offset`; `k` numbers the
/// run's snapshots.
#[allow(clippy::too_many_arguments)]
pub fn run_angle(
    cfg: &Config,
    inputs: &FlightInputs,
    model: &Model,
    alpha_deg: f64,
    ctx: &RunContext,
    rec: &mut FsiRecorder,
    t_offset: f64,
    k: usize,
) -> Result<AngleResult, SimError> {
    let cp = &cfg.coeffs;
    let dir = FsiSystem::velocity_direction(alpha_deg.to_radians());
    let v = dir.map(|d| d * cp.speed_mps);
    let mut fsi = cfg.fsi.clone();
    fsi.coupling.method = Some(coupling_method(cfg));
    fsi.fluid.low_mach_fix = Some(low_mach_fix(cfg));
    if let Some(m) = cp.mach {
        let rho = crate::fsi::ambient_at(cp.altitude_m, [0.0; 3]).rho;
        fsi.ambient_pressure_pa =
            Some(rho * cp.speed_mps * cp.speed_mps / (cfg.fsi.fluid.gamma * m * m));
    }
    let o = [0.0, 0.0, cp.altitude_m];
    let ((s_ref, l_ref), mut tunnel) = match model {
        Model::Canopy(mesh) => {
            let all: Vec<u32>;
            // Rigid, or held rigid until the release: every node; else as `coeffs.hold` says.
            let vent_hold = cp.hold == CoeffsHold::Vent;
            let held: &[u32] = if cp.rigid || cp.release_s > 0.0 {
                all = (0..mesh.inflated.len() as u32).collect();
                &all
            } else if vent_hold {
                &mesh.vent
            } else {
                &[]
            };
            let mut sys = FsiSystem::new(
                cfg,
                &fsi,
                inputs,
                (**mesh).clone(),
                &mesh.inflated,
                o,
                v,
                [0.0; 3],
                PayloadMode::Fixed,
                held,
                &paradyn_core::frames::world_from_descent(),
            )?;
            let release = (!cp.rigid && cp.release_s > 0.0).then(|| {
                let keep = if vent_hold { mesh.vent.clone() } else { Vec::new() };
                (cp.release_s, keep)
            });
            // Released from the start: the attitude hold applies at once.
            if !cp.rigid && release.is_none() {
                apply_hold(&mut sys, cp.hold);
            }
            (
                (cfg.canopy.nominal_area_m2(), cfg.canopy.dc()),
                Tunnel::Canopy {
                    sys: Box::new(sys),
                    alpha_deg,
                    release,
                    hold: cp.hold,
                },
            )
        }
        Model::Body(body) => (
            (body.reference_area_m2, body.reference_length_m),
            Tunnel::Body(Box::new(BodyTunnel::new(&fsi, body, alpha_deg, o, v)?)),
        ),
    };
    let mut samples = Samples::default();
    let reach0 = tunnel.placement().map(|p| p.1);
    let started = std::time::Instant::now();
    let mut steps = 0usize;
    let mut settled = false;
    // Settling is checked every quarter window.
    // The flexible canopy is averaged only after its release.
    let flexible = matches!(model, Model::Canopy(_)) && !cp.rigid;
    let average_from = if flexible {
        cp.average_from_s.max(cp.release_s)
    } else {
        cp.average_from_s
    };
    let mut next_check = average_from + 3.0 * cp.window_s;
    let rolling = matches!(model, Model::Body(b) if b.roll_rate_rad_s != 0.0);
    // Normal to the velocity in the plane of the angle: (cos alpha, 0, sin alpha).
    let ar = alpha_deg.to_radians();
    let lift_dir = [ar.cos(), 0.0, ar.sin()];
    while tunnel.time_s() < cp.t_end_s * (1.0 - 1e-12) {
        let dt_max = cp.dt_max_s.min(cp.t_end_s - tunnel.time_s());
        steps += 1;
        let row = tunnel.step(dt_max, s_ref, l_ref).map_err(|e| {
            SimError::Diverged(format!("alpha = {alpha_deg} deg, step {steps}: {e}"))
        })?;
        let now = tunnel.time_s();
        if now >= average_from {
            let qs = 0.5 * tunnel.fluid().ambient().rho * row.speed_mps * row.speed_mps * s_ref;
            let f = [row.aero_force_x_n, row.aero_force_y_n, row.aero_force_z_n];
            samples.t.push(now);
            samples.cd.push(row.cd);
            samples.cm.push(row.cm);
            samples
                .cl
                .push((f[0] * lift_dir[0] + f[2] * lift_dir[2]) / qs);
            samples.cx.push(f[2] / qs);
            samples.roll.push(-row.moment_o_z_nm / (qs * l_ref));
            samples.cy.push(-f[0] / qs);
            samples.area.push(row.projected_area_m2);
            samples.coupled.push(row.coupled_points);
            if let Some((out, reach)) = tunnel.placement() {
                samples.outside.push(out);
                samples.reach.push(reach);
            }
        }
        if now >= next_check - 1e-12 {
            next_check += 0.25 * cp.window_s;
            let sm = &samples;
            // A rolling body's rolling moment must settle too.
            let others: &[&[f64]] = if rolling {
                &[&sm.cm, &sm.cl, &sm.roll]
            } else {
                &[&sm.cm, &sm.cl]
            };
            if is_settled(
                &sm.t,
                &sm.cd,
                others,
                now,
                average_from,
                cp.window_s,
                cp.settle_tolerance,
            ) {
                settled = true;
            }
        }
        if steps % cfg.fsi.record_every_steps == 0 || settled {
            let mut row = row;
            row.t_s += t_offset;
            rec.row(&row)?;
        }
        if ctx.interrupted() {
            return Err(SimError::Interrupted);
        }
        if steps % 20 == 0 {
            ctx.progress.update(
                1e3 * (k as f64 * cp.t_end_s + now),
                &format!(
                    "alpha = {alpha_deg} deg ({} of {}), t = {now:.3} s, C_D {:.3}, {:.1} coupled steps/s",
                    k + 1,
                    cp.alpha_deg.len(),
                    row.cd,
                    steps as f64 / started.elapsed().as_secs_f64().max(1e-9)
                ),
            );
        }
        if settled {
            break;
        }
    }
    tunnel.snapshots(cfg, ctx, rec, k)?;
    // The averaging window: the last window_s of the run, not before average_from_s.
    let end = tunnel.time_s();
    let start = (end - cp.window_s).max(average_from);
    let sm = &samples;
    let lo = sm.t.partition_point(|&x| x < start);
    let mean = |y: &[f64]| mean_std(&y[lo..]);
    let (cd_m, cd_s) = mean(&sm.cd);
    let (cm_m, cm_s) = mean(&sm.cm);
    Ok(AngleResult {
        alpha_deg,
        cd: cd_m,
        cl: mean(&sm.cl).0,
        cm: cm_m,
        cx: mean(&sm.cx).0,
        cy: mean(&sm.cy).0,
        cd_std: cd_s,
        cm_std: cm_s,
        projected_area_m2: mean(&sm.area).0,
        steps,
        c_roll: mean(&sm.roll).0,
        cd_uncertainty: batch_means_error(&sm.t, &sm.cd, start, end + 1e-12, cp.batches),
        cm_uncertainty: batch_means_error(&sm.t, &sm.cm, start, end + 1e-12, cp.batches),
        c_roll_uncertainty: batch_means_error(&sm.t, &sm.roll, start, end + 1e-12, cp.batches),
        cd_drift: drift_at(&sm.t, &sm.cd, end, average_from, cp.window_s),
        cm_drift: drift_at(&sm.t, &sm.cm, end, average_from, cp.window_s),
        settled,
        window_start_s: start,
        window_end_s: end,
        min_coupled_points: sm.coupled[lo..].iter().fold(f64::INFINITY, |m, &c| m.min(c)),
        outside_box_fraction: sm.outside.get(lo..).map_or(0.0, |o| o.iter().fold(0.0, |m: f64, &x| m.max(x))),
        canopy_reach_ratio: match reach0 {
            Some(r0) if r0 > 0.0 && lo < sm.reach.len() => {
                sm.reach[lo..].iter().fold(f64::INFINITY, |m: f64, &x| m.min(x)) / r0
            }
            _ => f64::NAN,
        },
    })
}

/// The samples of a run from `average_from_s` on.
#[derive(Default)]
struct Samples {
    t: Vec<f64>,
    cd: Vec<f64>,
    cl: Vec<f64>,
    cm: Vec<f64>,
    cx: Vec<f64>,
    cy: Vec<f64>,
    /// Rolling-moment coefficient about -z.
    roll: Vec<f64>,
    area: Vec<f64>,
    coupled: Vec<f64>,
    /// The fabric outside the box (fraction), canopy only.
    outside: Vec<f64>,
    /// The fabric centroid's distance from O, m, canopy only.
    reach: Vec<f64>,
}

/// Table rows `(alpha, columns)` from a sweep: angles >= 0 in increasing order; where both
/// `alpha` and `-alpha` were run they are averaged as a mirror pair (a column marked `odd`
/// changes sign), a negative angle without its mirror is mirrored, and odd columns are 0 at
/// `alpha = 0` and 180 deg (a body's tail-first end) by symmetry (the flight model needs an
/// odd column to vanish there: `-180` and `180` deg are one attitude). A run that
/// lost its coupling or whose canopy left the box ([`AngleResult::unusable`]) is left out.
pub fn mirror_rows<const N: usize>(
    results: &[AngleResult],
    columns: impl Fn(&AngleResult) -> [f64; N],
    odd: [bool; N],
) -> Vec<(f64, [f64; N])> {
    let mut rows: Vec<(f64, [f64; N], usize)> = Vec::new();
    for r in results.iter().filter(|r| !r.unusable()) {
        let (a, sign) = if r.alpha_deg < 0.0 {
            (-r.alpha_deg, -1.0)
        } else {
            (r.alpha_deg, 1.0)
        };
        let mut c = columns(r);
        for (x, &o) in c.iter_mut().zip(&odd) {
            if o {
                *x *= sign;
            }
        }
        match rows.iter_mut().find(|x| x.0 == a) {
            Some(x) => {
                for (s, v) in x.1.iter_mut().zip(c) {
                    *s += v;
                }
                x.2 += 1;
            }
            None => rows.push((a, c, 1)),
        }
    }
    rows.sort_by(|x, y| x.0.total_cmp(&y.0));
    rows.into_iter()
        .map(|(a, mut c, n)| {
            for (x, &o) in c.iter_mut().zip(&odd) {
                *x = if o && (a == 0.0 || a == 180.0) {
                    0.0
                } else {
                    *x / n as f64
                };
            }
            (a, c)
        })
        .collect()
}

/// The rows `[alpha_deg, C_D, C_L, C_m,cp]` of the flight table (`alpha_deg,cd,cl,cm_cp`)
/// from a sweep: angles >= 0 in increasing order; where both `alpha` and `-alpha` were run
/// they are averaged as a mirror pair (`C_D` even, `C_L` and `C_m` odd), a negative angle
/// without its mirror is mirrored, and the odd columns are 0 at 0 deg by symmetry (the flight
/// model needs that). The flight model's lift is along the part of its canopy axis (pointing
/// along the travel, from the canopy towards O) normal to the airspeed, which is
/// `-(cos alpha, 0, sin alpha)` here: its `C_L` is minus the tunnel's. The couple about the
/// centre of pressure, `cp_over_dc` = l_cp / Dc from O along the axis, is what keeps the
/// measured moment about O: `C_m,cp = C_m,O + (l_cp / Dc) (C_D sin alpha + C_L cos alpha)`
/// (docs/flight-dynamics.md), so the flight model gets both the measured force and the
/// measured moment. A run that lost its coupling or whose canopy left the box
/// ([`AngleResult::unusable`]) is left out ([`mirror_rows`]).
pub fn flight_table_rows(results: &[AngleResult], cp_over_dc: f64) -> Vec<[f64; 4]> {
    mirror_rows(results, |r| [r.cd, r.cl, r.cm], [false, true, true])
        .into_iter()
        .map(|(a, [cd, cl, cm])| {
            let ar = a.to_radians();
            if a == 0.0 {
                return [a, cd, 0.0, 0.0];
            }
            let lift = -cl;
            [a, cd, lift, cm + cp_over_dc * (cd * ar.sin() + lift * ar.cos())]
        })
        .collect()
}

impl Scenario for CoeffsScenario {
    const NAME: &'static str = "coeffs";
    const ABOUT: &'static str =
        "Canopy drag and moment coefficients against angle of attack from coupled runs.";
    type Summary = CoeffsSummary;
    type Config = Config;
    type Prepared = CoeffsRun;

    fn prepare(loaded: &Loaded<Config>) -> Result<CoeffsRun, InputError> {
        let c = &loaded.config;
        c.fsi.validate()?;
        c.coeffs.validate()?;
        if c.fsi.handover_area_ratio.is_some() {
            return Err(InputError::new(
                "fsi.handover_area_ratio",
                "applies to `inflate` and the coupled drop (penalty while the canopy opens, \
                 then embedded); `coeffs` runs an open canopy with one coupling method \
                 (`fsi.coupling.method`): remove it",
            ));
        }
        let inputs = read_flight_inputs(loaded)?;
        let model = match &c.coeffs.body {
            None => Model::Canopy(Box::new(CanopyMesh::generate(&c.canopy, &c.lines))),
            Some(b) => {
                if c.fsi.coupling.method == Some(paradyn_coupling::Method::Penalty) {
                    return Err(InputError::new(
                        "fsi.coupling.method",
                        "a `coeffs.body` run uses the embedded coupling (a rigid surface has no \
                         fabric nodes to penalise); remove `penalty`",
                    ));
                }
                Model::Body(Box::new(Body::read(b, |p| loaded.resolve(p))?))
            }
        };
        Ok(CoeffsRun { inputs, model })
    }

    fn run(
        run: CoeffsRun,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<CoeffsSummary, SimError> {
        let cfg = &loaded.config;
        let cp = &cfg.coeffs;
        let start = std::time::Instant::now();
        let mut rec = FsiRecorder::open(ctx, &loaded.resolved_toml, "history.csv")?;
        let mut run = run;
        let mut relaxation = None;
        if let (Model::Canopy(mesh), false, CoeffsStart::Relaxed) =
            (&mut run.model, cp.rigid, cp.start_shape)
        {
            let rho = crate::fsi::ambient_at(cp.altitude_m, [0.0; 3]).rho;
            let q = 0.5 * rho * cp.speed_mps * cp.speed_mps;
            let (shape, r) = crate::fsi::relaxed_shape(cfg, mesh, q)?;
            rec.log(
                0.0,
                LogLevel::Info,
                &format!(
                    "start shape: the design shape relaxed under q = {q:.0} Pa in {:.2} s \
                     (kinetic energy {:.1e} of its peak): projected area {:.2} -> {:.2} m2, \
                     largest fabric strain {:.3} -> {:.3}, pull {:.0} N",
                    r.time_s,
                    r.kinetic_energy_ratio,
                    r.projected_area_m2[0],
                    r.projected_area_m2[1],
                    r.max_edge_strain[0],
                    r.max_edge_strain[1],
                    r.pull_n
                ),
            );
            mesh.inflated = shape;
            relaxation = Some(r);
        }
        let n = cp.alpha_deg.len();
        // Progress in simulated milliseconds over all angles.
        ctx.progress.start("coeffs", 1e3 * n as f64 * cp.t_end_s);
        let mut results: Vec<AngleResult> = Vec::new();
        let mut failure: Option<SimError> = None;
        for (i, &a) in cp.alpha_deg.iter().enumerate() {
            ctx.progress.update(
                1e3 * i as f64 * cp.t_end_s,
                &format!("alpha = {a} deg ({} of {n})", i + 1),
            );
            let t0 = i as f64 * cp.t_end_s;
            match run_angle(cfg, &run.inputs, &run.model, a, ctx, &mut rec, t0, i) {
                Ok(r) => {
                    rec.log(
                        t0 + cp.t_end_s,
                        LogLevel::Info,
                        &format!("alpha = {a} deg: C_D = {:.4}, C_m = {:.4}", r.cd, r.cm),
                    );
                    let msg = r.caveat().map(|c| match c {
                        Caveat::LeftBox => format!(
                            "alpha = {a} deg: {:.0} % of the canopy's fabric left the fluid box \
                             in the averaging window (blown out of the tunnel): the air missed \
                             it, its loads are not the canopy's, left out of the table",
                            100.0 * r.outside_box_fraction
                        ),
                        Caveat::Uncoupled => format!(
                            "alpha = {a} deg: in some step of the averaging window the surface \
                             coupled no point of the grid (a canopy folded within a cell crosses \
                             no face): its loads are an artefact, left out of the table"
                        ),
                        Caveat::Slack => format!(
                            "alpha = {a} deg: the canopy came towards O (its centroid at {:.2} of \
                             its starting distance: the lines went slack), so this is not a \
                             canopy held at this angle; kept in the table, marked there",
                            r.canopy_reach_ratio
                        ),
                    });
                    if let Some(msg) = msg {
                        rec.log(t0 + cp.t_end_s, LogLevel::Warning, &msg);
                        eprintln!("warning: {msg}");
                    }
                    results.push(r);
                }
                Err(e) => {
                    rec.log(t0, LogLevel::Error, &e.to_string());
                    failure = Some(e);
                    break;
                }
            }
        }
        ctx.progress.finish();
        rec.finish()?;
        // Tables.
        let body = match &run.model {
            Model::Body(b) => Some(b),
            Model::Canopy(_) => None,
        };
        if let Some(b) = body {
            let mut t = format!(
                "# Payload coefficients from `paradyn coeffs` on the rigid body `{}`\n\
                 # (coupled FSI wind-tunnel runs; coeffs.body, docs/fsi.md).\n\
                 # C_x (axial, against the travel at alpha = 0) and C_y (normal, against the\n\
                 # cross flow) on {} m^2; C_m about the mesh origin on {} m^2 x {} m, positive\n\
                 # increasing alpha. Angles >= 0; -alpha mirrored (C_x even, C_y and C_m odd).\n",
                b.source,
                num(b.reference_area_m2),
                num(b.reference_area_m2),
                num(b.reference_length_m)
            );
            t.push_str("alpha_deg,cx,cy,cm\n");
            for [a, cx, cy, cm] in payload_rows(&results) {
                t.push_str(&format!("{a:?},{cx:?},{cy:?},{cm:?}\n"));
            }
            paradyn_record::rundir::write_atomic(
                &ctx.path("payload-coefficients.csv"),
                t.as_bytes(),
            )?;
        }
        if body.is_none() {
            let b = &run.inputs.body;
            let mut table = String::from(
                "# Canopy coefficients from `paradyn coeffs` (coupled FSI wind-tunnel runs).\n",
            );
            table.push_str(&format!(
                "# C_D and C_L on S0 (C_L along the part of the canopy axis normal to the\n\
                 # airspeed, the flight model's lift); C_m,cp the couple about the centre of\n\
                 # pressure {:.3} m from O on S0 Dc (Dc = {} m), positive increasing alpha, which\n\
                 # keeps the measured moment about O: C_m,O = C_m,cp - (l_cp/Dc)(C_D sin a + C_L cos a).\n\
                 # Angles >= 0; a run at -alpha is mirrored into alpha (C_D even, C_L and C_m\n\
                 # odd) and averaged with it; the odd columns are 0 at 0 deg by symmetry.\n",
                b.cp_distance_m,
                num(b.nominal_diameter_m)
            ));
            for r in &results {
                let a = r.alpha_deg;
                table.push_str(&match r.caveat() {
                    Some(Caveat::LeftBox) => format!(
                        "# Left out: alpha = {a} deg, whose canopy left the fluid box in its window\n\
                         # ({:.0} % of the fabric outside: the air missed it).\n",
                        100.0 * r.outside_box_fraction
                    ),
                    Some(Caveat::Uncoupled) => format!(
                        "# Left out: alpha = {a} deg, whose canopy coupled no point of the grid in some\n\
                         # step of its window (folded within a cell: its loads are an artefact).\n"
                    ),
                    Some(Caveat::Slack) => format!(
                        "# Note: at alpha = {a} deg the canopy came towards O (centroid at {:.2} of its\n\
                         # starting distance, the lines slack): not a canopy held at that angle.\n",
                        r.canopy_reach_ratio
                    ),
                    None => String::new(),
                });
            }
            table.push_str("alpha_deg,cd,cl,cm_cp\n");
            let cp_over_dc = b.cp_distance_m / b.nominal_diameter_m;
            for [a, cd, cl, cm] in flight_table_rows(&results, cp_over_dc) {
                table.push_str(&format!("{a:?},{cd:?},{cl:?},{cm:?}\n"));
            }
            paradyn_record::rundir::write_atomic(
                &ctx.path("canopy-coefficients.csv"),
                table.as_bytes(),
            )?;
        }
        let cols = [
            "alpha_deg",
            "cd",
            "cl",
            "cm",
            "cx",
            "cy",
            "cd_std",
            "cm_std",
            "projected_area_m2",
            "steps",
            "cd_uncertainty",
            "cm_uncertainty",
            "cd_drift",
            "cm_drift",
            "settled",
            "window_start_s",
            "window_end_s",
            "min_coupled_points",
            "c_roll",
            "c_roll_uncertainty",
            "outside_box_fraction",
            "canopy_reach_ratio",
        ];
        let mut csv = CsvWriter::create(ctx.path("coefficients.csv"), &cols)?;
        for r in &results {
            csv.write_row(&[
                r.alpha_deg,
                r.cd,
                r.cl,
                r.cm,
                r.cx,
                r.cy,
                r.cd_std,
                r.cm_std,
                r.projected_area_m2,
                r.steps as f64,
                r.cd_uncertainty,
                r.cm_uncertainty,
                r.cd_drift,
                r.cm_drift,
                if r.settled { 1.0 } else { 0.0 },
                r.window_start_s,
                r.window_end_s,
                r.min_coupled_points,
                r.c_roll,
                r.c_roll_uncertainty,
                r.outside_box_fraction,
                r.canopy_reach_ratio,
            ])?;
        }
        csv.finish()?;
        if cfg.output.plots && results.len() > 1 {
            let p = |f: &dyn Fn(&AngleResult) -> f64| -> Vec<(f64, f64)> {
                results.iter().map(|r| (r.alpha_deg, f(r))).collect()
            };
            let (pcd, pcm) = (p(&|r| r.cd), p(&|r| r.cm));
            let ecd: Vec<f64> = results.iter().map(|r| r.cd_uncertainty).collect();
            let ecm: Vec<f64> = results.iter().map(|r| r.cm_uncertainty).collect();
            for (file, title, y_label, points, errors) in [
                (
                    "cd_alpha.png",
                    "Canopy drag coefficient (Fig. 11), bars: batch-means uncertainty",
                    "C_D",
                    &pcd,
                    &ecd,
                ),
                (
                    "cm_alpha.png",
                    "Canopy moment coefficient about O (Fig. 11), bars: batch-means uncertainty",
                    "C_m",
                    &pcm,
                    &ecm,
                ),
            ] {
                paradyn_record::plot::line_plot_with(
                    ctx.path(file),
                    &paradyn_record::plot::LinePlot {
                        title,
                        x_label: "angle of attack [deg]",
                        y_label,
                        series: &[Series {
                            name: "paradyn FSI",
                            points,
                        }],
                        y_errors: &[errors],
                        ..Default::default()
                    },
                )?;
            }
        }
        // Static stability from the slope at 0 deg (0 and the next angle).
        let slope = results
            .windows(2)
            .find(|w| w[0].alpha_deg == 0.0)
            .map(|w| (w[1].cm - w[0].cm) / (w[1].alpha_deg - w[0].alpha_deg).to_radians());
        let zero = results.iter().find(|r| r.alpha_deg == 0.0);
        let col = |f: &dyn Fn(&AngleResult) -> f64| results.iter().map(f).collect::<Vec<_>>();
        let summary = CoeffsSummary {
            angles: results.len(),
            alpha_deg: col(&|r| r.alpha_deg),
            cd: col(&|r| r.cd),
            cm: col(&|r| r.cm),
            cl: col(&|r| r.cl),
            cx: col(&|r| r.cx),
            cy: col(&|r| r.cy),
            c_roll: col(&|r| r.c_roll),
            c_roll_uncertainty: col(&|r| r.c_roll_uncertainty),
            body: body.map(|b| {
                let rate = b.roll_rate_rad_s * b.reference_length_m / (2.0 * cp.speed_mps);
                BodySummary {
                    mesh: b.source.clone(),
                    triangles: b.mesh.triangles.len(),
                    reference_area_m2: b.reference_area_m2,
                    reference_length_m: b.reference_length_m,
                    roll_rate_rad_s: b.roll_rate_rad_s,
                    reduced_roll_rate: rate,
                    roll_damping_derivative: (rate != 0.0)
                        .then(|| results.iter().map(|r| r.c_roll / rate).collect()),
                }
            }),
            canopy_cp_distance_m: body
                .is_none()
                .then_some(run.inputs.body.cp_distance_m),
            cd_uncertainty: col(&|r| r.cd_uncertainty),
            cm_uncertainty: col(&|r| r.cm_uncertainty),
            cd_drift: col(&|r| r.cd_drift),
            cm_drift: col(&|r| r.cm_drift),
            settled: results.iter().map(|r| r.settled).collect(),
            uncoupled: results.iter().map(AngleResult::uncoupled).collect(),
            outside_box_fraction: col(&|r| r.outside_box_fraction),
            canopy_reach_ratio: col(&|r| r.canopy_reach_ratio),
            averaging_window_s: results
                .iter()
                .map(|r| [r.window_start_s, r.window_end_s])
                .collect(),
            cd_alpha0: zero.map_or(f64::NAN, |r| r.cd),
            cm_alpha0: zero.map_or(f64::NAN, |r| r.cm),
            dcm_dalpha_per_rad: slope.unwrap_or(f64::NAN),
            statically_stable: slope.is_some_and(|s| s < 0.0),
            speed_mps: cp.speed_mps,
            coupling_method: coupling_method(cfg),
            low_mach_fix: low_mach_fix(cfg),
            rigid: cp.rigid,
            start_relaxation: relaxation,
            mach: cp.mach.unwrap_or_else(|| {
                let a = crate::fsi::ambient_at(cp.altitude_m, [0.0; 3]);
                let p = cfg.fsi.ambient_pressure_pa.unwrap_or(a.p);
                cp.speed_mps / (cfg.fsi.fluid.gamma * p / a.rho).sqrt()
            }),
            wall_time_s: start.elapsed().as_secs_f64(),
            diverged: matches!(failure, Some(SimError::Diverged(_))),
        };
        ctx.write_json("summary.json", &summary)?;
        match failure {
            Some(e) => Err(e),
            None => Ok(summary),
        }
    }

    fn describe(s: &CoeffsSummary) -> String {
        let mut t = match &s.body {
            None => format!(
                "canopy coefficients at {} angles ({:.0} s):\n",
                s.angles, s.wall_time_s
            ),
            Some(b) => format!(
                "body coefficients of `{}` at {} angles ({:.0} s):\n",
                b.mesh, s.angles, s.wall_time_s
            ),
        };
        for (i, a) in s.alpha_deg.iter().enumerate() {
            t.push_str(&match &s.body {
                None => format!(
                    "  alpha {a:>6.1} deg: C_D {:.4}, C_m {:+.4}\n",
                    s.cd[i], s.cm[i]
                ),
                Some(b) if b.roll_rate_rad_s != 0.0 => format!(
                    "  alpha {a:>6.1} deg: C_x {:.4}, C_y {:+.4}, C_m {:+.4}, C_l {:+.4} +- {:.4}\n",
                    s.cx[i], s.cy[i], s.cm[i], s.c_roll[i], s.c_roll_uncertainty[i]
                ),
                Some(_) => format!(
                    "  alpha {a:>6.1} deg: C_x {:.4}, C_y {:+.4}, C_m {:+.4}\n",
                    s.cx[i], s.cy[i], s.cm[i]
                ),
            });
        }
        if let Some(b) = &s.body {
            if let Some(d) = &b.roll_damping_derivative {
                t.push_str(&format!(
                    "rolling at {} rad/s (p L / 2 V = {:.4}): C_l / (p L / 2 V) = {} \
                     (the roll-damping derivative C_lp where C_l vanishes without roll)\n",
                    num(b.roll_rate_rad_s),
                    b.reduced_roll_rate,
                    d.iter()
                        .map(|x| format!("{x:.3}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
        }
        if s.dcm_dalpha_per_rad.is_finite() {
            t.push_str(&format!(
                "dC_m/dalpha {:.3} /rad: {}",
                s.dcm_dalpha_per_rad,
                if s.statically_stable {
                    "statically stable"
                } else {
                    "not statically stable"
                }
            ));
        } else {
            t.push_str("dC_m/dalpha not measured (it needs 0 deg and a larger angle)");
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(alpha_deg: f64, cd: f64, cm: f64) -> AngleResult {
        AngleResult {
            alpha_deg,
            cd,
            cm,
            min_coupled_points: 600.0,
            ..Default::default()
        }
    }

    #[test]
    fn flight_table_mirrors_negative_angles_and_zeroes_cm_at_0() {
        let r = [
            result(-10.0, 1.10, 0.21),
            result(0.0, 1.00, -0.0002),
            result(10.0, 1.12, -0.19),
            result(-20.0, 1.3, 0.4),
        ];
        // No lift: the couple about a centre of pressure 2 Dc from O is C_m + 2 C_D sin(alpha).
        let t = flight_table_rows(&r, 2.0);
        assert_eq!(t.len(), 3);
        assert_eq!(t[0], [0.0, 1.00, 0.0, 0.0]);
        assert_eq!(t[1][0], 10.0);
        let s10 = 10f64.to_radians().sin();
        assert!((t[1][1] - 1.11).abs() < 1e-12 && t[1][2] == 0.0);
        assert!((t[1][3] - (-0.20 + 2.0 * 1.11 * s10)).abs() < 1e-12);
        let s20 = 20f64.to_radians().sin();
        assert_eq!(t[2][..3], [20.0, 1.3, 0.0]);
        assert!((t[2][3] - (-0.4 + 2.0 * 1.3 * s20)).abs() < 1e-12);
        // The tunnel's C_L (along (cos a, 0, sin a)) is minus the flight model's, and the
        // flight model's moment about O from the written row is the measured one.
        let lifted = [AngleResult {
            cl: 0.06,
            ..result(10.0, 0.62, -0.084)
        }];
        let [_, cd, cl, cm_cp] = flight_table_rows(&lifted, 1.84)[0];
        let c10 = 10f64.to_radians().cos();
        assert_eq!(cl, -0.06);
        assert!((cm_cp - 1.84 * (cd * s10 + cl * c10) + 0.084).abs() < 1e-15);
        // A run whose surface coupled no point in some step of its window (a canopy folded
        // within a cell) is left out; one coupled point is enough to keep it.
        let lost = [
            result(0.0, 0.62, 0.0),
            AngleResult {
                min_coupled_points: 0.0,
                ..result(90.0, 0.0, 0.0)
            },
            AngleResult {
                min_coupled_points: 1.0,
                ..result(60.0, 0.07, -0.04)
            },
        ];
        assert!(lost[1].uncoupled() && !lost[2].uncoupled());
        let t = flight_table_rows(&lost, 1.84);
        assert_eq!(t.iter().map(|r| r[0]).collect::<Vec<_>>(), [0.0, 60.0]);
        // One whose canopy left the fluid box in its window (the default sweep's 90 deg run:
        // the fabric blown through O and out of the box's upstream face) is left out too.
        let blown = [
            result(0.0, 0.62, 0.0),
            AngleResult {
                min_coupled_points: 3.0,
                outside_box_fraction: 0.25,
                ..result(90.0, 0.1, 0.0)
            },
        ];
        assert!(blown[1].left_box() && blown[1].unusable() && !blown[1].uncoupled());
        let t = flight_table_rows(&blown, 1.84);
        assert_eq!(t.iter().map(|r| r[0]).collect::<Vec<_>>(), [0.0]);
        // A body's tail-first end: -180 and 180 deg are one attitude, so the odd columns
        // vanish there too; the even one is kept.
        let tail = [AngleResult {
            cx: -0.7,
            cy: 0.01,
            cm: 0.002,
            ..result(180.0, 0.7, 0.002)
        }];
        assert_eq!(
            mirror_rows(&tail, |r| [r.cx, r.cy, r.cm], [false, true, true]),
            [(180.0, [-0.7, 0.0, 0.0])]
        );
    }

    /// Deterministic pseudo-noise, uniform in [-0.5, 0.5) (a 64-bit LCG's top bits).
    fn lcg_noise(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// A first-order approach to a steady value with noise: not settled while the transient
    /// is larger than the tolerance, settled once it is not; the batch-means error of white
    /// noise is its sigma over sqrt(n).
    #[test]
    fn settling_and_batch_means() {
        let dt = 1e-3;
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * dt).collect();
        let mut noise = lcg_noise(12345);
        let cd: Vec<f64> = t
            .iter()
            .map(|&x| 1.0 - 0.5 * (-x / 0.1).exp() + 0.02 * noise())
            .collect();
        let zero = vec![0.0; t.len()];
        // At 0.4 s the windows [0, 0.2) and [0.2, 0.4) differ by about 0.05: not settled.
        assert!(!is_settled(&t, &cd, &[&zero, &zero], 0.4, 0.0, 0.2, 0.01));
        // At 1.0 s the transient is e^-8: settled.
        assert!(is_settled(&t, &cd, &[&zero, &zero], 1.0, 0.0, 0.2, 0.01));
        // Too early for three windows after `from`.
        assert!(!is_settled(&t, &cd, &[&zero, &zero], 1.0, 0.5, 0.2, 0.01));
        // White noise of sigma 0.02/sqrt(12) over 1000 samples: the standard error of the
        // mean is sigma / sqrt(1000) = 1.8e-4; batch means (10 batches) estimate it.
        let e = batch_means_error(&t, &cd, 1.0, 2.0, 10);
        let want = 0.02 / 12f64.sqrt() / 1000f64.sqrt();
        assert!(e > 0.4 * want && e < 2.5 * want, "{e} vs {want}");
    }

    /// A slow first-order decay (the flexible canopy's wake at 0 deg: C_D halves its distance
    /// to 0.677 every 0.5 s), with and without noise: two successive 0.2 s windows agree
    /// within 1 % while C_D is still near 3 % from its steady value, which fooled a rule on
    /// short windows alone (the default run at 0 deg stopped at 1.75 s); the run's thirds
    /// see the decay, the drift extrapolated from them is the last window's distance from the
    /// steady value (exact for a noiseless exponential), and the run settles once the last
    /// third's distance is within the tolerance.
    #[test]
    fn a_slow_decay_is_not_settled_until_it_is_close() {
        let dt = 1e-3;
        let tau = 0.5 / 2f64.ln();
        let t: Vec<f64> = (0..4000).map(|k| k as f64 * dt).collect();
        let steady = 0.677;
        let dist = |x: f64| 0.2 * (-x / tau).exp();
        let mut noise = lcg_noise(99);
        let clean: Vec<f64> = t.iter().map(|&x| steady + dist(x)).collect();
        let noisy: Vec<f64> = clean.iter().map(|&c| c + 0.03 * noise()).collect();
        let zero = vec![0.0; t.len()];
        let (w, tol) = (0.2, 0.01);
        for (name, cd) in [("clean", &clean), ("noisy", &noisy)] {
            // At 1.8 s the last two windows are 0.006 apart (within 1 % of C_D) while the
            // last one is still 0.019 (2.8 %) above the steady value.
            let now = 1.8;
            let m = three_windows(&t, cd, now, w);
            assert!((m[2] - m[1]).abs() <= tol * m[2] && m[2] - steady > 0.025 * steady);
            assert!(!is_settled(&t, cd, &[&zero, &zero], now, 0.0, w, tol), "{name}");
            let first = (0..300)
                .map(|k| 0.6 + k as f64 * 0.01)
                .find(|&x| is_settled(&t, cd, &[&zero, &zero], x, 0.0, w, tol))
                .unwrap();
            let m = three_windows(&t, cd, first, w);
            eprintln!("{name}: settled at {first:.2} s, last window {:.4}", m[2]);
            assert!(
                first > 2.5 && (m[2] - steady).abs() <= tol * m[2],
                "{name}: settled at {first} s with C_D {} against {steady}",
                m[2]
            );
        }
        // The drift still to come, from the run's thirds: the last window's distance from
        // the steady value (the thirds' means of an exponential are geometric; 1 % from the
        // sampling).
        let now = 1.8;
        let want = steady - three_windows(&t, &clean, now, w)[2];
        let got = drift_at(&t, &clean, now, 0.0, w);
        assert!((got - want).abs() < 0.01 * want.abs(), "{got} vs {want}");
    }

    /// An oscillation slower than the windows (the flexible canopy's C_m at 10 deg swings by
    /// 0.1 over about a second) is not settled however long it runs, and a growing drift has
    /// no estimate.
    #[test]
    fn slow_oscillations_and_growing_drifts_are_not_settled() {
        let dt = 1e-3;
        let t: Vec<f64> = (0..4000).map(|k| k as f64 * dt).collect();
        let cd = vec![0.7; t.len()];
        let cm: Vec<f64> = t
            .iter()
            .map(|&x| -0.13 + 0.05 * (2.0 * std::f64::consts::PI * x / 1.1).sin())
            .collect();
        let zero = vec![0.0; t.len()];
        for k in 0..20 {
            let now = 1.0 + 0.15 * k as f64;
            assert!(!is_settled(&t, &cd, &[&cm, &zero], now, 0.0, 0.2, 0.01), "{now}");
        }
        assert!(remaining_drift(1.0, 1.1, 1.3).is_nan());
        assert_eq!(remaining_drift(1.0, 1.1, 1.05), 0.0);
        assert!((remaining_drift(1.0, 1.5, 1.75) - 0.25).abs() < 1e-12);
    }
}
