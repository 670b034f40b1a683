//! Approximate Riemann solvers: pure functions with one signature, one file each.
//!
//! Convention (written once, here): a face separates the *left* cell (lower index along the
//! face normal) from the *right* cell. Face states are primitive vectors in the face's local
//! frame, `[rho, u_n, u_t1, u_t2, p]`, with velocities *relative to the grid* (ALE: v - w).
//! A solver returns the flux of `[rho, rho u_n, rho u_t1, rho u_t2, E']` through the face in
//! that relative frame (`E'` the total energy with relative velocities). [`flux_row`] turns it
//! into the ALE flux of the inertial conserved variables, `F(U) - w U`, by the Galilean
//! transformation
//! `F_m = F'_m + w F'_rho`, `F_E = F'_E + w . F'_m + |w|^2 F'_rho / 2`.

pub mod hllc;
pub mod hlle;

use crate::params::{LowMachFix, RiemannSolver};
use crate::NVAR;

/// One face: the solver signature.
pub trait FaceSolver {
    /// Flux through a face from the left and right states (see the module docs).
    fn face<const LOW_MACH: bool>(gamma: f64, l: [f64; NVAR], r: [f64; NVAR]) -> [f64; NVAR];
}

/// Thornber et al. (2008) low-Mach correction: the jump of every velocity component across
/// the face is scaled by `z = min(1, max(M_L, M_R))` (Mach numbers of the relative velocity).
/// Leaves uniform states and `M >= 1` untouched.
#[inline(always)]
pub fn thornber(gamma: f64, l: &mut [f64; NVAR], r: &mut [f64; NVAR]) {
    let q2l = l[1] * l[1] + l[2] * l[2] + l[3] * l[3];
    let q2r = r[1] * r[1] + r[2] * r[2] + r[3] * r[3];
    let m2l = q2l * l[0] / (gamma * l[4]);
    let m2r = q2r * r[0] / (gamma * r[4]);
    let z = m2l.max(m2r).sqrt().min(1.0);
    for v in 1..4 {
        let a = 0.5 * (l[v] + r[v]);
        let d = 0.5 * (l[v] - r[v]);
        l[v] = a + z * d;
        r[v] = a - z * d;
    }
}

/// The face states of one face from the reconstruction: left `lh + ls / 2`, right
/// `rh - rs / 2`, minus the grid velocity `wv` (local order, zero for `rho` and `p`).
#[inline(always)]
fn states(
    lh: &[&[f64]; NVAR],
    ls: &[&[f64]; NVAR],
    rh: &[&[f64]; NVAR],
    rs: &[&[f64]; NVAR],
    wv: [f64; NVAR],
    i: usize,
) -> ([f64; NVAR], [f64; NVAR]) {
    // Written out: `std::array::from_fn` here is not inlined into the AVX2 kernel (its
    // closure lacks the caller's target features) and cost 18 % of the fluid step.
    let l = |v: usize| (lh[v][i] + 0.5 * ls[v][i]) - wv[v];
    let r = |v: usize| (rh[v][i] - 0.5 * rs[v][i]) - wv[v];
    (
        [l(0), l(1), l(2), l(3), l(4)],
        [r(0), r(1), r(2), r(3), r(4)],
    )
}

#[inline(always)]
fn row_impl<S: FaceSolver, const LM: bool>(
    gamma: f64,
    w: [f64; 3],
    rec: Reconstruction<'_>,
    f: [&mut [f64]; NVAR],
) {
    let [f0, f1, f2, f3, f4] = f;
    let n = f0.len();
    let (f1, f2, f3, f4) = (&mut f1[..n], &mut f2[..n], &mut f3[..n], &mut f4[..n]);
    fn cut(a: [&[f64]; NVAR], n: usize) -> [&[f64]; NVAR] {
        a.map(|x| &x[..n])
    }
    let (lh, ls, rh, rs) = (
        cut(rec.lh, n),
        cut(rec.ls, n),
        cut(rec.rh, n),
        cut(rec.rs, n),
    );
    let wv = [0.0, w[0], w[1], w[2], 0.0];
    let w2h = 0.5 * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    for i in 0..n {
        let (l, r) = states(&lh, &ls, &rh, &rs, wv, i);
        let fl = S::face::<LM>(gamma, l, r);
        f0[i] = fl[0];
        f1[i] = fl[1] + w[0] * fl[0];
        f2[i] = fl[2] + w[1] * fl[0];
        f3[i] = fl[3] + w[2] * fl[0];
        f4[i] = fl[4] + (w[0] * fl[1] + w[1] * fl[2] + w[2] * fl[3]) + w2h * fl[0];
    }
}

/// A row of faces as the reconstruction gives them, in local order (see the module docs),
/// with inertial velocities: the left cells' centre values `lh` and slopes `ls`, the right
/// cells' `rh` and `rs`. The face states are `lh + ls / 2` and `rh - rs / 2`; forming them
/// inside the flux loop saves writing and reading them back.
#[derive(Clone, Copy)]
pub struct Reconstruction<'a> {
    /// Left cells' values.
    pub lh: [&'a [f64]; NVAR],
    /// Left cells' slopes.
    pub ls: [&'a [f64]; NVAR],
    /// Right cells' values.
    pub rh: [&'a [f64]; NVAR],
    /// Right cells' slopes.
    pub rs: [&'a [f64]; NVAR],
}

/// ALE fluxes of the inertial conserved variables (local order) for a row of faces from
/// their reconstruction. `w` is the grid velocity in the local frame `[w_n, w_t1, w_t2]`.
#[inline(always)]
pub fn flux_row(
    solver: RiemannSolver,
    low_mach: LowMachFix,
    gamma: f64,
    w: [f64; 3],
    rec: Reconstruction<'_>,
    f: [&mut [f64]; NVAR],
) {
    match (solver, low_mach) {
        (RiemannSolver::Hllc, LowMachFix::None) => row_impl::<hllc::Hllc, false>(gamma, w, rec, f),
        (RiemannSolver::Hllc, LowMachFix::Thornber) => {
            row_impl::<hllc::Hllc, true>(gamma, w, rec, f)
        }
        (RiemannSolver::Hlle, LowMachFix::None) => row_impl::<hlle::Hlle, false>(gamma, w, rec, f),
        (RiemannSolver::Hlle, LowMachFix::Thornber) => {
            row_impl::<hlle::Hlle, true>(gamma, w, rec, f)
        }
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
    let sql = l[0].sqrt();
    let sqr = r[0].sqrt();
    let inv = 1.0 / (sql + sqr);
    let ut = (sql * l[1] + sqr * r[1]) * inv;
    let du = r[1] - l[1];
    let ct2 = (sql * cl * cl + sqr * cr * cr) * inv + 0.5 * sql * sqr * inv * inv * du * du;
    let ct = ct2.sqrt();
    ((l[1] - cl).min(ut - ct), (r[1] + cr).max(ut + ct))
}
