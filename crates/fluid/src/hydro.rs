//! The finite-volume solver: ALE Euler (optionally Navier-Stokes) on the structured grid.
//!
//! Equations, per cell of fixed volume `V` translating with the uniform grid velocity `w(t)`:
//! `d(V U)/dt + sum_faces A (F(U) - w U) . n = V S`, with the inertial conserved variables
//! `U = [rho, rho v, E]`, `E = p / (gamma - 1) + rho |v|^2 / 2`, ideal gas. Inertial
//! velocities are kept; the Riemann problems are solved with the velocities relative to the
//! grid and transformed back (see [`crate::rsolvers`]), so a uniform stream is preserved bit
//! for bit on the moving grid.
//!
//! # Time integration: unsplit MUSCL-Hancock (default)
//! 1. `W = W(U^n)` on the interior; ghost cells from the boundary conditions ([`crate::bvals`]).
//! 2. Predictor per cell (primitive form, relative velocities `q = v - w`, limited slopes
//!    `s_d W` of [`crate::reconstruct`], widths `dx_d`):
//!    `W^{n+1/2} = W - dt/2 sum_d A_d(W) s_d W / dx_d (+ dt/2 g for the velocity)`,
//!    `A_d` the primitive Jacobian with advection speed `q_d`.
//! 3. Face states `W^{n+1/2} -+ s_d W / 2`, one Riemann solve per face, conservative update
//!    `U^{n+1} = U^n - dt sum_d (F_{d,+} - F_{d,-}) / dx_d + dt S`.
//!
//! Why MUSCL-Hancock and not SSP-RK2: both are second order with the same reconstruction,
//! but MUSCL-Hancock needs one reconstruction and one Riemann solve per face per step where
//! SSP-RK2 needs two, at the same CFL number (0.8 in the sum-over-axes measure used here).
//! Measured on the blast problem (64^3, 20 steps, 1 thread, 2-core AMD EPYC, 2026-12-13):
//! MUSCL-Hancock 7.4 M cell-updates/s, SSP-RK2 3.8 M, so MUSCL-Hancock is 2.0x faster per
//! step, and it needs 40 bytes/cell less. SSP-RK2 stays available
//! (`integrator = "ssp_rk2"`) as a cross-check.
//!
//! # Positivity
//! A predicted cell state with `rho <= 0` or `p <= 0` falls back to `W^n`. A cell any of whose
//! six face states `W^{n+1/2} -+ s_d W / 2` has `rho <= 0` or `p <= 0` goes first order: its
//! predicted state and all its face states become `W^n` (slopes zeroed). The check is one
//! vectorised count per row; only a row with such a cell takes the scalar fix-up. (The van Leer
//! slopes alone keep `W^n -+ s / 2` between the neighbours' values, so only the predictor can
//! make a face state non-positive.) Doing this per cell, rather than per face in the flux loop,
//! lets the face states be formed inside the Riemann-solver loop without reading `W^n` there.
//! With the Einfeldt wave speeds the first-order HLLC/HLLE update is positivity preserving
//! under the CFL condition, so the fallback keeps the 123 problem and strong blasts positive.
//!
//! # Kernels, threads, determinism
//! One fused kernel per chunk of [`CHUNK_SLABS`] z-slabs: for each slab, the limited slopes
//! of every cell along x, y, z and the predicted state go into a rolling slab buffer (each
//! cell's slopes are computed once per step); the plane of z faces below the slab is solved;
//! then the x and y faces of the previous slab are solved row by row and the slab is
//! updated with the x, y and z flux differences in one expression. The face states are formed
//! inside the Riemann-solver loop from the slab buffer (never stored); fluxes live in small
//! per-chunk scratch rows and planes. Every cell is written by one task with a fixed order of
//! operations and all reductions are done per slab and combined in slab order; the chunk
//! size does not depend on the thread count (a z-face plane at a chunk boundary is solved
//! by both chunks from identical inputs). So the result is bit-identical for any number of
//! threads. Each face flux is one value used by both neighbours (exact conservation); the
//! flux difference is taken before scaling (exact free-stream preservation).
//!
//! # SIMD
//! The row loops are written branch-free (selects) for auto-vectorisation. At run time, if
//! the CPU has AVX2 and FMA (`is_x86_feature_detected!`), the passes run in copies compiled
//! with `#[target_feature(enable = "avx2,fma")]`; otherwise the baseline x86-64 (SSE2) copy
//! runs. No explicit `mul_add` is used and Rust never contracts `a * b + c`, so both copies
//! give identical bits.

use crate::bvals::fill_ghosts;
use crate::grid::{Grid, NGHOST};
use crate::params::{Boundaries, Boundary, Integrator, Limiter, LowMachFix, Params, RiemannSolver};
use crate::reconstruct::slope_row;
use crate::rsolvers::{flux_row, Reconstruction};
use crate::state::{cons_to_prim, Ambient, Diagnostics, Sample, Sources, State};
use crate::util::Ptr;
use crate::walls::{Wall, WallFlux, Walls};
use crate::{IDN, IEN, NVAR};
use paradyn_core::{InputResult, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What went wrong in a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellFault {
    /// A conserved value is NaN or infinite.
    NonFinite,
    /// Density <= 0.
    NegativeDensity,
    /// Pressure <= 0.
    NegativePressure,
}

/// The first faulty cell (lowest flat index) after a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CellProblem {
    /// Flat interior index.
    pub cell: usize,
    /// `(i, j, k)`.
    pub ijk: [usize; 3],
    /// Kind of fault.
    pub fault: CellFault,
    /// Density there, kg/m^3.
    pub rho: f64,
    /// Pressure there, Pa.
    pub p: f64,
}

/// What a step reports instead of failing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Step size used, s.
    pub dt_s: f64,
    /// CFL number of this step (sum over axes, from the state at its start).
    pub cfl: f64,
    /// `cfl` exceeded the configured `fluid.cfl` (by more than 1e-9 relative).
    pub cfl_violation: bool,
    /// First faulty cell after the step, if any.
    pub problem: Option<CellProblem>,
    /// Number of faulty cells after the step.
    pub bad_cells: usize,
    /// Minimum density after the step, kg/m^3.
    pub min_rho: f64,
    /// Minimum pressure after the step, Pa.
    pub min_p: f64,
}

impl StepReport {
    /// No fault and no CFL violation.
    pub fn ok(&self) -> bool {
        self.problem.is_none() && !self.cfl_violation
    }
}

#[derive(Debug, Clone, Copy)]
struct SlabStats {
    max_rate: f64,
    min_rho: f64,
    min_p: f64,
    bad: usize,
    first: Option<(usize, CellFault, f64, f64)>,
    /// Volume integrals of the conserved variables over the slab (checks pass only).
    sums: [f64; NVAR],
}

impl Default for SlabStats {
    fn default() -> Self {
        Self {
            max_rate: 0.0,
            min_rho: f64::INFINITY,
            min_p: f64::INFINITY,
            bad: 0,
            first: None,
            sums: [0.0; NVAR],
        }
    }
}

/// Scratch memory of the solver, sized once. Never serialised.
#[derive(Debug)]
struct Workspace {
    /// Padded primitives at the start of the step (or stage).
    w: [Vec<f64>; NVAR],
    /// Interior conserved values at the start of the step (SSP-RK2 only).
    u0: [Vec<f64>; NVAR],
    chunks: Vec<ChunkScratch>,
    tmp: Vec<Vec<f64>>,
    slabs: Vec<SlabStats>,
    avx2: bool,
}

/// Everything a kernel needs, by reference or raw pointer.
#[derive(Clone, Copy)]
struct Ctx<'a> {
    grid: &'a Grid,
    gamma: f64,
    lim: Limiter,
    solver: RiemannSolver,
    low_mach: LowMachFix,
    w: [f64; 3],
    dt: f64,
    wp: [&'a [f64]; NVAR],
    u: [Ptr<'a>; NVAR],
    /// Embedded walls (padded masks): faces open (1) or blocked (0) per axis, and the slopes
    /// kept (1) or zeroed (0) beside a wall. `None` without walls.
    open: Option<[&'a [f64]; 3]>,
    keep: Option<[&'a [f64]; 3]>,
}

/// Multiply a row of `n` face fluxes by the open mask (0 at a wall face).
#[inline(always)]
fn mask_faces(out: &mut [&mut [f64]; NVAR], mask: &[f64]) {
    let n = mask.len();
    for f in out.iter_mut() {
        let f = &mut f[..n];
        for i in 0..n {
            f[i] *= mask[i];
        }
    }
}

/// Runs `$body(args)` in a copy compiled for AVX2+FMA when `$avx2`, else in the baseline copy.
macro_rules! dispatch {
    ($avx2:expr, $body:ident ( $($arg:expr),* $(,)? )) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if $avx2 {
                // SAFETY: the CPU supports AVX2 and FMA (checked at construction).
                unsafe { avx2::$body($($arg),*) }
            } else {
                $body($($arg),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $body($($arg),*)
        }
    }};
}

/// The ALE finite-volume solver with its state, sources and workspace.
#[derive(Debug)]
pub struct Fluid {
    params: Params,
    bc: Boundaries,
    grid: Grid,
    state: State,
    sources: Sources,
    ambient: Ambient,
    work: Workspace,
    /// Diagnostics of the current state, gathered by the last step's checks pass (in the
    /// same order as [`Fluid::diagnostics`] computes them, so bit-identical); cleared when
    /// the state is handed out mutably.
    diag: Option<Diagnostics>,
    /// Embedded walls ([`crate::walls`]).
    walls: Walls,
    /// The sponge layer's rate profiles ([`crate::sponge`]).
    sponge: crate::sponge::Profiles,
}

impl Fluid {
    /// Build from params (validated here) and the ambient air; the grid origin starts at
    /// `origin_m` (world, m) and the state is the uniform ambient stream.
    pub fn new(params: &Params, ambient: Ambient, origin_m: [f64; 3]) -> InputResult<Self> {
        params.validate()?;
        paradyn_core::error::check::positive("ambient.rho", ambient.rho)?;
        paradyn_core::error::check::positive("ambient.p", ambient.p)?;
        paradyn_core::error::check::finite_all("ambient.velocity", &ambient.velocity)?;
        let grid = Grid::new(params)?;
        let bc = params
            .boundaries
            .unwrap_or_else(|| Boundaries::all(Boundary::FarField));
        let state = State::uniform(&grid, params.gamma, ambient.primitive(), origin_m);
        let n = grid.n_cells();
        let np = grid.n_padded();
        let [nx, ny, nz] = grid.dims();
        let pad = || std::array::from_fn(|_| vec![0.0; np]);
        let empty = || std::array::from_fn(|_| Vec::new());
        let hancock = params.integrator == Integrator::MusclHancock;
        let work = Workspace {
            w: pad(),
            u0: if hancock {
                empty()
            } else {
                std::array::from_fn(|_| vec![0.0; n])
            },
            chunks: (0..nz.div_ceil(CHUNK_SLABS))
                .map(|_| ChunkScratch::new(nx, ny))
                .collect(),
            tmp: (0..nz).map(|_| vec![0.0; 2 * nx]).collect(),
            slabs: vec![SlabStats::default(); ny.max(nz) + 2 * NGHOST],
            avx2: detect_avx2(),
        };
        let sponge = params
            .sponge
            .map(|sp| crate::sponge::Profiles::new(&sp, &grid, &bc))
            .unwrap_or_default();
        Ok(Self {
            params: params.clone(),
            bc,
            grid,
            state,
            sources: Sources::new(n),
            ambient,
            work,
            diag: None,
            walls: Walls::default(),
            sponge,
        })
    }

    /// The params the solver was built with.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The boundary conditions in use.
    pub fn boundaries(&self) -> &Boundaries {
        &self.bc
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The state, for setting initial conditions or restoring a checkpoint (the dimensions
    /// and `gamma` must stay those of this solver).
    pub fn state_mut(&mut self) -> &mut State {
        self.diag = None;
        &mut self.state
    }

    /// Replace the state (checkpoint restore). Panics if the sizes do not match the grid.
    pub fn set_state(&mut self, s: State) {
        assert!(s.u.iter().all(|a| a.len() == self.grid.n_cells()));
        self.diag = None;
        self.state = s;
    }

    /// The per-cell sources (see [`Sources`] for the interface).
    pub fn sources(&self) -> &Sources {
        &self.sources
    }

    /// The per-cell sources, for the coupling to deposit into.
    pub fn sources_mut(&mut self) -> &mut Sources {
        &mut self.sources
    }

    /// The ambient air.
    pub fn ambient(&self) -> Ambient {
        self.ambient
    }

    /// Set the ambient air (the atmosphere changes as the system descends).
    pub fn set_ambient(&mut self, a: Ambient) {
        self.ambient = a;
    }

    /// Whether the AVX2+FMA copies of the kernels are in use.
    pub fn uses_avx2(&self) -> bool {
        self.work.avx2
    }

    /// Use (if the CPU has them) or do not use the AVX2+FMA copies of the kernels; for
    /// benchmarking the dispatch. Both give identical bits.
    pub fn set_avx2(&mut self, on: bool) {
        self.work.avx2 = on && detect_avx2();
    }

    /// Bytes of heap memory held per interior cell (state, sources and workspace).
    pub fn bytes_per_cell(&self) -> f64 {
        let f = |v: &[Vec<f64>]| v.iter().map(|a| a.capacity() * 8).sum::<usize>();
        let mut b = f(&self.state.u) + f(&self.work.w) + f(&self.work.u0);
        b += f(&self.sources.force_n) + self.sources.power_w.capacity() * 8;
        b += self.work.chunks.iter().map(|c| c.bytes()).sum::<usize>();
        b += f(&self.work.tmp);
        b as f64 / self.grid.n_cells() as f64
    }

    /// Largest stable time step for grid velocity `w` (m/s): `cfl / max_cells rate`, with
    /// `rate = sum_d (|v_d - w_d| + c) / dx_d` plus, with viscosity, the explicit diffusion
    /// limit `sum_d 2 nu / dx_d^2`, `nu = mu / rho max(4/3, gamma / Pr)`.
    pub fn stable_dt(&self, w: [f64; 3]) -> f64 {
        let g = &self.grid;
        let [nx, ny, nz] = g.dims();
        let gamma = self.params.gamma;
        let visc = self.params.viscosity;
        let nu_fac = visc.mu_pa_s * (4.0f64 / 3.0).max(gamma / visc.prandtl);
        let u = &self.state.u;
        let rate = (0..nz)
            .into_par_iter()
            .map(|k| {
                let mut m = 0.0f64;
                for j in 0..ny {
                    let idy = 1.0 / g.axes[1].widths[j];
                    let idz = 1.0 / g.axes[2].widths[k];
                    for i in 0..nx {
                        let c = g.idx(i, j, k);
                        let q = cons_to_prim(gamma, std::array::from_fn(|v| u[v][c]));
                        let cs = (gamma * q[4] / q[0]).sqrt();
                        let idx = 1.0 / g.axes[0].widths[i];
                        let mut r = ((q[1] - w[0]).abs() + cs) * idx
                            + ((q[2] - w[1]).abs() + cs) * idy
                            + ((q[3] - w[2]).abs() + cs) * idz;
                        if nu_fac > 0.0 {
                            r += 2.0 * nu_fac / q[0] * (idx * idx + idy * idy + idz * idz);
                        }
                        // NaN-propagating max: a broken state gives dt = NaN, not a huge dt.
                        m = if r > m || r.is_nan() { r } else { m };
                    }
                }
                m
            })
            .reduce(|| 0.0, |a, b| if b > a || b.is_nan() { b } else { a });
        self.params.cfl / rate
    }

    /// Totals and extremes, summed per z-slab and then in slab order (thread-independent).
    /// After a step this is the copy its checks pass gathered (no extra pass over the grid).
    pub fn diagnostics(&self) -> Diagnostics {
        if let Some(d) = self.diag {
            return d;
        }
        self.compute_diagnostics()
    }

    /// [`Fluid::diagnostics`] by a pass over the state.
    pub fn compute_diagnostics(&self) -> Diagnostics {
        let g = &self.grid;
        let [nx, ny, nz] = g.dims();
        let gamma = self.params.gamma;
        let u = &self.state.u;
        let per: Vec<[f64; 7]> = (0..nz)
            .into_par_iter()
            .map(|k| {
                let mut a = [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY, f64::INFINITY];
                for j in 0..ny {
                    for i in 0..nx {
                        let c = g.idx(i, j, k);
                        let vol = g.volume(i, j, k);
                        for v in 0..NVAR {
                            a[v] += u[v][c] * vol;
                        }
                        let q = cons_to_prim(gamma, std::array::from_fn(|v| u[v][c]));
                        // The rule of the checks pass (NaN never becomes the minimum).
                        a[5] = if q[0] < a[5] { q[0] } else { a[5] };
                        a[6] = if q[4] < a[6] { q[4] } else { a[6] };
                    }
                }
                a
            })
            .collect();
        let mut t = [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY, f64::INFINITY];
        for a in &per {
            for v in 0..NVAR {
                t[v] += a[v];
            }
            t[5] = t[5].min(a[5]);
            t[6] = t[6].min(a[6]);
        }
        Diagnostics {
            mass_kg: t[0],
            momentum_kgmps: [t[1], t[2], t[3]],
            energy_j: t[4],
            min_rho: t[5],
            min_p: t[6],
        }
    }

    /// Cell containing a world point, O(1): `(flat index, [i, j, k])`.
    pub fn cell_of(&self, point: Vec3) -> Option<(usize, [usize; 3])> {
        let o = self.state.origin_m;
        let ijk = self
            .grid
            .cell_of_local([point.x - o[0], point.y - o[1], point.z - o[2]])?;
        Some((self.grid.idx(ijk[0], ijk[1], ijk[2]), ijk))
    }

    /// Trilinear interpolation of density, inertial velocity and pressure between cell
    /// centres at a world point; constant in the half cell next to the boundary; `None`
    /// outside the domain.
    pub fn sample(&self, point: Vec3) -> Option<Sample> {
        sample(&self.grid, &self.state, point)
    }

    /// Advance by `dt` (s) with the grid velocity `w` (m/s, world) over the step: the origin
    /// moves by `w dt`. Does not allocate and does not fail: faults are in the report.
    pub fn step(&mut self, dt: f64, w: [f64; 3]) -> StepReport {
        self.advance(Some(dt), f64::INFINITY, w)
    }

    /// Advance by the stable step `min(cfl / rate, dt_max)` (see [`Fluid::stable_dt`]),
    /// computed in the step's own first pass (one pass over the state less than
    /// `stable_dt` + `step`). The step used is in the report.
    pub fn step_stable(&mut self, w: [f64; 3], dt_max: f64) -> StepReport {
        self.advance(None, dt_max, w)
    }

    fn advance(&mut self, dt: Option<f64>, dt_max: f64, w: [f64; 3]) -> StepReport {
        let integ = self.params.integrator;
        let (rate, _) = self.prim_and_ghosts(w);
        let dt = match dt {
            Some(dt) => dt,
            None => {
                let mut rate = rate;
                if self.params.viscosity.mu_pa_s > 0.0 {
                    rate = rate.max(self.params.cfl / self.stable_dt(w));
                }
                (self.params.cfl / rate).min(dt_max)
            }
        };
        let cfl = dt * rate;
        match integ {
            Integrator::MusclHancock => {
                self.flux_update(dt, w, true);
                self.apply_walls(dt);
                self.viscous(dt);
            }
            Integrator::SspRk2 => {
                for v in 0..NVAR {
                    self.work.u0[v].copy_from_slice(&self.state.u[v]);
                }
                self.flux_update(dt, w, false);
                self.apply_walls(dt);
                self.viscous(dt);
                self.final_pass(dt, false, true, false);
                self.prim_and_ghosts(w);
                self.flux_update(dt, w, false);
                self.apply_walls(dt);
                self.viscous(dt);
                self.final_pass(dt, false, true, false);
                let (u, u0) = (&mut self.state.u, &self.work.u0);
                for v in 0..NVAR {
                    u[v].par_iter_mut()
                        .zip(u0[v].par_iter())
                        .for_each(|(a, b)| *a = 0.5 * (*b + *a));
                }
            }
        }
        let hancock = integ == Integrator::MusclHancock;
        let st = self.final_pass(dt, hancock, hancock, true);
        if self.sponge.active() {
            let gamma = self.params.gamma;
            let amb = self.ambient.primitive();
            let c = (gamma * amb[4] / amb[0]).sqrt();
            let u_amb = crate::state::prim_to_cons(gamma, amb);
            self.sponge
                .apply(&self.grid, &mut self.state.u, u_amb, c, dt);
        }
        // With a sponge the checks pass summed the state before it: recompute on demand.
        self.diag = (!self.sponge.active()).then_some(Diagnostics {
            mass_kg: st.sums[0],
            momentum_kgmps: [st.sums[1], st.sums[2], st.sums[3]],
            energy_j: st.sums[4],
            min_rho: st.min_rho,
            min_p: st.min_p,
        });
        self.state.t_s += dt;
        for d in 0..3 {
            self.state.origin_m[d] += w[d] * dt;
        }
        let problem = st.first.map(|(c, fault, rho, p)| CellProblem {
            cell: c,
            ijk: self.grid.ijk(c),
            fault,
            rho,
            p,
        });
        StepReport {
            dt_s: dt,
            cfl,
            cfl_violation: !(cfl <= self.params.cfl * (1.0 + 1e-9)),
            problem,
            bad_cells: st.bad,
            min_rho: st.min_rho,
            min_p: st.min_p,
        }
    }

    fn ctx(&mut self, w: [f64; 3], dt: f64) -> Ctx<'_> {
        let u = self.state.u.each_mut().map(|x| Ptr::new(x));
        let wp: [&[f64]; NVAR] = std::array::from_fn(|v| &self.work.w[v][..]);
        let walls = &self.walls;
        let (open, keep) = if walls.active() {
            (
                Some(std::array::from_fn(|d| &walls.open[d][..])),
                Some(std::array::from_fn(|d| &walls.keep[d][..])),
            )
        } else {
            (None, None)
        };
        Ctx {
            grid: &self.grid,
            gamma: self.params.gamma,
            lim: self.params.limiter,
            solver: self.params.riemann_solver,
            low_mach: self.params.low_mach_fix,
            w,
            dt,
            wp,
            u,
            open,
            keep,
        }
    }

    /// Primitives of the interior, ghost cells, and the max signal rate (for the CFL check).
    fn prim_and_ghosts(&mut self, w: [f64; 3]) -> (f64, ()) {
        let nz = self.grid.dims()[2];
        let grid = &self.grid;
        let gamma = self.params.gamma;
        let u = &self.state.u;
        let wp: [Ptr<'_>; NVAR] = self.work.w.each_mut().map(|x| Ptr::new(x));
        let avx2 = self.work.avx2;
        self.work.slabs[..nz]
            .par_iter_mut()
            .zip(self.work.tmp[..nz].par_iter_mut())
            .enumerate()
            .for_each(|(k, (st, tmp))| {
                *st = dispatch!(avx2, prim_slab(grid, gamma, w, u, wp, k, tmp));
            });
        let rate = self.work.slabs[..nz].iter().fold(0.0f64, |m, s| {
            if s.max_rate > m || s.max_rate.is_nan() {
                s.max_rate
            } else {
                m
            }
        });
        let amb = self.ambient.primitive();
        fill_ghosts(&self.grid, &self.bc, gamma, amb, w, &mut self.work.w);
        (rate, ())
    }

    /// The fused reconstruct / predict / solve / update kernel over chunks of z-slabs.
    fn flux_update(&mut self, dt: f64, w: [f64; 3], hancock: bool) {
        let nz = self.grid.dims()[2];
        let avx2 = self.work.avx2;
        let g = self.params.gravity_mps2;
        let mut chunks = std::mem::take(&mut self.work.chunks);
        {
            let ctx = self.ctx(w, dt);
            chunks.par_iter_mut().enumerate().for_each(|(c, cs)| {
                let k0 = c * CHUNK_SLABS;
                let k1 = (k0 + CHUNK_SLABS).min(nz);
                dispatch!(avx2, chunk_kernel(&ctx, g, hancock, cs, k0, k1));
            });
        }
        self.work.chunks = chunks;
    }

    /// The walls' one-sided fluxes (after the kernel, which left their faces closed).
    fn apply_walls(&mut self, dt: f64) {
        if self.walls.active() {
            let gamma = self.params.gamma;
            self.walls
                .apply(&self.grid, gamma, dt, &self.work.w, &mut self.state.u);
        }
    }

    /// Replace the embedded walls (see [`crate::walls`]); an empty slice removes them. Walls
    /// whose two cells are not both interior are dropped; their count is returned. Does not
    /// allocate after the first call once the wall count has been reached.
    pub fn set_walls(&mut self, walls: &[Wall]) -> usize {
        self.walls.set(&self.grid, walls)
    }

    /// The walls set by [`Fluid::set_walls`] (valid ones, in order).
    pub fn walls(&self) -> &[Wall] {
        &self.walls.list
    }

    /// The cells that the walls set by [`Fluid::set_walls`] enclose: those not reached from
    /// the domain's boundary cells through open faces (flat interior indices, increasing). A
    /// closed surface's inside; empty for an open one.
    pub fn enclosed_cells(&self) -> Vec<usize> {
        let g = &self.grid;
        let [nx, ny, nz] = g.dims();
        let n = g.n_cells();
        let stride = [1, nx, nx * ny];
        let mut blocked: [Vec<bool>; 3] = std::array::from_fn(|_| Vec::new());
        for w in &self.walls.list {
            let d = w.axis as usize;
            if blocked[d].is_empty() {
                blocked[d] = vec![false; n];
            }
            let [i, j, k] = w.left.map(|v| v as usize);
            blocked[d][g.idx(i, j, k)] = true;
        }
        let open = |d: usize, left: usize| blocked[d].is_empty() || !blocked[d][left];
        let mut seen = vec![false; n];
        let mut stack = Vec::new();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let edge =
                        i == 0 || j == 0 || k == 0 || i + 1 == nx || j + 1 == ny || k + 1 == nz;
                    if edge {
                        let c = g.idx(i, j, k);
                        seen[c] = true;
                        stack.push(c);
                    }
                }
            }
        }
        while let Some(c) = stack.pop() {
            let ijk = g.ijk(c);
            for d in 0..3 {
                let dim = [nx, ny, nz][d];
                // The neighbour above across the face `c` is left of, and below across the
                // face left of `c`.
                if ijk[d] + 1 < dim && open(d, c) && !seen[c + stride[d]] {
                    seen[c + stride[d]] = true;
                    stack.push(c + stride[d]);
                }
                if ijk[d] > 0 && open(d, c - stride[d]) && !seen[c - stride[d]] {
                    seen[c - stride[d]] = true;
                    stack.push(c - stride[d]);
                }
            }
        }
        (0..n).filter(|&c| !seen[c]).collect()
    }

    /// What each wall did in the last step (same order as [`Fluid::walls`]).
    pub fn wall_fluxes(&self) -> &[WallFlux] {
        &self.walls.out
    }

    fn viscous(&mut self, dt: f64) {
        let visc = self.params.viscosity;
        if visc.mu_pa_s <= 0.0 {
            return;
        }
        let nz = self.grid.dims()[2];
        let ctx = self.ctx([0.0; 3], dt);
        (0..nz)
            .into_par_iter()
            .for_each(|k| viscous_slab(&ctx, visc.mu_pa_s, visc.prandtl, k));
    }

    /// Sources (gravity, per-cell) and the checks of the new state.
    fn final_pass(&mut self, dt: f64, centred: bool, sources: bool, check: bool) -> SlabStats {
        let nz = self.grid.dims()[2];
        let grid = &self.grid;
        let gamma = self.params.gamma;
        let g = self.params.gravity_mps2;
        let gravity = sources && g != [0.0; 3];
        let src = if sources && self.sources.active {
            Some(&self.sources)
        } else {
            None
        };
        if !gravity && src.is_none() && !check {
            return SlabStats::default();
        }
        let u: [Ptr<'_>; NVAR] = self.state.u.each_mut().map(|x| Ptr::new(x));
        let wp: [&[f64]; NVAR] = std::array::from_fn(|v| &self.work.w[v][..]);
        let avx2 = self.work.avx2;
        self.work.slabs[..nz]
            .par_iter_mut()
            .zip(self.work.tmp[..nz].par_iter_mut())
            .enumerate()
            .for_each(|(k, (st, tmp))| {
                *st = dispatch!(
                    avx2,
                    final_slab(grid, gamma, dt, g, gravity, centred, src, u, wp, k, tmp)
                );
            });
        let mut t = SlabStats::default();
        for s in &self.work.slabs[..nz] {
            t.min_rho = t.min_rho.min(s.min_rho);
            t.min_p = t.min_p.min(s.min_p);
            t.bad += s.bad;
            if t.first.is_none() {
                t.first = s.first;
            }
            for v in 0..NVAR {
                t.sums[v] += s.sums[v];
            }
        }
        t
    }
}

fn detect_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The eight cells and weights of trilinear interpolation between cell centres at a point
/// in grid-local coordinates (`world - origin`), as [`sample`] uses them: `(flat index,
/// weight)`, weights summing to 1, constant in the half cell next to the boundary (clamped
/// corners repeat a cell). `None` outside the domain. Depositing a force with the same
/// weights makes the transfer the adjoint of the sampling (the coupling does this).
pub fn trilinear_cells(grid: &Grid, local: [f64; 3]) -> Option<[(usize, f64); 8]> {
    let mut br = [(0usize, 0.0f64); 3];
    for d in 0..3 {
        br[d] = grid.axes[d].centre_bracket(local[d])?;
    }
    let dims = grid.dims();
    Some(std::array::from_fn(|corner| {
        let mut wgt = 1.0;
        let mut ijk = [0usize; 3];
        for d in 0..3 {
            let hi = (corner >> d) & 1 == 1;
            let (i, t) = br[d];
            ijk[d] = if hi { (i + 1).min(dims[d] - 1) } else { i };
            wgt *= if hi { t } else { 1.0 - t };
        }
        (grid.idx(ijk[0], ijk[1], ijk[2]), wgt)
    }))
}

/// Trilinear sample of `state` on `grid` at a world point (see [`Fluid::sample`]).
pub fn sample(grid: &Grid, state: &State, point: Vec3) -> Option<Sample> {
    let o = state.origin_m;
    let cells = trilinear_cells(grid, [point.x - o[0], point.y - o[1], point.z - o[2]])?;
    Some(sample_cells(state, &cells))
}

/// The weighted sum of the primitives of `cells` (the output of [`trilinear_cells`]).
pub fn sample_cells(state: &State, cells: &[(usize, f64); 8]) -> Sample {
    let mut acc = [0.0; NVAR];
    for &(c, wgt) in cells {
        if wgt == 0.0 {
            continue;
        }
        let q = state.prim(c);
        for v in 0..NVAR {
            acc[v] += wgt * q[v];
        }
    }
    Sample {
        rho: acc[0],
        velocity: [acc[1], acc[2], acc[3]],
        p: acc[4],
    }
}

/// Local-to-global primitive index for faces normal to axis `d`: local
/// `[rho, u_n, u_t1, u_t2, p]`, `t1 = d + 1`, `t2 = d + 2` (cyclic).
#[inline(always)]
const fn perm(d: usize) -> [usize; NVAR] {
    [0, 1 + d, 1 + (d + 1) % 3, 1 + (d + 2) % 3, 4]
}

#[inline(always)]
fn prim_slab(
    grid: &Grid,
    gamma: f64,
    w: [f64; 3],
    u: &[Vec<f64>; NVAR],
    wp: [Ptr<'_>; NVAR],
    k: usize,
    tmp: &mut [f64],
) -> SlabStats {
    let [nx, ny, _] = grid.dims();
    let idz = grid.axes[2].inv_dx_padded[k + NGHOST];
    let idx = &grid.axes[0].inv_dx_padded[NGHOST..NGHOST + nx];
    let tmp = &mut tmp[..nx];
    let mut st = SlabStats::default();
    for j in 0..ny {
        let idy = grid.axes[1].inv_dx_padded[j + NGHOST];
        let c0 = grid.idx(0, j, k);
        let p0 = grid.pidx(0, j as isize, k as isize);
        let uu: [&[f64]; NVAR] = std::array::from_fn(|v| &u[v][c0..c0 + nx]);
        // SAFETY: row (j, k) of the padded arrays is written by this slab task only.
        let ww: [&mut [f64]; NVAR] = std::array::from_fn(|v| unsafe { wp[v].slice_mut(p0, nx) });
        let [w0, w1, w2, w3, w4] = ww;
        for i in 0..nx {
            let q = cons_to_prim(gamma, [uu[0][i], uu[1][i], uu[2][i], uu[3][i], uu[4][i]]);
            w0[i] = q[0];
            w1[i] = q[1];
            w2[i] = q[2];
            w3[i] = q[3];
            w4[i] = q[4];
            let cs = (gamma * q[4] / q[0]).sqrt();
            tmp[i] = ((q[1] - w[0]).abs() + cs) * idx[i]
                + ((q[2] - w[1]).abs() + cs) * idy
                + ((q[3] - w[2]).abs() + cs) * idz;
        }
        // NaN-propagating max, in a separate scalar loop so that the one above vectorises.
        let mut m = st.max_rate;
        for &r in tmp.iter() {
            m = if r > m || r.is_nan() { r } else { m };
        }
        st.max_rate = m;
    }
    st
}

/// Slabs per chunk of the fused kernel. Fixed (not derived from the thread count), so that
/// the chunk boundaries, where one plane of z faces is solved by both neighbouring chunks
/// with identical inputs, never change the result.
pub const CHUNK_SLABS: usize = 24;

/// Reconstructed data of one z-slab over the cells `i in -1..=nx`, `j in -1..=ny` (row
/// stride `nx + 2`): predicted primitives `W^{n+1/2}` and the index-space slopes per axis.
#[derive(Debug, Clone)]
struct SlabBuf {
    wh: [Vec<f64>; NVAR],
    sx: [Vec<f64>; NVAR],
    sy: [Vec<f64>; NVAR],
    sz: [Vec<f64>; NVAR],
}

/// Scratch of one chunk task: two slab buffers (rolling), two planes of z-face fluxes, and
/// rows for face states and fluxes. Workspace data only: never serialised.
#[derive(Debug, Clone)]
struct ChunkScratch {
    slab: [SlabBuf; 2],
    fz: [[Vec<f64>; NVAR]; 2],
    fy: [[Vec<f64>; NVAR]; 2],
    fx: [Vec<f64>; NVAR],
}

impl ChunkScratch {
    fn new(nx: usize, ny: usize) -> Self {
        let arr = |n: usize| -> [Vec<f64>; NVAR] { std::array::from_fn(|_| vec![0.0; n]) };
        let ns = (nx + 2) * (ny + 2);
        let slab = || SlabBuf {
            wh: arr(ns),
            sx: arr(ns),
            sy: arr(ns),
            sz: arr(ns),
        };
        Self {
            slab: [slab(), slab()],
            fz: [arr(nx * ny), arr(nx * ny)],
            fy: [arr(nx), arr(nx)],
            fx: arr(nx + 1),
        }
    }

    fn bytes(&self) -> usize {
        let f = |v: &[Vec<f64>]| v.iter().map(|a| a.capacity() * 8).sum::<usize>();
        let mut b = 0;
        for s in &self.slab {
            b += f(&s.wh) + f(&s.sx) + f(&s.sy) + f(&s.sz);
        }
        b + f(&self.fz[0]) + f(&self.fz[1]) + f(&self.fy[0]) + f(&self.fy[1]) + f(&self.fx)
    }
}

/// Limited slopes of `n` cells from padded index `b` along `stride`, into `s[v][o..o + n]`.
#[inline(always)]
fn slopes_into(
    lim: Limiter,
    wp: [&[f64]; NVAR],
    b: usize,
    stride: usize,
    n: usize,
    s: &mut [Vec<f64>; NVAR],
    o: usize,
) {
    for v in 0..NVAR {
        let m = &wp[v][b - stride..b - stride + n];
        let c = &wp[v][b..b + n];
        let p = &wp[v][b + stride..b + stride + n];
        slope_row(lim, m, c, p, &mut s[v][o..o + n]);
    }
}

/// Reconstruct (and, for MUSCL-Hancock, predict) the z-slab `k` into `buf`.
#[inline(always)]
fn predict_slab(ctx: &Ctx<'_>, g: [f64; 3], hancock: bool, buf: &mut SlabBuf, k: isize) {
    let grid = ctx.grid;
    let [nx, ny, _] = grid.dims();
    let [px, py, _] = grid.padded_dims();
    let n = nx + 2;
    let idz = grid.axes[2].inv_dx_padded[(k + NGHOST as isize) as usize];
    let idx = &grid.axes[0].inv_dx_padded[NGHOST - 1..NGHOST - 1 + n];
    let hdt = 0.5 * ctx.dt;
    let hg = [hdt * g[0], hdt * g[1], hdt * g[2]];
    let SlabBuf { wh, sx, sy, sz } = buf;
    for j in -1..=ny as isize {
        let idy = grid.axes[1].inv_dx_padded[(j + NGHOST as isize) as usize];
        let b = grid.pidx(-1, j, k);
        let o = (j + 1) as usize * n;
        slopes_into(ctx.lim, ctx.wp, b, 1, n, sx, o);
        slopes_into(ctx.lim, ctx.wp, b, px, n, sy, o);
        slopes_into(ctx.lim, ctx.wp, b, px * py, n, sz, o);
        if let Some(keep) = ctx.keep {
            for (d, s) in [&mut *sx, &mut *sy, &mut *sz].into_iter().enumerate() {
                let m = &keep[d][b..b + n];
                for a in s.iter_mut() {
                    let a = &mut a[o..o + n];
                    for i in 0..n {
                        a[i] *= m[i];
                    }
                }
            }
        }
        let c = rows_at(ctx.wp, b);
        let out: [&mut [f64]; NVAR] = wh.each_mut().map(|a| &mut a[o..o + n]);
        if hancock {
            let sl = [rows_of(sx, o), rows_of(sy, o), rows_of(sz, o)];
            predict_row(c, sl, idx, [idy, idz], hdt, ctx.gamma, ctx.w, hg, out);
        } else {
            for (v, a) in out.into_iter().enumerate() {
                a.copy_from_slice(&c[v][..n]);
            }
        }
        if count_bad_faces(wh, [&*sx, &*sy, &*sz], o, n) > 0 {
            first_order_where_bad(c, wh, [sx, sy, sz], o, n);
        }
    }
}

/// Whether all six face states of a cell, `wh -+ s_d / 2`, have positive density and
/// pressure. `wh - |s| / 2 > 0` is evaluated exactly as the face value `wh -+ s / 2` is, so
/// this is the same test as on the face states themselves.
#[inline(always)]
fn faces_positive(rho: f64, p: f64, sr: [f64; 3], sp: [f64; 3]) -> bool {
    // NaN anywhere makes a comparison false: not positive.
    let f = |x: f64, s: f64| x - 0.5 * s.abs() > 0.0;
    f(rho, sr[0]) & f(rho, sr[1]) & f(rho, sr[2]) & f(p, sp[0]) & f(p, sp[1]) & f(p, sp[2])
}

/// Cells of a slab-buffer row (offset `o`, `n` cells) with a non-positive face state:
/// a vectorisable count, so that the common all-positive row costs one pass.
#[inline(always)]
fn count_bad_faces(wh: &[Vec<f64>; NVAR], s: [&[Vec<f64>; NVAR]; 3], o: usize, n: usize) -> usize {
    let (r, p) = (&wh[0][o..o + n], &wh[4][o..o + n]);
    let sr: [&[f64]; 3] = s.map(|a| &a[0][o..o + n]);
    let sp: [&[f64]; 3] = s.map(|a| &a[4][o..o + n]);
    let mut bad = 0usize;
    for i in 0..n {
        let ok = faces_positive(r[i], p[i], sr.map(|a| a[i]), sp.map(|a| a[i]));
        bad += usize::from(!ok);
    }
    bad
}

/// The rare path: cells of the row with a non-positive face state go first order, their
/// predicted state and all face states the cell's `W^n` (see the module docs).
#[inline(never)]
fn first_order_where_bad(
    c: [&[f64]; NVAR],
    wh: &mut [Vec<f64>; NVAR],
    s: [&mut [Vec<f64>; NVAR]; 3],
    o: usize,
    n: usize,
) {
    let [sx, sy, sz] = s;
    for i in 0..n {
        let t = o + i;
        let sr = [sx[0][t], sy[0][t], sz[0][t]];
        let sp = [sx[4][t], sy[4][t], sz[4][t]];
        if faces_positive(wh[0][t], wh[4][t], sr, sp) {
            continue;
        }
        for v in 0..NVAR {
            wh[v][t] = c[v][i];
            sx[v][t] = 0.0;
            sy[v][t] = 0.0;
            sz[v][t] = 0.0;
        }
    }
}

/// One row of the MUSCL-Hancock predictor from the cell values `c` and the index-space
/// slopes `s[d]`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn predict_row(
    c: [&[f64]; NVAR],
    s: [[&[f64]; NVAR]; 3],
    idx: &[f64],
    idyz: [f64; 2],
    hdt: f64,
    gamma: f64,
    wg: [f64; 3],
    hg: [f64; 3],
    out: [&mut [f64]; NVAR],
) {
    let [o0, o1, o2, o3, o4] = out;
    let n = o0.len();
    let (o1, o2, o3, o4) = (&mut o1[..n], &mut o2[..n], &mut o3[..n], &mut o4[..n]);
    let idx = &idx[..n];
    let [idy, idz] = idyz;
    let c: [&[f64]; NVAR] = std::array::from_fn(|v| &c[v][..n]);
    let sx: [&[f64]; NVAR] = std::array::from_fn(|v| &s[0][v][..n]);
    let sy: [&[f64]; NVAR] = std::array::from_fn(|v| &s[1][v][..n]);
    let sz: [&[f64]; NVAR] = std::array::from_fn(|v| &s[2][v][..n]);
    for i in 0..n {
        let (rho, vx, vy, vz, p) = (c[0][i], c[1][i], c[2][i], c[3][i], c[4][i]);
        let (ix, iy, iz) = (idx[i], idy, idz);
        let a = [(vx - wg[0]) * ix, (vy - wg[1]) * iy, (vz - wg[2]) * iz];
        let adv = |v: usize| a[0] * sx[v][i] + a[1] * sy[v][i] + a[2] * sz[v][i];
        let irho = 1.0 / rho;
        let div = sx[1][i] * ix + sy[2][i] * iy + sz[3][i] * iz;
        let r_h = rho - hdt * (adv(0) + rho * div);
        let vx_h = vx - hdt * (adv(1) + sx[4][i] * ix * irho) + hg[0];
        let vy_h = vy - hdt * (adv(2) + sy[4][i] * iy * irho) + hg[1];
        let vz_h = vz - hdt * (adv(3) + sz[4][i] * iz * irho) + hg[2];
        let p_h = p - hdt * (adv(4) + gamma * p * div);
        let ok = r_h > 0.0 && p_h > 0.0;
        o0[i] = if ok { r_h } else { rho };
        o1[i] = if ok { vx_h } else { vx };
        o2[i] = if ok { vy_h } else { vy };
        o3[i] = if ok { vz_h } else { vz };
        o4[i] = if ok { p_h } else { p };
    }
}

/// Riemann fluxes (ALE, inertial, local order) through a row of `n` faces normal to axis `d`
/// between the cells `a` (left) and `b` (right) of the slab buffers: predicted values `ah`,
/// `bh` and slopes `a_s`, `b_s` along `d` (global order; permuted here).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn face_fluxes(
    ctx: &Ctx<'_>,
    d: usize,
    ah: [&[f64]; NVAR],
    a_s: [&[f64]; NVAR],
    bh: [&[f64]; NVAR],
    b_s: [&[f64]; NVAR],
    out: [&mut [f64]; NVAR],
) {
    let pm = perm(d);
    fn permuted(pm: [usize; NVAR], a: [&[f64]; NVAR]) -> [&[f64]; NVAR] {
        std::array::from_fn(|v| a[pm[v]])
    }
    let loc = |a| permuted(pm, a);
    let rec = Reconstruction {
        lh: loc(ah),
        ls: loc(a_s),
        rh: loc(bh),
        rs: loc(b_s),
    };
    let wloc = [ctx.w[d], ctx.w[(d + 1) % 3], ctx.w[(d + 2) % 3]];
    flux_row(ctx.solver, ctx.low_mach, ctx.gamma, wloc, rec, out);
}

/// Rows of the padded arrays starting at `b`.
#[inline(always)]
fn rows_at(a: [&[f64]; NVAR], b: usize) -> [&[f64]; NVAR] {
    std::array::from_fn(|v| &a[v][b..])
}

#[inline(always)]
fn rows_of(a: &[Vec<f64>; NVAR], off: usize) -> [&[f64]; NVAR] {
    std::array::from_fn(|v| &a[v][off..])
}

#[inline(always)]
fn rows_mut(a: &mut [Vec<f64>; NVAR], off: usize, n: usize) -> [&mut [f64]; NVAR] {
    a.each_mut().map(|x| &mut x[off..off + n])
}

/// The plane of z faces between the slabs `k - 1` (`a`) and `k` (`b`), into `fz` (row `j`
/// at `j nx`).
#[inline(always)]
fn z_plane(ctx: &Ctx<'_>, a: &SlabBuf, b: &SlabBuf, k: isize, fz: &mut [Vec<f64>; NVAR]) {
    let [nx, ny, _] = ctx.grid.dims();
    let sn = nx + 2;
    for j in 0..ny {
        let o = (j + 1) * sn + 1;
        let mut out = rows_mut(fz, j * nx, nx);
        face_fluxes(
            ctx,
            2,
            rows_of(&a.wh, o),
            rows_of(&a.sz, o),
            rows_of(&b.wh, o),
            rows_of(&b.sz, o),
            out.each_mut().map(|r| &mut **r),
        );
        if let Some(open) = ctx.open {
            let p = ctx.grid.pidx(0, j as isize, k - 1);
            mask_faces(&mut out, &open[2][p..p + nx]);
        }
    }
}

/// Update the interior slab `m` with its x and y faces (rolling pair of y-face rows) and the
/// z-face planes below (`fzl`) and above (`fzh`) it.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn update_slab(
    ctx: &Ctx<'_>,
    s: &SlabBuf,
    fzl: &[Vec<f64>; NVAR],
    fzh: &[Vec<f64>; NVAR],
    m: usize,
    fy: &mut [[Vec<f64>; NVAR]; 2],
    fx: &mut [Vec<f64>; NVAR],
) {
    let grid = ctx.grid;
    let [nx, ny, _] = grid.dims();
    let sn = nx + 2;
    let idx = &grid.axes[0].inv_dx_padded[NGHOST..NGHOST + nx];
    let idz = grid.axes[2].inv_dx_padded[m + NGHOST];
    let dt = ctx.dt;
    let (pmx, pmy, pmz) = (perm(0), perm(1), perm(2));
    // Local slot of each global variable in faces normal to x, y, z.
    let slot = |pm: [usize; NVAR], gv: usize| pm.iter().position(|&q| q == gv).unwrap_or(0);
    let (f0, f1) = fy.split_at_mut(1);
    let (mut fp, mut fc) = (&mut f0[0], &mut f1[0]);
    for j in 0..=ny {
        let (oj, ojm) = ((j + 1) * sn + 1, j * sn + 1);
        {
            let mut out = rows_mut(fc, 0, nx);
            face_fluxes(
                ctx,
                1,
                rows_of(&s.wh, ojm),
                rows_of(&s.sy, ojm),
                rows_of(&s.wh, oj),
                rows_of(&s.sy, oj),
                out.each_mut().map(|r| &mut **r),
            );
            if let Some(open) = ctx.open {
                let p = grid.pidx(0, j as isize - 1, m as isize);
                mask_faces(&mut out, &open[1][p..p + nx]);
            }
        }
        if j >= 1 {
            let r = j - 1;
            let or = (r + 1) * sn;
            let mut out = rows_mut(fx, 0, nx + 1);
            face_fluxes(
                ctx,
                0,
                rows_of(&s.wh, or),
                rows_of(&s.sx, or),
                rows_of(&s.wh, or + 1),
                rows_of(&s.sx, or + 1),
                out.each_mut().map(|r| &mut **r),
            );
            if let Some(open) = ctx.open {
                let p = grid.pidx(-1, r as isize, m as isize);
                mask_faces(&mut out, &open[0][p..p + nx + 1]);
            }
            let idy = grid.axes[1].inv_dx_padded[r + NGHOST];
            let c0 = grid.idx(0, r, m);
            for gv in 0..NVAR {
                let (lx, ly, lz) = (slot(pmx, gv), slot(pmy, gv), slot(pmz, gv));
                // SAFETY: row (r, m) of U is written by this chunk task only.
                let uu = unsafe { ctx.u[gv].slice_mut(c0, nx) };
                let (fxa, fxb) = (&fx[lx][..nx], &fx[lx][1..nx + 1]);
                let (fya, fyb) = (&fp[ly][..nx], &fc[ly][..nx]);
                let (fza, fzb) = (
                    &fzl[lz][r * nx..(r + 1) * nx],
                    &fzh[lz][r * nx..(r + 1) * nx],
                );
                for i in 0..nx {
                    uu[i] -= dt
                        * ((fxb[i] - fxa[i]) * idx[i]
                            + (fyb[i] - fya[i]) * idy
                            + (fzb[i] - fza[i]) * idz);
                }
            }
        }
        std::mem::swap(&mut fp, &mut fc);
    }
}

/// The fused kernel for the interior slabs `k0..k1`: per slab, reconstruct + predict into a
/// rolling slab buffer, solve the z-face plane below it, then solve the x and y faces of the
/// previous slab and update it. Each cell's slopes are computed once per step.
#[inline(always)]
fn chunk_kernel(
    ctx: &Ctx<'_>,
    g: [f64; 3],
    hancock: bool,
    cs: &mut ChunkScratch,
    k0: usize,
    k1: usize,
) {
    let ChunkScratch { slab, fz, fy, fx } = cs;
    let (k0, k1) = (k0 as isize, k1 as isize);
    for kk in (k0 - 1)..=k1 {
        let cur = kk.rem_euclid(2) as usize;
        predict_slab(ctx, g, hancock, &mut slab[cur], kk);
        if kk >= k0 {
            z_plane(ctx, &slab[1 - cur], &slab[cur], kk, &mut fz[cur]);
        }
        if kk > k0 {
            let (lo, hi) = if cur == 0 {
                let (a, b) = fz.split_at_mut(1);
                (&b[0], &a[0])
            } else {
                let (a, b) = fz.split_at_mut(1);
                (&a[0], &b[0])
            };
            update_slab(ctx, &slab[1 - cur], lo, hi, (kk - 1) as usize, fy, fx);
        }
    }
}

/// Laminar viscous stress and heat flux, explicit, from `W^n` (first order in time under
/// MUSCL-Hancock, second under SSP-RK2; the viscous terms are small at the Reynolds numbers
/// of canopy flows). Face gradients: normal by the two-cell difference, transverse by the
/// average of the two cells' central differences. Each face flux is evaluated by the same
/// expression from both sides, so the update stays conservative.
fn viscous_slab(ctx: &Ctx<'_>, mu: f64, pr: f64, k: usize) {
    let grid = ctx.grid;
    let [nx, ny, _] = grid.dims();
    let [px, py, _] = grid.padded_dims();
    let st = [1usize, px, px * py];
    let gamma = ctx.gamma;
    let kcond = mu * gamma / ((gamma - 1.0) * pr); // k / R with T = p / (rho R)
    let w = &ctx.wp;
    let inv_dist = |d: usize, lo: isize| {
        // 1 / distance between the centres of cells lo and lo + 1 along d.
        let a = &grid.axes[d].inv_dx_padded;
        let i0 = (lo + NGHOST as isize) as usize;
        2.0 / (1.0 / a[i0] + 1.0 / a[i0 + 1])
    };
    // Flux through the face between padded cells a and a + st[d], cell indices along d
    // `ia` and `ia + 1`; `it` are the cell indices along the other two axes.
    let flux = |d: usize, a: usize, ia: isize, it: [isize; 3]| -> [f64; 4] {
        let b = a + st[d];
        let vel = |p: usize, e: usize| w[1 + e][p];
        let mut grad = [[0.0f64; 3]; 3]; // grad[e][m] = d v_e / d x_m
        let idn = inv_dist(d, ia);
        for e in 0..3 {
            grad[e][d] = (vel(b, e) - vel(a, e)) * idn;
        }
        for m in 0..3 {
            if m == d {
                continue;
            }
            let ax = &grid.axes[m].inv_dx_padded;
            let im = (it[m] + NGHOST as isize) as usize;
            let h = 0.25 * ax[im];
            for e in 0..3 {
                grad[e][m] = h
                    * (vel(a + st[m], e) - vel(a - st[m], e) + vel(b + st[m], e)
                        - vel(b - st[m], e));
            }
        }
        let div = grad[0][0] + grad[1][1] + grad[2][2];
        let mut tau = [0.0; 3];
        for e in 0..3 {
            tau[e] = mu * (grad[e][d] + grad[d][e]);
        }
        tau[d] -= 2.0 / 3.0 * mu * div;
        let vf: [f64; 3] = std::array::from_fn(|e| 0.5 * (vel(a, e) + vel(b, e)));
        let ta = w[4][a] / w[0][a];
        let tb = w[4][b] / w[0][b];
        let q = kcond * (tb - ta) * idn;
        // Flux of momentum (minus the stress) and energy.
        [
            -tau[0],
            -tau[1],
            -tau[2],
            -(tau[0] * vf[0] + tau[1] * vf[1] + tau[2] * vf[2]) - q,
        ]
    };
    for j in 0..ny {
        for i in 0..nx {
            let ijk = [i as isize, j as isize, k as isize];
            let p = grid.pidx(ijk[0], ijk[1], ijk[2]);
            let c = grid.idx(i, j, k);
            let mut du = [0.0; 4];
            for d in 0..3 {
                let fm = flux(d, p - st[d], ijk[d] - 1, ijk);
                let fp = flux(d, p, ijk[d], ijk);
                let id = grid.axes[d].inv_dx_padded[(ijk[d] + NGHOST as isize) as usize];
                for v in 0..4 {
                    du[v] += (fp[v] - fm[v]) * id;
                }
            }
            for (v, gv) in [1usize, 2, 3, IEN].iter().enumerate() {
                // SAFETY: cell c is written by this slab task only.
                unsafe {
                    let x = ctx.u[*gv].read(c);
                    ctx.u[*gv].write(c, x - ctx.dt * du[v]);
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn final_slab(
    grid: &Grid,
    gamma: f64,
    dt: f64,
    g: [f64; 3],
    gravity: bool,
    centred: bool,
    src: Option<&Sources>,
    u: [Ptr<'_>; NVAR],
    wp: [&[f64]; NVAR],
    k: usize,
    tmp: &mut [f64],
) -> SlabStats {
    let [nx, ny, _] = grid.dims();
    let mut st = SlabStats::default();
    for j in 0..ny {
        if !gravity && src.is_none() {
            break;
        }
        for i in 0..nx {
            let c = grid.idx(i, j, k);
            // SAFETY: cell c is accessed by this slab task only.
            let rd = |v: usize| unsafe { u[v].read(c) };
            let mut q: [f64; NVAR] = [rd(0), rd(1), rd(2), rd(3), rd(4)];
            let mut changed = false;
            if gravity {
                let p = grid.pidx(i as isize, j as isize, k as isize);
                let rho0 = wp[0][p];
                let m0 = [rho0 * wp[1][p], rho0 * wp[2][p], rho0 * wp[3][p]];
                let (rho, m) = if centred {
                    (
                        0.5 * (rho0 + q[IDN]),
                        [
                            0.5 * (m0[0] + q[1]),
                            0.5 * (m0[1] + q[2]),
                            0.5 * (m0[2] + q[3]),
                        ],
                    )
                } else {
                    (rho0, m0)
                };
                for d in 0..3 {
                    q[1 + d] += dt * rho * g[d];
                }
                q[IEN] += dt * (m[0] * g[0] + m[1] * g[1] + m[2] * g[2]);
                changed = true;
            }
            if let Some(s) = src {
                let iv = dt / grid.volume(i, j, k);
                for d in 0..3 {
                    q[1 + d] += iv * s.force_n[d][c];
                }
                q[IEN] += iv * s.power_w[c];
                changed = true;
            }
            if changed {
                for (v, x) in q.iter().enumerate() {
                    unsafe { u[v].write(c, *x) };
                }
            }
        }
    }
    // Checks: a vectorisable loop for density, pressure and the fault count per row, a cheap
    // scalar loop for the minima, and a rescan only of rows with a fault.
    let (tr, tp) = tmp.split_at_mut(nx);
    for j in 0..ny {
        let c0 = grid.idx(0, j, k);
        // SAFETY: row (j, k) of U is accessed by this slab task only.
        let uu: [&[f64]; NVAR] = std::array::from_fn(|v| unsafe { &*u[v].slice_mut(c0, nx) });
        let mut nbad = 0usize;
        for i in 0..nx {
            let q = [uu[0][i], uu[1][i], uu[2][i], uu[3][i], uu[4][i]];
            let w = cons_to_prim(gamma, q);
            // Zero for finite values, NaN for NaN or infinite ones.
            let fin = (q[0] + q[1] + q[2] + q[3] + q[4]) * 0.0 == 0.0;
            let ok = fin & (w[0] > 0.0) & (w[4] > 0.0);
            nbad += usize::from(!ok);
            tr[i] = w[0];
            tp[i] = w[4];
        }
        for i in 0..nx {
            st.min_rho = if tr[i] < st.min_rho {
                tr[i]
            } else {
                st.min_rho
            };
            st.min_p = if tp[i] < st.min_p { tp[i] } else { st.min_p };
        }
        // Volume integrals in the order of `Fluid::compute_diagnostics` (bit-identical).
        let (wx, wy, wz) = (
            &grid.axes[0].widths,
            grid.axes[1].widths[j],
            grid.axes[2].widths[k],
        );
        for i in 0..nx {
            let vol = wx[i] * wy * wz;
            for v in 0..NVAR {
                st.sums[v] += uu[v][i] * vol;
            }
        }
        if nbad > 0 {
            st.bad += nbad;
            for i in 0..nx {
                let q = [uu[0][i], uu[1][i], uu[2][i], uu[3][i], uu[4][i]];
                let w = cons_to_prim(gamma, q);
                let fault = if !q.iter().all(|x| x.is_finite()) {
                    Some(CellFault::NonFinite)
                } else if !(w[0] > 0.0) {
                    Some(CellFault::NegativeDensity)
                } else if !(w[4] > 0.0) {
                    Some(CellFault::NegativePressure)
                } else {
                    None
                };
                if let (Some(f), None) = (fault, st.first) {
                    st.first = Some((c0 + i, f, w[0], w[4]));
                }
            }
        }
    }
    st
}

/// AVX2+FMA copies of the hot passes (same source, compiled with the extra features).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn prim_slab(
        grid: &Grid,
        gamma: f64,
        w: [f64; 3],
        u: &[Vec<f64>; NVAR],
        wp: [Ptr<'_>; NVAR],
        k: usize,
        tmp: &mut [f64],
    ) -> SlabStats {
        super::prim_slab(grid, gamma, w, u, wp, k, tmp)
    }

    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn final_slab(
        grid: &Grid,
        gamma: f64,
        dt: f64,
        g: [f64; 3],
        gravity: bool,
        centred: bool,
        src: Option<&Sources>,
        u: [Ptr<'_>; NVAR],
        wp: [&[f64]; NVAR],
        k: usize,
        tmp: &mut [f64],
    ) -> SlabStats {
        super::final_slab(grid, gamma, dt, g, gravity, centred, src, u, wp, k, tmp)
    }

    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn chunk_kernel(
        ctx: &Ctx<'_>,
        g: [f64; 3],
        hancock: bool,
        cs: &mut ChunkScratch,
        k0: usize,
        k1: usize,
    ) {
        super::chunk_kernel(ctx, g, hancock, cs, k0, k1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The cell-wise test gives exactly the verdict of forming the six face values.
        #[test]
        fn faces_positive_matches_the_face_values(
            rho in -1.0f64..2.0, p in -1.0f64..2.0,
            sr in proptest::array::uniform3(-4.0f64..4.0),
            sp in proptest::array::uniform3(-4.0f64..4.0),
        ) {
            let direct = (0..3).all(|d| {
                rho + 0.5 * sr[d] > 0.0
                    && rho - 0.5 * sr[d] > 0.0
                    && p + 0.5 * sp[d] > 0.0
                    && p - 0.5 * sp[d] > 0.0
            });
            prop_assert_eq!(faces_positive(rho, p, sr, sp), direct);
        }
    }

    #[test]
    fn faces_positive_rejects_nan() {
        assert!(!faces_positive(1.0, 1.0, [f64::NAN, 0.0, 0.0], [0.0; 3]));
        assert!(!faces_positive(1.0, f64::NAN, [0.0; 3], [0.0; 3]));
        assert!(!faces_positive(1.0, 1.0, [0.0; 3], [0.0, 0.0, f64::NAN]));
    }

    /// A row of three cells where only the middle one has a face with negative pressure
    /// (its z slope is too steep): that cell, and only it, goes first order.
    #[test]
    fn only_cells_with_a_bad_face_go_first_order() {
        let n = 3;
        let arr = |x: f64| -> [Vec<f64>; NVAR] { std::array::from_fn(|_| vec![x; n]) };
        let mut wh = arr(1.0);
        let (mut sx, mut sy, mut sz) = (arr(0.1), arr(-0.2), arr(0.3));
        sz[4][1] = 2.5; // p - 0.5 * 2.5 < 0 at the middle cell's lower z face
        assert_eq!(count_bad_faces(&wh, [&sx, &sy, &sz], 0, n), 1);
        let c: [Vec<f64>; NVAR] = std::array::from_fn(|v| vec![2.0 + v as f64; n]);
        let cr: [&[f64]; NVAR] = std::array::from_fn(|v| &c[v][..]);
        first_order_where_bad(cr, &mut wh, [&mut sx, &mut sy, &mut sz], 0, n);
        for v in 0..NVAR {
            assert_eq!(wh[v], vec![1.0, 2.0 + v as f64, 1.0]);
            assert_eq!(sx[v], vec![0.1, 0.0, 0.1]);
            assert_eq!(sy[v], vec![-0.2, 0.0, -0.2]);
            assert_eq!(sz[v], vec![0.3, 0.0, 0.3]);
        }
        assert_eq!(count_bad_faces(&wh, [&sx, &sy, &sz], 0, n), 0);
    }
}
