//! The first pass of a step: primitives of the interior and the largest signal rate.

use super::SlabStats;
use crate::grid::{Grid, NGHOST};
use crate::state::cons_to_prim;
use crate::util::Ptr;
use crate::{IDN, IEN, IM1, IM2, IM3, IPR, IVX, IVY, IVZ, NVAR};

/// The primitives `W = W(U)` of the interior z-slab `k` into the padded arrays `wp`, and the
/// slab's largest signal rate `sum_d (|v_d - w_d| + c) / dx_d` (NaN if any is NaN) in the
/// returned stats. `tmp` is a scratch row of `nx` values.
#[inline(always)]
pub(super) fn prim_slab(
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
            let q = cons_to_prim(
                gamma,
                [uu[IDN][i], uu[IM1][i], uu[IM2][i], uu[IM3][i], uu[IEN][i]],
            );
            w0[i] = q[IDN];
            w1[i] = q[IVX];
            w2[i] = q[IVY];
            w3[i] = q[IVZ];
            w4[i] = q[IPR];
            let cs = (gamma * q[IPR] / q[IDN]).sqrt();
            tmp[i] = ((q[IVX] - w[0]).abs() + cs) * idx[i]
                + ((q[IVY] - w[1]).abs() + cs) * idy
                + ((q[IVZ] - w[2]).abs() + cs) * idz;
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
