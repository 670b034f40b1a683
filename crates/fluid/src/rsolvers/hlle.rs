//! HLLE (Harten, Lax & van Leer 1983 with Einfeldt 1988 wave speeds): two waves, one
//! intermediate state; `F = (S_R^+ F_L - S_L^- F_R + S_L^- S_R^+ (U_R - U_L)) / (S_R^+ - S_L^-)`
//! with `S_L^- = min(S_L, 0)`, `S_R^+ = max(S_R, 0)`. Positivity preserving, diffuses contacts.
//! Left/right and the local frame as in [`crate::rsolvers`].

use super::{einfeldt_speeds, RiemannFlux};
use crate::{IDN, IPR, IVX, IVY, IVZ, NVAR};

/// The HLLE solver.
pub struct Hlle;

#[inline(always)]
fn flux_and_cons(gamma: f64, q: &[f64; NVAR]) -> ([f64; NVAR], [f64; NVAR]) {
    let (rho, u, v, w, p) = (q[IDN], q[IVX], q[IVY], q[IVZ], q[IPR]);
    let e = p / (gamma - 1.0) + 0.5 * rho * (u * u + v * v + w * w);
    let mu = rho * u;
    (
        [mu, mu * u + p, mu * v, mu * w, (e + p) * u],
        [rho, mu, rho * v, rho * w, e],
    )
}

impl RiemannFlux for Hlle {
    #[inline(always)]
    fn flux(gamma: f64, l: [f64; NVAR], r: [f64; NVAR]) -> [f64; NVAR] {
        let cl = (gamma * l[IPR] / l[IDN]).sqrt();
        let cr = (gamma * r[IPR] / r[IDN]).sqrt();
        let (sl, sr) = einfeldt_speeds(&l, &r, cl, cr);
        let (sl, sr) = (sl.min(0.0), sr.max(0.0));
        let (fl, ul) = flux_and_cons(gamma, &l);
        let (fr, ur) = flux_and_cons(gamma, &r);
        let inv = 1.0 / (sr - sl);
        std::array::from_fn(|v| (sr * fl[v] - sl * fr[v] + sl * sr * (ur[v] - ul[v])) * inv)
    }
}
