//! Laminar viscosity (Navier-Stokes terms), applied after the inviscid update.

use super::Ctx;
use crate::grid::NGHOST;
use crate::{IDN, IEN, IM1, IM2, IM3, IPR, IVX};

/// Laminar viscous stress and heat flux on the interior z-slab `k`, explicit, from `W^n`
/// (first order in time under MUSCL-Hancock, second under SSP-RK2; the viscous terms are
/// small at the Reynolds numbers of canopy flows):
/// `d(rho v)/dt = div tau`, `dE/dt = div (tau v + kappa grad T)` with
/// `tau = mu (grad v + grad v^T) - 2/3 mu (div v) I` and `kappa grad T` written as
/// `mu gamma / ((gamma - 1) Pr) grad (p / rho)`. Face gradients: normal by the two-cell difference, transverse by the
/// average of the two cells' central differences. Each face flux is evaluated by the same
/// expression from both sides, so the update stays conservative.
pub(super) fn viscous_slab(ctx: &Ctx<'_>, mu: f64, pr: f64, k: usize) {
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
        let vel = |p: usize, e: usize| w[IVX + e][p];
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
        let ta = w[IPR][a] / w[IDN][a];
        let tb = w[IPR][b] / w[IDN][b];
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
            for (v, gv) in [IM1, IM2, IM3, IEN].iter().enumerate() {
                // SAFETY: cell c is written by this slab task only.
                unsafe {
                    let x = ctx.u[*gv].read(c);
                    ctx.u[*gv].write(c, x - ctx.dt * du[v]);
                }
            }
        }
    }
}
