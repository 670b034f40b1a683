//! Slope limiters: one file each, one trait ([`SlopeLimiter`]), one registry.
//!
//! A limiter is the function `phi(a, b)` of the backward difference `a` and the forward
//! difference `b` of a cell ([`super::plm`]). It is a type parameter of the row loops, so
//! that they are monomorphised per limiter (a `match` inside a loop would keep it from
//! vectorising); write it with selects, not branches, for the same reason.
//!
//! # Adding a limiter
//! Write `src/reconstruct/limiters/superbee.rs` with a unit struct implementing
//! [`SlopeLimiter`] (see [`minmod`]), then register it with one line in the `limiters!`
//! invocation below:
//! ```text
//!     /// Roe's superbee: the least dissipative TVD limiter.
//!     Superbee => superbee::Superbee,
//! ```
//! The line declares the module, adds the variant `Limiter::Superbee` (config value
//! `limiter = "superbee"`) and its arm in [`slope_row`].

use serde::{Deserialize, Serialize};

/// One slope: the signature every limiter implements.
pub trait SlopeLimiter {
    /// The limited slope `phi(a, b)` from the backward difference `a` and the forward
    /// difference `b`.
    fn slope(a: f64, b: f64) -> f64;
}

/// The registry: `Variant => module::Limiter` per limiter (with the variant's doc comment
/// and attributes). Declares the modules, the [`Limiter`] enum of the `[fluid]` config and
/// the dispatch of [`slope_row`].
macro_rules! limiters {
    ($($(#[$attr:meta])* $variant:ident => $module:ident :: $limiter:ident,)*) => {
        $(pub mod $module;)*

        /// Slope limiter of the piecewise-linear reconstruction (primitive variables; the
        /// `limiter` key of `[fluid]`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum Limiter {
            $($(#[$attr])* $variant,)*
        }

        /// Slopes of a row with the limiter `lim` ([`super::plm::slopes`]):
        /// `s[i] = phi(c[i] - m[i], p[i] - c[i])`.
        #[inline(always)]
        pub fn slope_row(lim: Limiter, m: &[f64], c: &[f64], p: &[f64], s: &mut [f64]) {
            match lim {
                $(Limiter::$variant => super::plm::slopes::<$module::$limiter>(m, c, p, s),)*
            }
        }
    };
}

limiters! {
    /// van Leer's harmonic limiter (default): monotone, second order away from extrema.
    #[default]
    VanLeer => van_leer::VanLeer,
    /// minmod: the most dissipative TVD limiter.
    Minmod => minmod::Minmod,
    /// Zero slopes: first-order Godunov (for tests and as a robust fallback).
    FirstOrder => first_order::FirstOrder,
}
