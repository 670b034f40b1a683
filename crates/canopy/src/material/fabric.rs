//! The canopy fabric's configuration (`canopy.membrane`): the orthotropic law's constants
//! ([`super::OrthotropicFabric::from_fabric`]), the part's thickness and density, and the
//! layers over the law (liner, damping; [`super::MembraneMat::from_fabric`]).

use paradyn_core::error::check;
use paradyn_core::{InputError, InputResult};
use serde::{Deserialize, Serialize};

/// Orthotropic fabric (paper eq. 22) of the canopy membrane (`canopy.membrane`).
///
/// `eps1 = (sig1 - nu12 sig2) / E1`, `eps2 = (sig2 - nu21 sig1) / E2` with `nu21 = nu12 E2 / E1`
/// (symmetry of the compliance), `2 eps12 = tau / G12 + alpha tau^3`. Direction 1 is the warp,
/// at `warp_angle_deg` from the gore centreline (disk) or the meridian (band).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FabricParams {
    /// Thickness t, m. Default 1e-4 (Table 2).
    pub thickness_m: f64,
    /// Density, kg/m^3. Default 5880 (Table 2).
    pub density_kg_m3: f64,
    /// Warp modulus E1, Pa. Default 4.309e8 (Table 2).
    pub e1_pa: f64,
    /// Fill modulus E2, Pa. Default 4.309e8 (Table 2 gives one modulus).
    pub e2_pa: f64,
    /// Poisson's ratio nu12 (nu1 of eq. 22). Default 0.3 (Table 2).
    pub nu12: f64,
    /// Shear modulus G12, Pa. Default none: isotropic value E1 / (2 (1 + nu12)).
    pub g12_pa: Option<f64>,
    /// Nonlinear shear coefficient alpha of eq. 22, 1/Pa^3. Default 0 (linear shear).
    pub shear_alpha_per_pa3: f64,
    /// Angle of the warp from the gore centreline (disk) / meridian (band), degrees. Default 0.
    pub warp_angle_deg: f64,
    /// Stiffness kept in compression, as a fraction of the fabric stiffness (a "liner" that
    /// regularises wrinkled regions). Default 0 (pure tension field).
    pub liner_fraction: f64,
    /// Stiffness-proportional damping time beta, s: the stress gets `beta * C : dE/dt`.
    /// Default 2e-6 s (about 10 % of critical at the highest mode of the default mesh).
    pub damping_time_s: f64,
}

impl Default for FabricParams {
    fn default() -> Self {
        Self {
            thickness_m: 1e-4,
            density_kg_m3: 5880.0,
            e1_pa: 4.309e8,
            e2_pa: 4.309e8,
            nu12: 0.3,
            g12_pa: None,
            shear_alpha_per_pa3: 0.0,
            warp_angle_deg: 0.0,
            liner_fraction: 0.0,
            damping_time_s: 2e-6,
        }
    }
}

impl FabricParams {
    /// G12, Pa (the isotropic value when not given).
    pub fn g12(&self) -> f64 {
        self.g12_pa
            .unwrap_or(self.e1_pa / (2.0 * (1.0 + self.nu12)))
    }

    /// nu21 = nu12 E2 / E1.
    pub fn nu21(&self) -> f64 {
        self.nu12 * self.e2_pa / self.e1_pa
    }

    /// Areal density rho t, kg/m^2.
    pub fn areal_density(&self) -> f64 {
        self.density_kg_m3 * self.thickness_m
    }

    /// Validate; keys are relative (`thickness_m`).
    pub fn validate(&self) -> InputResult {
        check::positive("thickness_m", self.thickness_m)?;
        check::positive("density_kg_m3", self.density_kg_m3)?;
        check::positive("e1_pa", self.e1_pa)?;
        check::positive("e2_pa", self.e2_pa)?;
        check::in_range("nu12", self.nu12, 0.0, 0.499)?;
        if self.nu12 * self.nu21() >= 1.0 {
            return Err(InputError::new(
                "nu12",
                format!(
                    "nu12 nu21 = {} must be < 1 for a positive-definite fabric",
                    self.nu12 * self.nu21()
                ),
            ));
        }
        if let Some(g) = self.g12_pa {
            check::positive("g12_pa", g)?;
        }
        check::non_negative("shear_alpha_per_pa3", self.shear_alpha_per_pa3)?;
        check::in_range("warp_angle_deg", self.warp_angle_deg, -180.0, 180.0)?;
        check::in_range("liner_fraction", self.liner_fraction, 0.0, 1.0)?;
        check::non_negative("damping_time_s", self.damping_time_s)?;
        Ok(())
    }
}
