//! The CPU idle-latency request (`/dev/cpu_dma_latency`, a PM QoS request), held for the
//! lifetime of a real-time process.
//!
//! Writing a latency in microseconds to `/dev/cpu_dma_latency` and keeping the file open asks
//! the kernel to keep every CPU out of idle states whose exit latency exceeds it; the request
//! ends when the file is closed (the process exits). With 0 the idle CPUs poll instead of
//! halting. cyclictest does exactly this while it measures; without it, a loop that sleeps
//! 1 ms wakes from a deep idle state every period (on this project's VM, cpuidle `haltpoll`:
//! wake-up p99 about 150 us instead of about 50 us). See docs/runtime.md ("CPU idle latency").
//!
//! The device is root-only by default; the systemd units run as user `armd`, which gets it
//! through the udev rule `systemd/99-armd-cpu-dma-latency.rules` (group `armd`, mode 0660).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The kernel's device for the CPU idle-latency request.
pub const DEVICE: &str = "/dev/cpu_dma_latency";

/// Environment variable naming another device node to use instead of [`DEVICE`] (tests: a
/// node with the same major/minor made elsewhere, with the permissions under test).
pub const DEVICE_ENV: &str = "ARMD_CPU_DMA_LATENCY_DEVICE";

/// Largest request the kernel accepts, us (`PM_QOS_DEFAULT_VALUE`: 2000 s).
pub const MAX_US: i32 = 2_000_000_000;

/// Why the request could not be had.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CpuLatencyError {
    #[error("opening {path}: {}", std::io::Error::from_raw_os_error(*errno))]
    Open { path: String, errno: i32 },
    #[error(
        "opening {path}: {}: the device is root-only unless a udev rule grants it \
         (systemd/99-armd-cpu-dma-latency.rules: group armd, mode 0660)",
        std::io::Error::from_raw_os_error(*errno)
    )]
    Denied { path: String, errno: i32 },
    #[error("writing {us} us to {path}: {}", std::io::Error::from_raw_os_error(*errno))]
    Write { path: String, us: i32, errno: i32 },
    #[error("{us} us is outside 0..={MAX_US}")]
    OutOfRange { us: i32 },
}

impl CpuLatencyError {
    /// The OS error behind it (EACCES for a device the user may not open), if any.
    pub fn errno(&self) -> Option<i32> {
        match self {
            CpuLatencyError::Open { errno, .. }
            | CpuLatencyError::Denied { errno, .. }
            | CpuLatencyError::Write { errno, .. } => Some(*errno),
            CpuLatencyError::OutOfRange { .. } => None,
        }
    }
}

/// A held request: the kernel keeps it while this value (its open file) lives.
#[derive(Debug)]
pub struct CpuLatencyRequest {
    _file: File,
    us: i32,
    path: PathBuf,
}

impl CpuLatencyRequest {
    /// Request `us` microseconds on the device ([`DEVICE`], or `$ARMD_CPU_DMA_LATENCY_DEVICE`).
    pub fn hold(us: i32) -> Result<Self, CpuLatencyError> {
        let path = std::env::var_os(DEVICE_ENV)
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from(DEVICE));
        Self::hold_at(&path, us)
    }

    /// Request `us` microseconds on the device at `path`.
    pub fn hold_at(path: &Path, us: i32) -> Result<Self, CpuLatencyError> {
        if !(0..=MAX_US).contains(&us) {
            return Err(CpuLatencyError::OutOfRange { us });
        }
        let shown = path.display().to_string();
        let errno = |e: std::io::Error| e.raw_os_error().unwrap_or(0);
        let mut file = OpenOptions::new().write(true).open(path).map_err(|e| {
            let path = shown.clone();
            match e.kind() {
                std::io::ErrorKind::PermissionDenied => CpuLatencyError::Denied {
                    path,
                    errno: errno(e),
                },
                _ => CpuLatencyError::Open {
                    path,
                    errno: errno(e),
                },
            }
        })?;
        // The kernel takes the value as a binary s32 (4 bytes) or as a hex string; the binary
        // form is what cyclictest writes.
        file.write_all(&us.to_ne_bytes())
            .map_err(|e| CpuLatencyError::Write {
                path: shown,
                us,
                errno: errno(e),
            })?;
        Ok(Self {
            _file: file,
            us,
            path: path.to_owned(),
        })
    }

    /// The latency requested, us.
    pub fn us(&self) -> i32 {
        self.us
    }

    /// The device the request is held on.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The request the kernel applies now (the smallest of all held), us: the device reads back
/// as a binary s32. None when it cannot be read.
pub fn current_us(path: &Path) -> Option<i32> {
    let bytes = std::fs::read(path).ok()?;
    let b: [u8; 4] = bytes.get(..4)?.try_into().ok()?;
    Some(i32::from_ne_bytes(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_requests_are_refused_before_opening() {
        let e = CpuLatencyRequest::hold_at(Path::new("/nonexistent/x"), -1).unwrap_err();
        assert_eq!(e.to_string(), "-1 us is outside 0..=2000000000");
    }

    #[test]
    fn a_missing_device_names_the_path_and_the_os_error() {
        let e =
            CpuLatencyRequest::hold_at(Path::new("/nonexistent/cpu_dma_latency"), 0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "opening /nonexistent/cpu_dma_latency: No such file or directory (os error 2)"
        );
        assert_eq!(e.errno(), Some(libc::ENOENT));
    }

    /// The real device: while the request is held the kernel reads back 0. Needs the
    /// right to open the device (root here; CI runs as root); skipped with a message otherwise.
    #[test]
    fn the_kernel_applies_a_held_request() {
        let dev = Path::new(DEVICE);
        let req = match CpuLatencyRequest::hold_at(dev, 0) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("skipped: {e} (needs root or the armd udev rule)");
                return;
            }
        };
        assert_eq!(current_us(dev), Some(0), "the kernel applies the request");
        assert_eq!(req.us(), 0);
    }
}
