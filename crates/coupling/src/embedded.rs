//! Embedded (sharp-interface) coupling: the membrane blocks the fluid faces it crosses.
//!
//! # Why
//! The penalty coupling ([`crate::penalty`]) acts on whole cells: every cell a membrane node
//! touches is driven to the seepage velocity, so a flat disc behaves as if it were about 1.7
//! cells wider in radius (docs/fsi.md) and the DGB's gap and vent, one or two cells wide,
//! are mostly closed. Here the membrane is a sharp interface between the cells on its two
//! sides, as in the FIVER family of embedded-boundary methods (Farhat, Wang, Huang, Avery;
//! used for the MSL disk-gap-band): only the faces whose dual edge it crosses are blocked.
//!
//! # Which faces
//! For each axis `d`, the dual edges are the segments between neighbouring cell centres along
//! `d`. A triangle crosses one when the edge's line (fixed transverse centre coordinates)
//! passes through the triangle's projection on the transverse plane and the crossing point
//! lies between the two centres (half-open: `c_i <= s < c_{i+1}`). The point-in-triangle test
//! uses edge functions evaluated on each mesh edge in a canonical vertex order (lower node
//! index first), so the two triangles sharing an edge compute bit-identical values of
//! opposite sense, and a point exactly on the edge goes to exactly one of them (the one on
//! the positive side): a closed surface is crossed exactly once per passage and does not
//! leak. Several crossings of one dual edge (folds, two layers within a cell) block the face
//! once, with the layers' pressure-jump laws in series.
//!
//! # The fabric's porosity
//! The fabric's law `dp = a v_n + b v_n |v_n|` ([`crate::porosity`]) is per area of fabric
//! with `v_n` the normal seepage velocity. A membrane of normal `n` crosses faces of every
//! axis, `|n_d|` of its area per area of `d`-faces. Giving every crossed face the velocity
//! `u = v_n / L1`, `L1 = |n_x| + |n_y| + |n_z|`, makes the volume flux through the blocked faces
//! equal to `v_n` times the fabric's area for a plane membrane of any orientation, so the face
//! law is `dp = a L1 u + b L1^2 u |u|`: independent of the cell size and exact for a membrane
//! normal to an axis.
//!
//! # Loads
//! Each blocked face gives the structure `A (p_L* - p_R*) e_d` (the two sides' wall
//! pressures, [`paradyn_fluid::walls`]); the fluid loses exactly that momentum. The force
//! goes to the crossing triangles (shared equally between layers) and to their nodes with the
//! crossing's barycentric weights. The face's piston is the grid's velocity `w` plus the
//! membrane's normal velocity relative to the grid, projected on the axis,
//! `u_w = w_d + n_d (n . (v - w))` (`n` the triangle's unit normal): a membrane sliding along
//! itself relative to the grid pumps nothing (with `u_w = v_d` the staircase faces of an
//! oblique membrane in tangential motion compress on one axis and rarefy on the other,
//! without bound for a cell between two walls). The power balance is then exact over a
//! plane membrane (`sum_d A |n_d| dp n_d^2 = dp A`) rather than per face. The acoustic stiffness of the air, `-d dp/du_w` per face, goes to the nodes as an
//! implicit normal damping ([`paradyn_canopy::Loads::damping`]) about the velocity the face
//! saw: the loads are lagged by one fluid step and an explicit `Z A` on a fabric node of
//! areal mass `m / A` is unstable once `2 Z dt > m / A` (about 0.05 kg/m^2 against
//! `rho c = 420` kg/m^2 s: any fluid step above 0.1 ms).
//!
//! # Cells swept by the membrane
//! When the membrane moves across a cell centre, the blocked face on that dual-edge line
//! moves from one side of the cell to the other and the cell changes side with the state it
//! had ([`SweptCells::Keep`], the default): the other side's air, which then belongs to
//! this side (a pulse where the sides' pressures differ: a loaded fin rolling through the
//! grid; a leak for a closed body moving through the grid). The wall fluxes carry no mass through an impermeable face (the face does not move; the
//! wall's transport is in the choice of blocked faces), so while the wall sits on a face the
//! cell ahead of it is drained (the air moves on, none comes through the face) and the cell
//! behind fills up (the air follows, none leaves): after a cell of travel the swept cell
//! holds what is left of the other side's air and its new neighbour the air that should
//! have filled it. [`SweptCells::Refill`] puts each back where it belongs: the swept cell's
//! content goes to the cell across the new wall on its old side, and the swept cell shares
//! its new neighbour's content with it (both at the pair's mean density, volume-weighted).
//! Every move is between cells of one side, so each side's mass, momentum and energy are
//! conserved exactly (tested: a pressurised sphere moving through the grid holds its air to
//! round-off, where kept cells leak 6 % over four cells of travel; the loads' momentum
//! balance stays exact). But the moves are whole cells at once: where the other side's air
//! was not drained (a surface in a cross flow, whose stream refills the cell ahead of it),
//! the cell across the new wall doubles its content and the new pair halves theirs, a
//! pressure pulse of the order of the pressure itself where keeping the cell leaves one of
//! the order of the jump across the surface. Measured: inside the moving sphere the pressure
//! scatters by 5.9 kPa (0.9 kPa kept); on the finned payload rolling at 20 rad/s the rolling
//! moment's scatter grows from 0.16 to 12 in C_l. Hence `Keep` by default and `Refill` only
//! for a closed body moving through the grid whose enclosed air matters more than the
//! local smoothness. A cell is
//! swept when a face blocked now was open in the previous [`Embedded::block`] and the face
//! next to it along the same line, blocked then, is open now (the membrane moved one cell
//! along that axis); a cell found on several axes is refilled once, from the first.
//!
//! # Determinism
//! Triangles are rasterised in parallel, each into its own list; the lists are concatenated
//! in triangle order and the crossings sorted by (face, triangle), unique keys: the walls
//! and loads do not depend on the thread count.

use paradyn_canopy::Loads;
use paradyn_fluid::{Fluid, Grid, Wall};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::porosity::Law;
use crate::Points;

/// One triangle crossing one dual edge.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Crossing {
    axis: u8,
    left: [u32; 3],
    tri: u32,
    lam: [f64; 3],
    /// The triangle's unit normal.
    n: [f64; 3],
}

impl Crossing {
    /// The blocked face as a sort key: axis, then the left cell in flat-index order.
    fn face(&self) -> (u8, u32, u32, u32) {
        (self.axis, self.left[2], self.left[1], self.left[0])
    }

    /// `|n_x| + |n_y| + |n_z|` of the triangle.
    fn l1(&self) -> f64 {
        self.n[0].abs() + self.n[1].abs() + self.n[2].abs()
    }
}

/// What happens to a cell whose centre the membrane crossed since the last
/// [`Embedded::block`] (see the module docs, "Cells swept by the membrane").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweptCells {
    /// The default: the cell keeps its state (the other side's air).
    #[default]
    Keep,
    /// The swept cell's content goes back to its old side and it shares its new neighbour's:
    /// each side keeps its mass, momentum and energy (with local pulses, see the module docs).
    Refill,
}

/// A blocked face as a sort key: axis, then its left cell (k, j, i).
pub type FaceKey = (u8, u32, u32, u32);

/// The cells swept between the faces blocked before (`prev`) and now (`now`, both sorted):
/// `(swept, new, old)` flat indices: the swept cell, its neighbour along the sweep on its new
/// side and the one across the new wall on its old side; one entry per swept cell, from the
/// first axis that found it.
fn swept_cells(grid: &Grid, prev: &[FaceKey], now: &[FaceKey]) -> Vec<[usize; 3]> {
    let dims = grid.dims();
    let has = |v: &[FaceKey], f: FaceKey| v.binary_search(&f).is_ok();
    let cell = |l: [u32; 3]| grid.idx(l[0] as usize, l[1] as usize, l[2] as usize);
    let mut out: Vec<[usize; 3]> = Vec::new();
    for &f in now {
        if has(prev, f) {
            continue;
        }
        let d = f.0 as usize;
        let left = [f.3, f.2, f.1];
        let key = |l: [u32; 3]| (f.0, l[2], l[1], l[0]);
        let at = |i: u32| {
            let mut l = left;
            l[d] = i;
            l
        };
        let i = left[d];
        // Moved up along d: the wall was between i - 1 and i, now between i and i + 1; cell
        // i is swept to the lower side, where i - 1 is.
        if i >= 1 && has(prev, key(at(i - 1))) && !has(now, key(at(i - 1))) {
            out.push([cell(left), cell(at(i - 1)), cell(at(i + 1))]);
        } else if (i as usize) + 2 < dims[d]
            && has(prev, key(at(i + 1)))
            && !has(now, key(at(i + 1)))
        {
            // Moved down: from between i + 1 and i + 2 to between i and i + 1; cell i + 1 is
            // swept to the upper side, where i + 2 is.
            out.push([cell(at(i + 1)), cell(at(i + 2)), cell(left)]);
        }
    }
    // Stable: the first axis that found a cell wins.
    out.sort_by_key(|x| x[0]);
    out.dedup_by_key(|x| x[0]);
    out
}

/// What one embedded coupling call did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EmbeddedReport {
    /// Blocked faces.
    pub walls: usize,
    /// Triangle crossings (a face crossed by two layers counts two).
    pub crossings: usize,
    /// Triangles with a non-finite node (skipped).
    pub non_finite: usize,
    /// Total force on the structure, N.
    pub force_on_structure_n: [f64; 3],
    /// Largest pressure jump across a wall face, Pa.
    pub max_pressure_jump_pa: f64,
    /// Largest seepage speed through a wall face, m/s.
    pub max_seepage_mps: f64,
    /// Cells refilled by the last block ([`SweptCells::Refill`]).
    #[serde(default)]
    pub refilled: usize,
}

/// The embedded coupling: the crossings of the last [`Embedded::block`] and workspace.
#[derive(Debug, Clone, Default)]
pub struct Embedded {
    law: Option<Law>,
    crossings: Vec<Crossing>,
    /// Per wall: range into `crossings`.
    groups: Vec<(u32, u32)>,
    walls: Vec<Wall>,
    per_tri: Vec<Vec<Crossing>>,
    report: EmbeddedReport,
    /// The walls' resistance as a fraction of the fabric's, while a hand-over from another
    /// coupling ramps them in ([`Embedded::set_ramp`]); none: the fabric's own.
    ramp: Option<f64>,
    /// Swept cells' treatment.
    swept: SweptCells,
    /// The faces blocked by the last block, sorted (for [`SweptCells::Refill`]).
    prev_faces: Vec<FaceKey>,
    /// Workspace for the next block's faces.
    next_faces: Vec<FaceKey>,
}

/// Canonical edge function of the edge `(p, q)` (`p` the lower node index) at `c`, in the
/// transverse coordinates.
#[inline]
fn edge_fn(p: [f64; 2], q: [f64; 2], c: [f64; 2]) -> f64 {
    (q[0] - p[0]) * (c[1] - p[1]) - (q[1] - p[1]) * (c[0] - p[0])
}

/// Indices `i` with `lo <= centres[i] <= hi`.
fn centre_range(centres: &[f64], lo: f64, hi: f64) -> std::ops::Range<usize> {
    let a = centres.partition_point(|&c| c < lo);
    let b = centres.partition_point(|&c| c <= hi);
    a..b.max(a)
}

/// Every crossing of triangle `t` (nodes `ids`, local positions `x`) with the dual edges.
fn rasterise(grid: &Grid, t: u32, ids: [u32; 3], x: [[f64; 3]; 3], out: &mut Vec<Crossing>) {
    out.clear();
    let cr = paradyn_canopy::triangle_cross(x);
    let len = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
    if !(len > 0.0) {
        return;
    }
    let nrm = cr.map(|c| c / len);
    let dims = grid.dims();
    for d in 0..3 {
        let (a1, a2) = ((d + 1) % 3, (d + 2) % 3);
        let pr = x.map(|p| [p[a1], p[a2]]);
        // Edges opposite each vertex, canonical order.
        let mut ef = [([0.0; 2], [0.0; 2], 0.0f64); 3];
        let mut degenerate = false;
        for v in 0..3 {
            let (i, j) = ((v + 1) % 3, (v + 2) % 3);
            let (p, q) = if ids[i] < ids[j] {
                (pr[i], pr[j])
            } else {
                (pr[j], pr[i])
            };
            let ev = edge_fn(p, q, pr[v]);
            if ev == 0.0 || !ev.is_finite() {
                degenerate = true;
            }
            ef[v] = (p, q, ev);
        }
        if degenerate {
            continue;
        }
        let (lo1, hi1) = (
            pr.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min),
            pr.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max),
        );
        let (lo2, hi2) = (
            pr.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min),
            pr.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max),
        );
        let c1 = &grid.axes[a1].centres;
        let c2 = &grid.axes[a2].centres;
        let cd = &grid.axes[d].centres;
        for j in centre_range(c1, lo1, hi1) {
            for k in centre_range(c2, lo2, hi2) {
                let c = [c1[j], c2[k]];
                let mut lam = [0.0; 3];
                let mut inside = true;
                for v in 0..3 {
                    let (p, q, ev) = ef[v];
                    let e = edge_fn(p, q, c);
                    let ok = if e == 0.0 {
                        ev > 0.0
                    } else {
                        (e > 0.0) == (ev > 0.0)
                    };
                    if !ok {
                        inside = false;
                        break;
                    }
                    lam[v] = e / ev;
                }
                if !inside {
                    continue;
                }
                let sum = lam[0] + lam[1] + lam[2];
                let lam = lam.map(|l| l / sum);
                let s = lam[0] * x[0][d] + lam[1] * x[1][d] + lam[2] * x[2][d];
                // Dual edge between centres i and i + 1 with c_i <= s < c_{i+1}.
                let ip = cd.partition_point(|&c| c <= s);
                if ip == 0 || ip >= dims[d] {
                    continue;
                }
                let i = ip - 1;
                let mut left = [0u32; 3];
                left[d] = i as u32;
                left[a1] = j as u32;
                left[a2] = k as u32;
                out.push(Crossing {
                    axis: d as u8,
                    left,
                    tri: t,
                    lam,
                    n: nrm,
                });
            }
        }
    }
}

impl Embedded {
    /// An embedded coupling for a fabric of law `law` (`None`: impermeable).
    pub fn new(law: Option<Law>) -> Self {
        Self {
            law,
            ..Self::default()
        }
    }

    /// Ramp the walls in: from the next [`Embedded::block`] their pressure-jump law is the
    /// fabric's times `s` in (0, 1] (an impermeable fabric's walls get `a = Z s / (1 - s)`, `Z`
    /// the ambient air's acoustic impedance, `b = 0`), so the flow through the faces the
    /// membrane crosses is stopped over the ramp instead of in one step (which sends a
    /// pressure pulse `rho c u` through the air); `None` (or `s >= 1`): the fabric's own law.
    pub fn set_ramp(&mut self, s: Option<f64>) {
        self.ramp = s.filter(|&s| s < 1.0).map(|s| s.max(1e-6));
    }

    /// An embedded coupling for a fabric of law `law` (`None`: impermeable) treating the
    /// cells the membrane sweeps as `swept` says.
    pub fn with_swept_cells(law: Option<Law>, swept: SweptCells) -> Self {
        let mut e = Self::new(law);
        e.set_swept_cells(swept);
        e
    }

    /// How cells swept by the membrane are treated from the next [`Embedded::block`] on.
    pub fn set_swept_cells(&mut self, s: SweptCells) {
        self.swept = s;
        self.prev_faces.clear();
    }

    /// The faces blocked by the last [`Embedded::block`] (sorted; kept only with
    /// [`SweptCells::Refill`]): part of a coupled run's dynamic state, since the next block
    /// finds the swept cells against them.
    pub fn blocked_faces(&self) -> &[FaceKey] {
        &self.prev_faces
    }

    /// Continue from [`Embedded::blocked_faces`] of a checkpoint.
    pub fn set_blocked_faces(&mut self, faces: Vec<FaceKey>) {
        self.prev_faces = faces;
    }

    /// The fabric law.
    pub fn law(&self) -> Option<Law> {
        self.law
    }

    /// The report of the last calls.
    pub fn report(&self) -> EmbeddedReport {
        self.report
    }

    /// Find the faces the membrane `triangles` of `pts` (world positions and velocities)
    /// crosses and block them in `fluid` for its next step(s), which moves at
    /// `grid_velocity` (m/s, world).
    pub fn block(
        &mut self,
        fluid: &mut Fluid,
        triangles: &[[u32; 3]],
        pts: &Points<'_>,
        grid_velocity: [f64; 3],
    ) {
        let w = grid_velocity;
        let grid = fluid.grid();
        let o = fluid.state().origin_m;
        let ramp = self.ramp.unwrap_or(1.0);
        // The impermeable wall's resistance while it ramps in.
        let z_ramp = self.ramp.map(|s| {
            let amb = fluid.ambient();
            let c = (fluid.params().gamma * amb.p / amb.rho).sqrt();
            amb.rho * c * s / (1.0 - s)
        });
        if self.per_tri.len() != triangles.len() {
            self.per_tri = vec![Vec::new(); triangles.len()];
        }
        let nf: usize = self
            .per_tri
            .par_iter_mut()
            .enumerate()
            .map(|(t, out)| {
                let ids = triangles[t];
                let x = ids.map(|i| {
                    let i = i as usize;
                    [pts.x[i] - o[0], pts.y[i] - o[1], pts.z[i] - o[2]]
                });
                if !x.iter().flatten().all(|v| v.is_finite()) {
                    out.clear();
                    return 1;
                }
                rasterise(grid, t as u32, ids, x, out);
                0
            })
            .sum();
        self.crossings.clear();
        for l in &self.per_tri {
            self.crossings.extend_from_slice(l);
        }
        self.crossings.sort_unstable_by_key(|c| (c.face(), c.tri));
        self.groups.clear();
        self.walls.clear();
        let mut s = 0;
        while s < self.crossings.len() {
            let mut e = s + 1;
            while e < self.crossings.len() && self.crossings[e].face() == self.crossings[s].face() {
                e += 1;
            }
            let c0 = self.crossings[s];
            let d = c0.axis as usize;
            let (mut a, mut b, mut vel) = (0.0, 0.0, 0.0);
            for c in &self.crossings[s..e] {
                let ids = triangles[c.tri as usize];
                // The face's piston: the grid's velocity plus the membrane's normal velocity
                // relative to the grid, along e_d (tangential motion pumps nothing).
                let vn: f64 = (0..3)
                    .map(|m| {
                        let i = ids[m] as usize;
                        c.lam[m]
                            * ((pts.vx[i] - w[0]) * c.n[0]
                                + (pts.vy[i] - w[1]) * c.n[1]
                                + (pts.vz[i] - w[2]) * c.n[2])
                    })
                    .sum();
                vel += w[d] + vn * c.n[d];
                if let Some(l) = self.law {
                    let l1 = c.l1();
                    a += ramp * l.a * l1;
                    b += ramp * l.b * l1 * l1;
                }
            }
            let k = (e - s) as f64;
            let a = match (self.law, z_ramp) {
                (Some(_), _) => a,
                (None, Some(z)) => k * z,
                (None, None) => f64::INFINITY,
            };
            self.walls.push(Wall {
                axis: c0.axis,
                left: c0.left,
                velocity: vel / k,
                a,
                b,
            });
            self.groups.push((s as u32, e as u32));
            s = e;
        }
        let mut refilled = 0;
        if self.swept == SweptCells::Refill {
            // The walls are in face order (the crossings were sorted by face).
            let mut now = std::mem::take(&mut self.next_faces);
            now.clear();
            now.extend(
                self.walls
                    .iter()
                    .map(|w| (w.axis, w.left[2], w.left[1], w.left[0])),
            );
            if !self.prev_faces.is_empty() {
                let grid = fluid.grid();
                let vol = |c: usize| {
                    let [i, j, k] = grid.ijk(c);
                    grid.volume(i, j, k)
                };
                let moves: Vec<([usize; 3], [f64; 3])> = swept_cells(grid, &self.prev_faces, &now)
                    .into_iter()
                    .map(|m| (m, m.map(vol)))
                    .collect();
                refilled = moves.len();
                let st = fluid.state_mut();
                // One cell after another (in cell order: deterministic); each move conserves
                // mass, momentum and energy on each side.
                for &([c, new, old], [vc, vn, vo]) in &moves {
                    for uv in st.u.iter_mut() {
                        uv[old] += uv[c] * vc / vo;
                        let shared = uv[new] * vn / (vn + vc);
                        uv[new] = shared;
                        uv[c] = shared;
                    }
                }
            }
            // The old list becomes the next call's buffer.
            self.next_faces = std::mem::replace(&mut self.prev_faces, now);
        }
        // Only interior faces are rasterised (crossings beyond the outer centres are skipped).
        let dropped = fluid.set_walls(&self.walls);
        assert_eq!(
            dropped, 0,
            "the rasteriser produced a wall on the box's boundary"
        );
        self.report = EmbeddedReport {
            walls: self.walls.len(),
            crossings: self.crossings.len(),
            non_finite: nf,
            refilled,
            ..EmbeddedReport::default()
        };
    }

    /// After the fluid step: **add** the walls' forces to `loads.fx/fy/fz` and their
    /// acoustic stiffness to `loads.damping` (sized here) along the node normals of `pts`,
    /// about each node's current normal velocity. Returns the report.
    pub fn loads(
        &mut self,
        fluid: &Fluid,
        triangles: &[[u32; 3]],
        pts: &Points<'_>,
        loads: &mut Loads,
    ) -> EmbeddedReport {
        let n = pts.len();
        loads.enable_damping(n);
        let fluxes = fluid.wall_fluxes();
        // Every wall was kept ([`Embedded::block`]), in order.
        debug_assert_eq!(fluxes.len(), self.walls.len());
        let mut rep = self.report;
        rep.force_on_structure_n = [0.0; 3];
        for ((g, w), &f) in self.groups.iter().zip(&self.walls).zip(fluxes) {
            let d = w.axis as usize;
            let dp = f.p_left - f.p_right;
            rep.max_pressure_jump_pa = rep.max_pressure_jump_pa.max(dp.abs());
            rep.max_seepage_mps = rep.max_seepage_mps.max(f.seepage.abs());
            let (s, e) = (g.0 as usize, g.1 as usize);
            let share = 1.0 / (e - s) as f64;
            let force = f.area * dp * share;
            let damp = f.area * f.impedance * share;
            rep.force_on_structure_n[d] += f.area * dp;
            for c in &self.crossings[s..e] {
                let ids = triangles[c.tri as usize];
                for m in 0..3 {
                    let i = ids[m] as usize;
                    let fm = c.lam[m] * force;
                    match d {
                        0 => loads.fx[i] += fm,
                        1 => loads.fy[i] += fm,
                        _ => loads.fz[i] += fm,
                    }
                    loads.damping[i] += c.lam[m] * damp * c.n[d] * c.n[d];
                }
            }
        }
        for i in 0..n {
            let nn = pts.normals[i];
            loads.damping_normal[i] = nn;
            loads.damping_velocity[i] = nn[0] * pts.vx[i] + nn[1] * pts.vy[i] + nn[2] * pts.vz[i];
        }
        self.report = rep;
        rep
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use paradyn_fluid::{Cells, Params};

    fn grid(n: usize) -> Grid {
        let p = Params {
            cells: Cells::Each([n, n, n]),
            length_m: Some([1.0; 3]),
            lower_m: Some([-0.5; 3]),
            ..Params::default()
        };
        Grid::new(&p).unwrap()
    }

    /// Two triangles of a square sharing a diagonal that passes exactly through cell
    /// centres: every dual edge under the square is crossed exactly once.
    #[test]
    fn shared_edges_are_crossed_once() {
        let g = grid(8);
        // Square z = 0.01 covering x, y in [-0.5, 0.5], diagonal through centres (x = y).
        let p = [
            [-0.5, -0.5, 0.01],
            [0.5, -0.5, 0.01],
            [0.5, 0.5, 0.01],
            [-0.5, 0.5, 0.01],
        ];
        let tris = [[0u32, 1, 2], [0u32, 2, 3]];
        let mut all = Vec::new();
        let mut out = Vec::new();
        for (t, ids) in tris.iter().enumerate() {
            rasterise(&g, t as u32, *ids, ids.map(|i| p[i as usize]), &mut out);
            all.extend_from_slice(&out);
        }
        let z: Vec<_> = all.iter().filter(|c| c.axis == 2).collect();
        assert_eq!(z.len(), 64, "each of the 8 x 8 z dual edges once");
        let mut keys: Vec<_> = z.iter().map(|c| c.face()).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), 64);
        assert!(z.iter().all(|c| c.left[2] == 3));
    }
}
