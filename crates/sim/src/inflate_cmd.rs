//! `paradyn inflate`: canopy inflation from the folded cone at line stretch, fully coupled
//! (canopy FEM + ALE fluid grid + penalty coupling with Ergun porosity), with O carried by a
//! point-mass payload (or moving at a fixed velocity).
//!
//! Outputs: `inflation.csv` (one row per recorded step, [`crate::fsi_out::COLUMNS`]),
//! `summary.json`, `run.mcap` (`/fsi/state`, `/log`, config metadata), `canopy.pvd` with
//! `vtk/canopy_*.vtu`, `fluid.pvd` with `vtk/fluid_*.vti`, PNG plots of projected area, line
//! force and speed against time.
//!
//! Figures in the summary (docs/outputs.md):
//! - `fill_time_s`: the first time the projected area reaches the steady value, the mean of
//!   the recorded projected area over the last quarter of the run (the paper's "fully
//!   inflated" instant, its Fig. 7);
//! - `fill_constant_n = t_f V_ls / D0` with the line-stretch speed V_ls;
//! - `peak_line_force_n` and `opening_load_factor = F_peak / (q_ls (C_D S)_end)`, the
//!   measured steady drag area `(C_D S)_end` (the mean of `drag / q` over the last quarter);
//! - `steady_cd`: `(C_D S)_end / S0`.

use paradyn_canopy::CanopyMesh;
use paradyn_core::error::check;
use paradyn_core::InputError;
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::plot::{line_plot, Series};
use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::fluid_cmd::snapshot_due;
use crate::fsi::{FsiStep, FsiSystem, PayloadMode};
use crate::fsi_out::{FsiRecorder, FsiRow};
use crate::setup::{read_flight_inputs, Config, FlightInputs};
use crate::{Loaded, RunContext, Scenario, SimError};

/// Which shape the canopy starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartShape {
    /// The folded cone of the mesh generator (the paper's initial state).
    #[default]
    Folded,
    /// The inflated design shape.
    Inflated,
}

/// Config section `inflate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InflateParams {
    /// Descent speed at line stretch, m/s (vertical). Default 30 (paper-notes.md).
    pub speed_mps: f64,
    /// Altitude of O at line stretch, m. Default 950.
    pub altitude_m: f64,
    /// How O moves: `free` (point-mass payload) or `fixed` (constant velocity). Default free.
    pub payload: PayloadMode,
    /// Starting shape. Default folded.
    pub start: StartShape,
    /// Simulated time, s. Default 1.2.
    pub t_end_s: f64,
    /// Largest coupled step, s (the fluid's CFL step is usually smaller). Default 1e-3.
    pub dt_max_s: f64,
}

impl Default for InflateParams {
    fn default() -> Self {
        Self {
            speed_mps: 30.0,
            altitude_m: 950.0,
            payload: PayloadMode::Free,
            start: StartShape::Folded,
            t_end_s: 1.2,
            dt_max_s: 1e-3,
        }
    }
}

impl InflateParams {
    /// Check every key; errors name `inflate.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        let w = |e: InputError| e.within("inflate");
        check::in_range("speed_mps", self.speed_mps, 0.1, 150.0).map_err(w)?;
        check::in_range("altitude_m", self.altitude_m, 0.0, 30_000.0).map_err(w)?;
        check::in_range("t_end_s", self.t_end_s, 1e-4, 60.0).map_err(w)?;
        check::in_range("dt_max_s", self.dt_max_s, 1e-7, 0.1).map_err(w)?;
        Ok(())
    }
}

/// The inflation scenario.
pub struct InflateScenario;

/// What `prepare` read and checked.
pub struct InflateRun {
    inputs: FlightInputs,
    mesh: CanopyMesh,
}

/// Figures of a recorded inflation history (rows in time order).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InflationFigures {
    /// Mean projected area over the last quarter of the run, m^2.
    pub steady_projected_area_m2: f64,
    /// First time the projected area reaches the steady value, s (NaN if never).
    pub fill_time_s: f64,
    /// Mean drag area `drag / q` over the last quarter, m^2.
    pub steady_drag_area_m2: f64,
    /// Peak line force, N, and when.
    pub peak_line_force_n: f64,
    /// Time of the peak line force, s.
    pub peak_line_force_t_s: f64,
}

/// Inflation figures from recorded rows (see the module docs for the definitions).
pub fn inflation_figures(rows: &[FsiRow], rho: f64) -> InflationFigures {
    let t_end = rows.last().map_or(0.0, |r| r.t_s);
    let tail: Vec<&FsiRow> = rows.iter().filter(|r| r.t_s >= 0.75 * t_end).collect();
    let mean =
        |f: &dyn Fn(&FsiRow) -> f64| tail.iter().map(|r| f(r)).sum::<f64>() / tail.len() as f64;
    let a_ss = mean(&|r| r.projected_area_m2);
    let cds = mean(&|r| r.drag_n / (0.5 * rho * r.speed_mps * r.speed_mps));
    let fill = rows
        .iter()
        .find(|r| r.projected_area_m2 >= a_ss)
        .map_or(f64::NAN, |r| r.t_s);
    let peak = rows.iter().fold((0.0f64, 0.0f64), |(m, t), r| {
        if r.line_force_n > m {
            (r.line_force_n, r.t_s)
        } else {
            (m, t)
        }
    });
    InflationFigures {
        steady_projected_area_m2: a_ss,
        fill_time_s: fill,
        steady_drag_area_m2: cds,
        peak_line_force_n: peak.0,
        peak_line_force_t_s: peak.1,
    }
}

/// What [`run_inflation`] did.
pub struct InflationRun {
    /// Recorded rows (times offset as asked).
    pub rows: Vec<FsiRow>,
    /// Coupled steps.
    pub steps: usize,
    /// A fault that stopped the run.
    pub failure: Option<String>,
    /// Stopped by the user.
    pub interrupted: bool,
    /// Largest penetration, m.
    pub max_pen: f64,
    /// Most structural substeps in a step.
    pub max_sub: usize,
    /// Wall time, s.
    pub wall: f64,
}

/// The loop of [`run_inflation`] between two steps: what a checkpoint of a coupled run holds
/// besides the system itself.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LoopState {
    /// Coupled steps so far.
    pub steps: usize,
    /// Index of the next due canopy snapshot.
    pub k_canopy: usize,
    /// Index of the next due fluid snapshot.
    pub k_fluid: usize,
    /// Recorded rows so far.
    pub rows: Vec<FsiRow>,
    /// Largest penetration so far, m.
    pub max_pen: f64,
    /// Most structural substeps in a step so far.
    pub max_sub: usize,
    /// Wall time of the run's earlier parts (before a resume), s.
    pub wall_s: f64,
}

/// What the caller of [`run_inflation`] does around each step. Any
/// `FnMut(&FsiSystem, &FsiStep, Option<&FsiRow>) -> bool` is a hook whose [`StepHook::step`]
/// it is.
pub trait StepHook {
    /// After every step, with the step and the row recorded in it (if any): true ends the
    /// run (its goal is reached).
    fn step(&mut self, sys: &FsiSystem, r: &FsiStep, row: Option<&FsiRow>) -> bool;

    /// Between two steps (after a step that did not end the run, its snapshots written),
    /// with the loop's state and the recorder: where checkpoints are written. `stopping`: the
    /// run stops here (Ctrl-C, SIGTERM). `Ok(true)` pauses the run (it stops as interrupted).
    fn between(
        &mut self,
        _sys: &FsiSystem,
        _lp: &LoopState,
        _rec: &mut FsiRecorder,
        _stopping: bool,
    ) -> Result<bool, SimError> {
        Ok(false)
    }

    /// The progress bar's label.
    fn label(&self) -> &'static str {
        "inflate"
    }

    /// The fraction of the run done (0-1), for the progress bar and its time estimate; by
    /// default the simulated time's fraction `t_frac`.
    fn fraction(&self, _sys: &FsiSystem, t_frac: f64) -> f64 {
        t_frac
    }
}

impl<F: FnMut(&FsiSystem, &FsiStep, Option<&FsiRow>) -> bool> StepHook for F {
    fn step(&mut self, sys: &FsiSystem, r: &FsiStep, row: Option<&FsiRow>) -> bool {
        self(sys, r, row)
    }
}

/// Advance `sys` to its time `t_end` (s) in coupled steps of at most `dt_max`, recording rows
/// (times plus `t_offset`) and snapshots into `rec`; stops early on a fault, on Ctrl-C, or
/// when the hook ends or pauses it. `resume`: the loop's state at a checkpoint the system was
/// restored to (the opening snapshots are then not written again).
#[allow(clippy::too_many_arguments)]
pub fn run_inflation(
    sys: &mut FsiSystem,
    fsi: &crate::fsi::FsiParams,
    t_end: f64,
    dt_max: f64,
    t_offset: f64,
    ctx: &RunContext,
    rec: &mut FsiRecorder,
    resume: Option<LoopState>,
    hook: &mut impl StepHook,
) -> Result<InflationRun, SimError> {
    let (s0, dc) = (sys.reference_area_m2, sys.reference_length_m);
    let start = std::time::Instant::now();
    let mut lp = match resume {
        Some(lp) => lp,
        None => {
            rec.canopy_snapshot(ctx, sys)?;
            if fsi.fluid_snapshots > 0 {
                rec.fluid_snapshot(ctx, &sys.fluid)?;
            }
            LoopState {
                k_canopy: 1,
                k_fluid: 1,
                ..LoopState::default()
            }
        }
    };
    ctx.progress.start(hook.label(), 1000.0);
    let (started, steps0, wall0) = (std::time::Instant::now(), lp.steps, lp.wall_s);
    let mut failure: Option<String> = None;
    let mut interrupted = false;
    while sys.time_s() < t_end * (1.0 - 1e-12) {
        let r = sys.step(dt_max.min(t_end - sys.time_s()));
        lp.steps += 1;
        let steps = lp.steps;
        lp.max_pen = lp.max_pen.max(r.coupling.max_penetration_m);
        lp.max_sub = lp.max_sub.max(r.substeps);
        if let Some(f) = r.fault {
            failure = Some(format!(
                "{f} at t = {:.6} s, step {steps} (fluid cell {:?}, structure node {:?})",
                r.t_s, r.fluid_problem, r.structure_node
            ));
        }
        let recorded = steps % fsi.record_every_steps == 0 || failure.is_some();
        if recorded {
            let mut row = FsiRow::of(sys, &r, 0.0, s0, dc);
            row.t_s += t_offset;
            rec.row(&row)?;
            lp.rows.push(row);
        }
        let done = hook.step(sys, &r, lp.rows.last().filter(|_| recorded));
        let frac = sys.time_s() / t_end;
        if snapshot_due(fsi.canopy_snapshots, lp.k_canopy, frac) {
            rec.canopy_snapshot(ctx, sys)?;
            lp.k_canopy += 1;
        }
        if snapshot_due(fsi.fluid_snapshots, lp.k_fluid, frac) {
            rec.fluid_snapshot(ctx, &sys.fluid)?;
            lp.k_fluid += 1;
        }
        let rate = (steps - steps0) as f64 / started.elapsed().as_secs_f64().max(1e-9);
        ctx.progress.update(
            1000.0 * hook.fraction(sys, frac).clamp(0.0, 1.0),
            &format!(
                "t = {:.3} s, altitude {:.0} m, area {:.1} m2, {rate:.1} coupled steps/s",
                sys.time_s() + t_offset,
                sys.o_m[2],
                lp.rows.last().map_or(0.0, |r| r.projected_area_m2),
            ),
        );
        if failure.is_some() || done {
            break;
        }
        let stopping = ctx.interrupted();
        lp.wall_s = wall0 + start.elapsed().as_secs_f64();
        if hook.between(sys, &lp, rec, stopping)? || stopping {
            interrupted = true;
            break;
        }
    }
    ctx.progress.finish();
    if fsi.canopy_snapshots > 1 {
        rec.canopy_snapshot(ctx, sys)?;
    }
    if fsi.fluid_snapshots > 1 {
        rec.fluid_snapshot(ctx, &sys.fluid)?;
    }
    let wall = wall0 + start.elapsed().as_secs_f64();
    Ok(InflationRun {
        rows: lp.rows,
        steps: lp.steps,
        failure,
        interrupted,
        max_pen: lp.max_pen,
        max_sub: lp.max_sub,
        wall,
    })
}

impl Scenario for InflateScenario {
    type Config = Config;
    type Prepared = InflateRun;

    fn prepare(loaded: &Loaded<Config>) -> Result<InflateRun, InputError> {
        let c = &loaded.config;
        c.fsi.validate()?;
        c.inflate.validate()?;
        let inputs = read_flight_inputs(loaded)?;
        let mesh = CanopyMesh::generate(&c.canopy, &c.lines);
        Ok(InflateRun { inputs, mesh })
    }

    fn run(
        run: InflateRun,
        loaded: &Loaded<Config>,
        ctx: &RunContext,
    ) -> Result<serde_json::Value, SimError> {
        let cfg = &loaded.config;
        let ip = &cfg.inflate;
        let fsi = &cfg.fsi;
        let shape = match ip.start {
            StartShape::Folded => run.mesh.folded.clone(),
            StartShape::Inflated => run.mesh.inflated.clone(),
        };
        let wind = cfg.wind.constant_mps();
        let mut sys = FsiSystem::new(
            cfg,
            fsi,
            &run.inputs,
            run.mesh,
            &shape,
            [0.0, 0.0, ip.altitude_m],
            [0.0, 0.0, -ip.speed_mps],
            wind,
            ip.payload,
            &[],
            &paradyn_core::frames::world_from_descent(),
        )?;
        let (s0, dc) = (cfg.canopy.nominal_area_m2(), cfg.canopy.dc());
        let rho = sys.fluid.ambient().rho;
        let mut rec = FsiRecorder::open(ctx, &loaded.resolved_toml, "inflation.csv")?;
        let InflationRun {
            rows,
            steps,
            failure,
            interrupted,
            max_pen,
            max_sub,
            wall,
        } = run_inflation(
            &mut sys,
            fsi,
            ip.t_end_s,
            ip.dt_max_s,
            0.0,
            ctx,
            &mut rec,
            None,
            &mut |_: &FsiSystem, _: &FsiStep, _: Option<&FsiRow>| false,
        )?;
        let fig = inflation_figures(&rows, rho);
        let q_ls = 0.5 * rho * ip.speed_mps * ip.speed_mps;
        let cells = sys.fluid.grid().n_cells();
        let dx_min = (0..3)
            .map(|d| {
                sys.fluid.grid().axes[d]
                    .widths
                    .iter()
                    .cloned()
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::INFINITY, f64::min);
        let msg = match (&failure, interrupted) {
            (Some(f), _) => format!("diverged: {f}"),
            (None, true) => "interrupted by the user".to_string(),
            (None, false) => format!(
                "finished: {steps} coupled steps to t = {:.4} s; fill time {:.3} s, peak line force {:.0} N",
                sys.time_s(),
                fig.fill_time_s,
                fig.peak_line_force_n
            ),
        };
        rec.log(
            sys.time_s(),
            if failure.is_some() {
                LogLevel::Error
            } else {
                LogLevel::Info
            },
            &msg,
        );
        rec.finish()?;
        if cfg.output.plots && !rows.is_empty() {
            let pts = |f: &dyn Fn(&FsiRow) -> f64| -> Vec<(f64, f64)> {
                rows.iter().map(|r| (r.t_s, f(r))).collect()
            };
            let plot = |name: &str, title: &str, y: &str, p: Vec<(f64, f64)>| {
                line_plot(
                    ctx.path(name),
                    title,
                    "time [s]",
                    y,
                    &[Series {
                        name: "paradyn FSI",
                        points: &p,
                    }],
                )
                .map_err(|e| SimError::Output(e.to_string()))
            };
            plot(
                "projected_area.png",
                "Canopy projected area during inflation (Fig. 7)",
                "projected area [m2]",
                pts(&|r| r.projected_area_m2),
            )?;
            plot(
                "line_force.png",
                "Line force at the confluence point",
                "force [N]",
                pts(&|r| r.line_force_n),
            )?;
            plot(
                "speed.png",
                "Speed of the confluence point",
                "speed [m/s]",
                pts(&|r| r.speed_mps),
            )?;
        }
        // An unfinished run has no steady figures (null in the summary).
        let done = failure.is_none() && !interrupted;
        let steady = |x: f64| if done { x } else { f64::NAN };
        let summary = json!({
            "t_end_s": sys.time_s(),
            "interrupted": interrupted,
            "coupling_method": cfg.fsi.coupling.method_or(paradyn_coupling::Method::Penalty),
            "coupled_steps": steps,
            "wall_time_s": wall,
            "fluid_cells": cells,
            "fluid_min_cell_m": dx_min,
            "canopy_nodes": sys.structure.nodes(),
            "canopy_triangles": sys.structure.triangles(),
            "max_structure_substeps": max_sub,
            "line_stretch_speed_mps": ip.speed_mps,
            "final_speed_mps": (sys.v_o_mps[0].powi(2) + sys.v_o_mps[1].powi(2) + sys.v_o_mps[2].powi(2)).sqrt(),
            "payload_mode": match ip.payload { PayloadMode::Free => "free", PayloadMode::Fixed => "fixed" },
            "initial_projected_area_m2": rows.first().map_or(f64::NAN, |r| r.projected_area_m2),
            "steady_projected_area_m2": steady(fig.steady_projected_area_m2),
            "fill_time_s": steady(fig.fill_time_s),
            "fill_constant_n": steady(fig.fill_time_s * ip.speed_mps / dc),
            "peak_line_force_n": fig.peak_line_force_n,
            "peak_line_force_t_s": fig.peak_line_force_t_s,
            "steady_drag_area_m2": steady(fig.steady_drag_area_m2),
            "steady_cd": steady(fig.steady_drag_area_m2 / s0),
            "opening_load_factor": steady(fig.peak_line_force_n / (q_ls * fig.steady_drag_area_m2)),
            "max_penetration_m": max_pen,
            "max_penetration_over_cell": max_pen / dx_min,
            "diverged": failure.is_some(),
        });
        ctx.write_json("summary.json", &summary)?;
        if let Some(f) = failure {
            Err(SimError::Diverged(f))
        } else if interrupted {
            Err(SimError::Interrupted)
        } else {
            Ok(summary)
        }
    }

    fn describe(s: &serde_json::Value) -> String {
        let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
        format!(
            "inflation: {} coupled steps to t = {:.3} s in {:.1} s\nfill time {:.3} s (n = {:.2}), projected area {:.1} m2, steady C_D {:.3}\npeak line force {:.0} N at {:.3} s, opening-load factor {:.2}; final speed {:.2} m/s",
            s["coupled_steps"],
            f("t_end_s"),
            f("wall_time_s"),
            f("fill_time_s"),
            f("fill_constant_n"),
            f("steady_projected_area_m2"),
            f("steady_cd"),
            f("peak_line_force_n"),
            f("peak_line_force_t_s"),
            f("opening_load_factor"),
            f("final_speed_mps"),
        )
    }
}
