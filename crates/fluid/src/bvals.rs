//! Boundary values: fill the two ghost layers of the padded primitive arrays, axis by axis
//! (x for interior y, z; then y over all x including ghosts; then z over everything), so that
//! edges and corners are filled consistently.
//!
//! Velocities in the ghost cells are inertial; the grid velocity `w` enters the slip wall
//! (which moves with the grid) and the characteristic far field (whose characteristic speeds
//! are relative to the grid).

use crate::grid::{Grid, NGHOST};
use crate::params::{Boundaries, Boundary};
use crate::util::Ptr;
use crate::NVAR;
use rayon::prelude::*;

/// Characteristic (Riemann-invariant) far-field ghost state from the edge cell `wi` and the
/// ambient state `wa`, for an axis `d` whose outward normal has the sign `sgn`.
///
/// Written as perturbations of the edge state, so that an edge state equal to the ambient one
/// is returned bit for bit (exact free-stream preservation).
#[inline]
pub fn far_field(
    gamma: f64,
    d: usize,
    sgn: f64,
    w: [f64; 3],
    wi: [f64; NVAR],
    wa: [f64; NVAR],
) -> [f64; NVAR] {
    let ci = (gamma * wi[4] / wi[0]).sqrt();
    let ca = (gamma * wa[4] / wa[0]).sqrt();
    let uni = sgn * (wi[1 + d] - w[d]);
    let una = sgn * (wa[1 + d] - w[d]);
    if uni >= ci {
        return wi; // supersonic outflow
    }
    if una <= -ca {
        return wa; // supersonic inflow
    }
    let gm1 = gamma - 1.0;
    let unb = uni + 0.5 * ((una - uni) - 2.0 / gm1 * (ca - ci));
    let cb = ci + 0.25 * gm1 * (uni - una) + 0.5 * (ca - ci);
    let (wr, cr, unr) = if unb >= 0.0 {
        (wi, ci, uni)
    } else {
        (wa, ca, una)
    };
    if cb <= 0.0 || !cb.is_finite() {
        return wr;
    }
    let ratio = cb / cr;
    let mut out = wr;
    out[0] = wr[0] * ratio.powf(2.0 / gm1);
    out[4] = wr[4] * ratio.powf(2.0 * gamma / gm1);
    out[1 + d] = wr[1 + d] + sgn * (unb - unr);
    out
}

/// Fill all ghost cells of `wp` (padded primitive arrays).
pub fn fill_ghosts(
    grid: &Grid,
    bc: &Boundaries,
    gamma: f64,
    ambient: [f64; NVAR],
    w: [f64; 3],
    wp: &mut [Vec<f64>; NVAR],
) {
    let ptrs: [Ptr<'_>; NVAR] = wp.each_mut().map(|x| Ptr::new(x));
    let [nx, ny, nz] = grid.dims();
    let [px, py, _] = grid.padded_dims();
    let g = NGHOST as isize;
    let strides = [1usize, px, px * py];
    for d in 0..3 {
        let n = [nx, ny, nz][d] as isize;
        // Transverse ranges: interior for later axes, padded for earlier ones.
        let (ta, tb) = match d {
            0 => ((0..ny as isize), (0..nz as isize)),
            1 => ((-g..nx as isize + g), (0..nz as isize)),
            _ => ((-g..nx as isize + g), (-g..ny as isize + g)),
        };
        let sides = bc.axis(d);
        let s = strides[d] as isize;
        tb.clone().into_par_iter().for_each(|b| {
            for a in ta.clone() {
                let base = match d {
                    0 => grid.pidx(0, a, b),
                    1 => grid.pidx(a, 0, b),
                    _ => grid.pidx(a, b, 0),
                } as isize;
                let at = |i: isize| (base + i * s) as usize;
                // SAFETY: every line (a, b) of axis d writes only its own ghost cells and
                // reads cells of the same line; lines are disjoint.
                let get = |p: usize| -> [f64; NVAR] {
                    std::array::from_fn(|v| unsafe { ptrs[v].read(p) })
                };
                let set = |p: usize, q: [f64; NVAR]| {
                    for (v, x) in q.iter().enumerate() {
                        unsafe { ptrs[v].write(p, *x) };
                    }
                };
                for (side, &kind) in sides.iter().enumerate() {
                    let sgn = if side == 0 { -1.0 } else { 1.0 };
                    let edge = if side == 0 { 0 } else { n - 1 };
                    for gl in 1..=g {
                        let ghost = if side == 0 { -gl } else { n - 1 + gl };
                        let q = match kind {
                            Boundary::Periodic => get(at(ghost.rem_euclid(n))),
                            Boundary::Outflow => get(at(edge)),
                            Boundary::Inflow => ambient,
                            Boundary::SlipWall => {
                                let src = if side == 0 { gl - 1 } else { n - gl };
                                let mut q = get(at(src.clamp(0, n - 1)));
                                q[1 + d] = 2.0 * w[d] - q[1 + d];
                                q
                            }
                            Boundary::FarField => {
                                far_field(gamma, d, sgn, w, get(at(edge)), ambient)
                            }
                        };
                        set(at(ghost), q);
                    }
                }
            }
        });
    }
}
