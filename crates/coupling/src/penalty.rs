//! Penalty coupling between the canopy membrane and the air (paper sec. 3.2.3, eqs. 25-27).
//!
//! # Coupling points
//! One point per structure node (the paper tracks "the penalty depth of structural nodes"),
//! with the node's normal `n` (the area-weighted average of the normals of the triangles that
//! share it, eq. 26's `n_s`) and coupling area `A` (one third of the area of each of those
//! triangles), see [`NodeGeometry`]. Nodes with no triangle (line-only nodes) have `A = 0` and
//! are skipped.
//!
//! # Penetration (eqs. 25-26) and sign convention
//! Each point keeps a scalar penetration `d`, the normal component `n . d_vec` of the paper's
//! penetration vector. With the fluid velocity `v_f` interpolated (trilinear) at the point and
//! the structure velocity `v_s`,
//!
//! ```text
//! d^{n+1} = d^n + dt (v_s - v_f) . n          (no porosity)
//! ```
//!
//! The paper penalises only when `n_s . d < 0`. With the canopy's outward normals this is the
//! inner, pressurised side: the structure moving along `-n` relative to the air (or the air
//! inside pushing out along `+n`) drives `d` negative. The force on the structure is
//!
//! ```text
//! F = -k d n = p A n,     p = -k d / A  (the penalty pressure, > 0 when penetrated)
//! ```
//!
//! and the fluid cell containing the point receives `-F` with the power `-F . v_f`.
//! [`Sides::Inner`] (default, the paper's rule) resets `d` to zero whenever the update would
//! make it positive (separation); [`Sides::Both`] penalises either sign (an impermeable wall on
//! both faces).
//!
//! # Stiffness
//! The usual LS-DYNA form `k = p_f K A^2 / V` with `K = rho c^2 = gamma p` the bulk modulus of
//! the air sampled at the point, `A` the coupling area, `V` the volume of the containing cell
//! and `p_f` the scale factor ([`Params::penalty_factor`], default 0.1). The structure's own
//! explicit step must satisfy roughly `dt < 2 sqrt(m / k)` for node mass `m`: the report gives
//! the largest `k`.
//!
//! # Porous leakage (eq. 27)
//! The fabric lets air through at the Ergun seepage velocity `u(p)` for the pressure jump `p`
//! it carries ([`crate::porosity::Law`]); that part of the relative normal motion does not
//! penetrate. With `p` taken at the end of the step (implicit, so that the stiff limit of a
//! very permeable fabric is stable):
//!
//! ```text
//! d^{n+1} = d^n + dt ((v_s - v_f) . n + u(p^{n+1})),   p^{n+1} = -k d^{n+1} / A
//! ```
//!
//! Writing `s = -(k/A) (d^n + dt w)` for the trial pressure (no leakage) and `c = k dt / A`,
//! this is `b u |u| + (a + c) u = s`, solved in closed form; then `p = s - c u = a u + b u |u|`
//! (same sign as `s`). So an impermeable fabric (`u = 0`) gives `p = s`, a fully porous one `p -> 0`, and a
//! steady relative velocity `w` settles at the Ergun pressure `p = a |w| + b w^2`.
//!
//! # Damping
//! Optional: `p += -zeta rho c (d^{n+1} - d^n) / dt`, a fraction `zeta` ([`Params::damping`],
//! default 0) of the acoustic impedance `rho c` of the air; with [`Sides::Inner`] the total
//! pressure is clamped at zero (the penalty never pulls).
//!
//! # Velocities
//! The paper uses `v^{n+1/2}`. The canopy's leapfrog [`paradyn_canopy::State`] holds
//! `v_{n-1/2}` with positions `x_n`: passing them lags the structure velocity by half a step,
//! which is what is available before the structural step.
//!
//! # Sampling and transfer to the fluid
//! [`Deposit::Cell`] (default): the point's fluid state is that of the cell containing it and
//! its reaction `-F` goes into that cell. [`Deposit::Trilinear`]: the state is interpolated
//! trilinearly between cell centres and the reaction goes to the same eight cells with the
//! same weights (the adjoint of the sampling). Both are consistent (the force acts where the
//! velocity is measured); the trilinear stencil reaches half a cell further, which at a free
//! edge stops flow that passes outside the membrane: on the flat disc below, `C_D` 2.83 /
//! 2.13 / 1.66 (trilinear) against 2.39 / 1.74 / 1.50 (cell) at 24 / 40 / 56 cells across
//! four diameters. The power `-F . v_f` uses the sampled velocity.
//!
//! # Free edges (a known limitation)
//! Where a membrane edge lies inside a fluid cell (the skirt, the vent, the gap edges, a
//! disc's rim), the smeared flow around the edge cannot be stopped at the edge nodes, whose
//! penetration then grows until their penalty pressure is tens of times the dynamic pressure.
//! On a flat disc (tests/disc_drag.rs) the interior nodes carry about the expected pressure
//! jump (1.4 q at the centre) but the edge rings carry two to seven times that, and `C_D`
//! comes out 2.39 / 1.74 / 1.50 at 24 / 40 / 56 cells across four diameters (1.17 measured in
//! experiments): the error falls about in proportion to the cell size. See docs/fsi.md.
//!
//! # Determinism
//! Per-point work (sampling, penetration update, force) runs in parallel, each point writing
//! only its own slots. The reactions are then deposited serially, in point order
//! ([`Deposit::Trilinear`]) or binned by fluid cell (a sort on `(cell, point)`, unique keys,
//! [`Deposit::Cell`]), with [`paradyn_fluid::Sources::add_force`]: the sources do not depend on
//! the thread count. Structure forces are added per node in
//! point order. `couple` does not allocate after the first call with a given point count.

use paradyn_canopy::Loads;
use paradyn_core::error::check;
use paradyn_core::InputResult;
use paradyn_fluid::Fluid;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::porosity::{seep_with_extra_linear, Law, Porosity};

/// Which side of the membrane is coupled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sides {
    /// The paper's rule: penalise only `d < 0` (penetration from the `-n` side: with outward
    /// normals the canopy's inside).
    #[default]
    Inner,
    /// Penalise penetration of either sign.
    Both,
}

/// How the reaction forces reach the fluid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Deposit {
    /// The containing cell's state is the point's fluid state and the reaction goes into
    /// that cell (default): the flow is stopped only in the cells the membrane passes through.
    #[default]
    Cell,
    /// Trilinear sampling between cell centres, the reaction spread with the same weights
    /// (the adjoint of the interpolation).
    Trilinear,
}

/// Which coupling method joins the membrane and the air.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's penalty coupling at the membrane nodes ([`crate::penalty`]); needs
    /// several cells across every free edge (docs/fsi.md).
    #[default]
    Penalty,
    /// The sharp interface: the faces the membrane crosses are blocked, each side with its
    /// own wall flux, porosity as a pressure-jump law per face ([`crate::embedded`]).
    Embedded,
}

/// The `[coupling]` section. Each field's default is in its doc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Coupling method, `penalty` or `embedded`. Default: the command's, `embedded` for
    /// `coeffs` (an open canopy, resolved by the grid) and `penalty` for `inflate` and the
    /// coupled opening of `drop` (the folded cone is thinner than a cell: the dual edges of
    /// the grid pass beside it, docs/fsi.md). [`Params::method_or`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub method: Option<Method>,
    /// Penalty scale factor `p_f` in `k = p_f K A^2 / V`. Default 0.1 (the LS-DYNA default
    /// `PFAC`).
    pub penalty_factor: f64,
    /// Damping as a fraction of the acoustic impedance `rho c`. Default 0.
    pub damping: f64,
    /// Coupled sides. Default `inner` (the paper's `n . d < 0` rule).
    pub sides: Sides,
    /// Fabric permeability. Default MIL-C-7020 type III (an assumption, see
    /// [`crate::porosity`]).
    pub porosity: Porosity,
    /// Air viscosity for the Ergun law, Pa s. Default 1.81e-5 (air at 15 degC; the fluid
    /// solver may itself be inviscid).
    pub air_viscosity_pa_s: f64,
    /// How the fluid is sampled and the reaction forces spread over the cells. Default `cell`.
    pub deposit: Deposit,
    /// The embedded coupling's cells swept by the moving membrane: `keep` (default: the cell
    /// keeps the other side's air) or `refill` (the swept cell's air goes back to its old
    /// side and it shares its new neighbour's: each side's mass conserved exactly, with
    /// pressure pulses of the order of the pressure); [`crate::embedded`], "Cells swept by
    /// the membrane".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swept_cells: Option<crate::embedded::SweptCells>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            method: None,
            penalty_factor: 0.1,
            damping: 0.0,
            sides: Sides::Inner,
            porosity: Porosity::default(),
            air_viscosity_pa_s: 1.81e-5,
            deposit: Deposit::Cell,
            swept_cells: None,
        }
    }
}

impl Params {
    /// The method, or `default` where the config leaves it to the command.
    pub fn method_or(&self, default: Method) -> Method {
        self.method.unwrap_or(default)
    }

    /// Check every key; errors name `coupling.<key>`.
    pub fn validate(&self) -> InputResult {
        check::positive("coupling.penalty_factor", self.penalty_factor)?;
        check::non_negative("coupling.damping", self.damping)?;
        check::positive("coupling.air_viscosity_pa_s", self.air_viscosity_pa_s)?;
        self.porosity.validate()
    }
}

/// Penetration per coupling point, m (`n . d`, see the module docs). Serialised with
/// checkpoints.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Penetration per point, m.
    pub d: Vec<f64>,
}

/// Per-point outcome codes in the workspace.
const ST_OK: u8 = 0;
const ST_SKIP: u8 = 1;
const ST_OUTSIDE: u8 = 2;
const ST_NON_FINITE: u8 = 3;
const NO_CELL: u32 = u32::MAX;

/// Scratch of the coupling (only workspace data, so it is never serialised).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    cell: Vec<u32>,
    force: Vec<[f64; 3]>,
    vf: Vec<[f64; 3]>,
    stiff: Vec<f64>,
    status: Vec<u8>,
    order: Vec<u32>,
    corners: Vec<[(u32, f64); 8]>,
}

impl Workspace {
    fn resize(&mut self, n: usize) {
        if self.cell.len() != n {
            self.cell.resize(n, NO_CELL);
            self.force.resize(n, [0.0; 3]);
            self.vf.resize(n, [0.0; 3]);
            self.stiff.resize(n, 0.0);
            self.status.resize(n, ST_SKIP);
            self.corners.resize(n, [(0, 0.0); 8]);
            self.order = Vec::with_capacity(n);
        }
    }
}

/// The structure side of one coupling call: SoA positions (m) and velocities (m/s) in the
/// world frame, unit normals and coupling areas (m^2), one entry per point.
#[derive(Debug, Clone, Copy)]
pub struct Points<'a> {
    /// Positions, m.
    pub x: &'a [f64],
    /// Positions, m.
    pub y: &'a [f64],
    /// Positions, m.
    pub z: &'a [f64],
    /// Velocities, m/s.
    pub vx: &'a [f64],
    /// Velocities, m/s.
    pub vy: &'a [f64],
    /// Velocities, m/s.
    pub vz: &'a [f64],
    /// Unit normals.
    pub normals: &'a [[f64; 3]],
    /// Coupling areas, m^2 (0 skips the point).
    pub areas: &'a [f64],
}

impl<'a> Points<'a> {
    /// The nodes of a canopy state with their geometry.
    pub fn from_state(st: &'a paradyn_canopy::State, geom: &'a NodeGeometry) -> Self {
        Self {
            x: &st.x,
            y: &st.y,
            z: &st.z,
            vx: &st.vx,
            vy: &st.vy,
            vz: &st.vz,
            normals: &geom.normals,
            areas: &geom.areas,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True without points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    fn check_lengths(&self) {
        let n = self.len();
        assert!(
            [
                self.y.len(),
                self.z.len(),
                self.vx.len(),
                self.vy.len(),
                self.vz.len(),
                self.normals.len(),
                self.areas.len()
            ]
            .iter()
            .all(|&l| l == n),
            "coupling points: slice lengths differ"
        );
    }
}

/// Node normals and coupling areas of a triangle mesh in its current shape.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeGeometry {
    /// Unit normal per node: the area-weighted mean of the adjacent triangle normals (zero for
    /// a node without triangles).
    pub normals: Vec<[f64; 3]>,
    /// One third of the adjacent triangle areas per node, m^2.
    pub areas: Vec<f64>,
}

impl NodeGeometry {
    /// Geometry for `n` nodes, all zero.
    pub fn new(n: usize) -> Self {
        Self {
            normals: vec![[0.0; 3]; n],
            areas: vec![0.0; n],
        }
    }

    /// Recompute from `triangles` (counter-clockwise about the normal) and the node positions;
    /// triangles are visited in order (deterministic). Does not allocate.
    pub fn update(&mut self, triangles: &[[u32; 3]], x: &[f64], y: &[f64], z: &[f64]) {
        self.normals.iter_mut().for_each(|v| *v = [0.0; 3]);
        self.areas.iter_mut().for_each(|v| *v = 0.0);
        let p = |i: u32| {
            let i = i as usize;
            [x[i], y[i], z[i]]
        };
        for t in triangles {
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            // Twice the area times the unit normal.
            let cr = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let area = 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
            for &v in t {
                let v = v as usize;
                self.areas[v] += area / 3.0;
                for d in 0..3 {
                    self.normals[v][d] += cr[d];
                }
            }
        }
        for n in self.normals.iter_mut() {
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if l > 0.0 {
                *n = [n[0] / l, n[1] / l, n[2] / l];
            }
        }
    }
}

/// What one coupling call did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CouplingReport {
    /// Points carrying a non-zero penalty force.
    pub active: usize,
    /// Points outside the fluid grid (not coupled; their penetration is reset).
    pub outside: usize,
    /// Points with a non-finite input or result (not coupled; penetration kept).
    pub non_finite: usize,
    /// The first such point.
    pub first_non_finite: Option<usize>,
    /// Largest `|d|` after the update, m.
    pub max_penetration_m: f64,
    /// Largest penalty stiffness `k`, N/m.
    pub max_stiffness_n_per_m: f64,
    /// Largest penalty pressure `|F| / A`, Pa.
    pub max_pressure_pa: f64,
    /// Energy stored in the penalty springs, `sum k d^2 / 2`, J.
    pub penalty_energy_j: f64,
    /// Total force on the structure, N (summed in point order).
    pub force_on_structure_n: [f64; 3],
    /// Total force deposited into the fluid, N (summed in deposit order).
    pub force_on_fluid_n: [f64; 3],
    /// Total power deposited into the fluid (`-F . v_f`), W.
    pub power_to_fluid_w: f64,
}

impl CouplingReport {
    /// No non-finite point.
    pub fn ok(&self) -> bool {
        self.non_finite == 0
    }
}

/// Penetration update and penalty pressure of one point (pure kernel, see the module docs).
///
/// `d0` penetration (m), `w = (v_s - v_f) . n` (m/s), `k_per_a = k / A` (Pa/m), `law` the
/// fabric (`None` impermeable), `damp = zeta rho c` (Pa s/m). Returns `(d1, p)` with `p` the
/// pressure along `n` on the structure (Pa).
#[inline]
pub fn penalty_pressure(
    d0: f64,
    w: f64,
    dt: f64,
    k_per_a: f64,
    law: Option<Law>,
    damp: f64,
    sides: Sides,
) -> (f64, f64) {
    let s = -k_per_a * (d0 + dt * w);
    if sides == Sides::Inner && !(s > 0.0) {
        // Separated (or NaN, caught by the caller): no penalty, penetration reset.
        return (if s.is_nan() { f64::NAN } else { 0.0 }, 0.0);
    }
    let p = match law {
        None => s,
        Some(l) => {
            let c = k_per_a * dt;
            let u = seep_with_extra_linear(l.a + c, l.b, s);
            // Equal to `s - c u`, without its cancellation when the fabric is very permeable.
            l.pressure_jump(u)
        }
    };
    let d1 = -p / k_per_a;
    let mut pt = p - damp * (d1 - d0) / dt;
    if sides == Sides::Inner {
        pt = pt.max(0.0);
    }
    (d1, pt)
}

/// The penalty coupling: params, penetration state and workspace.
#[derive(Debug, Clone)]
pub struct Penalty {
    params: Params,
    state: State,
    work: Workspace,
}

impl Penalty {
    /// A coupling for `n` points with zero penetration; validates `params`.
    pub fn new(params: Params, n: usize) -> InputResult<Self> {
        params.validate()?;
        let mut work = Workspace::default();
        work.resize(n);
        Ok(Self {
            params,
            state: State { d: vec![0.0; n] },
            work,
        })
    }

    /// The params.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The penetration state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Replace the state (checkpoint restore); its length sets the point count.
    pub fn set_state(&mut self, s: State) {
        self.work.resize(s.d.len());
        self.state = s;
    }

    /// One coupling step of `dt` (s): update every point's penetration against the fluid,
    /// **add** the penalty forces to `loads.fx/fy/fz` (per point = per node; `loads.pressure`
    /// untouched) and **add** the opposite forces to the fluid's sources (the caller clears
    /// both beforehand; other sources may coexist). Never fails; faults are in the report.
    /// Panics if slice lengths differ from each other, from the state or from `loads`.
    pub fn couple(
        &mut self,
        fluid: &mut Fluid,
        pts: &Points<'_>,
        dt: f64,
        loads: &mut Loads,
    ) -> CouplingReport {
        pts.check_lengths();
        let n = pts.len();
        assert_eq!(n, self.state.d.len(), "coupling points vs state");
        assert!(loads.fx.len() == n && loads.fy.len() == n && loads.fz.len() == n);
        self.work.resize(n);
        let prm = self.params;
        let gamma = fluid.params().gamma;
        let mu = prm.air_viscosity_pa_s;
        let rho_dep = prm.porosity.depends_on_density();
        let law0 = prm.porosity.law(mu, fluid.ambient().rho);
        let (grid, fstate) = (fluid.grid(), fluid.state());
        let origin = fstate.origin_m;
        let w = &mut self.work;

        self.state
            .d
            .par_iter_mut()
            .zip(w.cell.par_iter_mut())
            .zip(w.force.par_iter_mut())
            .zip(w.vf.par_iter_mut())
            .zip(w.stiff.par_iter_mut())
            .zip(w.status.par_iter_mut())
            .zip(w.corners.par_iter_mut())
            .enumerate()
            .for_each(
                |(i, ((((((d, cell), force), vf), stiff), status), corners))| {
                    *cell = NO_CELL;
                    *force = [0.0; 3];
                    *vf = [0.0; 3];
                    *stiff = 0.0;
                    let area = pts.areas[i];
                    if area == 0.0 {
                        *status = ST_SKIP;
                        return;
                    }
                    let x = [pts.x[i], pts.y[i], pts.z[i]];
                    let vs = [pts.vx[i], pts.vy[i], pts.vz[i]];
                    let nn = pts.normals[i];
                    let finite = x
                        .iter()
                        .chain(vs.iter())
                        .chain(nn.iter())
                        .all(|v| v.is_finite())
                        && area.is_finite()
                        && d.is_finite();
                    if !finite {
                        *status = ST_NON_FINITE;
                        return;
                    }
                    let local = [x[0] - origin[0], x[1] - origin[1], x[2] - origin[2]];
                    let Some(ijk) = grid.cell_of_local(local) else {
                        *status = ST_OUTSIDE;
                        *d = 0.0;
                        return;
                    };
                    // The fluid state where the reaction will go (see the module docs).
                    let smp = match prm.deposit {
                        Deposit::Cell => {
                            let q = fstate.prim(grid.idx(ijk[0], ijk[1], ijk[2]));
                            paradyn_fluid::Sample {
                                rho: q[0],
                                velocity: [q[1], q[2], q[3]],
                                p: q[4],
                            }
                        }
                        Deposit::Trilinear => {
                            let Some(tri) = paradyn_fluid::trilinear_cells(grid, local) else {
                                *status = ST_OUTSIDE;
                                *d = 0.0;
                                return;
                            };
                            *corners = tri.map(|(k, wgt)| (k as u32, wgt));
                            paradyn_fluid::sample_cells(fstate, &tri)
                        }
                    };
                    let vol = grid.volume(ijk[0], ijk[1], ijk[2]);
                    let bulk = gamma * smp.p;
                    let k_per_a = prm.penalty_factor * bulk * area / vol;
                    let v_f = smp.velocity;
                    let wn = (vs[0] - v_f[0]) * nn[0]
                        + (vs[1] - v_f[1]) * nn[1]
                        + (vs[2] - v_f[2]) * nn[2];
                    let law = if rho_dep {
                        prm.porosity.law(mu, smp.rho)
                    } else {
                        law0
                    };
                    let damp = prm.damping * smp.rho * (bulk / smp.rho).sqrt();
                    let (d1, p) = penalty_pressure(*d, wn, dt, k_per_a, law, damp, prm.sides);
                    let f = [p * area * nn[0], p * area * nn[1], p * area * nn[2]];
                    if !(d1.is_finite() && f.iter().all(|v| v.is_finite()) && k_per_a.is_finite()) {
                        *status = ST_NON_FINITE;
                        return;
                    }
                    *d = d1;
                    *force = f;
                    *vf = v_f;
                    *stiff = k_per_a * area;
                    *cell = grid.idx(ijk[0], ijk[1], ijk[2]) as u32;
                    *status = ST_OK;
                },
            );

        let mut rep = CouplingReport::default();
        // Structure side, in point order.
        for i in 0..n {
            match w.status[i] {
                ST_OK => {
                    let f = w.force[i];
                    loads.fx[i] += f[0];
                    loads.fy[i] += f[1];
                    loads.fz[i] += f[2];
                    for d in 0..3 {
                        rep.force_on_structure_n[d] += f[d];
                    }
                    if f != [0.0; 3] {
                        rep.active += 1;
                    }
                    let k = w.stiff[i];
                    let d = self.state.d[i];
                    rep.max_stiffness_n_per_m = rep.max_stiffness_n_per_m.max(k);
                    rep.penalty_energy_j += 0.5 * k * d * d;
                    let fa = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / pts.areas[i];
                    rep.max_pressure_pa = rep.max_pressure_pa.max(fa);
                    rep.max_penetration_m = rep.max_penetration_m.max(self.state.d[i].abs());
                }
                ST_OUTSIDE => rep.outside += 1,
                ST_NON_FINITE => {
                    rep.non_finite += 1;
                    rep.first_non_finite.get_or_insert(i);
                }
                _ => {}
            }
        }
        if prm.deposit == Deposit::Trilinear {
            // Fluid side: each point's reaction with the sampling weights, in point order.
            let src = fluid.sources_mut();
            for i in 0..n {
                if w.status[i] != ST_OK || w.force[i] == [0.0; 3] {
                    continue;
                }
                let f = w.force[i];
                let v = w.vf[i];
                for (c, wgt) in w.corners[i] {
                    if wgt != 0.0 {
                        src.add_force(c as usize, [-wgt * f[0], -wgt * f[1], -wgt * f[2]], v);
                    }
                }
                for d in 0..3 {
                    rep.force_on_fluid_n[d] -= f[d];
                }
                rep.power_to_fluid_w -= f[0] * v[0] + f[1] * v[1] + f[2] * v[2];
            }
            return rep;
        }
        // Fluid side: bin by cell, then deposit in (cell, point) order.
        w.order.clear();
        w.order.extend(
            (0..n as u32)
                .filter(|&i| w.status[i as usize] == ST_OK && w.force[i as usize] != [0.0; 3]),
        );
        let cell = &w.cell;
        w.order.sort_unstable_by_key(|&i| (cell[i as usize], i));
        let src = fluid.sources_mut();
        for &i in &w.order {
            let i = i as usize;
            let f = w.force[i];
            let ff = [-f[0], -f[1], -f[2]];
            let v = w.vf[i];
            src.add_force(w.cell[i] as usize, ff, v);
            for d in 0..3 {
                rep.force_on_fluid_n[d] += ff[d];
            }
            rep.power_to_fluid_w += ff[0] * v[0] + ff[1] * v[1] + ff[2] * v[2];
        }
        rep
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 2000,
            rng_seed: proptest::test_runner::RngSeed::Fixed(20_261_213),
            ..ProptestConfig::default()
        })]

        /// Leakage only relaxes the penalty: same sign as the trial pressure, never larger, and
        /// the penetration stays consistent with the pressure.
        #[test]
        fn leakage_relaxes_but_never_reverses(
            d0 in -1e-2f64..1e-2,
            w in -50.0f64..50.0,
            dt in 1e-6f64..1e-2,
            k_per_a in 1e2f64..1e7,
            a in 0.0f64..1e4,
            b in 0.0f64..1e2,
            both in any::<bool>(),
        ) {
            let sides = if both { Sides::Both } else { Sides::Inner };
            let law = Law { a, b: b + 1e-12 };
            let (d_imp, p_imp) = penalty_pressure(d0, w, dt, k_per_a, None, 0.0, sides);
            let (d1, p) = penalty_pressure(d0, w, dt, k_per_a, Some(law), 0.0, sides);
            prop_assert!(p.abs() <= p_imp.abs() * (1.0 + 1e-12));
            prop_assert!(p * p_imp >= 0.0);
            prop_assert!(d1.abs() <= d_imp.abs() * (1.0 + 1e-12) + 1e-300);
            prop_assert!((d1 + p / k_per_a).abs() <= 1e-12 * d1.abs().max(1e-300));
            if sides == Sides::Inner {
                prop_assert!(p >= 0.0 && d1 <= 0.0);
            }
            // The pressure is the fabric's own at the seepage velocity of the leaked motion.
            let u = (d1 - d0) / dt - w;
            let err_u = 1e-15 * ((d0.abs() + d1.abs()) / dt + w.abs());
            let tol = 1e-9 * p.abs() + (a + 2.0 * b * u.abs()) * 10.0 * err_u;
            prop_assert!((law.pressure_jump(u) - p).abs() <= tol || p == 0.0);
        }
    }
}
