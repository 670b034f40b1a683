//! A sponge layer inside the far-field faces: after each step the conserved state of the
//! cells within `cells` of a far-field face relaxes towards the ambient stream,
//! `U <- U + (1 - exp(-sigma dt)) (U_amb - U)`, with the rate growing quadratically into
//! the layer, `sigma = strength c_amb xi^2 / L` (`xi` from 0 at the layer's inner edge to 1 at
//! the face, measured between cell centres; `L` the layer's thickness on that face; `c_amb`
//! the ambient speed of sound). A wave crossing the layer and back is damped by about
//! `exp(-2 strength / 3)`. The characteristic far field alone lets an isolated plane
//! acoustic wave out cleanly; the sponge is for what it reflects: vortices and wakes leaving
//! through the outlet, and oblique or non-linear waves (docs/fluid.md, "Sponge layer").
//!
//! The update is per cell (bit-identical for any thread count) and exact on the ambient
//! stream (a cell at the ambient state is left bit for bit). It does not conserve mass,
//! momentum or energy inside the layer: that is its purpose; the diagnostics of a step are
//! gathered before it.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::Grid;
use crate::params::{Boundaries, Boundary};
use crate::NVAR;
use paradyn_core::error::check;
use paradyn_core::InputError;

/// `fluid.sponge`: the layer's depth and strength.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sponge {
    /// Cells of the layer inside each far-field face. Default 8.
    pub cells: usize,
    /// Strength (dimensionless; see the module docs). Default 4: a round trip through the
    /// layer is damped by about 0.07.
    pub strength: f64,
}

impl Default for Sponge {
    fn default() -> Self {
        Self {
            cells: 8,
            strength: 4.0,
        }
    }
}

impl Sponge {
    /// Check the keys; errors name `sponge.<key>`.
    pub fn validate(&self) -> Result<(), InputError> {
        if !(1..=1000).contains(&self.cells) {
            return Err(InputError::new(
                "sponge.cells",
                format!("must be within [1, 1000], got {}", self.cells),
            ));
        }
        check::in_range("strength", self.strength, 0.0, 1e3).map_err(|e| e.within("sponge"))
    }
}

/// The rate profiles of a grid: per axis, per cell index, the rate over `c_amb` (1/m).
#[derive(Debug, Clone, Default)]
pub struct Profiles {
    per_axis: [Vec<f64>; 3],
    active: bool,
}

impl Profiles {
    /// The profiles of `sponge` on `grid` with the boundaries `bc` (far-field faces only; on
    /// an axis shorter than the layer the layer is the whole axis, and where the layers of
    /// two faces overlap the larger rate holds).
    pub fn new(sponge: &Sponge, grid: &Grid, bc: &Boundaries) -> Self {
        let mut per_axis: [Vec<f64>; 3] = std::array::from_fn(|d| vec![0.0; grid.axes[d].n]);
        let mut active = false;
        for (d, prof) in per_axis.iter_mut().enumerate() {
            let ax = &grid.axes[d];
            let n = ax.n;
            let m = sponge.cells.min(n);
            let [lo, hi] = bc.axis(d);
            for (far, from_lo) in [(lo, true), (hi, false)] {
                if far != Boundary::FarField || m == 0 {
                    continue;
                }
                active = true;
                // The layer: cells 0..m from the face; xi from the inner edge (the centre of
                // cell m, exclusive) to the face.
                let idx = |k: usize| if from_lo { k } else { n - 1 - k };
                let face = if from_lo { ax.faces[0] } else { ax.faces[n] };
                let inner = if m < n {
                    ax.centres[idx(m)]
                } else {
                    ax.centres[idx(m - 1)]
                };
                let thick = (face - inner).abs();
                if thick <= 0.0 {
                    continue;
                }
                for k in 0..m {
                    let xi = ((ax.centres[idx(k)] - inner).abs() / thick).min(1.0);
                    let r = sponge.strength * xi * xi / thick;
                    let p = &mut prof[idx(k)];
                    *p = p.max(r);
                }
            }
        }
        Self { per_axis, active }
    }

    /// Whether any face has a layer.
    pub fn active(&self) -> bool {
        self.active
    }

    /// Relax `u` (conserved, interior cells) towards `u_amb` over `dt` at the ambient speed of
    /// sound `c_amb`.
    pub fn apply(
        &self,
        grid: &Grid,
        u: &mut [Vec<f64>; NVAR],
        u_amb: [f64; NVAR],
        c_amb: f64,
        dt: f64,
    ) {
        if !self.active {
            return;
        }
        let [nx, ny, _] = grid.dims();
        let [sx, sy, sz] = &self.per_axis;
        for (v, uv) in u.iter_mut().enumerate() {
            let target = u_amb[v];
            uv.par_chunks_mut(nx * ny)
                .enumerate()
                .for_each(|(k, slab)| {
                    let rk = sz[k];
                    for j in 0..ny {
                        let rjk = rk.max(sy[j]);
                        let row = &mut slab[j * nx..(j + 1) * nx];
                        for (i, x) in row.iter_mut().enumerate() {
                            let r = rjk.max(sx[i]);
                            if r > 0.0 {
                                let f = -(-r * c_amb * dt).exp_m1();
                                *x += f * (target - *x);
                            }
                        }
                    }
                });
        }
    }
}
