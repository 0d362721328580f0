//! Configuration files: bounded reading, TOML parsing on top of the defaults, and the range
//! checks whose messages every armd configuration error shares ("`key`: must be in
//! `[min, max]` unit, got `value`").

use std::path::Path;

use serde::de::DeserializeOwned;

use crate::bounded_read::{read_input_to_string, BoundedReadError, InputFile};

/// A configuration file that could not be loaded: refused before parsing (not a regular
/// file, too large, unreadable) or not the expected TOML.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    #[error(transparent)]
    Read(#[from] BoundedReadError),
    /// `origin` is the file's path; `message` toml's description (line, column, key).
    #[error("{origin}: {message}")]
    Parse { origin: String, message: String },
}

/// Parses `text` (from `origin`, for the message) into `T`, every key missing from it taking
/// `T`'s serde default.
pub fn parse<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, ConfigFileError> {
    toml::from_str(text).map_err(|e: toml::de::Error| ConfigFileError::Parse {
        origin: origin.to_owned(),
        message: e.to_string().trim_end().to_owned(),
    })
}

/// Reads (bounded: [`crate::bounded_read`]) and parses the configuration file at `path`.
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigFileError> {
    let text = read_input_to_string(path, InputFile::Config)?;
    parse(&text, &path.display().to_string())
}

/// A float for an error message: plain for ordinary magnitudes, exponent form otherwise
/// (`1e308`, not 309 digits).
pub fn fmt_value(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && v != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A setting outside its documented range.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key}: must be in {range}, got {value}")]
pub struct OutOfRange {
    /// The key as written in the file (`loop.period`, `brake_damping[2]`).
    pub key: String,
    /// `[min, max] unit` or `min..=max unit`.
    pub range: String,
    pub value: String,
}

/// `v` in `[min, max]` (NaN is outside every range).
pub fn check_f64(key: &str, v: f64, min: f64, max: f64, unit: &str) -> Result<(), OutOfRange> {
    if !(v >= min && v <= max) {
        return Err(OutOfRange {
            key: key.to_owned(),
            range: format!("[{}, {}]{unit}", fmt_value(min), fmt_value(max)),
            value: fmt_value(v),
        });
    }
    Ok(())
}

/// An integer `v` in `min..=max`.
pub fn check_int<T: PartialOrd + std::fmt::Display>(
    key: &str,
    v: T,
    min: T,
    max: T,
    unit: &str,
) -> Result<(), OutOfRange> {
    if !(v >= min && v <= max) {
        return Err(OutOfRange {
            key: key.to_owned(),
            range: format!("{min}..={max}{unit}"),
            value: v.to_string(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_print_compactly() {
        assert_eq!(fmt_value(1e308), "1e308");
        assert_eq!(fmt_value(0.001), "0.001");
        assert_eq!(fmt_value(1e-5), "1e-5");
        assert_eq!(fmt_value(-2.5), "-2.5");
        assert_eq!(fmt_value(f64::NAN), "NaN");
        assert_eq!(fmt_value(f64::NEG_INFINITY), "-inf");
        assert_eq!(fmt_value(0.0), "0");
    }

    #[test]
    fn ranges_refuse_nan_and_name_the_key() {
        assert_eq!(
            check_f64("loop.period", f64::NAN, 1e-4, 0.1, " s")
                .unwrap_err()
                .to_string(),
            "loop.period: must be in [0.0001, 0.1] s, got NaN"
        );
        assert_eq!(
            check_int("rt.priority", 0, 1, 99, "")
                .unwrap_err()
                .to_string(),
            "rt.priority: must be in 1..=99, got 0"
        );
        assert!(check_f64("x", 0.5, 0.0, 1.0, "").is_ok());
    }

    #[test]
    fn parse_errors_name_the_file() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct C {
            #[allow(dead_code)]
            a: u32,
        }
        let e = parse::<C>("b = 1\n", "/etc/armd/x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("/etc/armd/x.toml: "), "{e}");
        assert!(e.contains('b'), "{e}");
    }
}
