//! Independent references shared by the stability tests.

/// US76 density in its first layer (troposphere, below 11 km) from the standard's definition,
/// independent of paradyn's atmosphere code: geopotential altitude `H = r0 h / (r0 + h)`
/// (`r0` = 6 356 766 m), `T = 288.15 K - 0.0065 K/m H`,
/// `p = 101 325 Pa (T / 288.15 K)^(g0 / (R L))`, `rho = p / (R T)` with `g0` = 9.80665 m/s^2,
/// `R` = 287.053 J/(kg K), `L` = 0.0065 K/m.
pub fn us76_troposphere_density(h_m: f64) -> f64 {
    let (r0, g0, r, lapse) = (6_356_766.0, 9.80665, 287.053, 0.0065);
    assert!(
        (0.0..11_000.0).contains(&h_m),
        "{h_m} m is outside the first layer"
    );
    let geopotential = r0 * h_m / (r0 + h_m);
    let t = 288.15 - lapse * geopotential;
    let p = 101_325.0 * (t / 288.15).powf(g0 / (r * lapse));
    p / (r * t)
}
