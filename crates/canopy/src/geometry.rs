//! Disk-gap-band (DGB) canopy and suspension-line parameters, with the analytic areas,
//! masses and mass properties derived from them (config sections `canopy` and `lines`).
//!
//! # DGB geometry (paper sec. 2, notes on Table 2)
//! All lengths scale with the construct (nominal) diameter `Dc`:
//! - vent diameter `Dv = vent_diameter_ratio * Dc`, disk diameter `Dd = disk_diameter_ratio * Dc`;
//! - the **disk** is a flat annulus from `Dv/2` to `Dd/2`, made of `N` sector gores:
//!   `S_disk = pi/4 (Dd^2 - Dv^2)`, `S_vent = pi/4 Dv^2`;
//! - the **gap** is an open cylindrical ring of diameter `Dd` and height `Hg = gap_width_ratio Dc`,
//!   crossed only by the radial tapes: `S_gap = pi Dd Hg`;
//! - the **band** is a cylinder of diameter `Dd` and height `HB = band_width_ratio Dc`, made of `N`
//!   rectangular gores: `S_band = pi Dd HB`.
//!
//! The nominal area is `S0 = pi Dc^2 / 4` ([`CanopyParams::nominal_area_m2`]); it counts vent,
//! disk, gap and band. With the Viking proportions (0.726, 0.0738, 0.0424, 0.1209) the four parts
//! are 0.0043 + 0.4097 + 0.0967 + 0.2757 = 0.7864 Dc^2, within 0.2 % of pi/4
//! ([`CanopyParams::total_area_m2`] is the sum). Cloth area = disk + band (about 38.5 m^2 for
//! Dc = 7.5 m); geometric porosity = (vent + gap) / S0, about 12.9 %.
//!
//! Every gore panel is developable (disk gores are plane sectors, band gores rectangles rolled
//! onto the cylinder), so this constructed geometry is the stress-free state of the fabric.
//!
//! # Material meridian coordinate
//! A material point of the canopy is named by `(s, theta)`: `s` is the arc length along the
//! constructed meridian from the vent edge (disk `0..l_d` with `l_d = (Dd - Dv)/2`, gap
//! `l_d..l_d+Hg`, band `l_d+Hg..l_tot`, `l_tot = l_d + Hg + HB`), `theta` the hoop angle. Radial
//! tapes run along the gore seams over the whole meridian; reinforcing rings sit at the vent
//! (`s = 0`, vent material), the disk edge, the band top and the skirt (`s = l_tot`).
//!
//! # Mesh frame
//! Canopy meshes use their own frame ([`crate::frame`]): confluence point O at the origin,
//! symmetry axis +z with the apex at the top (z > 0); [`mesh_to_body`] maps to the parachute
//! body frame.
//!
//! # Inflated design shape
//! Along the seams the meridian keeps its constructed length: the disk is wrapped
//! isometrically onto a sphere of radius `Rs = (Dd/2) / phi_e` (`phi_e` =
//! `inflated_disk_half_angle_deg`), so flat radius `rho` goes to polar angle `rho / Rs`; gap and
//! band continue as a straight cone flared by `inflated_band_flare_deg` from the axis (0 =
//! cylinder); the lines run straight from the skirt to O with length `L`. The hoop
//! circumference shrinks, so between two seams each gore bulges outward as a circular arc of its
//! constructed width (the mesh does this; the mass properties below neglect the bulge and put
//! the cloth on the seam surface of revolution). The bulge is horizontal, at the seam's
//! height, so along and across the gores the fabric is stretched against the flat pattern,
//! by up to 15 % on the coarse test mesh and 19 % on the default mesh (near the disk edge;
//! 11,760 of the default mesh's 45,720 triangle edges by more than 1 %): the design shape is a
//! geometric start, not an equilibrium, and springs when released unloaded. `coeffs` starts
//! from it relaxed under the dynamic pressure (`paradyn_sim::fsi::relaxed_shape`, docs/fsi.md);
//! the folded cone of `inflate` is strain-free (no edge longer than in the pattern).

use std::f64::consts::PI;

use paradyn_core::error::check;
use paradyn_core::{InputError, InputResult, Vec3};
use serde::{Deserialize, Serialize};

pub use crate::frame::{body_to_mesh, mesh_to_body, mesh_to_body_matrix};
use crate::material::cable::tabulated_or_linear;
pub use crate::material::{FabricParams, TapeParams};
use crate::solver::SolverParams;

/// Mesh resolution (`canopy.mesh`). The defaults give 15,240 triangles (the paper: 14,888) and
/// 1,872 suspension-line elements (the paper's count) plus tapes and rings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshParams {
    /// Element rows along a disk gore's meridian. Default 34.
    pub disk_radial_divisions: usize,
    /// Tape elements across the gap. Default 3.
    pub gap_divisions: usize,
    /// Element rows along a band gore. Default 13.
    pub band_divisions: usize,
    /// Elements across one gore at the disk edge and on the band; disk rows nearer the vent
    /// get proportionally fewer (at least 1). Default 10.
    pub hoop_divisions: usize,
    /// Elements per suspension line. Default 78 (1,872 for 24 lines, Table 1).
    pub line_divisions: usize,
}

impl Default for MeshParams {
    fn default() -> Self {
        Self {
            disk_radial_divisions: 34,
            gap_divisions: 3,
            band_divisions: 13,
            hoop_divisions: 10,
            line_divisions: 78,
        }
    }
}

impl MeshParams {
    /// Validate; keys are relative.
    pub fn validate(&self) -> InputResult {
        let pos = |k: &str, v: usize, max: usize| {
            if v == 0 || v > max {
                Err(InputError::new(
                    k,
                    format!("must be an integer in [1, {max}], got {v}"),
                ))
            } else {
                Ok(())
            }
        };
        pos("disk_radial_divisions", self.disk_radial_divisions, 1000)?;
        pos("gap_divisions", self.gap_divisions, 1000)?;
        pos("band_divisions", self.band_divisions, 1000)?;
        pos("hoop_divisions", self.hoop_divisions, 1000)?;
        pos("line_divisions", self.line_divisions, 10000)?;
        Ok(())
    }
}

/// Most canopy triangles a generated mesh may have (an upper bound from the mesh counts,
/// checked before meshing): 130 times the default's, a few GB with the coupling's buffers.
pub const MAX_TRIANGLES: f64 = 2e6;

/// Most suspension-line and tape elements a generated mesh may have.
pub const MAX_SEGMENTS: f64 = 1e6;

/// The canopy (config section `canopy`). Default: the paper's DGB.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CanopyParams {
    /// Construct (nominal) diameter Dc, m. Default 7.5.
    pub nominal_diameter_m: f64,
    /// Disk diameter / Dc. Default 0.726 (Viking DGB).
    pub disk_diameter_ratio: f64,
    /// Vent diameter / Dc. Default 0.0738.
    pub vent_diameter_ratio: f64,
    /// Gap height / Dc. Default 0.0424.
    pub gap_width_ratio: f64,
    /// Band height / Dc. Default 0.1209.
    pub band_width_ratio: f64,
    /// Width B of the radial and reinforcing tapes, m. Default 0.02.
    pub tape_width_m: f64,
    /// Number of gores N (= radial tapes = suspension lines). Default 24.
    pub gores: usize,
    /// Canopy fabric.
    pub membrane: FabricParams,
    /// Radial tapes and edge rings (disk edge, band top, skirt): Table 2 seam & edge.
    pub seam: TapeParams,
    /// Vent ring: Table 2 aperture reinforcement.
    pub vent_reinforcement: TapeParams,
    /// Polar half-angle of the inflated disk's sphere at the disk edge, degrees. Default 45
    /// (projected diameter about 0.65 Dc).
    pub inflated_disk_half_angle_deg: f64,
    /// Flare of the inflated gap and band from the axis, degrees (positive outward). Default 0.
    pub inflated_band_flare_deg: f64,
    /// Radius of the folded cone at the vent edge / Dc. Default 0.01.
    pub folded_vent_radius_ratio: f64,
    /// Radius of the folded cone's skirt opening / Dc. Default 0.06.
    pub folded_skirt_radius_ratio: f64,
    /// Mesh resolution.
    pub mesh: MeshParams,
    /// Structural solver knobs.
    pub solver: SolverParams,
}

impl Default for CanopyParams {
    fn default() -> Self {
        Self {
            nominal_diameter_m: 7.5,
            disk_diameter_ratio: 0.726,
            vent_diameter_ratio: 0.0738,
            gap_width_ratio: 0.0424,
            band_width_ratio: 0.1209,
            tape_width_m: 0.02,
            gores: 24,
            membrane: FabricParams::default(),
            seam: TapeParams::seam_default(),
            vent_reinforcement: TapeParams::vent_default(),
            inflated_disk_half_angle_deg: 45.0,
            inflated_band_flare_deg: 0.0,
            folded_vent_radius_ratio: 0.01,
            folded_skirt_radius_ratio: 0.06,
            mesh: MeshParams::default(),
            solver: SolverParams::default(),
        }
    }
}

impl CanopyParams {
    /// Config section name.
    pub const SECTION: &'static str = "canopy";

    /// Validate; keys are prefixed `canopy.`.
    pub fn validate(&self) -> InputResult {
        self.validate_inner().map_err(|e| e.within(Self::SECTION))
    }

    fn validate_inner(&self) -> InputResult {
        check::positive("nominal_diameter_m", self.nominal_diameter_m)?;
        check::in_range("disk_diameter_ratio", self.disk_diameter_ratio, 0.05, 1.0)?;
        check::in_range("vent_diameter_ratio", self.vent_diameter_ratio, 0.0, 0.5)?;
        if self.vent_diameter_ratio <= 0.0 || self.vent_diameter_ratio >= self.disk_diameter_ratio {
            return Err(InputError::new(
                "vent_diameter_ratio",
                format!(
                    "must be > 0 and below disk_diameter_ratio {}, got {}",
                    self.disk_diameter_ratio, self.vent_diameter_ratio
                ),
            ));
        }
        check::in_range("gap_width_ratio", self.gap_width_ratio, 0.0, 0.5)?;
        check::in_range("band_width_ratio", self.band_width_ratio, 0.0, 1.0)?;
        if self.band_width_ratio <= 0.0 {
            return Err(InputError::new("band_width_ratio", "must be > 0, got 0"));
        }
        check::positive("tape_width_m", self.tape_width_m)?;
        if self.gores < 3 || self.gores > 1000 {
            return Err(InputError::new(
                "gores",
                format!("must be an integer in [3, 1000], got {}", self.gores),
            ));
        }
        self.membrane.validate().map_err(|e| e.within("membrane"))?;
        self.seam.validate().map_err(|e| e.within("seam"))?;
        self.vent_reinforcement
            .validate()
            .map_err(|e| e.within("vent_reinforcement"))?;
        check::in_range(
            "inflated_disk_half_angle_deg",
            self.inflated_disk_half_angle_deg,
            1.0,
            120.0,
        )?;
        check::in_range(
            "inflated_band_flare_deg",
            self.inflated_band_flare_deg,
            -60.0,
            60.0,
        )?;
        check::in_range(
            "folded_vent_radius_ratio",
            self.folded_vent_radius_ratio,
            0.0,
            self.vent_diameter_ratio / 2.0,
        )?;
        check::in_range(
            "folded_skirt_radius_ratio",
            self.folded_skirt_radius_ratio,
            0.0,
            self.disk_diameter_ratio / 2.0,
        )?;
        let l_tot = self.meridian_length_m() / self.nominal_diameter_m;
        if (self.folded_skirt_radius_ratio - self.folded_vent_radius_ratio).abs() >= l_tot {
            return Err(InputError::new(
                "folded_skirt_radius_ratio",
                "the folded cone's radius change exceeds the meridian length",
            ));
        }
        self.mesh.validate().map_err(|e| e.within("mesh"))?;
        let m = &self.mesh;
        let triangles = self.gores as f64
            * m.hoop_divisions as f64
            * 2.0
            * (m.disk_radial_divisions + m.band_divisions) as f64;
        let segments = self.gores as f64 * (m.line_divisions + 2 * m.gap_divisions) as f64;
        if triangles > MAX_TRIANGLES || segments > MAX_SEGMENTS {
            return Err(InputError::new(
                "mesh",
                format!(
                    "gores x hoop_divisions x (disk_radial_divisions + band_divisions) gives up \
                     to {} triangles and {} line and tape elements (at most {} and {}; the \
                     default mesh has 15,240 triangles)",
                    check::num(triangles),
                    check::num(segments),
                    check::num(MAX_TRIANGLES),
                    check::num(MAX_SEGMENTS)
                ),
            ));
        }
        self.solver.validate().map_err(|e| e.within("solver"))?;
        Ok(())
    }

    /// Dc, m.
    pub fn dc(&self) -> f64 {
        self.nominal_diameter_m
    }
    /// Disk diameter Dd, m.
    pub fn disk_diameter_m(&self) -> f64 {
        self.disk_diameter_ratio * self.dc()
    }
    /// Vent diameter Dv, m.
    pub fn vent_diameter_m(&self) -> f64 {
        self.vent_diameter_ratio * self.dc()
    }
    /// Gap height Hg, m.
    pub fn gap_width_m(&self) -> f64 {
        self.gap_width_ratio * self.dc()
    }
    /// Band height HB, m.
    pub fn band_width_m(&self) -> f64 {
        self.band_width_ratio * self.dc()
    }
    /// Meridian length of the disk l_d = (Dd - Dv) / 2, m.
    pub fn disk_meridian_m(&self) -> f64 {
        0.5 * (self.disk_diameter_m() - self.vent_diameter_m())
    }
    /// Whole constructed meridian l_tot = l_d + Hg + HB (vent edge to skirt), m.
    pub fn meridian_length_m(&self) -> f64 {
        self.disk_meridian_m() + self.gap_width_m() + self.band_width_m()
    }
    /// Nominal area S0 = pi Dc^2 / 4, m^2.
    pub fn nominal_area_m2(&self) -> f64 {
        PI * self.dc() * self.dc() / 4.0
    }
    /// Vent area pi Dv^2 / 4, m^2.
    pub fn vent_area_m2(&self) -> f64 {
        PI * self.vent_diameter_m().powi(2) / 4.0
    }
    /// Disk cloth area pi (Dd^2 - Dv^2) / 4, m^2.
    pub fn disk_area_m2(&self) -> f64 {
        PI * (self.disk_diameter_m().powi(2) - self.vent_diameter_m().powi(2)) / 4.0
    }
    /// Gap area pi Dd Hg, m^2.
    pub fn gap_area_m2(&self) -> f64 {
        PI * self.disk_diameter_m() * self.gap_width_m()
    }
    /// Band cloth area pi Dd HB, m^2.
    pub fn band_area_m2(&self) -> f64 {
        PI * self.disk_diameter_m() * self.band_width_m()
    }
    /// Vent + disk + gap + band, m^2 (close to S0 for Viking proportions).
    pub fn total_area_m2(&self) -> f64 {
        self.vent_area_m2() + self.disk_area_m2() + self.gap_area_m2() + self.band_area_m2()
    }
    /// Cloth area disk + band, m^2.
    pub fn cloth_area_m2(&self) -> f64 {
        self.disk_area_m2() + self.band_area_m2()
    }
    /// Geometric porosity (vent + gap) / S0.
    pub fn geometric_porosity(&self) -> f64 {
        (self.vent_area_m2() + self.gap_area_m2()) / self.nominal_area_m2()
    }
    /// Tape cross-section for `t`, m^2.
    pub fn tape_area_m2(&self, t: &TapeParams) -> f64 {
        self.tape_width_m * t.thickness_m
    }
    /// Total length of radial tapes (N seams over the whole meridian), m.
    pub fn radial_tape_length_m(&self) -> f64 {
        self.gores as f64 * self.meridian_length_m()
    }
    /// Total length of the seam-material rings (disk edge, band top, skirt), m.
    pub fn edge_ring_length_m(&self) -> f64 {
        3.0 * PI * self.disk_diameter_m()
    }
    /// Length of the vent ring, m.
    pub fn vent_ring_length_m(&self) -> f64 {
        PI * self.vent_diameter_m()
    }
    /// Membrane mass (cloth area x rho t), kg.
    pub fn membrane_mass_kg(&self) -> f64 {
        self.cloth_area_m2() * self.membrane.areal_density()
    }
    /// Mass of radial tapes and all rings, kg.
    pub fn tape_mass_kg(&self) -> f64 {
        let seam = self.tape_area_m2(&self.seam) * self.seam.density_kg_m3;
        let vent =
            self.tape_area_m2(&self.vent_reinforcement) * self.vent_reinforcement.density_kg_m3;
        seam * (self.radial_tape_length_m() + self.edge_ring_length_m())
            + vent * self.vent_ring_length_m()
    }
    /// Canopy mass: membrane + tapes and rings (lines excluded), kg.
    pub fn canopy_mass_kg(&self) -> f64 {
        self.membrane_mass_kg() + self.tape_mass_kg()
    }

    /// Constructed (stress-free) position `(r, z_rel)` of meridian coordinate `s`, with `z_rel`
    /// measured from the skirt plane upward.
    pub fn constructed_meridian(&self, s: f64) -> (f64, f64) {
        let ld = self.disk_meridian_m();
        let rd = 0.5 * self.disk_diameter_m();
        let l_tot = self.meridian_length_m();
        if s <= ld {
            (0.5 * self.vent_diameter_m() + s, l_tot - ld)
        } else {
            (rd, l_tot - s)
        }
    }

    /// Sphere radius Rs of the inflated disk, m.
    pub fn inflated_sphere_radius_m(&self) -> f64 {
        0.5 * self.disk_diameter_m() / self.inflated_disk_half_angle_deg.to_radians()
    }

    /// Inflated design position `(r, z_rel)` of meridian coordinate `s` along a seam, `z_rel`
    /// from the skirt plane upward.
    pub fn inflated_meridian(&self, s: f64) -> (f64, f64) {
        let ld = self.disk_meridian_m();
        let rs = self.inflated_sphere_radius_m();
        let phi_e = self.inflated_disk_half_angle_deg.to_radians();
        let beta = self.inflated_band_flare_deg.to_radians();
        let lb = self.gap_width_m() + self.band_width_m();
        let r_e = rs * phi_e.sin();
        let z_e = lb * beta.cos();
        if s <= ld {
            let phi = (0.5 * self.vent_diameter_m() + s) / rs;
            (rs * phi.sin(), z_e + rs * (phi.cos() - phi_e.cos()))
        } else {
            let u = s - ld;
            (r_e + u * beta.sin(), z_e - u * beta.cos())
        }
    }

    /// Folded (cone) position `(r, z_rel)` of meridian coordinate `s`, `z_rel` from the skirt
    /// plane upward: a straight generator of the constructed meridian length.
    pub fn folded_meridian(&self, s: f64) -> (f64, f64) {
        let l_tot = self.meridian_length_m();
        let r0 = self.folded_vent_radius_ratio * self.dc();
        let r1 = self.folded_skirt_radius_ratio * self.dc();
        let sin_a = (r1 - r0) / l_tot;
        let cos_a = (1.0 - sin_a * sin_a).sqrt();
        (r0 + s * sin_a, (l_tot - s) * cos_a)
    }

    /// Inflated radius at the disk edge (the design shape's largest radius when the band is
    /// not flared outward), m.
    pub fn inflated_radius_m(&self) -> f64 {
        let (r_e, _) = self.inflated_meridian(self.disk_meridian_m());
        let (r_s, _) = self.inflated_meridian(self.meridian_length_m());
        r_e.max(r_s)
    }

    /// Height of the inflated canopy from the skirt plane to the vent edge, m.
    pub fn inflated_height_m(&self) -> f64 {
        self.inflated_meridian(0.0).1
    }
}

/// Suspension lines (config section `lines`), one per gore seam, from the skirt to O.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LineParams {
    /// Line length L / Dc (skirt to confluence point). Default 1.713.
    pub length_ratio: f64,
    /// Cross-section, m^2. Default 4e-6 (Table 2).
    pub area_m2: f64,
    /// Density, kg/m^3. Default 5840 (Table 2).
    pub density_kg_m3: f64,
    /// Young's modulus, Pa. Default 1.2e12 (Table 2; wave speed about 14.3 km/s).
    pub modulus_pa: f64,
    /// Damping C of eq. 23, N s (`F = p(eps) + C deps/dt` while taut). Default 5 (about 10 %
    /// of critical at the highest mode of a default line element).
    pub damping_n_s: f64,
    /// Optional tabulated tension p(eps): `[[strain, tension_N], ...]`, strains strictly
    /// increasing and > 0, tensions >= 0; p(0) = 0 is implied, linear in between and extended
    /// with the last slope. Empty (default): `p = E A eps`.
    pub tension_table: Vec<[f64; 2]>,
}

impl Default for LineParams {
    fn default() -> Self {
        Self {
            length_ratio: 1.713,
            area_m2: 4e-6,
            density_kg_m3: 5840.0,
            modulus_pa: 1.2e12,
            damping_n_s: 5.0,
            tension_table: Vec::new(),
        }
    }
}

impl LineParams {
    /// Config section name.
    pub const SECTION: &'static str = "lines";

    /// Validate; keys are prefixed `lines.`.
    pub fn validate(&self) -> InputResult {
        self.validate_inner().map_err(|e| e.within(Self::SECTION))
    }

    fn validate_inner(&self) -> InputResult {
        check::in_range("length_ratio", self.length_ratio, 0.05, 100.0)?;
        check::positive("area_m2", self.area_m2)?;
        check::positive("density_kg_m3", self.density_kg_m3)?;
        check::positive("modulus_pa", self.modulus_pa)?;
        check::non_negative("damping_n_s", self.damping_n_s)?;
        let mut prev = [0.0, 0.0];
        for (i, p) in self.tension_table.iter().enumerate() {
            let key = format!("tension_table[{i}]");
            check::finite_all(&key, p)?;
            if p[0] <= prev[0] {
                return Err(InputError::new(
                    key,
                    format!(
                        "strain {} must be > 0 and above the previous row's {}",
                        p[0], prev[0]
                    ),
                ));
            }
            if p[1] < 0.0 {
                return Err(InputError::new(
                    key,
                    format!("tension {} must be >= 0", p[1]),
                ));
            }
            prev = *p;
        }
        Ok(())
    }

    /// Line length L = length_ratio Dc, m.
    pub fn line_length_m(&self, canopy: &CanopyParams) -> f64 {
        self.length_ratio * canopy.dc()
    }

    /// Mass of one line, kg.
    pub fn line_mass_kg(&self, canopy: &CanopyParams) -> f64 {
        self.density_kg_m3 * self.area_m2 * self.line_length_m(canopy)
    }

    /// Mass of all N lines, kg.
    pub fn lines_mass_kg(&self, canopy: &CanopyParams) -> f64 {
        canopy.gores as f64 * self.line_mass_kg(canopy)
    }

    /// Axial wave speed sqrt(E / rho), m/s.
    pub fn wave_speed_mps(&self) -> f64 {
        (self.modulus_pa / self.density_kg_m3).sqrt()
    }

    /// Tension p(eps) for eps > 0 (without damping), N.
    pub fn tension(&self, eps: f64) -> f64 {
        tabulated_or_linear(&self.tension_table, self.modulus_pa * self.area_m2, eps)
    }
}

/// Rigid-body mass properties of an axisymmetric body about the confluence point O.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Distance of the centre of mass from O along the axis towards the apex, m (body frame:
    /// the cm is at x = -cm_from_o_m).
    pub cm_from_o_m: f64,
    /// Moment of inertia about the symmetry axis, kg m^2.
    pub axial_inertia_kg_m2: f64,
    /// Moment of inertia about a transverse axis through O, kg m^2.
    pub transverse_inertia_o_kg_m2: f64,
}

impl MassProperties {
    /// Sum of two bodies on the same axis.
    pub fn combine(&self, o: &MassProperties) -> MassProperties {
        let m = self.mass_kg + o.mass_kg;
        MassProperties {
            mass_kg: m,
            cm_from_o_m: if m > 0.0 {
                (self.mass_kg * self.cm_from_o_m + o.mass_kg * o.cm_from_o_m) / m
            } else {
                0.0
            },
            axial_inertia_kg_m2: self.axial_inertia_kg_m2 + o.axial_inertia_kg_m2,
            transverse_inertia_o_kg_m2: self.transverse_inertia_o_kg_m2
                + o.transverse_inertia_o_kg_m2,
        }
    }

    /// Transverse inertia about the centre of mass (parallel-axis theorem), kg m^2.
    pub fn transverse_inertia_cm_kg_m2(&self) -> f64 {
        self.transverse_inertia_o_kg_m2 - self.mass_kg * self.cm_from_o_m.powi(2)
    }

    /// Centre of mass in parachute body axes, m.
    pub fn cm_body(&self) -> Vec3 {
        Vec3::new(-self.cm_from_o_m, 0.0, 0.0)
    }

    /// Inertia about O in body axes `[axial, transverse, transverse]`, kg m^2.
    pub fn inertia_o_body(&self) -> [f64; 3] {
        [
            self.axial_inertia_kg_m2,
            self.transverse_inertia_o_kg_m2,
            self.transverse_inertia_o_kg_m2,
        ]
    }
}

/// Mass properties of the parachute in its inflated design shape.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ParachuteMass {
    /// Membrane.
    pub membrane: MassProperties,
    /// Radial tapes and rings.
    pub tapes: MassProperties,
    /// Suspension lines.
    pub lines: MassProperties,
    /// All of them.
    pub total: MassProperties,
}

/// Mass properties about O of membrane, tapes and lines in the inflated design shape
/// (see the module docs; the gores' bulge is neglected). Lines are straight rods from the
/// skirt to O; canopy parts are integrated along the meridian (2000 midpoints each on disk, gap, band).
pub fn mass_properties(canopy: &CanopyParams, lines: &LineParams) -> ParachuteMass {
    let l = lines.line_length_m(canopy);
    let l_tot = canopy.meridian_length_m();
    let (r_sk, _) = canopy.inflated_meridian(l_tot);
    let z_sk = (l * l - r_sk * r_sk).max(0.0).sqrt();
    let pos = |s: f64| {
        let (r, z) = canopy.inflated_meridian(s);
        (r, z + z_sk)
    };
    // Accumulate a ring of mass dm at meridian coordinate s.
    let add = |acc: &mut MassProperties, s: f64, dm: f64| {
        let (r, z) = pos(s);
        acc.mass_kg += dm;
        acc.cm_from_o_m += dm * z;
        acc.axial_inertia_kg_m2 += dm * r * r;
        acc.transverse_inertia_o_kg_m2 += dm * (z * z + 0.5 * r * r);
    };
    let ld = canopy.disk_meridian_m();
    let hg = canopy.gap_width_m();
    let rv = 0.5 * canopy.vent_diameter_m();
    let rho_t = canopy.membrane.areal_density();
    let seam_lin = canopy.tape_area_m2(&canopy.seam) * canopy.seam.density_kg_m3;
    let vent_lin =
        canopy.tape_area_m2(&canopy.vent_reinforcement) * canopy.vent_reinforcement.density_kg_m3;
    let mut mem = MassProperties::default();
    let mut tap = MassProperties::default();
    // Midpoint rule on each of disk, gap and band: the integrands are smooth within each.
    let n = 2000;
    let band_circ = PI * canopy.disk_diameter_m();
    for (s0, s1, disk, cloth) in [
        (0.0, ld, true, true),
        (ld, ld + hg, false, false),
        (ld + hg, l_tot, false, true),
    ] {
        let ds = (s1 - s0) / n as f64;
        for i in 0..n {
            let s = s0 + (i as f64 + 0.5) * ds;
            let circ = if disk { 2.0 * PI * (rv + s) } else { band_circ };
            if cloth {
                add(&mut mem, s, rho_t * circ * ds);
            }
            add(&mut tap, s, seam_lin * canopy.gores as f64 * ds);
        }
    }
    let ring = PI * canopy.disk_diameter_m() * seam_lin;
    add(&mut tap, 0.0, vent_lin * PI * canopy.vent_diameter_m());
    add(&mut tap, ld, ring);
    add(&mut tap, ld + hg, ring);
    add(&mut tap, l_tot, ring);
    for m in [&mut mem, &mut tap] {
        if m.mass_kg > 0.0 {
            m.cm_from_o_m /= m.mass_kg;
        }
    }
    let ml = lines.lines_mass_kg(canopy);
    let lin = MassProperties {
        mass_kg: ml,
        cm_from_o_m: 0.5 * z_sk,
        axial_inertia_kg_m2: ml * r_sk * r_sk / 3.0,
        transverse_inertia_o_kg_m2: ml * (z_sk * z_sk / 3.0 + r_sk * r_sk / 6.0),
    };
    let total = mem.combine(&tap).combine(&lin);
    ParachuteMass {
        membrane: mem,
        tapes: tap,
        lines: lin,
        total,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_areas_and_porosity() {
        let c = CanopyParams::default();
        let s0 = c.nominal_area_m2();
        assert!((s0 - 44.178).abs() < 1e-3);
        assert!((c.total_area_m2() / s0 - 1.0).abs() < 2e-3);
        let dc2 = c.dc() * c.dc();
        assert!((c.vent_area_m2() / dc2 - 0.0043).abs() < 1e-4);
        assert!((c.disk_area_m2() / dc2 - 0.4097).abs() < 1e-4);
        assert!((c.gap_area_m2() / dc2 - 0.0967).abs() < 1e-4);
        assert!((c.band_area_m2() / dc2 - 0.2757).abs() < 1e-4);
        assert!(
            (c.cloth_area_m2() - 38.55).abs() < 0.05,
            "{}",
            c.cloth_area_m2()
        );
        let p = c.geometric_porosity();
        assert!((p - 0.1286).abs() < 1e-3, "{p}");
        let l = LineParams::default();
        assert!((l.line_length_m(&c) - 12.8475).abs() < 1e-9);
        assert!((l.wave_speed_mps() - 14334.6).abs() < 1.0);
        assert!((c.membrane_mass_kg() - 22.67).abs() < 0.05);
        assert!((l.lines_mass_kg(&c) - 7.203).abs() < 0.01);
    }

    #[test]
    fn meridians_keep_constructed_length() {
        let c = CanopyParams::default();
        let l = c.meridian_length_m();
        let ld = c.disk_meridian_m();
        let lg = ld + c.gap_width_m();
        for f in [
            CanopyParams::constructed_meridian,
            CanopyParams::inflated_meridian,
            CanopyParams::folded_meridian,
        ] {
            let mut len = 0.0;
            for (s0, s1) in [(0.0, ld), (ld, lg), (lg, l)] {
                let n = 20000;
                let mut p = f(&c, s0);
                for i in 1..=n {
                    let q = f(&c, s0 + (s1 - s0) * i as f64 / n as f64);
                    len += ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt();
                    p = q;
                }
            }
            assert!((len / l - 1.0).abs() < 1e-8, "{len} vs {l}");
            // The skirt sits at z_rel = 0 in every shape.
            assert!(f(&c, l).1.abs() < 1e-12);
        }
    }

    #[test]
    fn mass_properties_are_consistent() {
        let c = CanopyParams::default();
        let l = LineParams::default();
        let m = mass_properties(&c, &l);
        println!(
            "{m:#?} radius {} height {}",
            c.inflated_radius_m(),
            c.inflated_height_m()
        );
        assert!((m.membrane.mass_kg - c.membrane_mass_kg()).abs() < 1e-6 * c.membrane_mass_kg());
        assert!((m.tapes.mass_kg - c.tape_mass_kg()).abs() < 1e-6 * c.tape_mass_kg());
        assert!((m.lines.mass_kg - l.lines_mass_kg(&c)).abs() < 1e-12);
        let tot = c.canopy_mass_kg() + l.lines_mass_kg(&c);
        assert!((m.total.mass_kg - tot).abs() < 1e-6 * tot);
        // The canopy cm lies between the skirt and the vent, above the line cm.
        let z_sk = (l.line_length_m(&c).powi(2) - c.inflated_radius_m().powi(2)).sqrt();
        assert!(m.membrane.cm_from_o_m > z_sk && m.membrane.cm_from_o_m < z_sk + 3.0);
        assert!(m.total.transverse_inertia_cm_kg_m2() > 0.0);
        assert!(m.total.axial_inertia_kg_m2 < 2.0 * m.total.transverse_inertia_cm_kg_m2());
        let r = c.inflated_radius_m() / c.dc();
        assert!(r > 0.3 && r < 0.35, "inflated radius ratio {r}");
    }

    #[test]
    fn validation_names_the_key() {
        let key = |c: CanopyParams| c.validate().unwrap_err().key;
        let d = CanopyParams::default;
        assert!(d().validate().is_ok());
        assert_eq!(
            key(CanopyParams {
                nominal_diameter_m: 0.0,
                ..d()
            }),
            "canopy.nominal_diameter_m"
        );
        assert_eq!(
            key(CanopyParams {
                nominal_diameter_m: f64::NAN,
                ..d()
            }),
            "canopy.nominal_diameter_m"
        );
        assert_eq!(key(CanopyParams { gores: 2, ..d() }), "canopy.gores");
        assert_eq!(
            key(CanopyParams {
                vent_diameter_ratio: 0.8,
                ..d()
            }),
            "canopy.vent_diameter_ratio"
        );
        let mut c = d();
        c.membrane.thickness_m = -1e-4;
        assert_eq!(key(c), "canopy.membrane.thickness_m");
        let mut c = d();
        c.mesh.hoop_divisions = 0;
        assert_eq!(key(c), "canopy.mesh.hoop_divisions");
        let l = LineParams {
            tension_table: vec![[0.01, 10.0], [0.005, 20.0]],
            ..LineParams::default()
        };
        assert_eq!(l.validate().unwrap_err().key, "lines.tension_table[1]");
        let l = LineParams {
            modulus_pa: -1.0,
            ..LineParams::default()
        };
        assert_eq!(l.validate().unwrap_err().key, "lines.modulus_pa");
    }

    #[test]
    fn config_rejects_unknown_keys_and_defaults_fill_in() {
        let c: CanopyParams =
            toml::from_str("nominal_diameter_m = 5.0\n[membrane]\nnu12 = 0.2\n").unwrap();
        assert_eq!(c.nominal_diameter_m, 5.0);
        assert_eq!(c.membrane.nu12, 0.2);
        assert_eq!(c.gores, 24);
        assert!(toml::from_str::<CanopyParams>("diameter = 5.0").is_err());
        assert!(toml::from_str::<LineParams>("[x]\n").is_err());
        let l: LineParams =
            toml::from_str("tension_table = [[0.01, 100.0], [0.02, 300.0]]").unwrap();
        assert!((l.tension(0.005) - 50.0).abs() < 1e-9);
        assert!((l.tension(0.03) - 500.0).abs() < 1e-9);
        assert_eq!(l.tension(-0.01), 0.0);
    }
}
