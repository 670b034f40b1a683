//! `paradyn fluid`: fluid-only verification problems (`problem.kind` = riemann, blast, vortex,
//! uniform). Outputs: `summary.json`, `lineout.csv`, VTK snapshots (ImageData `.vti`, or
//! RectilinearGrid `.vtr` on a stretched grid) with a `.pvd`
//! series, `run.mcap` (`/fluid/diagnostics`, `/log`, config metadata).

use paradyn_core::InputError;
use paradyn_fluid::{lineout, Flow, Problem, Setup};
use paradyn_record::mcap::foxglove::LogLevel;
use paradyn_record::mcap::{ns_from_secs, schema_from_example};
use paradyn_record::plot::Series;
use paradyn_record::vtk::PvdSeries;
use serde::Serialize;

use crate::params::FluidConfig;
use crate::recorder::{self, RunLog};
use crate::snapshots::{snapshot_due, write_snapshot};
use crate::{Loaded, RunContext, Scenario, SimError};

/// `/fluid/diagnostics`.
#[derive(Debug, Clone, Copy, Default, Serialize)]
struct DiagMsg {
    t_s: f64,
    step: f64,
    mass_kg: f64,
    energy_j: f64,
    min_rho: f64,
    min_p: f64,
}

/// `summary.json` of `paradyn fluid` (docs/outputs.md).
#[derive(Debug, Clone, Serialize)]
pub struct FluidSummary {
    /// `problem.kind`.
    pub problem: &'static str,
    /// Cells of the grid.
    pub cells: usize,
    /// Cells per axis.
    pub dims: [usize; 3],
    /// Steps taken.
    pub steps: usize,
    /// Final time, s.
    pub t_end_s: f64,
    /// Wall time of the stepping, s.
    pub wall_time_s: f64,
    /// Cell updates per second.
    pub cell_updates_per_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// `(M_end - M_0) / M_0`.
    pub mass_drift_rel: f64,
    /// `(E_end - E_0) / E_0`.
    pub energy_drift_rel: f64,
    /// Smallest density over the run, kg/m^3.
    pub min_density_kg_m3: f64,
    /// Smallest pressure over the run, Pa.
    pub min_pressure_pa: f64,
    /// The run stopped on a faulty state.
    pub diverged: bool,
    /// Steps whose report was not ok.
    pub step_problems: usize,
}

/// The fluid scenario.
pub struct FluidScenario;

impl Scenario for FluidScenario {
    const NAME: &'static str = "fluid";
    const ABOUT: &'static str =
        "Fluid-only verification problem (Riemann, blast, vortex, uniform stream).";
    type Summary = FluidSummary;
    type Config = FluidConfig;
    type Prepared = Setup;

    fn prepare(loaded: &Loaded<FluidConfig>) -> Result<Setup, InputError> {
        paradyn_fluid::setup(&loaded.config.fluid, &loaded.config.problem)
    }

    fn run(
        mut setup: Setup,
        loaded: &Loaded<FluidConfig>,
        ctx: &RunContext,
    ) -> Result<FluidSummary, SimError> {
        let cfg = &loaded.config;
        let mut rec = recorder::create(ctx, &loaded.resolved_toml, None)?;
        let diag_ch = rec.add_channel(
            "/fluid/diagnostics",
            "paradyn.FluidDiagnostics",
            &schema_from_example("paradyn.FluidDiagnostics", &DiagMsg::default())?,
        )?;
        let log = RunLog::open(&mut rec, "paradyn.fluid")?;
        let snaps = cfg.output.vtk_snapshots;
        let mut pvd = PvdSeries::new(ctx.path("fluid.pvd"));
        if snaps > 0 {
            std::fs::create_dir_all(ctx.path("vtk"))
                .map_err(|e| SimError::Output(e.to_string()))?;
        }
        let (t_end, n_steps) = (setup.t_end_s, setup.steps);
        ctx.progress.start("fluid", 1000.0);
        let mut next_snap = 0usize;
        let mut err: Option<SimError> = None;
        let every = cfg.output.mcap_every_steps;
        let report = setup.run(1, |fluid, step| {
            let t = fluid.state().t_s;
            let frac = match (t_end, n_steps) {
                (Some(te), Some(n)) => (t / te).max(step as f64 / n as f64),
                (Some(te), None) => t / te,
                (None, Some(n)) => step as f64 / n as f64,
                (None, None) => 0.0,
            };
            if step % every == 0 {
                let d = fluid.diagnostics();
                let m = DiagMsg {
                    t_s: t,
                    step: step as f64,
                    mass_kg: d.mass_kg,
                    energy_j: d.energy_j,
                    min_rho: d.min_rho,
                    min_p: d.min_p,
                };
                if let Err(e) = rec.write(diag_ch, ns_from_secs(t), &m) {
                    err = Some(e.into());
                    return Flow::Stop;
                }
            }
            // Snapshot k is due when the run is k/(snaps-1) done; the final one is written after.
            if snapshot_due(snaps, next_snap, frac) {
                if let Err(e) = write_snapshot(ctx, fluid, next_snap, &mut pvd) {
                    err = Some(e);
                    return Flow::Stop;
                }
                next_snap += 1;
            }
            ctx.progress.update(
                1000.0 * frac.min(1.0),
                &format!("step {step}, t = {t:.4e} s"),
            );
            if ctx.interrupted() {
                Flow::Stop
            } else {
                Flow::Continue
            }
        });
        if let Some(e) = err {
            return Err(e);
        }
        let fluid = &setup.fluid;
        if snaps > 0 {
            write_snapshot(ctx, fluid, next_snap, &mut pvd)?;
        }
        let axis = setup.axis.unwrap_or(0);
        let rows: Vec<Vec<f64>> = lineout(fluid.grid(), fluid.state(), axis)
            .iter()
            .map(|r| r.to_vec())
            .collect();
        paradyn_record::csv::write_table(ctx.path("lineout.csv"), &["x", "rho", "u", "p"], &rows)?;
        if let Problem::Riemann(rp) = &cfg.problem {
            if cfg.output.plots && rp.grid_velocity_mps == 0.0 && fluid.state().t_s > 0.0 {
                riemann_plots(ctx, rp, cfg.fluid.gamma, fluid.state().t_s, &rows)?;
            }
        }
        let t = fluid.state().t_s;
        let msg = if report.diverged {
            format!(
                "diverged at step {} (t = {t:.6e} s): {:?}",
                report.steps,
                report.problems.last()
            )
        } else if report.stopped_by_callback {
            "interrupted by the user".to_string()
        } else {
            format!("finished: {} steps to t = {t:.6e} s", report.steps)
        };
        let level = if report.diverged {
            LogLevel::Error
        } else {
            LogLevel::Info
        };
        log.write(&mut rec, t, level, &msg);
        rec.finish()?;
        let summary = FluidSummary {
            problem: problem_kind(&cfg.problem),
            cells: report.cells,
            dims: report.dims,
            steps: report.steps,
            t_end_s: report.t_end_s,
            wall_time_s: report.wall_s,
            cell_updates_per_s: report.cell_updates_per_s,
            threads: rayon::current_num_threads(),
            mass_drift_rel: report.mass_drift_rel,
            energy_drift_rel: report.energy_drift_rel,
            min_density_kg_m3: report.min_rho,
            min_pressure_pa: report.min_p,
            diverged: report.diverged,
            step_problems: report.problems.len(),
        };
        ctx.write_json("summary.json", &summary)?;
        if report.diverged {
            Err(SimError::Diverged(msg))
        } else if report.stopped_by_callback && ctx.interrupted() {
            Err(SimError::Interrupted)
        } else {
            Ok(summary)
        }
    }

    fn describe(s: &FluidSummary) -> String {
        format!(
            "{} problem: {} cells, {} steps to t = {:.4e} s in {:.3} s ({:.2} M cell-updates/s)\nmass drift {:.2e}, energy drift {:.2e}",
            s.problem,
            s.cells,
            s.steps,
            s.t_end_s,
            s.wall_time_s,
            s.cell_updates_per_s / 1e6,
            s.mass_drift_rel,
            s.energy_drift_rel,
        )
    }
}

/// `lineout_rho.png`, `lineout_u.png`, `lineout_p.png`: the lineout of a Riemann run at
/// time `t` (cell values) against the exact solution (Toro's, sampled finely).
fn riemann_plots(
    ctx: &RunContext,
    rp: &paradyn_fluid::problems::RiemannProblem,
    gamma: f64,
    t: f64,
    rows: &[Vec<f64>],
) -> Result<(), SimError> {
    let exact = paradyn_fluid::problems::ExactRiemann::new(gamma, rp.left, rp.right);
    // Lineout x is measured from the domain centre; the diaphragm sits at x0 from the end.
    let x0 = rp.x0_m - 0.5 * rp.length_m;
    let half = 0.5 * rp.length_m;
    let fine: Vec<f64> = (0..=2000)
        .map(|k| -half + rp.length_m * k as f64 / 2000.0)
        .collect();
    for (k, name, label) in [
        (1, "rho", "density [kg/m^3]"),
        (2, "u", "velocity [m/s]"),
        (3, "p", "pressure [Pa]"),
    ] {
        let computed: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[k])).collect();
        let ex: Vec<(f64, f64)> = fine
            .iter()
            .map(|&x| {
                let (r, u, p) = exact.sample((x - x0) / t);
                (x, [r, u, p][k - 1])
            })
            .collect();
        paradyn_record::plot::line_plot(
            ctx.path(&format!("lineout_{name}.png")),
            &format!("Riemann problem at t = {t:.4} s: {name}"),
            "x from the domain centre [m]",
            label,
            &[
                Series {
                    name: "paradyn (cell values)",
                    points: &computed,
                },
                Series {
                    name: "exact",
                    points: &ex,
                },
            ],
        )
        .map_err(|e| SimError::Output(e.to_string()))?;
    }
    Ok(())
}

fn problem_kind(p: &Problem) -> &'static str {
    match p {
        Problem::Riemann(_) => "riemann",
        Problem::Blast(_) => "blast",
        Problem::Vortex(_) => "vortex",
        Problem::Uniform(_) => "uniform",
    }
}
