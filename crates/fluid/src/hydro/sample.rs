//! Sampling the state at a point: trilinear interpolation between cell centres.

use crate::grid::Grid;
use crate::state::{Sample, State};
use crate::{IDN, IPR, IVX, IVY, IVZ, NVAR};
use paradyn_core::Vec3;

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

/// Trilinear sample of `state` on `grid` at a world point (see [`super::Fluid::sample`]).
pub fn sample(grid: &Grid, state: &State, point: Vec3) -> Option<Sample> {
    let o = state.origin_m;
    let cells = trilinear_cells(grid, [point.x - o[0], point.y - o[1], point.z - o[2]])?;
    Some(sample_cells(state, &cells))
}

/// The weighted sum `sum_c w_c W_c` of the primitives of `cells` (the output of
/// [`trilinear_cells`]).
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
        rho: acc[IDN],
        velocity: [acc[IVX], acc[IVY], acc[IVZ]],
        p: acc[IPR],
    }
}
