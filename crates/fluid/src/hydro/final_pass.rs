//! The last pass of a step: sources (gravity and the per-cell sources) and the checks of the
//! new state, per z-slab.

use super::{CellFault, SlabStats};
use crate::grid::Grid;
use crate::state::{cons_to_prim, Sources};
use crate::util::Ptr;
use crate::{IDN, IEN, IM1, IM2, IM3, IPR, IVX, IVY, IVZ, NVAR};

/// The final pass over the interior z-slab `k`: the sources ([`add_sources`]) if there are
/// any, then the checks ([`check_slab`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn final_slab(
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
    if gravity || src.is_some() {
        add_sources(grid, dt, g, gravity, centred, src, u, wp, k);
    }
    check_slab(grid, gamma, u, k, tmp)
}

/// Sources on the interior z-slab `k`. Gravity (if `gravity`):
/// `rho v += dt rho* g`, `E += dt (rho v)* . g`, with `*` the values of `W^n` (`wp`), or
/// with `centred` the mean of those and the updated state. Then the per-cell sources `src`:
/// `rho v += dt f / V`, `E += dt P / V` for the cell's force `f`, power `P` and volume `V`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn add_sources(
    grid: &Grid,
    dt: f64,
    g: [f64; 3],
    gravity: bool,
    centred: bool,
    src: Option<&Sources>,
    u: [Ptr<'_>; NVAR],
    wp: [&[f64]; NVAR],
    k: usize,
) {
    let [nx, ny, _] = grid.dims();
    for j in 0..ny {
        for i in 0..nx {
            let c = grid.idx(i, j, k);
            // SAFETY: cell c is accessed by this slab task only.
            let rd = |v: usize| unsafe { u[v].read(c) };
            let mut q: [f64; NVAR] = [rd(IDN), rd(IM1), rd(IM2), rd(IM3), rd(IEN)];
            if gravity {
                let p = grid.pidx(i as isize, j as isize, k as isize);
                let rho0 = wp[IDN][p];
                let m0 = [rho0 * wp[IVX][p], rho0 * wp[IVY][p], rho0 * wp[IVZ][p]];
                let (rho, m) = if centred {
                    (
                        0.5 * (rho0 + q[IDN]),
                        [
                            0.5 * (m0[0] + q[IM1]),
                            0.5 * (m0[1] + q[IM2]),
                            0.5 * (m0[2] + q[IM3]),
                        ],
                    )
                } else {
                    (rho0, m0)
                };
                for d in 0..3 {
                    q[IM1 + d] += dt * rho * g[d];
                }
                q[IEN] += dt * (m[0] * g[0] + m[1] * g[1] + m[2] * g[2]);
            }
            if let Some(s) = src {
                let iv = dt / grid.volume(i, j, k);
                for d in 0..3 {
                    q[IM1 + d] += iv * s.force_n[d][c];
                }
                q[IEN] += iv * s.power_w[c];
            }
            for (v, x) in q.iter().enumerate() {
                // SAFETY: as above.
                unsafe { u[v].write(c, *x) };
            }
        }
    }
}

/// The checks of the interior z-slab `k`: minimum density and pressure, the volume
/// integrals `sum V U` (in the order of `Fluid::compute_diagnostics`, so bit-identical), the
/// number of faulty cells and the first one ([`cell_fault`]). A vectorisable loop for
/// density, pressure and the fault count per row, a cheap scalar loop for the minima, and a
/// rescan only of rows with a fault. `tmp` is a scratch row of `2 nx` values.
#[inline(always)]
fn check_slab(grid: &Grid, gamma: f64, u: [Ptr<'_>; NVAR], k: usize, tmp: &mut [f64]) -> SlabStats {
    let [nx, ny, _] = grid.dims();
    let mut st = SlabStats::default();
    let (tr, tp) = tmp.split_at_mut(nx);
    for j in 0..ny {
        let c0 = grid.idx(0, j, k);
        // SAFETY: row (j, k) of U is accessed by this slab task only.
        let uu: [&[f64]; NVAR] = std::array::from_fn(|v| unsafe { &*u[v].slice_mut(c0, nx) });
        let mut nbad = 0usize;
        for i in 0..nx {
            let q = [uu[IDN][i], uu[IM1][i], uu[IM2][i], uu[IM3][i], uu[IEN][i]];
            let w = cons_to_prim(gamma, q);
            // Zero for finite values, NaN for NaN or infinite ones.
            let fin = (q[IDN] + q[IM1] + q[IM2] + q[IM3] + q[IEN]) * 0.0 == 0.0;
            let ok = fin & (w[IDN] > 0.0) & (w[IPR] > 0.0);
            nbad += usize::from(!ok);
            tr[i] = w[IDN];
            tp[i] = w[IPR];
        }
        for i in 0..nx {
            st.min_rho = if tr[i] < st.min_rho {
                tr[i]
            } else {
                st.min_rho
            };
            st.min_p = if tp[i] < st.min_p { tp[i] } else { st.min_p };
        }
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
                let q = [uu[IDN][i], uu[IM1][i], uu[IM2][i], uu[IM3][i], uu[IEN][i]];
                let w = cons_to_prim(gamma, q);
                if let (Some(f), None) = (cell_fault(q, w), st.first) {
                    st.first = Some((c0 + i, f, w[IDN], w[IPR]));
                }
            }
        }
    }
    st
}

/// What is wrong with a cell of conserved state `q` and primitive state `w`, if anything:
/// a non-finite value, else `rho <= 0`, else `p <= 0`.
#[inline(always)]
fn cell_fault(q: [f64; NVAR], w: [f64; NVAR]) -> Option<CellFault> {
    if !q.iter().all(|x| x.is_finite()) {
        Some(CellFault::NonFinite)
    } else if !(w[IDN] > 0.0) {
        Some(CellFault::NegativeDensity)
    } else if !(w[IPR] > 0.0) {
        Some(CellFault::NegativePressure)
    } else {
        None
    }
}
