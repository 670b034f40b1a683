//! Embedded walls: interior grid faces blocked by a membrane, each side with its own flux.
//!
//! The coupling (paradyn-coupling's embedded method) finds the faces whose dual edge (the
//! segment between the two cell centres) a membrane triangle crosses and hands them to
//! [`crate::Fluid::set_walls`] as [`Wall`]s. In the next steps such a face carries no
//! Riemann flux (the fused kernel multiplies its flux by zero, and the slopes along that
//! axis of the two cells beside it are zeroed so that no reconstruction reaches across the
//! membrane). After the flux update each side gets its own flux against the moving wall
//! (the fluid-structure Riemann problem of the FIVER family, Farhat et al.), computed from
//! the cells' states at the start of the step (first order at the wall):
//!
//! - the membrane moves at `u_w` along the face normal `e_d` and lets the air through at the
//!   seepage velocity `u` (relative to the membrane, along `+e_d`), so each side sees a piston
//!   at `u_w + u`: `p_L* = P(W_L, u_L - u_w - u)` and `p_R* = P(W_R, u_w + u - u_R)`, with
//!   `P(W, du)` the exact one-sided piston pressure (a shock for `du > 0`, an isentropic
//!   rarefaction for `du < 0`, see [`piston_pressure`]);
//! - `u` solves `p_L* - p_R* = a u + b u |u|` (the fabric's pressure jump; `a = inf` is an
//!   impermeable wall, `u = 0`): the left side is decreasing and the right increasing in `u`,
//!   so the root is unique; safeguarded Newton on a bracket;
//! - fluxes through the face (the grid face does not move relative to the wall: the wall's
//!   transport is in the choice of blocked faces, not in the flux), with `up` the upwind
//!   cell of `u`: mass `rho_up u`, momentum `rho_up u v_up + p_side* e_d`, energy
//!   `u (E_up + p_up*) + p_side* u_w`. Mass and the advected parts are the same on both
//!   sides (mass is conserved exactly); the fluid loses the momentum `dt A (p_L* - p_R*) e_d`
//!   and the energy `dt A (p_L* - p_R*) u_w`, exactly what the membrane gains (its force and
//!   power); the fabric's dissipation `dp u` stays in the air as heat.
//!
//! [`WallFlux::impedance`] is `-d(p_L* - p_R*)/du_w`, the acoustic stiffness of the air on
//! the membrane (`(Z_L + Z_R) a' / (Z_L + Z_R + a')` with `Z = dP/d(du)`, `a'` the fabric's
//! slope): the coupling treats that part of the load implicitly in the structure (an
//! explicit treatment is unstable for light fabric, the added-mass instability).

use crate::grid::{Grid, NGHOST};
use crate::{IDN, IEN, NVAR};

/// One blocked interior face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Face normal axis, 0..3.
    pub axis: u8,
    /// The cell below the face along `axis` (interior `i, j, k`; the cell above is `+1` along
    /// `axis`, and must be interior too).
    pub left: [u32; 3],
    /// The membrane's velocity along `+e_axis` (inertial), m/s.
    pub velocity: f64,
    /// Linear coefficient of the pressure jump, `dp = a u + b u |u|` (Pa s/m); `f64::INFINITY`
    /// for an impermeable wall.
    pub a: f64,
    /// Quadratic coefficient (Pa s^2/m^2).
    pub b: f64,
}

/// What one wall face did in the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WallFlux {
    /// Pressure on the wall from the cell below, Pa.
    pub p_left: f64,
    /// Pressure on the wall from the cell above, Pa.
    pub p_right: f64,
    /// Seepage velocity relative to the wall along `+e_axis`, m/s.
    pub seepage: f64,
    /// `-d(p_left - p_right)/d(velocity)`, Pa s/m (>= 0).
    pub impedance: f64,
    /// Face area, m^2.
    pub area: f64,
}

/// The wall set and its masks (padded layout).
#[derive(Debug, Default)]
pub(crate) struct Walls {
    pub list: Vec<Wall>,
    pub out: Vec<WallFlux>,
    /// Per axis: 1 where the face above the padded cell is open, 0 where blocked.
    pub open: [Vec<f64>; 3],
    /// Per axis: 1 where the cell's slope along the axis is kept, 0 beside a wall.
    pub keep: [Vec<f64>; 3],
    /// (axis, padded index) of every mask entry set to 0, to reset them.
    touched: Vec<(u8, usize)>,
}

impl Walls {
    /// Replace the wall set. Walls whose cells are not both interior are dropped (counted).
    pub fn set(&mut self, grid: &Grid, walls: &[Wall]) -> usize {
        let np = grid.n_padded();
        for d in 0..3 {
            if self.open[d].len() != np {
                self.open[d] = vec![1.0; np];
                self.keep[d] = vec![1.0; np];
            }
        }
        for &(d, p) in &self.touched {
            self.open[d as usize][p] = 1.0;
            self.keep[d as usize][p] = 1.0;
        }
        self.touched.clear();
        self.list.clear();
        let dims = grid.dims();
        let mut dropped = 0;
        for w in walls {
            let d = w.axis as usize;
            let ok = d < 3
                && (0..3).all(|e| (w.left[e] as usize) < dims[e])
                && (w.left[d] as usize) + 1 < dims[d];
            if !ok {
                dropped += 1;
                continue;
            }
            let [i, j, k] = w.left.map(|v| v as isize);
            let p = grid.pidx(i, j, k);
            let pr = p + stride(grid, d);
            self.open[d][p] = 0.0;
            self.keep[d][p] = 0.0;
            self.keep[d][pr] = 0.0;
            self.touched.push((d as u8, p));
            self.touched.push((d as u8, pr));
            self.list.push(*w);
        }
        self.out.clear();
        self.out.resize(self.list.len(), WallFlux::default());
        dropped
    }

    pub fn active(&self) -> bool {
        !self.list.is_empty()
    }

    /// Apply every wall's two one-sided fluxes over `dt` to the interior state `u`, from the
    /// padded primitives `wp` of the start of the step, in list order (deterministic).
    pub fn apply(
        &mut self,
        grid: &Grid,
        gamma: f64,
        dt: f64,
        wp: &[Vec<f64>; NVAR],
        u: &mut [Vec<f64>; NVAR],
    ) {
        for (n, w) in self.list.iter().enumerate() {
            let d = w.axis as usize;
            let [i, j, k] = w.left.map(|v| v as usize);
            let pl = grid.pidx(i as isize, j as isize, k as isize);
            let pr = pl + stride(grid, d);
            let prim = |p: usize| -> [f64; NVAR] { std::array::from_fn(|v| wp[v][p]) };
            let (ql, qr) = (prim(pl), prim(pr));
            let fl = wall_flux(gamma, d, &ql, &qr, w.velocity, w.a, w.b);
            let mut ijk_r = [i, j, k];
            ijk_r[d] += 1;
            let cl = grid.idx(i, j, k);
            let cr = grid.idx(ijk_r[0], ijk_r[1], ijk_r[2]);
            let idl = grid.axes[d].inv_dx_padded[w.left[d] as usize + NGHOST];
            let idr = grid.axes[d].inv_dx_padded[w.left[d] as usize + 1 + NGHOST];
            for v in 0..NVAR {
                u[v][cl] -= dt * idl * fl.left[v];
                u[v][cr] += dt * idr * fl.right[v];
            }
            let mut area = 1.0;
            for e in 0..3 {
                if e != d {
                    area *= grid.axes[e].widths[w.left[e] as usize];
                }
            }
            self.out[n] = WallFlux {
                p_left: fl.p_left,
                p_right: fl.p_right,
                seepage: fl.u,
                impedance: fl.impedance,
                area,
            };
        }
    }
}

fn stride(grid: &Grid, d: usize) -> usize {
    let [px, py, _] = grid.padded_dims();
    [1, px, px * py][d]
}

/// The exact pressure behind a piston pushed into a gas at rest relative to it with speed
/// `du` (positive: compression, a shock; negative: an isentropic rarefaction, zero at
/// vacuum), and its derivative `dP/d(du)` (the impedance, `rho c` at `du = 0`).
pub fn piston_pressure(gamma: f64, rho: f64, p: f64, du: f64) -> (f64, f64) {
    let c = (gamma * p / rho).sqrt();
    if du > 0.0 {
        let a = 2.0 / ((gamma + 1.0) * rho);
        let bb = (gamma - 1.0) / (gamma + 1.0) * p;
        // du = (p* - p) sqrt(a / (p* + bb)):  a x^2 - du^2 x - du^2 (p + bb) = 0, x = p* - p.
        let d2 = du * du;
        let x = (d2 + (d2 * d2 + 4.0 * a * d2 * (p + bb)).sqrt()) / (2.0 * a);
        let dx = 2.0 * du * (x + p + bb) / (2.0 * a * x - d2);
        (p + x, dx)
    } else {
        let e = 1.0 + 0.5 * (gamma - 1.0) * du / c;
        if e <= 0.0 {
            return (0.0, 0.0);
        }
        let ps = p * e.powf(2.0 * gamma / (gamma - 1.0));
        let dps = gamma * p / c * e.powf((gamma + 1.0) / (gamma - 1.0));
        (ps, dps)
    }
}

/// The two sides' fluxes (global variable order) and the wall data.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SideFluxes {
    pub left: [f64; NVAR],
    pub right: [f64; NVAR],
    pub p_left: f64,
    pub p_right: f64,
    pub u: f64,
    pub impedance: f64,
}

/// Fluxes through a wall face normal to `d` between the primitive states `ql` (below) and
/// `qr` (above), the wall moving at `uw`, fabric `dp = a u + b u|u|` (`a = inf`:
/// impermeable). See the module docs.
pub(crate) fn wall_flux(
    gamma: f64,
    d: usize,
    ql: &[f64; NVAR],
    qr: &[f64; NVAR],
    uw: f64,
    a: f64,
    b: f64,
) -> SideFluxes {
    let (ul, ur) = (ql[1 + d], qr[1 + d]);
    let sides = |u: f64| {
        let (pl, zl) = piston_pressure(gamma, ql[IDN], ql[IEN], ul - uw - u);
        let (pr, zr) = piston_pressure(gamma, qr[IDN], qr[IEN], uw + u - ur);
        (pl, pr, zl, zr)
    };
    let impermeable = !a.is_finite();
    let u = if impermeable {
        0.0
    } else {
        // g(u) = p_L*(u) - p_R*(u) - a u - b u|u|, strictly decreasing.
        let g = |u: f64| {
            let (pl, pr, zl, zr) = sides(u);
            (
                pl - pr - a * u - b * u * u.abs(),
                -(zl + zr) - a - 2.0 * b * u.abs(),
            )
        };
        let (g0, _) = g(0.0);
        if g0 == 0.0 || !g0.is_finite() {
            0.0
        } else {
            // Bracket: expand from 0 in the root's direction.
            let dir = g0.signum();
            let mut lo = 0.0;
            let mut step = (g0.abs() / (a.max(1e-300) + (ql[IDN] + qr[IDN]) * 340.0)).max(1e-6);
            let mut hi = dir * step;
            let mut it = 0;
            while g(hi).0 * dir > 0.0 && it < 200 {
                lo = hi;
                step *= 2.0;
                hi = dir * step;
                it += 1;
            }
            let (mut l, mut h) = if lo < hi { (lo, hi) } else { (hi, lo) };
            let mut x = 0.5 * (l + h);
            for _ in 0..60 {
                let (gx, dg) = g(x);
                if gx == 0.0 {
                    break;
                }
                if gx > 0.0 {
                    l = x;
                } else {
                    h = x;
                }
                let xn = x - gx / dg;
                let xn = if xn > l && xn < h && dg < 0.0 {
                    xn
                } else {
                    0.5 * (l + h)
                };
                if (xn - x).abs() <= 1e-13 * (1.0 + x.abs()) {
                    x = xn;
                    break;
                }
                x = xn;
            }
            x
        }
    };
    let (pl, pr, zl, zr) = sides(u);
    let zt = zl + zr;
    let impedance = if impermeable {
        zt
    } else {
        let ap = a + 2.0 * b * u.abs();
        zt * ap / (zt + ap)
    };
    let (qu, pu) = if u >= 0.0 { (ql, pl) } else { (qr, pr) };
    let ke = 0.5 * qu[IDN] * (qu[1] * qu[1] + qu[2] * qu[2] + qu[3] * qu[3]);
    let e_up = qu[IEN] / (gamma - 1.0) + ke;
    let mut adv = [0.0; NVAR];
    adv[IDN] = qu[IDN] * u;
    for e in 0..3 {
        adv[1 + e] = qu[IDN] * u * qu[1 + e];
    }
    adv[IEN] = u * (e_up + pu);
    let (mut left, mut right) = (adv, adv);
    left[1 + d] += pl;
    right[1 + d] += pr;
    left[IEN] += pl * uw;
    right[IEN] += pr * uw;
    SideFluxes {
        left,
        right,
        p_left: pl,
        p_right: pr,
        u,
        impedance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn piston_is_acoustic_for_small_speeds_and_continuous() {
        let (g, rho, p): (f64, f64, f64) = (1.4, 1.2, 1.0e5);
        let z = rho * (g * p / rho).sqrt();
        for du in [-1e-3, 1e-3] {
            let (ps, dps) = piston_pressure(g, rho, p, du);
            assert!(((ps - p) / du - z).abs() < 1e-3 * z);
            assert!((dps - z).abs() < 1e-3 * z);
        }
        // Derivative against a finite difference on both branches.
        for du in [-50.0, -5.0, 5.0, 50.0] {
            let h = 1e-4;
            let fd = (piston_pressure(g, rho, p, du + h).0 - piston_pressure(g, rho, p, du - h).0)
                / (2.0 * h);
            let an = piston_pressure(g, rho, p, du).1;
            assert!((fd - an).abs() < 1e-6 * an, "du {du}: {fd} vs {an}");
        }
    }

    #[test]
    fn porous_wall_seepage_satisfies_its_law() {
        let g = 1.4;
        let ql = [1.2, 0.0, 0.0, 3.0, 1.0e5 + 500.0];
        let qr = [1.2, 0.0, 0.0, 3.0, 1.0e5];
        let (a, b) = (300.0, 40.0);
        let f = wall_flux(g, 2, &ql, &qr, 1.0, a, b);
        let dp = f.p_left - f.p_right;
        assert!((dp - (a * f.u + b * f.u * f.u.abs())).abs() < 1e-9 * dp.abs());
        assert!(f.u > 0.0 && dp > 0.0);
        // Mass flux equal on both sides; momentum differs by the pressure jump only.
        assert_eq!(f.left[0], f.right[0]);
        assert!((f.left[3] - f.right[3] - dp).abs() < 1e-9 * dp);
        // Impermeable: no mass flux, and a wall moving with the air is felt at ambient.
        let f = wall_flux(g, 2, &qr, &qr, 3.0, f64::INFINITY, 0.0);
        assert_eq!(f.left[0], 0.0);
        assert!((f.p_left - qr[4]).abs() < 1e-9 * qr[4]);
        assert!((f.p_right - qr[4]).abs() < 1e-9 * qr[4]);
    }
}

#[cfg(test)]
mod fluid_tests {
    use super::Wall;
    use crate::{Ambient, Boundaries, Boundary, Cells, Fluid, Params};

    /// A wall at rest relative to air moving with the grid leaves the air as it is (the ALE
    /// wall flux equals the regular flux of that state), along each axis.
    #[test]
    fn one_wall_in_comoving_air() {
        for axis in 0..3u8 {
            let w = [10.0, -5.0, 20.0];
            let p = Params {
                cells: Cells::Each([6, 6, 6]),
                length_m: Some([1.0; 3]),
                boundaries: Some(Boundaries::all(Boundary::Periodic)),
                ..Params::default()
            };
            let amb = Ambient {
                rho: 1.2,
                p: 1e5,
                velocity: w,
            };
            let mut f = Fluid::new(&p, amb, [0.0; 3]).unwrap();
            f.set_walls(&[Wall {
                axis,
                left: [2, 2, 2],
                velocity: w[axis as usize],
                a: f64::INFINITY,
                b: 0.0,
            }]);
            let r = f.step_stable(w, 1e-3);
            assert!(r.ok());
            let n = f.grid().n_cells();
            let d = (0..n)
                .map(|c| (f.state().prim(c)[4] - 1e5).abs())
                .fold(0.0, f64::max);
            let dv = (0..n)
                .map(|c| (f.state().prim(c)[1] - w[0]).abs())
                .fold(0.0, f64::max);
            assert!(d < 1e-9 && dv < 1e-12, "axis {axis}: dp {d}, dvx {dv}");
        }
    }
}
