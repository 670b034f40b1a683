//! van Leer (1974): `phi(a, b) = 2ab / (a + b)` if `ab > 0`, else 0 (the harmonic mean;
//! monotone, TVD, clips extrema to first order).

use super::SlopeLimiter;

/// The van Leer limiter.
pub struct VanLeer;

impl SlopeLimiter for VanLeer {
    #[inline(always)]
    fn slope(a: f64, b: f64) -> f64 {
        let ab = a * b;
        let q = 2.0 * ab / (a + b);
        if ab > 0.0 {
            q
        } else {
            0.0
        }
    }
}
