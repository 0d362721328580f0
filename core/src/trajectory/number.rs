//! Numbers in error messages: fixed decimals where that reads well, scientific otherwise.
//!
//! `format!("{:.3}", 1e308)` prints 309 digits and `format!("{:.3}", 1e-300)` prints `0.000`,
//! which hides the very value a rejection is about. [`Compact`] prints a value with fixed
//! decimals when its magnitude is in `[1e-3, 1e6)` (or it is exactly zero), so every message
//! about ordinary values reads as before (`4.600 rad`), and in scientific notation with the
//! same number of decimals otherwise (`1.000e308`, `1.000e-300`). NaN and infinities print as
//! `NaN`, `inf`, `-inf`.

use std::fmt;

/// Smallest magnitude printed with fixed decimals.
const FIXED_MIN: f64 = 1e-3;
/// Magnitudes from here on are printed in scientific notation.
const FIXED_MAX: f64 = 1e6;

/// A number formatted for an error message; see the module docs.
///
/// ```
/// use armd_core::trajectory::Compact;
/// assert_eq!(Compact(4.6).to_string(), "4.600");
/// assert_eq!(Compact(0.0).to_string(), "0.000");
/// assert_eq!(Compact(1e308).to_string(), "1.000e308");
/// assert_eq!(Compact(-1e-300).to_string(), "-1.000e-300");
/// assert_eq!(Compact(f64::NAN).to_string(), "NaN");
/// assert_eq!(format!("{:.1}", Compact(2.25e7)), "2.2e7");
/// ```
///
/// The precision of the format (`{:.N}`) sets the decimals, 3 when absent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compact(pub f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let decimals = f.precision().unwrap_or(3);
        let magnitude = v.abs();
        if !v.is_finite() {
            write!(f, "{v}")
        } else if v == 0.0 || (FIXED_MIN..FIXED_MAX).contains(&magnitude) {
            write!(f, "{v:.decimals$}")
        } else {
            write!(f, "{v:.decimals$e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_values_keep_fixed_decimals() {
        assert_eq!(Compact(-0.785).to_string(), "-0.785");
        assert_eq!(Compact(3.927).to_string(), "3.927");
        assert_eq!(Compact(0.001).to_string(), "0.001");
        assert_eq!(Compact(999_999.0).to_string(), "999999.000");
        assert_eq!(format!("{:.6}", Compact(0.5)), "0.500000");
    }

    #[test]
    fn extreme_values_are_scientific_and_short() {
        let huge = Compact(1e308).to_string();
        assert_eq!(huge, "1.000e308");
        assert!(huge.len() < 12);
        assert_eq!(Compact(1e6).to_string(), "1.000e6");
        assert_eq!(Compact(1e-300).to_string(), "1.000e-300");
        assert_eq!(Compact(0.0004).to_string(), "4.000e-4");
        assert_eq!(Compact(f64::MAX).to_string(), "1.798e308");
        assert_eq!(Compact(f64::NEG_INFINITY).to_string(), "-inf");
    }
}
