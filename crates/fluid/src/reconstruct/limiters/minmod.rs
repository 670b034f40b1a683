//! minmod: `phi(a, b) = sign(a) min(|a|, |b|)` if `ab > 0`, else 0.

use super::SlopeLimiter;

/// The minmod limiter.
pub struct Minmod;

impl SlopeLimiter for Minmod {
    #[inline(always)]
    fn slope(a: f64, b: f64) -> f64 {
        let m = if a.abs() < b.abs() { a } else { b };
        if a * b > 0.0 {
            m
        } else {
            0.0
        }
    }
}
