//! First order: `phi(a, b) = 0` (piecewise-constant states, Godunov's scheme).

use super::SlopeLimiter;

/// Zero slopes.
pub struct FirstOrder;

impl SlopeLimiter for FirstOrder {
    #[inline(always)]
    fn slope(_a: f64, _b: f64) -> f64 {
        0.0
    }
}
