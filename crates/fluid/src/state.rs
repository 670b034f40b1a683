//! The fluid state (serde, structure-of-arrays), the ambient air, the per-cell sources the
//! coupling deposits, and diagnostics.

use crate::grid::Grid;
use crate::{IDN, IEN, IM1, IM2, IM3, NVAR};
use serde::{Deserialize, Serialize};

/// Ambient air from the atmosphere model: the state of the far field and of inflow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ambient {
    /// Density, kg/m^3.
    pub rho: f64,
    /// Pressure, Pa.
    pub p: f64,
    /// Inertial (world ENU) velocity of the air, m/s (the wind; zero in still air).
    pub velocity: [f64; 3],
}

impl Ambient {
    /// Still air.
    pub fn still(rho: f64, p: f64) -> Self {
        Self {
            rho,
            p,
            velocity: [0.0; 3],
        }
    }

    /// Primitive vector `[rho, vx, vy, vz, p]`.
    pub fn primitive(&self) -> [f64; NVAR] {
        [
            self.rho,
            self.velocity[0],
            self.velocity[1],
            self.velocity[2],
            self.p,
        ]
    }
}

/// Conserved state on the interior cells, structure-of-arrays: `u[IDN]` density (kg/m^3),
/// `u[IM1..=IM3]` inertial momentum density (kg/(m^2 s)), `u[IEN]` total energy density
/// (J/m^3, internal + kinetic in the inertial frame). Flat index as in [`Grid::idx`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Time, s.
    pub t_s: f64,
    /// World position of the grid origin (it moves with the grid velocity), m.
    pub origin_m: [f64; 3],
    /// Ratio of specific heats the energy is to be read with.
    pub gamma: f64,
    /// Conserved variables, `[IDN, IM1, IM2, IM3, IEN]`.
    pub u: [Vec<f64>; NVAR],
}

/// Primitive `[rho, vx, vy, vz, p]` from conserved values.
#[inline(always)]
pub fn cons_to_prim(gamma: f64, u: [f64; NVAR]) -> [f64; NVAR] {
    let rho = u[IDN];
    let inv = 1.0 / rho;
    let vx = u[IM1] * inv;
    let vy = u[IM2] * inv;
    let vz = u[IM3] * inv;
    let ke = 0.5 * (u[IM1] * vx + u[IM2] * vy + u[IM3] * vz);
    [rho, vx, vy, vz, (gamma - 1.0) * (u[IEN] - ke)]
}

/// Conserved values from primitive `[rho, vx, vy, vz, p]`.
#[inline(always)]
pub fn prim_to_cons(gamma: f64, w: [f64; NVAR]) -> [f64; NVAR] {
    let rho = w[0];
    let (mx, my, mz) = (rho * w[1], rho * w[2], rho * w[3]);
    let ke = 0.5 * (mx * w[1] + my * w[2] + mz * w[3]);
    [rho, mx, my, mz, w[4] / (gamma - 1.0) + ke]
}

impl State {
    /// Uniform state with primitive `w` on `grid`, origin at `origin_m`.
    pub fn uniform(grid: &Grid, gamma: f64, w: [f64; NVAR], origin_m: [f64; 3]) -> Self {
        let n = grid.n_cells();
        let c = prim_to_cons(gamma, w);
        Self {
            t_s: 0.0,
            origin_m,
            gamma,
            u: std::array::from_fn(|v| vec![c[v]; n]),
        }
    }

    /// Conserved values of cell `c`.
    #[inline]
    pub fn cons(&self, c: usize) -> [f64; NVAR] {
        std::array::from_fn(|v| self.u[v][c])
    }

    /// Primitive values of cell `c`.
    #[inline]
    pub fn prim(&self, c: usize) -> [f64; NVAR] {
        cons_to_prim(self.gamma, self.cons(c))
    }

    /// Set cell `c` from primitive values.
    pub fn set_prim(&mut self, c: usize, w: [f64; NVAR]) {
        let u = prim_to_cons(self.gamma, w);
        for (v, x) in u.iter().enumerate() {
            self.u[v][c] = *x;
        }
    }

    /// Fill every cell from a function of the cell centre (world coordinates) returning
    /// primitive values.
    pub fn fill_with(&mut self, grid: &Grid, mut f: impl FnMut([f64; 3]) -> [f64; NVAR]) {
        let [nx, ny, nz] = grid.dims();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let x = grid.centre(i, j, k);
                    let xw = std::array::from_fn(|d| x[d] + self.origin_m[d]);
                    self.set_prim(grid.idx(i, j, k), f(xw));
                }
            }
        }
    }
}

/// Per-cell momentum and energy sources applied over each step, filled by the coupling.
///
/// Interface: `force_n[d][c]` is the force (N, world components) the structure exerts on the
/// air in cell `c`, and `power_w[c]` the rate of work of those forces (W). They stay in place
/// until [`Sources::clear`]: a coupled step clears, deposits with [`Sources::add_force`] and
/// steps. The step adds `dt F / V` to the momentum density and `dt P / V` to the energy density
/// of the cell (V the cell volume), so the air receives exactly the impulse `F dt` the
/// structure loses. Deposit in a fixed order for thread-count-independent results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sources {
    /// Force on the air per cell, N, `[x, y, z]` arrays.
    pub force_n: [Vec<f64>; 3],
    /// Power of the forces per cell, W.
    pub power_w: Vec<f64>,
    /// Whether any source is non-zero (skips the pass when all are zero).
    pub active: bool,
}

impl Sources {
    /// Zero sources for `n` cells.
    pub fn new(n: usize) -> Self {
        Self {
            force_n: std::array::from_fn(|_| vec![0.0; n]),
            power_w: vec![0.0; n],
            active: false,
        }
    }

    /// Add force `f` (N, on the air) in cell `cell`, doing work at the velocity `v` (m/s) of
    /// its point of application: power `f . v`.
    #[inline]
    pub fn add_force(&mut self, cell: usize, f: [f64; 3], v: [f64; 3]) {
        for (d, fd) in f.iter().enumerate() {
            self.force_n[d][cell] += fd;
        }
        self.power_w[cell] += f[0] * v[0] + f[1] * v[1] + f[2] * v[2];
        self.active = true;
    }

    /// Add a pure energy source (W) in `cell`.
    #[inline]
    pub fn add_power(&mut self, cell: usize, p: f64) {
        self.power_w[cell] += p;
        self.active = true;
    }

    /// Zero every source.
    pub fn clear(&mut self) {
        if self.active {
            for a in &mut self.force_n {
                a.fill(0.0);
            }
            self.power_w.fill(0.0);
        }
        self.active = false;
    }
}

/// Totals over the domain (for conservation checks) and extremes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Total inertial momentum, kg m/s.
    pub momentum_kgmps: [f64; 3],
    /// Total energy, J.
    pub energy_j: f64,
    /// Minimum density, kg/m^3.
    pub min_rho: f64,
    /// Minimum pressure, Pa.
    pub min_p: f64,
}

/// Fluid values at a point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Density, kg/m^3.
    pub rho: f64,
    /// Inertial velocity, m/s.
    pub velocity: [f64; 3],
    /// Pressure, Pa.
    pub p: f64,
}
