//! US Standard Atmosphere 1976, 0 to 86 km geometric altitude (the seven layers of the
//! lower atmosphere, geopotential altitude, constant lapse rate per layer).
//!
//! With geopotential altitude `H = r0 h / (r0 + h)` (`r0` = 6 356 766 m) and a layer of base
//! `H_b`, `T_b`, `p_b` and lapse `L`:
//!
//! `T = T_b + L (H - H_b)`,
//! `p = p_b (T_b / T)^(g0 / (R L))` for `L != 0`, `p = p_b exp(-g0 (H - H_b) / (R T_b))` for
//! `L = 0`, `rho = p / (R T)`, `a = sqrt(gamma R T)`, and Sutherland's law
//! `mu = beta T^1.5 / (T + S)` with `beta = 1.458e-6`, `S = 110.4 K`.
//!
//! Below sea level the first layer is extrapolated (valid to a few km); above 86 km the last
//! layer is extrapolated, which is outside the standard and only keeps the model finite.

use paradyn_core::units::{G0, GAMMA_AIR, R_AIR};

/// Effective earth radius of US76 for geopotential altitude, m.
pub const EARTH_RADIUS_M: f64 = 6_356_766.0;
/// Upper limit of the model (geometric altitude), m.
pub const MAX_ALTITUDE_M: f64 = 86_000.0;
/// Sutherland constant beta, kg/(m s K^0.5).
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland temperature S, K.
pub const SUTHERLAND_S_K: f64 = 110.4;

/// Layer bases: geopotential altitude m, temperature K, lapse K/m.
const LAYERS: [(f64, f64, f64); 7] = [
    (0.0, 288.15, -0.0065),
    (11_000.0, 216.65, 0.0),
    (20_000.0, 216.65, 0.001),
    (32_000.0, 228.65, 0.0028),
    (47_000.0, 270.65, 0.0),
    (51_000.0, 270.65, -0.0028),
    (71_000.0, 214.65, -0.002),
];

/// Base pressure of each layer, Pa: the hydrostatic integral of the layers with
/// R = 287.053 (checked in a test; within 3e-6 of the printed US76 table, which used
/// R* / M0 = 287.0529).
const BASE_PRESSURE_PA: [f64; 7] = [
    101_325.0,
    22_632.055_458_751_71,
    5_474.884_659_730_908,
    868.017_647_755_642_8,
    110.906_115_784_328_56,
    66.938_750_097_411_5,
    3.956_410_348_188_567,
];

/// Atmospheric state at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereState {
    /// Temperature, K.
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound_mps: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity_pa_s: f64,
}

impl AtmosphereState {
    /// The state of air at temperature `t_k`, pressure `p_pa` and density `rho` (the speed
    /// of sound and Sutherland's viscosity of dry air at `t_k`).
    pub fn of_air(t_k: f64, p_pa: f64, rho: f64) -> Self {
        Self {
            temperature_k: t_k,
            pressure_pa: p_pa,
            density_kg_m3: rho,
            speed_of_sound_mps: (GAMMA_AIR * R_AIR * t_k).sqrt(),
            viscosity_pa_s: SUTHERLAND_BETA * t_k.powf(1.5) / (t_k + SUTHERLAND_S_K),
        }
    }
}

/// Geopotential altitude (m) of a geometric altitude `h_m` above mean sea level.
#[inline]
pub fn geopotential_altitude(h_m: f64) -> f64 {
    EARTH_RADIUS_M * h_m / (EARTH_RADIUS_M + h_m)
}

#[inline]
fn layer_index(hg: f64) -> usize {
    let mut i = 0;
    while i + 1 < LAYERS.len() && hg >= LAYERS[i + 1].0 {
        i += 1;
    }
    i
}

#[inline]
fn temperature_pressure(h_m: f64) -> (f64, f64) {
    let hg = geopotential_altitude(h_m);
    let i = layer_index(hg);
    let (hb, tb, lapse) = LAYERS[i];
    let pb = BASE_PRESSURE_PA[i];
    if lapse == 0.0 {
        (tb, pb * (-G0 * (hg - hb) / (R_AIR * tb)).exp())
    } else {
        let t = tb + lapse * (hg - hb);
        (t, pb * (tb / t).powf(G0 / (R_AIR * lapse)))
    }
}

/// Density only (the hot path of the flight model), kg/m^3, at geometric altitude `h_m` above
/// mean sea level.
#[inline]
pub fn density(h_m: f64) -> f64 {
    let (t, p) = temperature_pressure(h_m);
    p / (R_AIR * t)
}

/// Full US76 state at geometric altitude `h_m` above mean sea level.
pub fn us76(h_m: f64) -> AtmosphereState {
    let (t, p) = temperature_pressure(h_m);
    AtmosphereState::of_air(t, p, p / (R_AIR * t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn sea_level_matches_validation_table() {
        let s = us76(0.0);
        assert!(rel(s.temperature_k, 288.15) < 1e-12);
        assert!(rel(s.pressure_pa, 101_325.0) < 1e-12);
        assert!(rel(s.density_kg_m3, 1.225) < 1e-4, "{}", s.density_kg_m3);
        // validation.md prints 340.26; sqrt(1.4 R T0) = 340.294 is the US76 value.
        assert!(
            rel(s.speed_of_sound_mps, 340.294) < 1e-5,
            "{}",
            s.speed_of_sound_mps
        );
        assert!(rel(s.speed_of_sound_mps, 340.26) < 2e-4);
        assert!(
            rel(s.viscosity_pa_s, 1.7894e-5) < 1e-3,
            "{}",
            s.viscosity_pa_s
        );
    }

    #[test]
    fn eleven_km_density_matches_validation_table() {
        // The table's 0.36392 kg/m^3 is at 11 km *geopotential* (the tropopause), i.e.
        // 11.019 km geometric; at 11 km geometric US76 gives 0.36480.
        let h = EARTH_RADIUS_M * 11_000.0 / (EARTH_RADIUS_M - 11_000.0);
        let s = us76(h);
        assert!(rel(s.density_kg_m3, 0.36392) < 1e-4, "{}", s.density_kg_m3);
        assert!(rel(s.temperature_k, 216.65) < 1e-9, "{}", s.temperature_k);
        assert!(rel(us76(11_000.0).density_kg_m3, 0.36480) < 1e-4);
    }

    #[test]
    fn base_pressures_are_the_hydrostatic_integral_of_the_layers() {
        let mut p = BASE_PRESSURE_PA[0];
        for i in 0..LAYERS.len() - 1 {
            let (hb, tb, lapse) = LAYERS[i];
            let dh = LAYERS[i + 1].0 - hb;
            p = if lapse == 0.0 {
                p * (-G0 * dh / (R_AIR * tb)).exp()
            } else {
                p * (tb / (tb + lapse * dh)).powf(G0 / (R_AIR * lapse))
            };
            assert!(rel(BASE_PRESSURE_PA[i + 1], p) < 1e-12, "layer {}", i + 1);
            // Temperature is continuous at each base.
            let t_end = tb + lapse * dh;
            assert!((t_end - LAYERS[i + 1].1).abs() < 1e-9);
        }
    }

    #[test]
    fn state_is_continuous_across_layer_boundaries() {
        for &(hb, _, _) in &LAYERS[1..] {
            let h = EARTH_RADIUS_M * hb / (EARTH_RADIUS_M - hb);
            let a = us76(h - 1e-6);
            let b = us76(h + 1e-6);
            assert!(rel(a.density_kg_m3, b.density_kg_m3) < 1e-6);
        }
        assert!(density(MAX_ALTITUDE_M) > 0.0 && density(MAX_ALTITUDE_M) < 1e-5);
    }
}
