//! Recording file names: `armd_<instance>_<UTC start time>_<index>.mcap`.

use std::time::{SystemTime, UNIX_EPOCH};

/// Nanoseconds since the Unix epoch now.
pub fn unix_now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// `YYYYmmddTHHMMSS.mmmZ` for a Unix time in ns (UTC, proleptic Gregorian calendar).
pub fn utc_timestamp(unix_ns: u64) -> String {
    let secs = unix_ns / 1_000_000_000;
    let millis = (unix_ns % 1_000_000_000) / 1_000_000;
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}.{millis:03}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Days since 1970-01-01 to (year, month, day); H. Hinnant's `civil_from_days`.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// File name of the `index`-th file of a recording started at `unix_ns`.
pub fn recording_file_name(instance: &str, unix_ns: u64, index: u32) -> String {
    format!("armd_{instance}_{}_{index:03}.mcap", utc_timestamp(unix_ns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_timestamps_match_known_dates() {
        assert_eq!(utc_timestamp(0), "19700101T000000.000Z");
        // 2000-02-29T12:34:56.789Z = 951827696.789 s
        assert_eq!(
            utc_timestamp(951_827_696_789_000_000),
            "20000229T123456.789Z"
        );
        // 2026-12-14T16:30:28Z = 1797265828 s
        assert_eq!(
            utc_timestamp(1_797_265_828_000_000_000),
            "20261214T163028.000Z"
        );
        assert_eq!(
            recording_file_name("arm0", 0, 2),
            "armd_arm0_19700101T000000.000Z_002.mcap"
        );
    }
}
