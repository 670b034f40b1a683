//! The orthotropic St Venant-Kirchhoff fabric with nonlinear shear (paper eq. 22), in the
//! warp/fill basis, with `E = [E11, E22, 2 E12]` and `S = [S11, S22, S12]`:
//!
//! `S11 = C11 E11 + C12 E22`, `S22 = C12 E11 + C22 E22`, with
//! `C11 = E1 / (1 - nu12 nu21)`, `C22 = E2 / (1 - nu12 nu21)`, `C12 = nu12 E2 / (1 - nu12 nu21)`,
//! and the shear `gamma = 2 E12 = tau / G12 + alpha tau^3`, inverted for `S12 = tau` by
//! Newton's method (monotone from `tau = G12 gamma`, which lies on the convex side).
//!
//! Energy density `W = (S11 E11 + S22 E22) / 2 + S12 gamma - U12` with the shear's
//! complementary energy `U12 = S12^2 / (2 G12) + alpha S12^4 / 4` (`S12 gamma / 2` for linear
//! shear). Its tension-field state is the closed form or the direction solve of
//! [`super::wrinkling`] ([`Compliance::wrinkled_state`]).

use super::wrinkling::{Compliance, Relaxed};
use super::{FabricParams, MembraneMaterial};

/// The orthotropic fabric's constants, precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrthotropicFabric {
    /// C11, Pa.
    pub c11: f64,
    /// C22, Pa.
    pub c22: f64,
    /// C12, Pa.
    pub c12: f64,
    /// G12, Pa.
    pub g12: f64,
    /// alpha of eq. 22, 1/Pa^3.
    pub alpha: f64,
    /// Compliance constants of the wrinkled solve, derived from the fields above by
    /// [`OrthotropicFabric::from_fabric`] (keep them in step when changing a modulus by hand).
    pub compliance: Compliance,
}

impl OrthotropicFabric {
    /// From fabric parameters.
    pub fn from_fabric(f: &FabricParams) -> Self {
        let d = 1.0 - f.nu12 * f.nu21();
        let (c11, c22, c12, g12) = (f.e1_pa / d, f.e2_pa / d, f.nu12 * f.e2_pa / d, f.g12());
        Self {
            c11,
            c22,
            c12,
            g12,
            alpha: f.shear_alpha_per_pa3,
            compliance: Compliance::new(c11, c22, c12, g12, f.shear_alpha_per_pa3),
        }
    }
}

impl MembraneMaterial for OrthotropicFabric {
    /// `S11 = C11 E11 + C12 E22`, `S22 = C12 E11 + C22 E22`, `S12` from
    /// `gamma = S12 / G12 + alpha S12^3` ([`shear_stress`]); `W` as in the module docs.
    #[inline]
    fn stress_energy(&self, e: [f64; 3]) -> ([f64; 3], f64) {
        let s11 = self.c11 * e[0] + self.c12 * e[1];
        let s22 = self.c12 * e[0] + self.c22 * e[1];
        let s12 = shear_stress(e[2], self.g12, self.alpha);
        let w = 0.5 * (s11 * e[0] + s22 * e[1])
            + if self.alpha == 0.0 {
                0.5 * s12 * e[2]
            } else {
                // W = S12 gamma - U with U = S12^2 / (2 G) + alpha S12^4 / 4.
                s12 * e[2] - s12 * s12 / (2.0 * self.g12) - 0.25 * self.alpha * s12.powi(4)
            };
        ([s11, s22, s12], w)
    }

    /// `k C0 : X = [k (C11 X1 + C12 X2), k (C12 X1 + C22 X2), k G12 X3]`.
    #[inline]
    fn stiffness_contraction(&self, k: f64, x: [f64; 3]) -> [f64; 3] {
        [
            k * (self.c11 * x[0] + self.c12 * x[1]),
            k * (self.c12 * x[0] + self.c22 * x[1]),
            k * self.g12 * x[2],
        ]
    }

    /// `max(C11, C22, G12)`.
    #[inline]
    fn wave_modulus(&self) -> f64 {
        self.c11.max(self.c22).max(self.g12)
    }

    /// [`Compliance::wrinkled_state`].
    #[inline]
    fn wrinkled_state(&self, e: [f64; 3], em: f64, er: f64) -> Relaxed {
        self.compliance.wrinkled_state(e, em, er)
    }
}

/// Shear stress from engineering shear strain: solve `gamma = tau / G + alpha tau^3`.
#[inline]
pub fn shear_stress(gamma: f64, g: f64, alpha: f64) -> f64 {
    let mut tau = g * gamma;
    if alpha == 0.0 {
        return tau;
    }
    for _ in 0..30 {
        let r = tau / g + alpha * tau * tau * tau - gamma;
        let d = 1.0 / g + 3.0 * alpha * tau * tau;
        let step = r / d;
        tau -= step;
        if step.abs() <= 1e-14 * tau.abs() {
            break;
        }
    }
    tau
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nonlinear_shear_inverts_eq_22() {
        let (g, alpha) = (1.6e8, 1e-24);
        for gamma in [-0.05, -1e-3, 0.0, 2e-4, 0.01, 0.1] {
            let tau = shear_stress(gamma, g, alpha);
            let back = tau / g + alpha * tau.powi(3);
            assert!(
                (back - gamma).abs() <= 1e-12 * gamma.abs().max(1e-12),
                "{gamma}"
            );
        }
        assert_eq!(shear_stress(0.01, g, 0.0), g * 0.01);
    }
}
