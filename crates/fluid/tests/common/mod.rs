//! Shared test helpers: the exact Riemann solver and problem builders.
#![allow(dead_code)]

use paradyn_fluid::problems::{ProblemConfig, RiemannProblem};
use paradyn_fluid::{Params, Problem, ProblemAxis, RiemannState};

/// The exact Riemann solver of the library (moved there so `paradyn fluid` can plot it).
pub use paradyn_fluid::problems::ExactRiemann as Exact;

pub fn rs(rho: f64, u: f64, p: f64) -> RiemannState {
    RiemannState { rho, u, p }
}

pub const SOD: (RiemannState, RiemannState, f64) = (
    RiemannState {
        rho: 1.0,
        u: 0.0,
        p: 1.0,
    },
    RiemannState {
        rho: 0.125,
        u: 0.0,
        p: 0.1,
    },
    0.2,
);
pub const LAX: (RiemannState, RiemannState, f64) = (
    RiemannState {
        rho: 0.445,
        u: 0.698,
        p: 3.528,
    },
    RiemannState {
        rho: 0.5,
        u: 0.0,
        p: 0.571,
    },
    0.14,
);

pub fn riemann(axis: ProblemAxis, l: RiemannState, r: RiemannState, t_end: f64) -> RiemannProblem {
    RiemannProblem {
        axis,
        left: l,
        right: r,
        x0_m: 0.5,
        t_end_s: t_end,
        length_m: 1.0,
        transverse_cells: 4,
        grid_velocity_mps: 0.0,
    }
}

pub fn params_cells(n: usize) -> Params {
    Params {
        cells: paradyn_fluid::Cells::Axis(n),
        ..Params::default()
    }
}

pub fn load(name: &str) -> ProblemConfig {
    let path = format!(
        "{}/../../solver-configs/verification/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

pub fn as_problem(p: RiemannProblem) -> Problem {
    Problem::Riemann(p)
}
