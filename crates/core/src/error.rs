//! Bad input: one error type shared by every library crate's `validate()`, so the binary can
//! turn any of them into exit code 2 with a message that names the key (or file and line).

use std::fmt;

/// A rejected input: which key (dotted TOML path) or file location, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    /// Dotted key such as `payload.mass_kg`, or `file.csv:12` for a table or mesh line.
    pub key: String,
    /// Human-readable reason, including the offending value where useful.
    pub reason: String,
}

impl InputError {
    /// Build an error for `key` with `reason`.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Prefix the key with a parent section, e.g. `mass_kg` -> `payload.mass_kg`.
    pub fn within(mut self, section: &str) -> Self {
        if !section.is_empty() {
            self.key = if self.key.is_empty() {
                section.to_string()
            } else {
                format!("{section}.{}", self.key)
            };
        }
        self
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.reason)
    }
}

impl std::error::Error for InputError {}

/// Result of validation.
pub type InputResult<T = ()> = Result<T, InputError>;

/// Check helpers used by every `validate()`; each names the key on failure.
pub mod check {
    use super::{InputError, InputResult};

    /// `x` must be finite.
    pub fn finite(key: &str, x: f64) -> InputResult {
        if x.is_finite() {
            Ok(())
        } else {
            Err(InputError::new(
                key,
                format!("must be a finite number, got {x}"),
            ))
        }
    }

    /// A number for a message: plain for ordinary magnitudes, scientific beyond (1e300 is
    /// not printed as 301 digits).
    pub fn num(x: f64) -> String {
        let a = x.abs();
        if x != 0.0 && a.is_finite() && !(1e-4..1e9).contains(&a) {
            // Four significant digits, trailing zeros dropped: 1e300, 2.5e-7.
            let s = format!("{x:.3e}");
            let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{e}")
        } else {
            format!("{x}")
        }
    }

    /// `x` must be finite and > 0.
    pub fn positive(key: &str, x: f64) -> InputResult {
        finite(key, x)?;
        if x > 0.0 {
            Ok(())
        } else {
            Err(InputError::new(key, format!("must be > 0, got {}", num(x))))
        }
    }

    /// `x` must be finite and >= 0.
    pub fn non_negative(key: &str, x: f64) -> InputResult {
        finite(key, x)?;
        if x >= 0.0 {
            Ok(())
        } else {
            Err(InputError::new(
                key,
                format!("must be >= 0, got {}", num(x)),
            ))
        }
    }

    /// `x` must be finite and within `[lo, hi]`.
    pub fn in_range(key: &str, x: f64, lo: f64, hi: f64) -> InputResult {
        finite(key, x)?;
        if (lo..=hi).contains(&x) {
            Ok(())
        } else {
            Err(InputError::new(
                key,
                format!("must be within [{}, {}], got {}", num(lo), num(hi), num(x)),
            ))
        }
    }

    /// Every component finite.
    pub fn finite_all(key: &str, xs: &[f64]) -> InputResult {
        for (i, &x) in xs.iter().enumerate() {
            if !x.is_finite() {
                return Err(InputError::new(
                    key,
                    format!("component {i} must be finite, got {x}"),
                ));
            }
        }
        Ok(())
    }
}
