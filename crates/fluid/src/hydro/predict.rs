//! Reconstruction and the MUSCL-Hancock predictor of one z-slab into the slab buffer.

use super::kernel::SlabBuf;
use super::positivity::{count_bad_faces, first_order_where_bad};
use super::{rows_at, rows_of, Ctx};
use crate::grid::NGHOST;
use crate::params::Limiter;
use crate::reconstruct::slope_row;
use crate::{IDN, IPR, IVX, IVY, IVZ, NVAR};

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

/// Reconstruct (and, for MUSCL-Hancock, predict) the z-slab `k` into `buf`: the slopes
/// `s_d W` of every cell along x, y, z (zeroed beside a wall), the predicted state
/// `W^{n+1/2}` (or `W^n` without the predictor), and first order for the cells with a
/// non-positive face state.
#[inline(always)]
pub(super) fn predict_slab(ctx: &Ctx<'_>, g: [f64; 3], hancock: bool, buf: &mut SlabBuf, k: isize) {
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

/// One row of the MUSCL-Hancock predictor from the cell values `c` and the index-space
/// slopes `s[d]` (relative velocities `q = v - w`, `a_d = q_d / dx_d`):
/// `rho' = rho - dt/2 (a . s rho + rho div)`, `v_e' = v_e - dt/2 (a . s v_e + s_e p / (rho
/// dx_e)) + dt/2 g_e`, `p' = p - dt/2 (a . s p + gamma p div)` with `div = sum_d s_d v_d /
/// dx_d`; a predicted state with `rho' <= 0` or `p' <= 0` falls back to `W^n`.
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
        let (rho, vx, vy, vz, p) = (c[IDN][i], c[IVX][i], c[IVY][i], c[IVZ][i], c[IPR][i]);
        let (ix, iy, iz) = (idx[i], idy, idz);
        let a = [(vx - wg[0]) * ix, (vy - wg[1]) * iy, (vz - wg[2]) * iz];
        let adv = |v: usize| a[0] * sx[v][i] + a[1] * sy[v][i] + a[2] * sz[v][i];
        let irho = 1.0 / rho;
        let div = sx[IVX][i] * ix + sy[IVY][i] * iy + sz[IVZ][i] * iz;
        let r_h = rho - hdt * (adv(IDN) + rho * div);
        let vx_h = vx - hdt * (adv(IVX) + sx[IPR][i] * ix * irho) + hg[0];
        let vy_h = vy - hdt * (adv(IVY) + sy[IPR][i] * iy * irho) + hg[1];
        let vz_h = vz - hdt * (adv(IVZ) + sz[IPR][i] * iz * irho) + hg[2];
        let p_h = p - hdt * (adv(IPR) + gamma * p * div);
        let ok = r_h > 0.0 && p_h > 0.0;
        o0[i] = if ok { r_h } else { rho };
        o1[i] = if ok { vx_h } else { vx };
        o2[i] = if ok { vy_h } else { vy };
        o3[i] = if ok { vz_h } else { vz };
        o4[i] = if ok { p_h } else { p };
    }
}
