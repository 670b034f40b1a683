//! `paradyn coeffs`: canopy drag and pitching-moment coefficients against angle of attack
//! from coupled runs (the paper's Fig. 11), written as a table the flight model reads.
//!
//! Each angle is a wind-tunnel run: the canopy starts from the inflated design shape with the
//! confluence point O and the vent ring held (moving with the system, so the canopy keeps its
//! attitude), the system moves at `speed_mps` in the direction at `alpha` from the canopy
//! axis ([`FsiSystem::velocity_direction`]), and the grid moves with it. The aerodynamic force
//! is the sum of the coupling forces on the canopy and the moment is taken about O; both are
//! averaged over `[average_from_s, t_end_s]`:
//! - `C_D = D / (q S0)`, `D` the force component against the velocity;
//! - `C_L = L / (q S0)`, `L` the component along `(cos alpha, 0, sin alpha)`, normal to the
//!   velocity in the plane of the angle;
//! - `C_m = M_y / (q S0 Dc)` about the axis along which alpha grows (world y): the flight
//!   table's convention, so a restoring canopy has `C_m < 0` for `alpha > 0`.
//!
//! Outputs: `canopy-coefficients.csv` (`alpha_deg,cd,cm`, readable as
//! `flight.canopy_table`), `coefficients.csv` (per angle: means, standard deviations over the
//! window, projected area), `history.csv` and `run.mcap` (`/fsi/state` for every run, times
//! offset run after run), canopy snapshots at the end of each run, PNG plots of C_D and C_m.

use paradyn_canopy::CanopyMesh;
use paradyn_core::error::check;
use paradyn_core::InputError;
use paradyn_record::csv::CsvWriter;
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::plot::{line_plot, Series};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::fsi::{FsiSystem, PayloadMode};
use crate::fsi_out::{FsiRecorder, FsiRow};
use crate::setup::{read_flight_inputs, Config, FlightInputs};
use crate::{Loaded, RunContext, Scenario, SimError};

/// Config section `coeffs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoeffsParams {
    /// Angles of attack, deg, each in [-90, 90], increasing. Default [0, 5, 10, 20, 30].
    pub alpha_deg: Vec<f64>,
    /// Speed of the system relative to the air, m/s. Default 30: the coefficients of a
    /// bluff canopy hardly depend on the Reynolds number, and the acoustic time-step limit
    /// makes the steady-descent speed (about 9 m/s) three times dearer per flow-through.
    pub speed_mps: f64,
    /// Altitude, m. Default 950.
    pub altitude_m: f64,
    /// Simulated time per angle, s. Default 0.5 (two flow-through times D0 / V).
    pub t_end_s: f64,
    /// Start of the averaging window, s. Default 0.3.
    pub average_from_s: f64,
    /// Largest coupled step, s. Default 1e-3.
    pub dt_max_s: f64,
}

impl Default for CoeffsParams {
    fn default() -> Self {
        Self {
            alpha_deg: vec![0.0, 5.0, 10.0, 20.0, 30.0],
            speed_mps: 30.0,
            altitude_m: 950.0,
            t_end_s: 0.5,
            average_from_s: 0.3,
            dt_max_s: 1e-3,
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
        for (i, a) in self.alpha_deg.iter().enumerate() {
            check::in_range(&format!("alpha_deg[{i}]"), *a, -90.0, 90.0).map_err(w)?;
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
        Ok(())
    }
}

/// The coefficient scenario.
pub struct CoeffsScenario;

/// What `prepare` read and checked.
pub struct CoeffsRun {
    inputs: FlightInputs,
    mesh: CanopyMesh,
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
    /// Standard deviation of C_D over the window.
    pub cd_std: f64,
    /// Standard deviation of C_m over the window.
    pub cm_std: f64,
    /// Mean projected area, m^2.
    pub projected_area_m2: f64,
    /// Coupled steps.
    pub steps: usize,
}

/// Mean and standard deviation.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    (m, var.sqrt())
}

/// One angle's wind-tunnel run (see the module docs); every step is averaged in the window,
/// every `record_every_steps`-th recorded with times offset by `t_offset`.
#[allow(clippy::too_many_arguments)]
pub fn run_angle(
    cfg: &Config,
    inputs: &FlightInputs,
    mesh: &CanopyMesh,
    alpha_deg: f64,
    ctx: &RunContext,
    rec: &mut FsiRecorder,
    t_offset: f64,
) -> Result<AngleResult, SimError> {
    let cp = &cfg.coeffs;
    let (s0, dc) = (cfg.canopy.nominal_area_m2(), cfg.canopy.dc());
    let dir = FsiSystem::velocity_direction(alpha_deg.to_radians());
    let v = dir.map(|d| d * cp.speed_mps);
    let mut sys = FsiSystem::new(
        cfg,
        &cfg.fsi,
        inputs,
        mesh.clone(),
        &mesh.inflated,
        [0.0, 0.0, cp.altitude_m],
        v,
        [0.0; 3],
        PayloadMode::Fixed,
        &mesh.vent,
    )?;
    let (mut cd, mut cl, mut cm, mut area) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut steps = 0usize;
    // Normal to the velocity in the plane of the angle: (cos alpha, 0, sin alpha).
    let ar = alpha_deg.to_radians();
    let lift_dir = [ar.cos(), 0.0, ar.sin()];
    while sys.time_s() < cp.t_end_s * (1.0 - 1e-12) {
        let r = sys.step(cp.dt_max_s.min(cp.t_end_s - sys.time_s()));
        steps += 1;
        if let Some(f) = r.fault {
            return Err(SimError::Diverged(format!(
                "alpha = {alpha_deg} deg: {f} at t = {:.6} s, step {steps} (fluid cell {:?}, structure node {:?})",
                r.t_s, r.fluid_problem, r.structure_node
            )));
        }
        let row = FsiRow::of(&sys, &r, alpha_deg, s0, dc);
        if sys.time_s() >= cp.average_from_s {
            let q = 0.5 * sys.fluid.ambient().rho * row.speed_mps * row.speed_mps;
            let f = r.aero_force_n;
            let l = f[0] * lift_dir[0] + f[2] * lift_dir[2];
            cd.push(row.cd);
            cm.push(row.cm);
            cl.push(l / (q * s0));
            area.push(row.projected_area_m2);
        }
        if steps % cfg.fsi.record_every_steps == 0 {
            let mut row = row;
            row.t_s += t_offset;
            rec.row(&row)?;
        }
        if ctx.interrupted() {
            return Err(SimError::Interrupted);
        }
    }
    if cfg.fsi.canopy_snapshots > 0 {
        rec.canopy_snapshot(ctx, &sys)?;
    }
    if cfg.fsi.fluid_snapshots > 0 {
        rec.fluid_snapshot(ctx, &sys)?;
    }
    let (cd_m, cd_s) = mean_std(&cd);
    let (cm_m, cm_s) = mean_std(&cm);
    Ok(AngleResult {
        alpha_deg,
        cd: cd_m,
        cl: mean_std(&cl).0,
        cm: cm_m,
        cd_std: cd_s,
        cm_std: cm_s,
        projected_area_m2: mean_std(&area).0,
        steps,
    })
}

impl Scenario for CoeffsScenario {
    type Config = Config;
    type Prepared = CoeffsRun;

    fn prepare(loaded: &Loaded<Config>) -> Result<CoeffsRun, InputError> {
        let c = &loaded.config;
        c.fsi.validate()?;
        c.coeffs.validate()?;
        let inputs = read_flight_inputs(loaded)?;
        let mesh = CanopyMesh::generate(&c.canopy, &c.lines);
        Ok(CoeffsRun { inputs, mesh })
    }

    fn run(
        run: CoeffsRun,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<serde_json::Value, SimError> {
        let out = |e: paradyn_record::Error| SimError::Output(e.to_string());
        let cfg = &loaded.config;
        let cp = &cfg.coeffs;
        let start = std::time::Instant::now();
        let mut rec = FsiRecorder::open(ctx, &loaded.resolved_toml, "history.csv")?;
        let n = cp.alpha_deg.len();
        ctx.progress.start("coeffs", n as f64);
        let mut results: Vec<AngleResult> = Vec::new();
        let mut failure: Option<SimError> = None;
        for (i, &a) in cp.alpha_deg.iter().enumerate() {
            ctx.progress
                .update(i as f64, &format!("alpha = {a} deg ({} of {n})", i + 1));
            let t0 = i as f64 * cp.t_end_s;
            match run_angle(cfg, &run.inputs, &run.mesh, a, ctx, &mut rec, t0) {
                Ok(r) => {
                    rec.log(
                        t0 + cp.t_end_s,
                        LogLevel::Info,
                        &format!("alpha = {a} deg: C_D = {:.4}, C_m = {:.4}", r.cd, r.cm),
                    );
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
        let mut table = String::from(
            "# Canopy coefficients from `paradyn coeffs` (coupled FSI wind-tunnel runs).\n\
             # C_D on S0; C_m about the confluence point O on S0 Dc, positive increasing alpha.\n",
        );
        table.push_str("alpha_deg,cd,cm\n");
        for r in &results {
            table.push_str(&format!("{:?},{:?},{:?}\n", r.alpha_deg, r.cd, r.cm));
        }
        paradyn_record::rundir::write_atomic(
            &ctx.path("canopy-coefficients.csv"),
            table.as_bytes(),
        )
        .map_err(out)?;
        let cols = [
            "alpha_deg",
            "cd",
            "cl",
            "cm",
            "cd_std",
            "cm_std",
            "projected_area_m2",
            "steps",
        ];
        let mut csv = CsvWriter::create(ctx.path("coefficients.csv"), &cols).map_err(out)?;
        for r in &results {
            csv.write_row(&[
                r.alpha_deg,
                r.cd,
                r.cl,
                r.cm,
                r.cd_std,
                r.cm_std,
                r.projected_area_m2,
                r.steps as f64,
            ])
            .map_err(out)?;
        }
        csv.finish().map_err(out)?;
        if cfg.output.plots && results.len() > 1 {
            let p = |f: &dyn Fn(&AngleResult) -> f64| -> Vec<(f64, f64)> {
                results.iter().map(|r| (r.alpha_deg, f(r))).collect()
            };
            let (pcd, pcm) = (p(&|r| r.cd), p(&|r| r.cm));
            line_plot(
                ctx.path("cd_alpha.png"),
                "Canopy drag coefficient (Fig. 11)",
                "angle of attack [deg]",
                "C_D",
                &[Series {
                    name: "paradyn FSI",
                    points: &pcd,
                }],
            )
            .map_err(out)?;
            line_plot(
                ctx.path("cm_alpha.png"),
                "Canopy moment coefficient about O (Fig. 11)",
                "angle of attack [deg]",
                "C_m",
                &[Series {
                    name: "paradyn FSI",
                    points: &pcm,
                }],
            )
            .map_err(out)?;
        }
        // Static stability from the slope at the smallest non-negative angle.
        let slope = results
            .windows(2)
            .find(|w| w[0].alpha_deg >= 0.0)
            .map(|w| (w[1].cm - w[0].cm) / (w[1].alpha_deg - w[0].alpha_deg).to_radians());
        let zero = results.iter().find(|r| r.alpha_deg == 0.0);
        let summary = json!({
            "angles": results.len(),
            "alpha_deg": results.iter().map(|r| r.alpha_deg).collect::<Vec<_>>(),
            "cd": results.iter().map(|r| r.cd).collect::<Vec<_>>(),
            "cm": results.iter().map(|r| r.cm).collect::<Vec<_>>(),
            "cl": results.iter().map(|r| r.cl).collect::<Vec<_>>(),
            "cd_alpha0": zero.map_or(f64::NAN, |r| r.cd),
            "cm_alpha0": zero.map_or(f64::NAN, |r| r.cm),
            "dcm_dalpha_per_rad": slope.unwrap_or(f64::NAN),
            "statically_stable": slope.is_some_and(|s| s < 0.0),
            "speed_mps": cp.speed_mps,
            "wall_time_s": start.elapsed().as_secs_f64(),
            "diverged": matches!(failure, Some(SimError::Diverged(_))),
        });
        ctx.write_json("summary.json", &summary)?;
        match failure {
            Some(e) => Err(e),
            None => Ok(summary),
        }
    }

    fn describe(s: &serde_json::Value) -> String {
        let mut t = format!(
            "canopy coefficients at {} angles ({:.0} s):\n",
            s["angles"],
            s["wall_time_s"].as_f64().unwrap_or(f64::NAN)
        );
        if let (Some(a), Some(cd), Some(cm)) = (
            s["alpha_deg"].as_array(),
            s["cd"].as_array(),
            s["cm"].as_array(),
        ) {
            for i in 0..a.len() {
                t.push_str(&format!(
                    "  alpha {:>6.1} deg: C_D {:.4}, C_m {:+.4}\n",
                    a[i].as_f64().unwrap_or(f64::NAN),
                    cd[i].as_f64().unwrap_or(f64::NAN),
                    cm[i].as_f64().unwrap_or(f64::NAN)
                ));
            }
        }
        t.push_str(&format!(
            "dC_m/dalpha {:.3} /rad: {}",
            s["dcm_dalpha_per_rad"].as_f64().unwrap_or(f64::NAN),
            if s["statically_stable"].as_bool().unwrap_or(false) {
                "statically stable"
            } else {
                "not statically stable"
            }
        ));
        t
    }
}
