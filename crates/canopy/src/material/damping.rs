//! Stiffness-proportional (Rayleigh) damping, a layer over any [`MembraneMaterial`]: the
//! viscous stress
//!
//! `S_v = beta C0 : dE/dt`
//!
//! with `C0` the material's small-strain stiffness
//! ([`MembraneMaterial::stiffness_contraction`]) and `beta` the damping time. It vanishes for
//! rigid motion (`dE/dt = 0`) and damps the mode of frequency `w` by the fraction
//! `beta w / 2`. The element kernel adds it to taut and wrinkled elements; slack elements carry
//! no fabric stress.

use super::MembraneMaterial;

/// The damping layer: the damping time `beta`, s (zero: none).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StiffnessDamping {
    /// Damping time beta, s.
    pub time_s: f64,
}

impl StiffnessDamping {
    /// Any damping.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.time_s > 0.0
    }

    /// `S_v = beta C0 : dE/dt` of material `m` at the strain rate `rate = dE/dt`
    /// (`[dE11, dE22, 2 dE12]`, 1/s), Pa.
    #[inline]
    pub fn stress<M: MembraneMaterial>(&self, m: &M, rate: [f64; 3]) -> [f64; 3] {
        m.stiffness_contraction(self.time_s, rate)
    }
}
