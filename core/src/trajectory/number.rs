//! Numbers in error messages: fixed decimals where that reads well, scientific otherwise.
//!
//! `format!("{:.3}", 1e308)` prints 309 digits and `format!("{:.3}", 1e-300)` prints `0.000`,
//! which hides the very value a rejection is about. [`Compact`] prints a value as `f64` does
//! when its magnitude is in `[1e-3, 1e6)` (or it is exactly zero), so every message about
//! ordinary values reads as before (`4.600 rad`, `0.08`), and in scientific notation with the
//! same precision otherwise (`1.000e308`, `1.000e-300`, `1e308`). NaN and infinities print as
//! `NaN`, `inf`, `-inf`.

use std::fmt;

/// Smallest magnitude printed with fixed decimals.
const FIXED_MIN: f64 = 1e-3;
/// Magnitudes from here on are printed in scientific notation.
const FIXED_MAX: f64 = 1e6;

/// A number formatted for an error message; see the module docs. Like `f64`'s own
/// formatting, with a precision (`{:.3}`) it prints that many decimals and without one the
/// shortest representation that reads back exactly, in both cases switching to scientific
/// notation outside `[1e-3, 1e6)`.
///
/// ```
/// use armd_core::trajectory::Compact;
/// assert_eq!(format!("{:.3}", Compact(4.6)), "4.600");
/// assert_eq!(format!("{:.3}", Compact(0.0)), "0.000");
/// assert_eq!(format!("{:.3}", Compact(1e308)), "1.000e308");
/// assert_eq!(format!("{:.3}", Compact(-1e-300)), "-1.000e-300");
/// assert_eq!(format!("{:.3}", Compact(f64::NAN)), "NaN");
/// assert_eq!(Compact(0.08).to_string(), "0.08");
/// assert_eq!(Compact(1e308).to_string(), "1e308");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compact(pub f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let magnitude = v.abs();
        let fixed = v == 0.0 || (FIXED_MIN..FIXED_MAX).contains(&magnitude);
        match (f.precision(), fixed) {
            _ if !v.is_finite() => write!(f, "{v}"),
            (Some(d), true) => write!(f, "{v:.d$}"),
            (Some(d), false) => write!(f, "{v:.d$e}"),
            (None, true) => write!(f, "{v}"),
            (None, false) => write!(f, "{v:e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three(v: f64) -> String {
        format!("{:.3}", Compact(v))
    }

    #[test]
    fn ordinary_values_keep_fixed_decimals() {
        assert_eq!(three(-0.785), "-0.785");
        assert_eq!(three(3.927), "3.927");
        assert_eq!(three(0.001), "0.001");
        assert_eq!(three(999_999.0), "999999.000");
        assert_eq!(format!("{:.6}", Compact(0.5)), "0.500000");
        assert_eq!(Compact(0.28).to_string(), "0.28");
        assert_eq!(Compact(3600.0).to_string(), "3600");
    }

    #[test]
    fn extreme_values_are_scientific_and_short() {
        let huge = three(1e308);
        assert_eq!(huge, "1.000e308");
        assert!(huge.len() < 12);
        assert_eq!(format!("{}", 1e308).len(), 309, "what f64 itself prints");
        assert_eq!(three(1e6), "1.000e6");
        assert_eq!(three(1e-300), "1.000e-300");
        assert_eq!(three(0.0004), "4.000e-4");
        assert_eq!(three(f64::MAX), "1.798e308");
        assert_eq!(three(f64::NEG_INFINITY), "-inf");
        assert_eq!(Compact(-1e308).to_string(), "-1e308");
        assert_eq!(Compact(1.5e-7).to_string(), "1.5e-7");
    }
}
