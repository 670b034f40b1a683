//! Approximate Riemann solvers: one file each, one trait ([`RiemannFlux`]), one registry.
//!
//! Convention (written once, here): a face separates the *left* cell (lower index along the
//! face normal) from the *right* cell. Face states are primitive vectors in the face's local
//! frame, indexed by [`IDN`], [`IVX`] (the normal velocity `u_n`), [`IVY`], [`IVZ`] (the
//! tangential velocities `u_t1`, `u_t2`) and [`IPR`], with velocities *relative to the grid*
//! (ALE: v - w). The reconstruction ([`crate::reconstruct`]) produces them ([`FaceStates`]);
//! a solver sees one face at a time and returns the flux of
//! `[rho, rho u_n, rho u_t1, rho u_t2, E']` through it in that relative frame (`E'` the total
//! energy with relative velocities). [`riemann_row`] applies the optional low-Mach correction ([`thornber`]) to the
//! states, calls the solver per face, and turns its flux into the ALE flux of the inertial
//! conserved variables, `F(U) - w U`, by the Galilean transformation
//! `F_m = F'_m + w F'_rho`, `F_E = F'_E + w . F'_m + |w|^2 F'_rho / 2`.
//!
//! # Adding a Riemann solver
//! Write `src/rsolvers/roe.rs` with a unit struct implementing [`RiemannFlux`] (see
//! [`hlle`] for a small one; [`einfeldt_speeds`] is here to share), then register it with one
//! line in the `riemann_solvers!` invocation below:
//! ```text
//!     /// Roe (1981) with the Harten entropy fix.
//!     Roe => roe::Roe,
//! ```
//! The line declares the module, adds the variant `RiemannSolver::Roe` (config value
//! `riemann_solver = "roe"`) and its arm in [`riemann_row`]. Nothing else changes: the
//! solver never sees the reconstruction, the grid velocity or the low-Mach correction.

use crate::params::LowMachFix;
use crate::reconstruct::FaceStates;
use crate::{IDN, IEN, IM1, IM2, IM3, IPR, IVX, IVY, IVZ, NVAR};
use serde::{Deserialize, Serialize};

/// One face: the signature every Riemann solver implements.
pub trait RiemannFlux {
    /// Flux through a face from the left state `l` and the right state `r` (see the module
    /// docs for the frame and the variables).
    fn flux(gamma: f64, l: [f64; NVAR], r: [f64; NVAR]) -> [f64; NVAR];
}

/// The registry: `Variant => module::Solver` per solver (with the variant's doc comment and
/// attributes). Declares the modules, the [`RiemannSolver`] enum of the `[fluid]` config and
/// the dispatch of [`riemann_row`].
macro_rules! riemann_solvers {
    ($($(#[$attr:meta])* $variant:ident => $module:ident :: $solver:ident,)*) => {
        $(pub mod $module;)*

        /// Approximate Riemann solver (the `riemann_solver` key of `[fluid]`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum RiemannSolver {
            $($(#[$attr])* $variant,)*
        }

        /// ALE fluxes of the inertial conserved variables (local order) `flx` for a row of
        /// faces with the left and right states `faces` (local frame, relative velocities;
        /// as many faces as `flx` holds). `w` is the grid velocity in the local frame
        /// `[w_n, w_t1, w_t2]`.
        #[inline(always)]
        pub fn riemann_row<F: FaceStates>(
            solver: RiemannSolver,
            low_mach: LowMachFix,
            gamma: f64,
            w: [f64; 3],
            faces: F,
            flx: [&mut [f64]; NVAR],
        ) {
            match (solver, low_mach) {
                $(
                    (RiemannSolver::$variant, LowMachFix::None) => {
                        row::<$module::$solver, false, F>(gamma, w, faces, flx)
                    }
                    (RiemannSolver::$variant, LowMachFix::Thornber) => {
                        row::<$module::$solver, true, F>(gamma, w, faces, flx)
                    }
                )*
            }
        }
    };
}

riemann_solvers! {
    /// HLLC (Toro, Spruce & Speares 1994) with Einfeldt wave speeds (default).
    #[default]
    Hllc => hllc::Hllc,
    /// HLLE: two-wave, more dissipative, diffuses contacts.
    Hlle => hlle::Hlle,
}

/// Thornber et al. (2008) low-Mach correction: the jump of every velocity component across
/// the face is scaled by `z = min(1, max(M_L, M_R))` (Mach numbers of the relative velocity).
/// Leaves uniform states and `M >= 1` untouched.
#[inline(always)]
pub fn thornber(gamma: f64, l: &mut [f64; NVAR], r: &mut [f64; NVAR]) {
    let q2l = l[IVX] * l[IVX] + l[IVY] * l[IVY] + l[IVZ] * l[IVZ];
    let q2r = r[IVX] * r[IVX] + r[IVY] * r[IVY] + r[IVZ] * r[IVZ];
    let m2l = q2l * l[IDN] / (gamma * l[IPR]);
    let m2r = q2r * r[IDN] / (gamma * r[IPR]);
    let z = m2l.max(m2r).sqrt().min(1.0);
    for v in IVX..=IVZ {
        let a = 0.5 * (l[v] + r[v]);
        let d = 0.5 * (l[v] - r[v]);
        l[v] = a + z * d;
        r[v] = a - z * d;
    }
}

/// The row driver of solver `S` (with the low-Mach correction when `LM`): per face
/// `F' = S(wl, wr)`, then the Galilean transformation of the module docs.
#[inline(always)]
fn row<S: RiemannFlux, const LM: bool, F: FaceStates>(
    gamma: f64,
    w: [f64; 3],
    faces: F,
    flx: [&mut [f64]; NVAR],
) {
    let [f0, f1, f2, f3, f4] = flx;
    let n = f0.len();
    let (f1, f2, f3, f4) = (&mut f1[..n], &mut f2[..n], &mut f3[..n], &mut f4[..n]);
    let faces = faces.first(n);
    let w2h = 0.5 * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for i in 0..n {
        let (mut l, mut r) = faces.at(i);
        if LM {
            thornber(gamma, &mut l, &mut r);
        }
        let fl = S::flux(gamma, l, r);
        f0[i] = fl[IDN];
        f1[i] = fl[IM1] + w[0] * fl[IDN];
        f2[i] = fl[IM2] + w[1] * fl[IDN];
        f3[i] = fl[IM3] + w[2] * fl[IDN];
        f4[i] = fl[IEN] + (w[0] * fl[IM1] + w[1] * fl[IM2] + w[2] * fl[IM3]) + w2h * fl[IDN];
    }
}

/// Einfeldt (1988) wave-speed estimates `(S_L, S_R)` for states with sound speeds `cl`, `cr`:
/// the extremes of the one-sided speeds and the Roe-averaged speeds `u~ +- c~` with
/// `c~^2 = (sqrt(rho_L) c_L^2 + sqrt(rho_R) c_R^2) / (sqrt(rho_L) + sqrt(rho_R)) + eta2 (u_R - u_L)^2`
/// and `eta2 = sqrt(rho_L rho_R) / (2 (sqrt(rho_L) + sqrt(rho_R))^2)`.
///
/// With these the HLL-type fluxes are positivity preserving at first order.
#[inline(always)]
pub fn einfeldt_speeds(l: &[f64; NVAR], r: &[f64; NVAR], cl: f64, cr: f64) -> (f64, f64) {
    let sql = l[IDN].sqrt();
    let sqr = r[IDN].sqrt();
    let inv = 1.0 / (sql + sqr);
    let ut = (sql * l[IVX] + sqr * r[IVX]) * inv;
    let du = r[IVX] - l[IVX];
    let ct2 = (sql * cl * cl + sqr * cr * cr) * inv + 0.5 * sql * sqr * inv * inv * du * du;
    let ct = ct2.sqrt();
    ((l[IVX] - cl).min(ut - ct), (r[IVX] + cr).max(ut + ct))
}
