//! Materials of the canopy's parts, behind one interface: the membrane laws
//! ([`MembraneMaterial`], registered in [`FabricLaw`]), the layers over any of them (tension-field
//! wrinkling, [`wrinkling`]; a liner; stiffness-proportional damping, [`damping`]) assembled per
//! part in [`MembraneMat`], and the tension-only cable law ([`CableMat`]). Both the solver
//! ([`crate::fem`]) and the canopy configuration ([`crate::geometry`]) depend on this module,
//! neither on the other.
//!
//! # Conventions
//! In-plane tensors in the warp/fill basis of the triangle's reference plane, in Voigt form:
//! the Green-Lagrange strain `E = (F^T F - I) / 2` as `[E11, E22, 2 E12]` (engineering shear)
//! and the second Piola-Kirchhoff stress as `[S11, S22, S12]`, so that `S : E = S1 E1 + S2 E2 +
//! S3 E3`. Stresses in Pa, energy densities in J/m^3 (per reference volume).
//!
//! # Adding a fabric law
//! One new file in this directory with a `Copy` type implementing [`MembraneMaterial`], and one
//! line in the `fabric_laws!` list of this module (`Variant(module::Type),`): the line declares the
//! module, re-exports the type, adds the [`FabricLaw`] variant and its dispatch. Build a part's
//! material with [`MembraneMat::new`].

pub mod cable;
pub mod damping;
pub mod fabric;
pub mod wrinkling;

pub use cable::{CableMat, TapeParams};
pub use damping::StiffnessDamping;
pub use fabric::FabricParams;
use wrinkling::Relaxed;

/// A hyperelastic membrane law (plane stress, total Lagrangian): a strain energy density
/// `W(E)` of the Green-Lagrange strain with the second Piola-Kirchhoff stress `S = dW/dE`,
/// in the Voigt form of the [module docs](self).
pub trait MembraneMaterial {
    /// The stress `S(E) = dW/dE` and the energy density `W(E)` (J/m^3) at the strain
    /// `e = [E11, E22, 2 E12]`, together (the element kernel needs both).
    fn stress_energy(&self, e: [f64; 3]) -> ([f64; 3], f64);

    /// The second Piola-Kirchhoff stress `S(E) = dW/dE`, `[S11, S22, S12]`, Pa.
    #[inline]
    fn stress(&self, e: [f64; 3]) -> [f64; 3] {
        self.stress_energy(e).0
    }

    /// The strain energy density `W(E)`, J/m^3 (zero at `E = 0`).
    #[inline]
    fn energy_density(&self, e: [f64; 3]) -> f64 {
        self.stress_energy(e).1
    }

    /// The small-strain stiffness `C0 = d^2 W / dE^2 (E = 0)` contracted with `x` and scaled
    /// by `k`: `k C0 : x`, Pa per unit of `x` (the liner's `liner C0 : E`, the damping's
    /// `beta C0 : dE/dt`).
    fn stiffness_contraction(&self, k: f64, x: [f64; 3]) -> [f64; 3];

    /// The largest in-plane wave modulus `max_i (C0)_ii` (with the shear modulus), Pa: the
    /// stable step takes the wave speed `sqrt(modulus / rho)`.
    fn wave_modulus(&self) -> f64;

    /// The wrinkled state of the tension-field layer ([`wrinkling`]), asked for when the
    /// smaller principal stress of `S(E)` is not positive but the larger principal strain
    /// `em + er` is (`em`, `er` the mean and radius of the principal strains): the uniaxial
    /// tension `S = sigma n n^T` maximising `sigma E_nn - U(sigma n n^T)` over directions `n`
    /// and `sigma > 0` (`U` the complementary energy), with its energy, state and wrinkling
    /// strain.
    fn wrinkled_state(&self, e: [f64; 3], em: f64, er: f64) -> Relaxed;
}

/// The registry of fabric laws: each line `Variant(module::Type),` declares the module (a file
/// of this directory), re-exports its type and makes it a [`FabricLaw`] variant, dispatched
/// statically (a `match`, no trait objects) by [`FabricLaw`]'s [`MembraneMaterial`] impl.
macro_rules! fabric_laws {
    ($($(#[$doc:meta])* $variant:ident($module:ident::$ty:ident),)+) => {
        $(pub mod $module;
        pub use $module::$ty;)+

        /// The fabric law of a membrane part, one variant per registered law.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum FabricLaw {
            $($(#[$doc])* $variant($ty),)+
        }

        $(impl From<$ty> for FabricLaw {
            fn from(m: $ty) -> Self {
                FabricLaw::$variant(m)
            }
        })+

        impl MembraneMaterial for FabricLaw {
            #[inline]
            fn stress_energy(&self, e: [f64; 3]) -> ([f64; 3], f64) {
                match self {
                    $(FabricLaw::$variant(m) => m.stress_energy(e),)+
                }
            }
            #[inline]
            fn stiffness_contraction(&self, k: f64, x: [f64; 3]) -> [f64; 3] {
                match self {
                    $(FabricLaw::$variant(m) => m.stiffness_contraction(k, x),)+
                }
            }
            #[inline]
            fn wave_modulus(&self) -> f64 {
                match self {
                    $(FabricLaw::$variant(m) => m.wave_modulus(),)+
                }
            }
            #[inline]
            fn wrinkled_state(&self, e: [f64; 3], em: f64, er: f64) -> Relaxed {
                match self {
                    $(FabricLaw::$variant(m) => m.wrinkled_state(e, em, er),)+
                }
            }
        }
    };
}

fabric_laws! {
    /// The orthotropic St Venant-Kirchhoff fabric with nonlinear shear (paper eq. 22).
    Orthotropic(orthotropic::OrthotropicFabric),
}

/// The material of a membrane part: a fabric law and the layers over it,
///
/// `S = R(S_law)(E) + liner C0 : E + beta C0 : dE/dt`,
///
/// with `R` the tension-field relaxation ([`wrinkling::relaxed_stress`]) when `wrinkling` is on
/// (else the plain law), the liner's stiffness kept in every state, and the damping
/// ([`StiffnessDamping`]) on taut and wrinkled elements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MembraneMat {
    /// The fabric law.
    pub law: FabricLaw,
    /// Tension-field wrinkling on.
    pub wrinkling: bool,
    /// Liner fraction: `liner C0 : E` added in every state (regularises wrinkled regions).
    pub liner: f64,
    /// Stiffness-proportional damping.
    pub damping: StiffnessDamping,
}

impl MembraneMat {
    /// A law with its layers.
    pub fn new(
        law: impl Into<FabricLaw>,
        wrinkling: bool,
        liner: f64,
        damping: StiffnessDamping,
    ) -> Self {
        Self {
            law: law.into(),
            wrinkling,
            liner,
            damping,
        }
    }

    /// The canopy fabric's: the orthotropic law, its liner and damping, with or without
    /// the wrinkling layer.
    pub fn from_fabric(f: &FabricParams, wrinkling: bool) -> Self {
        Self::new(
            OrthotropicFabric::from_fabric(f),
            wrinkling,
            f.liner_fraction,
            StiffnessDamping {
                time_s: f.damping_time_s,
            },
        )
    }

    /// The elastic response at `e` (no damping): the relaxed or plain law plus the liner,
    /// `[S11, S22, S12]` with energy density, state and tension direction.
    #[inline]
    pub fn elastic(&self, e: [f64; 3]) -> Relaxed {
        let mut r = if self.wrinkling {
            wrinkling::relaxed_stress(e, &self.law)
        } else {
            let (s, energy) = self.law.stress_energy(e);
            Relaxed {
                s,
                energy,
                ..Default::default()
            }
        };
        if self.liner > 0.0 {
            let l = self.law.stiffness_contraction(self.liner, e);
            r.s[0] += l[0];
            r.s[1] += l[1];
            r.s[2] += l[2];
            r.energy += 0.5 * (l[0] * e[0] + l[1] * e[1] + l[2] * e[2]);
        }
        r
    }

    /// Largest in-plane wave modulus with the liner (for the stable step),
    /// `(1 + liner) max_i (C0)_ii`, Pa.
    pub fn wave_modulus(&self) -> f64 {
        self.law.wave_modulus() * (1.0 + self.liner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contract of [`MembraneMaterial`], checked by central differences: `S = dW/dE`, and
    /// `C0 : x` is the derivative of `S` at `E = 0` along `x`.
    fn check_law<M: MembraneMaterial>(m: &M) {
        let e = [0.004, -0.002, 0.003];
        let s = m.stress(e);
        let h = 1e-7;
        for i in 0..3 {
            let (mut ep, mut em) = (e, e);
            ep[i] += h;
            em[i] -= h;
            let ds = (m.energy_density(ep) - m.energy_density(em)) / (2.0 * h);
            assert!(
                (ds - s[i]).abs() <= 1e-6 * s[i].abs().max(1e3),
                "{i}: {ds} vs {}",
                s[i]
            );
        }
        let x = [0.3, -0.7, 0.5];
        let c = m.stiffness_contraction(1.0, x);
        let sp = m.stress([h * x[0], h * x[1], h * x[2]]);
        let sm = m.stress([-h * x[0], -h * x[1], -h * x[2]]);
        for i in 0..3 {
            let d = (sp[i] - sm[i]) / (2.0 * h);
            assert!(
                (d - c[i]).abs() <= 1e-6 * c[i].abs(),
                "{i}: {d} vs {}",
                c[i]
            );
        }
    }

    #[test]
    fn the_fabric_laws_keep_the_contract() {
        let f = FabricParams {
            e2_pa: 2e8,
            g12_pa: Some(5e7),
            nu12: 0.25,
            shear_alpha_per_pa3: 2e-20,
            ..FabricParams::default()
        };
        for law in [
            FabricLaw::from(OrthotropicFabric::from_fabric(&FabricParams::default())),
            FabricLaw::from(OrthotropicFabric::from_fabric(&f)),
        ] {
            check_law(&law);
        }
    }
}
