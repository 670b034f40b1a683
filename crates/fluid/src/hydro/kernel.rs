//! The fused kernel of a step over a chunk of z-slabs: reconstruct and predict each slab
//! ([`super::predict`]), form the face states ([`crate::reconstruct`]), solve the Riemann
//! problems ([`crate::rsolvers`]) and update the conserved state with the flux differences.

use super::predict::predict_slab;
use super::{rows_mut, rows_of, Ctx};
use crate::grid::NGHOST;
use crate::reconstruct::PlmFaces;
use crate::rsolvers::riemann_row;
use crate::{IDN, IPR, IVX, NVAR};

/// Slabs per chunk of the fused kernel. Fixed (not derived from the thread count), so that
/// the chunk boundaries, where one plane of z faces is solved by both neighbouring chunks
/// with identical inputs, never change the result.
pub const CHUNK_SLABS: usize = 24;

/// Reconstructed data of one z-slab over the cells `i in -1..=nx`, `j in -1..=ny` (row
/// stride `nx + 2`): predicted primitives `W^{n+1/2}` and the index-space slopes per axis.
#[derive(Debug, Clone)]
pub(super) struct SlabBuf {
    pub(super) wh: [Vec<f64>; NVAR],
    pub(super) sx: [Vec<f64>; NVAR],
    pub(super) sy: [Vec<f64>; NVAR],
    pub(super) sz: [Vec<f64>; NVAR],
}

/// Scratch of one chunk task: two slab buffers (rolling), two planes of z-face fluxes, and
/// rows for face states and fluxes. Workspace data only: never serialised.
#[derive(Debug, Clone)]
pub(super) struct ChunkScratch {
    slab: [SlabBuf; 2],
    fz: [[Vec<f64>; NVAR]; 2],
    fy: [[Vec<f64>; NVAR]; 2],
    fx: [Vec<f64>; NVAR],
}

impl ChunkScratch {
    pub(super) fn new(nx: usize, ny: usize) -> Self {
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

    pub(super) fn bytes(&self) -> usize {
        let f = |v: &[Vec<f64>]| v.iter().map(|a| a.capacity() * 8).sum::<usize>();
        let mut b = 0;
        for s in &self.slab {
            b += f(&s.wh) + f(&s.sx) + f(&s.sy) + f(&s.sz);
        }
        b + f(&self.fz[0]) + f(&self.fz[1]) + f(&self.fy[0]) + f(&self.fy[1]) + f(&self.fx)
    }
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

/// Local-to-global primitive index for faces normal to axis `d`: local
/// `[rho, u_n, u_t1, u_t2, p]`, `t1 = d + 1`, `t2 = d + 2` (cyclic).
#[inline(always)]
const fn perm(d: usize) -> [usize; NVAR] {
    [IDN, IVX + d, IVX + (d + 1) % 3, IVX + (d + 2) % 3, IPR]
}

/// Riemann fluxes (ALE, inertial, local order) through a row of faces normal to axis `d`
/// (as many as `out` holds) between the cells `a` (left) and `b` (right) of the slab
/// buffers: predicted values `ah`, `bh` and slopes `a_s`, `b_s` along `d` (global order;
/// permuted here).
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
    let wloc = [ctx.w[d], ctx.w[(d + 1) % 3], ctx.w[(d + 2) % 3]];
    let faces = PlmFaces {
        wa: loc(ah),
        sa: loc(a_s),
        wb: loc(bh),
        sb: loc(b_s),
        wv: [0.0, wloc[0], wloc[1], wloc[2], 0.0],
    };
    riemann_row(ctx.solver, ctx.low_mach, ctx.gamma, wloc, faces, out);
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
/// z-face planes below (`fzl`) and above (`fzh`) it:
/// `U -= dt ((F_x+ - F_x-) / dx + (F_y+ - F_y-) / dy + (F_z+ - F_z-) / dz)`.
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
pub(super) fn chunk_kernel(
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
