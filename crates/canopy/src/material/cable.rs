//! Tension-only damped cables (suspension lines, radial tapes, rings), paper eq. 23: the
//! axial force
//!
//! `N = 0` for `eps <= 0`, `N = max(p(eps) + C deps/dt, 0)` for `eps > 0`,
//!
//! with the engineering strain `eps = l / L0 - 1`, `p` linear (`E A eps`) or tabulated
//! ([`tabulated_or_linear`]) and the damping `C`; the strain energy is `L0 int_0^eps p`.
//! The tape's configuration ([`TapeParams`]) is here too; the element kinematics are in
//! [`crate::fem::cable`].

use paradyn_core::error::check;
use paradyn_core::InputResult;
use serde::{Deserialize, Serialize};

/// A reinforcing tape (radial tapes, rings): a tension-only band of width `canopy.tape_width_m`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TapeParams {
    /// Thickness, m. Default 1e-3 (Table 2).
    pub thickness_m: f64,
    /// Density, kg/m^3. Default 6800 (Table 2).
    pub density_kg_m3: f64,
    /// Young's modulus, Pa. Default 4.309e8 (seams and edges), 5.309e8 (vent), Table 2.
    pub modulus_pa: f64,
    /// Poisson's ratio (Table 2: 0.14). Not used by the one-dimensional tape model.
    pub poisson: f64,
    /// Damping C of eq. 23 (F = p(eps) + C deps/dt), N s. Default 0.05.
    pub damping_n_s: f64,
}

impl TapeParams {
    /// Seam and edge reinforcement of Table 2.
    pub fn seam_default() -> Self {
        Self {
            thickness_m: 1e-3,
            density_kg_m3: 6800.0,
            modulus_pa: 4.309e8,
            poisson: 0.14,
            damping_n_s: 0.05,
        }
    }

    /// Vent (aperture) reinforcement of Table 2.
    pub fn vent_default() -> Self {
        Self {
            modulus_pa: 5.309e8,
            ..Self::seam_default()
        }
    }

    /// Validate; keys are relative.
    pub fn validate(&self) -> InputResult {
        check::positive("thickness_m", self.thickness_m)?;
        check::positive("density_kg_m3", self.density_kg_m3)?;
        check::positive("modulus_pa", self.modulus_pa)?;
        check::in_range("poisson", self.poisson, 0.0, 0.5)?;
        check::non_negative("damping_n_s", self.damping_n_s)?;
        Ok(())
    }
}

impl Default for TapeParams {
    fn default() -> Self {
        Self::seam_default()
    }
}

/// Cable material, precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct CableMat {
    /// Axial stiffness E A, N.
    pub ea: f64,
    /// Mass per unit length, kg/m.
    pub mass_per_length: f64,
    /// Damping C, N s.
    pub damping: f64,
    /// Optional `[strain, tension]` table (empty: linear).
    pub table: Vec<[f64; 2]>,
}

impl CableMat {
    /// Largest tangent stiffness d p / d eps, N (for the stable step).
    pub fn max_stiffness(&self) -> f64 {
        let mut k: f64 = if self.table.is_empty() { self.ea } else { 0.0 };
        let mut prev = [0.0, 0.0];
        for p in &self.table {
            k = k.max((p[1] - prev[1]) / (p[0] - prev[0]));
            prev = *p;
        }
        k
    }

    /// Tension p(eps) without damping, N.
    #[inline]
    pub fn tension(&self, eps: f64) -> f64 {
        tabulated_or_linear(&self.table, self.ea, eps)
    }

    /// Axial force of a taut element (`eps > 0`) at strain rate `rate` (1/s), never
    /// compressive: `N = max(p(eps) + C deps/dt, 0)`, N.
    #[inline]
    pub fn axial_force(&self, eps: f64, rate: f64) -> f64 {
        let p = if self.table.is_empty() {
            self.ea * eps
        } else {
            self.tension(eps)
        };
        (p + self.damping * rate).max(0.0)
    }

    /// Strain energy of an element of reference length `l0` at strain `eps`, J (exact for the
    /// linear law; trapezoidal over the table otherwise).
    pub fn energy(&self, eps: f64, l0: f64) -> f64 {
        if eps <= 0.0 {
            return 0.0;
        }
        if self.table.is_empty() {
            return 0.5 * self.ea * eps * eps * l0;
        }
        let mut w = 0.0;
        let mut prev = [0.0, 0.0];
        for p in &self.table {
            if eps <= p[0] {
                return (w + 0.5 * (prev[1] + self.tension(eps)) * (eps - prev[0])) * l0;
            }
            w += 0.5 * (prev[1] + p[1]) * (p[0] - prev[0]);
            prev = *p;
        }
        (w + 0.5 * (prev[1] + self.tension(eps)) * (eps - prev[0])) * l0
    }
}

/// `p(eps)` from a table (see [`crate::LineParams::tension_table`]) or `ea * eps` when empty.
pub fn tabulated_or_linear(table: &[[f64; 2]], ea: f64, eps: f64) -> f64 {
    if eps <= 0.0 {
        return 0.0;
    }
    if table.is_empty() {
        return ea * eps;
    }
    let mut prev = [0.0, 0.0];
    for p in table {
        if eps <= p[0] {
            return prev[1] + (p[1] - prev[1]) * (eps - prev[0]) / (p[0] - prev[0]);
        }
        prev = *p;
    }
    let n = table.len();
    let before = if n >= 2 { table[n - 2] } else { [0.0, 0.0] };
    let slope = (prev[1] - before[1]) / (prev[0] - before[0]);
    prev[1] + slope * (eps - prev[0])
}

/// The linear cable of the cable tests (`ea` 1000 N, 0.01 kg/m, damping 5 N s).
#[cfg(test)]
pub(crate) fn test_mat() -> CableMat {
    CableMat {
        ea: 1000.0,
        mass_per_length: 0.01,
        damping: 5.0,
        table: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use super::test_mat as mat;

    #[test]
    fn table_energy_integrates_tension() {
        let m = CableMat {
            table: vec![[0.01, 10.0], [0.02, 30.0]],
            ..mat()
        };
        assert_eq!(m.max_stiffness(), 2000.0);
        // Energy = area under p: 0.05 + 0.2 at eps = 0.02, per unit length.
        assert!((m.energy(0.02, 1.0) - 0.25).abs() < 1e-12);
        assert!((m.energy(0.005, 2.0) - 2.0 * 0.5 * 5.0 * 0.005).abs() < 1e-12);
    }
}
