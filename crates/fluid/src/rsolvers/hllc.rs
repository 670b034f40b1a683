//! HLLC (Toro, Spruce & Speares 1994; Toro 2009 sec. 10.4) for the Euler equations.
//!
//! Waves: `S_L <= S_M <= S_R` (Einfeldt estimates for `S_L`, `S_R`), the contact speed
//! `S_M = (p_R - p_L + rho_L u_L (S_L - u_L) - rho_R u_R (S_R - u_R))
//!        / (rho_L (S_L - u_L) - rho_R (S_R - u_R))`.
//! Flux: `F = F_K + s (U*_K - U_K)` with `K = L, s = min(S_L, 0)` if `S_M >= 0`, else
//! `K = R, s = max(S_R, 0)`; this covers all four HLLC cases without branches and gives
//! exactly `F_K` for supersonic faces. Star state
//! `U*_K = rho_K (S_K - u_K) / (S_K - S_M) [1, S_M, v_K, w_K,
//!  E_K / rho_K + (S_M - u_K) (S_M + p_K / (rho_K (S_K - u_K)))]`.
//! Left/right and the local frame as in [`crate::rsolvers`].

use super::{einfeldt_speeds, RiemannFlux};
use crate::{IDN, IPR, IVX, IVY, IVZ, NVAR};

/// The HLLC solver.
pub struct Hllc;

impl RiemannFlux for Hllc {
    #[inline(always)]
    fn flux(gamma: f64, l: [f64; NVAR], r: [f64; NVAR]) -> [f64; NVAR] {
        // One division for both inverse densities.
        let inv = 1.0 / (l[IDN] * r[IDN]);
        let cl = (gamma * l[IPR] * (r[IDN] * inv)).sqrt();
        let cr = (gamma * r[IPR] * (l[IDN] * inv)).sqrt();
        let (sl, sr) = einfeldt_speeds(&l, &r, cl, cr);
        let ml = l[IDN] * (sl - l[IVX]);
        let mr = r[IDN] * (sr - r[IVX]);
        let sm = (r[IPR] - l[IPR] + ml * l[IVX] - mr * r[IVX]) / (ml - mr);
        let left = sm >= 0.0;
        let k = if left { l } else { r };
        let sk = if left { sl } else { sr };
        let s = if left { sl.min(0.0) } else { sr.max(0.0) };
        let (rho, u, v, w, p) = (k[IDN], k[IVX], k[IVY], k[IVZ], k[IPR]);
        let e = p / (gamma - 1.0) + 0.5 * rho * (u * u + v * v + w * w);
        let mu = rho * u;
        // U*_K with one division: q = 1 / (S_K - S_M), fac = rho (S_K - u) q,
        // E* = (S_K - u) q E + fac (S_M - u) S_M + (S_M - u) p q.
        let q = 1.0 / (sk - sm);
        let sku = sk - u;
        let fac = rho * sku * q;
        let smu = sm - u;
        let est = sku * q * e + fac * smu * sm + smu * p * q;
        [
            mu + s * (fac - rho),
            mu * u + p + s * (fac * sm - mu),
            mu * v + s * (fac * v - rho * v),
            mu * w + s * (fac * w - rho * w),
            (e + p) * u + s * (est - e),
        ]
    }
}
