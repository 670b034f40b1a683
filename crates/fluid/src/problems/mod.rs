//! Verification problems as library code (the `[problem]` section, selected by
//! `problem.kind`), the driver that runs them, and line-outs.
//!
//! A config file for `paradyn fluid --config FILE` has exactly the sections `[fluid]`
//! ([`Params`]) and `[problem]` ([`Problem`]); see [`ProblemConfig`].

mod exact;
pub use exact::ExactRiemann;

use crate::grid::Grid;
use crate::hydro::{Fluid, StepReport};
use crate::params::{Boundaries, Boundary, Cells, Params};
use crate::state::{Ambient, State};
use paradyn_core::error::check;
use paradyn_core::{InputError, InputResult};
use serde::{Deserialize, Serialize};

/// A whole verification config: `[fluid]` and `[problem]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemConfig {
    /// Solver parameters.
    #[serde(default)]
    pub fluid: Params,
    /// The problem.
    pub problem: Problem,
}

impl ProblemConfig {
    /// Validate both sections; keys are prefixed `fluid.` / `problem.`.
    pub fn validate(&self) -> InputResult {
        self.fluid.validate().map_err(|e| e.within("fluid"))?;
        self.problem.validate().map_err(|e| e.within("problem"))?;
        if let Problem::Riemann(rp) = &self.problem {
            let n = match self.fluid.cells {
                Cells::Axis(n) => n,
                Cells::Each(c) => c[rp.axis.index()],
            } as f64;
            let t = rp.transverse_cells as f64;
            crate::params::check_cell_count("problem.transverse_cells", n * t * t)?;
        }
        Ok(())
    }
}

/// Axis of a one-dimensional problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProblemAxis {
    /// x (east).
    X,
    /// y (north).
    Y,
    /// z (up).
    Z,
}

impl ProblemAxis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            ProblemAxis::X => 0,
            ProblemAxis::Y => 1,
            ProblemAxis::Z => 2,
        }
    }
}

/// One side of a Riemann problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RiemannState {
    /// Density.
    pub rho: f64,
    /// Velocity along the problem axis.
    pub u: f64,
    /// Pressure.
    pub p: f64,
}

impl RiemannState {
    fn validate(&self) -> InputResult {
        check::positive("rho", self.rho)?;
        check::finite("u", self.u)?;
        check::positive("p", self.p)
    }
}

fn default_transverse() -> usize {
    4
}

/// `kind = "riemann"`: a 1D Riemann problem along `axis` on a 3D grid; the transverse
/// directions have `transverse_cells` cubic cells and are periodic; the ends are zero-gradient
/// outflow. `fluid.cells` is the number of cells along the axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RiemannProblem {
    /// Problem axis.
    pub axis: ProblemAxis,
    /// State left of the diaphragm (lower coordinate).
    pub left: RiemannState,
    /// State right of the diaphragm.
    pub right: RiemannState,
    /// Diaphragm position measured from the lower end of the domain, m.
    pub x0_m: f64,
    /// End time, s.
    pub t_end_s: f64,
    /// Domain length along the axis, m.
    pub length_m: f64,
    /// Cells across each transverse direction. Default 4.
    #[serde(default = "default_transverse")]
    pub transverse_cells: usize,
    /// Grid velocity along the axis, m/s (for Galilean-invariance checks). Default 0.
    #[serde(default)]
    pub grid_velocity_mps: f64,
}

/// `kind = "blast"`: a spherical blast at the centre of a box (default periodic, length from
/// `fluid.length_m`, default 1 m cube): pressure `p_blast` inside `radius_m`, `p_ambient`
/// outside, uniform density, at rest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlastProblem {
    /// Density.
    pub rho: f64,
    /// Pressure outside.
    pub p_ambient: f64,
    /// Pressure inside.
    pub p_blast: f64,
    /// Radius of the over-pressure region, m.
    pub radius_m: f64,
    /// Stop after this many steps (at least one of `steps`, `t_end_s`).
    #[serde(default)]
    pub steps: Option<usize>,
    /// Stop at this time, s.
    #[serde(default)]
    pub t_end_s: Option<f64>,
}

fn default_beta() -> f64 {
    5.0
}
fn default_vortex_velocity() -> [f64; 2] {
    [1.0, 1.0]
}
fn default_vortex_length() -> f64 {
    10.0
}

/// `kind = "vortex"`: the isentropic vortex of Yee et al. (1999) in the x-y plane of a
/// periodic box `[-L/2, L/2]^2` (z: `fluid.cells[2]` cells of the same size, periodic),
/// `rho_inf = p_inf = 1`, advected by `velocity`:
/// `(du, dv) = beta / (2 pi) exp((1 - r^2) / 2) (-y, x)`,
/// `T = 1 - (gamma - 1) beta^2 / (8 gamma pi^2) exp(1 - r^2)`, `rho = T^(1/(gamma-1))`,
/// `p = rho T`. The exact solution is the initial field translated by `velocity t`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VortexProblem {
    /// Vortex strength. Default 5.
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Advection velocity `[u, v]`. Default `[1, 1]`.
    #[serde(default = "default_vortex_velocity")]
    pub velocity: [f64; 2],
    /// Box side, m. Default 10.
    #[serde(default = "default_vortex_length")]
    pub length_m: f64,
    /// End time, s.
    pub t_end_s: f64,
}

/// `kind = "uniform"`: a uniform stream through a grid moving with `grid_velocity_mps`;
/// boundaries default to the characteristic far field against the same stream. The state
/// must stay uniform to round-off.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformProblem {
    /// Density.
    pub rho: f64,
    /// Pressure.
    pub p: f64,
    /// Inertial velocity of the stream, m/s.
    pub velocity_mps: [f64; 3],
    /// Grid velocity, m/s.
    pub grid_velocity_mps: [f64; 3],
    /// Stop after this many steps (at least one of `steps`, `t_end_s`).
    #[serde(default)]
    pub steps: Option<usize>,
    /// Stop at this time, s.
    #[serde(default)]
    pub t_end_s: Option<f64>,
}

/// The `[problem]` section, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Problem {
    /// 1D Riemann problem.
    Riemann(RiemannProblem),
    /// 3D spherical blast.
    Blast(BlastProblem),
    /// Isentropic vortex.
    Vortex(VortexProblem),
    /// Uniform stream on a moving grid.
    Uniform(UniformProblem),
}

fn check_end(steps: Option<usize>, t_end: Option<f64>) -> InputResult {
    if let Some(t) = t_end {
        check::positive("t_end_s", t)?;
    }
    if steps.is_none() && t_end.is_none() {
        return Err(InputError::new(
            "steps",
            "give `steps` or `t_end_s` (or both: whichever comes first)",
        ));
    }
    Ok(())
}

impl Problem {
    /// Validate; keys are relative to `[problem]`.
    pub fn validate(&self) -> InputResult {
        match self {
            Problem::Riemann(p) => {
                p.left.validate().map_err(|e| e.within("left"))?;
                p.right.validate().map_err(|e| e.within("right"))?;
                check::positive("length_m", p.length_m)?;
                check::in_range("x0_m", p.x0_m, 0.0, p.length_m)?;
                check::positive("t_end_s", p.t_end_s)?;
                check::finite("grid_velocity_mps", p.grid_velocity_mps)?;
                if p.transverse_cells < 1 {
                    return Err(InputError::new("transverse_cells", "must be >= 1"));
                }
                Ok(())
            }
            Problem::Blast(p) => {
                check::positive("rho", p.rho)?;
                check::positive("p_ambient", p.p_ambient)?;
                check::positive("p_blast", p.p_blast)?;
                check::positive("radius_m", p.radius_m)?;
                check_end(p.steps, p.t_end_s)
            }
            Problem::Vortex(p) => {
                check::positive("beta", p.beta)?;
                if p.beta >= 6.0 {
                    return Err(InputError::new(
                        "beta",
                        format!(
                            "must be < 6 (temperature must stay positive), got {}",
                            p.beta
                        ),
                    ));
                }
                check::finite_all("velocity", &p.velocity)?;
                check::positive("length_m", p.length_m)?;
                check::positive("t_end_s", p.t_end_s)
            }
            Problem::Uniform(p) => {
                check::positive("rho", p.rho)?;
                check::positive("p", p.p)?;
                check::finite_all("velocity_mps", &p.velocity_mps)?;
                check::finite_all("grid_velocity_mps", &p.grid_velocity_mps)?;
                check_end(p.steps, p.t_end_s)
            }
        }
    }
}

/// Exact isentropic-vortex primitive state at world point `(x, y)` and time `t` (periodic
/// images of the nine nearest boxes summed for the velocity perturbation are not needed: the
/// perturbation decays as `exp(-r^2 / 2)`; the nearest image is used).
pub fn vortex_exact(p: &VortexProblem, gamma: f64, x: f64, y: f64, t: f64) -> [f64; 5] {
    let l = p.length_m;
    let wrap = |s: f64| s - l * (s / l).round();
    let dx = wrap(x - p.velocity[0] * t);
    let dy = wrap(y - p.velocity[1] * t);
    let r2 = dx * dx + dy * dy;
    let pi = std::f64::consts::PI;
    let e = (0.5 * (1.0 - r2)).exp();
    let du = -p.beta / (2.0 * pi) * e * dy;
    let dv = p.beta / (2.0 * pi) * e * dx;
    let temp = 1.0 - (gamma - 1.0) * p.beta * p.beta / (8.0 * gamma * pi * pi) * e * e;
    let rho = temp.powf(1.0 / (gamma - 1.0));
    [rho, p.velocity[0] + du, p.velocity[1] + dv, 0.0, rho * temp]
}

/// A problem ready to run: the solver with its initial state and how to drive it.
#[derive(Debug)]
pub struct Setup {
    /// The solver.
    pub fluid: Fluid,
    /// Grid velocity, constant over the run, m/s.
    pub grid_velocity: [f64; 3],
    /// Stop at this time.
    pub t_end_s: Option<f64>,
    /// Stop after this many steps.
    pub steps: Option<usize>,
    /// Problem axis (for [`lineout`]), if the problem is one-dimensional.
    pub axis: Option<usize>,
}

/// Whether the driver goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop after this observation.
    Stop,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunReport {
    /// Interior cells.
    pub cells: usize,
    /// Cells per axis.
    pub dims: [usize; 3],
    /// Steps taken.
    pub steps: usize,
    /// Final time, s.
    pub t_end_s: f64,
    /// `(M_end - M_0) / M_0` (total mass).
    pub mass_drift_rel: f64,
    /// `(E_end - E_0) / E_0` (total energy).
    pub energy_drift_rel: f64,
    /// Minimum density over all steps.
    pub min_rho: f64,
    /// Minimum pressure over all steps.
    pub min_p: f64,
    /// Steps whose report was not ok (first 16): `(step number, report)`.
    pub problems: Vec<(usize, StepReport)>,
    /// The run stopped on a faulty state (non-finite / non-positive).
    pub diverged: bool,
    /// The callback asked to stop.
    pub stopped_by_callback: bool,
    /// Wall-clock time of the stepping, s.
    pub wall_s: f64,
    /// Cell updates per second (cells x steps / wall_s).
    pub cell_updates_per_s: f64,
}

/// Build the solver for `problem` with the `[fluid]` params `fluid`. Errors name the key
/// with its section (`fluid.cells`, `problem.left.rho`).
pub fn setup(fluid: &Params, problem: &Problem) -> InputResult<Setup> {
    fluid.validate().map_err(|e| e.within("fluid"))?;
    problem.validate().map_err(|e| e.within("problem"))?;
    let f = |e: InputError| e.within("fluid");
    let mut p = fluid.clone();
    match problem {
        Problem::Riemann(rp) => {
            let d = rp.axis.index();
            let n = match fluid.cells {
                Cells::Axis(n) => n,
                Cells::Each(c) => c[d],
            };
            if fluid.length_m.is_some() {
                return Err(InputError::new(
                    "fluid.length_m",
                    "the riemann problem takes its length from problem.length_m",
                ));
            }
            let h = rp.length_m / n as f64;
            let nt = rp.transverse_cells;
            let mut cells = [nt; 3];
            cells[d] = n;
            let mut len = [nt as f64 * h; 3];
            len[d] = rp.length_m;
            p.cells = Cells::Each(cells);
            p.length_m = Some(len);
            if p.boundaries.is_none() {
                let mut b = Boundaries::all(Boundary::Periodic);
                b.set_axis(d, [Boundary::Outflow; 2]);
                p.boundaries = Some(b);
            }
            let mut fl =
                Fluid::new(&p, Ambient::still(rp.left.rho, rp.left.p), [0.0; 3]).map_err(f)?;
            let lower = fl.grid().axes[d].lower();
            let gamma = p.gamma;
            let mut st = fl.state().clone();
            st.fill_with(fl.grid(), |x| {
                let s = if x[d] - lower < rp.x0_m {
                    rp.left
                } else {
                    rp.right
                };
                let mut q = [s.rho, 0.0, 0.0, 0.0, s.p];
                q[1 + d] = s.u;
                q
            });
            st.gamma = gamma;
            fl.set_state(st);
            let mut w = [0.0; 3];
            w[d] = rp.grid_velocity_mps;
            Ok(Setup {
                fluid: fl,
                grid_velocity: w,
                t_end_s: Some(rp.t_end_s),
                steps: None,
                axis: Some(d),
            })
        }
        Problem::Blast(bp) => {
            p.cells_each().map_err(f)?;
            if p.boundaries.is_none() {
                p.boundaries = Some(Boundaries::all(Boundary::Periodic));
            }
            let mut fl =
                Fluid::new(&p, Ambient::still(bp.rho, bp.p_ambient), [0.0; 3]).map_err(f)?;
            let c = fl.grid().domain_centre();
            let mut st = fl.state().clone();
            st.fill_with(fl.grid(), |x| {
                let r2 = (0..3).map(|d| (x[d] - c[d]).powi(2)).sum::<f64>();
                let pr = if r2 < bp.radius_m * bp.radius_m {
                    bp.p_blast
                } else {
                    bp.p_ambient
                };
                [bp.rho, 0.0, 0.0, 0.0, pr]
            });
            fl.set_state(st);
            Ok(Setup {
                fluid: fl,
                grid_velocity: [0.0; 3],
                t_end_s: bp.t_end_s,
                steps: bp.steps,
                axis: None,
            })
        }
        Problem::Vortex(vp) => {
            let cells = p.cells_each().map_err(f)?;
            if p.length_m.is_some() {
                return Err(InputError::new(
                    "fluid.length_m",
                    "the vortex problem takes its size from problem.length_m",
                ));
            }
            let h = vp.length_m / cells[0] as f64;
            p.length_m = Some([vp.length_m, h * cells[1] as f64, h * cells[2] as f64]);
            if cells[0] != cells[1] {
                return Err(InputError::new(
                    "fluid.cells",
                    "the vortex problem needs nx = ny (square cells)",
                ));
            }
            p.boundaries = Some(p.boundaries.unwrap_or(Boundaries::all(Boundary::Periodic)));
            let mut fl = Fluid::new(&p, Ambient::still(1.0, 1.0), [0.0; 3]).map_err(f)?;
            let gamma = p.gamma;
            let mut st = fl.state().clone();
            st.fill_with(fl.grid(), |x| vortex_exact(vp, gamma, x[0], x[1], 0.0));
            fl.set_state(st);
            Ok(Setup {
                fluid: fl,
                grid_velocity: [0.0; 3],
                t_end_s: Some(vp.t_end_s),
                steps: None,
                axis: None,
            })
        }
        Problem::Uniform(up) => {
            p.cells_each().map_err(f)?;
            let amb = Ambient {
                rho: up.rho,
                p: up.p,
                velocity: up.velocity_mps,
            };
            let fl = Fluid::new(&p, amb, [0.0; 3]).map_err(f)?;
            Ok(Setup {
                fluid: fl,
                grid_velocity: up.grid_velocity_mps,
                t_end_s: up.t_end_s,
                steps: up.steps,
                axis: None,
            })
        }
    }
}

impl Setup {
    /// Advance to `t_end_s` / `steps` (whichever first). `observe(fluid, steps_done)` is
    /// called before the first step, after every `every`-th step (0: never in between) and
    /// after the last; returning [`Flow::Stop`] ends the run. The run also ends on a faulty
    /// state (reported as `diverged`).
    pub fn run(
        &mut self,
        every: usize,
        mut observe: impl FnMut(&Fluid, usize) -> Flow,
    ) -> RunReport {
        let d0 = self.fluid.diagnostics();
        let mut min_rho = d0.min_rho;
        let mut min_p = d0.min_p;
        let mut problems = Vec::new();
        let mut steps = 0usize;
        let mut diverged = false;
        let mut stopped = observe(&self.fluid, 0) == Flow::Stop;
        let w = self.grid_velocity;
        let start = std::time::Instant::now();
        while !stopped {
            if let Some(n) = self.steps {
                if steps >= n {
                    break;
                }
            }
            let t = self.fluid.state().t_s;
            let mut dt_max = f64::INFINITY;
            if let Some(te) = self.t_end_s {
                if t >= te * (1.0 - 1e-14) {
                    break;
                }
                dt_max = te - t;
            }
            let rep = self.fluid.step_stable(w, dt_max);
            let mut last = rep.dt_s == dt_max;
            if !(rep.dt_s > 0.0 && rep.dt_s.is_finite()) {
                diverged = true;
            }
            steps += 1;
            min_rho = min_rho.min(rep.min_rho);
            min_p = min_p.min(rep.min_p);
            if !rep.ok() && problems.len() < 16 {
                problems.push((steps, rep));
            }
            if rep.problem.is_some() {
                diverged = true;
            }
            last |= self.steps == Some(steps) || diverged;
            if (every > 0 && steps % every == 0) || last {
                stopped = observe(&self.fluid, steps) == Flow::Stop;
            }
            if last {
                break;
            }
        }
        let wall_s = start.elapsed().as_secs_f64();
        let d1 = self.fluid.diagnostics();
        let cells = self.fluid.grid().n_cells();
        RunReport {
            cells,
            dims: self.fluid.grid().dims(),
            steps,
            t_end_s: self.fluid.state().t_s,
            mass_drift_rel: (d1.mass_kg - d0.mass_kg) / d0.mass_kg,
            energy_drift_rel: (d1.energy_j - d0.energy_j) / d0.energy_j,
            min_rho,
            min_p,
            problems,
            diverged,
            stopped_by_callback: stopped,
            wall_s,
            cell_updates_per_s: if wall_s > 0.0 {
                (cells * steps) as f64 / wall_s
            } else {
                0.0
            },
        }
    }
}

/// Set up and run a problem (see [`setup`] and [`Setup::run`]); returns the report and the
/// setup (with the final state) for line-outs and output.
pub fn run_problem(
    fluid: &Params,
    problem: &Problem,
    every: usize,
    observe: impl FnMut(&Fluid, usize) -> Flow,
) -> InputResult<(RunReport, Setup)> {
    let mut s = setup(fluid, problem)?;
    let r = s.run(every, observe);
    Ok((r, s))
}

/// Values along `axis` (0, 1, 2) through the domain's centre (the cell row at index `n / 2`
/// of each transverse axis): `[x from the domain centre (m), rho, u along the axis, p]`.
pub fn lineout(grid: &Grid, state: &State, axis: usize) -> Vec<[f64; 4]> {
    let dims = grid.dims();
    let c = grid.domain_centre();
    let mut ijk = [dims[0] / 2, dims[1] / 2, dims[2] / 2];
    (0..dims[axis])
        .map(|i| {
            ijk[axis] = i;
            let q = state.prim(grid.idx(ijk[0], ijk[1], ijk[2]));
            [
                grid.axes[axis].centres[i] - c[axis],
                q[0],
                q[1 + axis],
                q[4],
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn configs() -> Vec<(&'static str, &'static str)> {
        macro_rules! cfg {
            ($($n:literal),*) => {
                vec![$(($n, include_str!(concat!("../../../../solver-configs/verification/", $n)))),*]
            };
        }
        cfg!(
            "sod-x.toml",
            "sod-y.toml",
            "lax.toml",
            "problem-123.toml",
            "left-blast.toml",
            "blast-3d.toml",
            "vortex.toml",
            "uniform-moving.toml"
        )
    }

    #[test]
    fn every_verification_config_parses_and_validates() {
        let dir = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../solver-configs/verification"
        );
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".toml"))
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = configs().iter().map(|c| c.0.to_string()).collect();
        listed.sort();
        assert_eq!(on_disk, listed, "every file in the folder is checked here");
        for (name, text) in configs() {
            let cfg: ProblemConfig = toml::from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            cfg.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            // Small enough to build? Set up the solver (not run) for all but the big blast.
            if !name.starts_with("blast") {
                setup(&cfg.fluid, &cfg.problem).unwrap_or_else(|e| panic!("{name}: {e}"));
            }
        }
    }

    #[test]
    fn unknown_keys_are_rejected_with_their_name() {
        let bad = "[fluid]\ncells = 10\ncfll = 0.5\n[problem]\nkind = \"uniform\"\nrho = 1\np = 1\nvelocity_mps = [0,0,0]\ngrid_velocity_mps = [0,0,0]\nsteps = 1\n";
        let e = toml::from_str::<ProblemConfig>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cfll"), "{e}");
        let bad = "[problem]\nkind = \"blast\"\nrho = 1\np_ambient = 1\np_blast = 2\nradius_m = 0.1\nsteps = 1\nradius = 3\n";
        let e = toml::from_str::<ProblemConfig>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("radius"), "{e}");
    }

    #[test]
    fn validation_names_the_key() {
        let text = include_str!("../../../../solver-configs/verification/sod-x.toml");
        let mut cfg: ProblemConfig = toml::from_str(text).unwrap();
        if let Problem::Riemann(r) = &mut cfg.problem {
            r.left.rho = -1.0;
        }
        let e = setup(&cfg.fluid, &cfg.problem).unwrap_err();
        assert_eq!(e.key, "problem.left.rho");
        cfg.fluid.cfl = 2.0;
        assert_eq!(cfg.validate().unwrap_err().key, "fluid.cfl");
    }
}
