//! Reading an input file without trusting it: only regular files, never blocking on open,
//! and never more than a size limit.
//!
//! Every file a user hands an armd program (a configuration, a trajectory, a robot model) goes
//! through [`read_input`]. `std::fs::read` on `/dev/zero` reads until the OOM killer acts, and
//! on a FIFO without a writer it blocks in `open(2)` forever (ignoring the SIGTERM flag the
//! programs poll). Here the path is `stat`ed first (no side effects, unlike opening a device
//! such as a watchdog), opened with `O_NONBLOCK` (a FIFO or terminal cannot block the open),
//! checked again on the open descriptor, and read through a `take(limit + 1)` so that a file
//! that grows while it is read is still refused.

use std::fs::{File, Metadata};
use std::io::{self, Read};
use std::os::unix::fs::{FileTypeExt, MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Largest configuration file accepted (`armd --config`, `armd-plant --config`): 1 MiB. The
/// shipped example with every key and comment is under 3 KiB.
pub const CONFIG_FILE_MAX_BYTES: u64 = 1 << 20;

/// Largest robot model file accepted (`armctl model FILE.toml`): 1 MiB (the PUMA 560 file
/// is under 5 KiB).
pub const ROBOT_FILE_MAX_BYTES: u64 = 1 << 20;

/// Points of the largest trajectory a file may hold: the daemon's default (and documented)
/// `[trajectory] max_points`, one million.
pub const TRAJECTORY_FILE_MAX_POINTS: u64 = 1_000_000;

/// Bytes allowed per point of a trajectory file: 256, room for a time and 12 values at full
/// `f64` precision (`-0.12345678901234568,` is 21 characters), e.g. six joint positions and
/// velocities per CSV line or a JSON point of six joint positions with its keys.
pub const TRAJECTORY_FILE_BYTES_PER_POINT: u64 = 256;

/// Largest trajectory file accepted (`armctl send FILE`): 256 000 000 bytes (244 MiB).
pub const TRAJECTORY_FILE_MAX_BYTES: u64 =
    TRAJECTORY_FILE_MAX_POINTS * TRAJECTORY_FILE_BYTES_PER_POINT;

/// What kind of input a file is, for its size limit and for messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputFile {
    Config,
    Trajectory,
    RobotModel,
}

impl InputFile {
    /// The size limit of this kind of file, bytes.
    pub const fn max_bytes(self) -> u64 {
        match self {
            InputFile::Config => CONFIG_FILE_MAX_BYTES,
            InputFile::Trajectory => TRAJECTORY_FILE_MAX_BYTES,
            InputFile::RobotModel => ROBOT_FILE_MAX_BYTES,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            InputFile::Config => "configuration file",
            InputFile::Trajectory => "trajectory file",
            InputFile::RobotModel => "robot model file",
        }
    }
}

/// Why an input file was not read: `<path>: <reason>`.
#[derive(Debug, Error)]
#[error("{}: {reason}", .path.display())]
pub struct BoundedReadError {
    pub path: PathBuf,
    pub reason: ReadRefusal,
}

/// The reason part of a [`BoundedReadError`]. The OS error is part of the message (and not
/// also a `source()`, so that `{:#}` prints it once).
#[derive(Debug, Error)]
pub enum ReadRefusal {
    #[error("cannot open {what}: {error}")]
    Open {
        what: &'static str,
        error: io::Error,
    },
    #[error("is {found}, not a regular file; a {what} must be a regular file")]
    NotRegular {
        what: &'static str,
        /// `a FIFO`, `a character device`, ...
        found: &'static str,
    },
    #[error("{found} bytes, more than the {limit} bytes a {what} may have")]
    TooLarge {
        what: &'static str,
        limit: u64,
        /// The size found (from the metadata), bytes.
        found: u64,
    },
    #[error("more than the {limit} bytes a {what} may have (it grew while being read)")]
    GrewTooLarge { what: &'static str, limit: u64 },
    #[error("cannot read {what}: {error}")]
    Read {
        what: &'static str,
        error: io::Error,
    },
    #[error("{what} is not UTF-8 text (invalid byte at offset {offset})")]
    NotUtf8 { what: &'static str, offset: usize },
}

impl BoundedReadError {
    fn new(path: &Path, reason: ReadRefusal) -> Self {
        Self {
            path: path.to_owned(),
            reason,
        }
    }
}

/// `a FIFO`, `a directory`, ... for a file that is not regular.
fn kind_of(m: &Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Opens `path` for reading if it is a regular file, without ever blocking in `open(2)`.
/// The file is positioned at its start, in blocking mode.
pub fn open_regular(path: &Path, what: &'static str) -> Result<(File, Metadata), BoundedReadError> {
    let open_err = |error| BoundedReadError::new(path, ReadRefusal::Open { what, error });
    let not_regular = |m: &Metadata| {
        BoundedReadError::new(
            path,
            ReadRefusal::NotRegular {
                what,
                found: kind_of(m),
            },
        )
    };
    // stat first: refusing a device before opening it avoids the open's side effects.
    let before = std::fs::metadata(path).map_err(open_err)?;
    if !before.file_type().is_file() {
        return Err(not_regular(&before));
    }
    // The path may have been replaced since the stat: O_NONBLOCK keeps a FIFO or a terminal
    // from blocking this open, and the descriptor is checked again.
    let file = File::options()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)
        .map_err(open_err)?;
    let meta = file.metadata().map_err(open_err)?;
    if !meta.file_type().is_file() {
        return Err(not_regular(&meta));
    }
    if (meta.dev(), meta.ino()) != (before.dev(), before.ino()) {
        return Err(open_err(io::Error::other(
            "the file was replaced while being opened",
        )));
    }
    clear_nonblocking(&file).map_err(open_err)?;
    Ok((file, meta))
}

fn clear_nonblocking(file: &File) -> io::Result<()> {
    use std::os::fd::AsRawFd;
    let fd = file.as_raw_fd();
    // SAFETY: fcntl on a descriptor we own; F_GETFL/F_SETFL take and return plain flags.
    unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        if flags < 0 || libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) < 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Reads the whole regular file at `path`, refusing more than `limit` bytes (checked on the
/// metadata before reading, and enforced while reading).
pub fn read_bounded(
    path: &Path,
    limit: u64,
    what: &'static str,
) -> Result<Vec<u8>, BoundedReadError> {
    let (file, meta) = open_regular(path, what)?;
    if meta.len() > limit {
        return Err(BoundedReadError::new(
            path,
            ReadRefusal::TooLarge {
                what,
                limit,
                found: meta.len(),
            },
        ));
    }
    // Files of /proc and /sys report size 0: the take() below still bounds them.
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|error| BoundedReadError::new(path, ReadRefusal::Read { what, error }))?;
    if bytes.len() as u64 > limit {
        return Err(BoundedReadError::new(
            path,
            ReadRefusal::GrewTooLarge { what, limit },
        ));
    }
    Ok(bytes)
}

/// Reads an input file of kind `kind` with that kind's size limit.
pub fn read_input(path: &Path, kind: InputFile) -> Result<Vec<u8>, BoundedReadError> {
    read_bounded(path, kind.max_bytes(), kind.name())
}

/// [`read_input`] for text (configuration and robot files).
pub fn read_input_to_string(path: &Path, kind: InputFile) -> Result<String, BoundedReadError> {
    let bytes = read_input(path, kind)?;
    String::from_utf8(bytes).map_err(|e| {
        BoundedReadError::new(
            path,
            ReadRefusal::NotUtf8 {
                what: kind.name(),
                offset: e.utf8_error().valid_up_to(),
            },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("armd-bounded-read-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    #[test]
    fn a_small_regular_file_is_read_whole() {
        let p = temp("small.toml");
        std::fs::write(&p, "robot = \"elbow2\"\n").unwrap();
        assert_eq!(
            read_input_to_string(&p, InputFile::Config).unwrap(),
            "robot = \"elbow2\"\n"
        );
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn regression_dev_zero_config_read_without_bound_is_refused_as_a_device() {
        let e = read_input(Path::new("/dev/zero"), InputFile::Config).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/zero: is a character device, not a regular file; a configuration file must be a regular file"
        );
    }

    #[test]
    fn regression_fifo_without_writer_blocked_forever_is_refused_at_once() {
        let p = temp("fifo");
        let _ = std::fs::remove_file(&p);
        let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo with a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let e = read_input(&p, InputFile::Trajectory).unwrap_err();
        assert!(
            matches!(
                e.reason,
                ReadRefusal::NotRegular {
                    found: "a FIFO",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().ends_with(
            "fifo: is a FIFO, not a regular file; a trajectory file must be a regular file"
        ));
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn a_directory_and_a_missing_file_are_named() {
        let e = read_input(Path::new("/"), InputFile::Config).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/: is a directory, not a regular file; a configuration file must be a regular file"
        );
        let e = read_input(Path::new("/nonexistent/armd.toml"), InputFile::Config).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/nonexistent/armd.toml: cannot open configuration file: No such file or directory (os error 2)"
        );
    }

    #[test]
    fn a_file_over_the_limit_is_refused_with_the_limit_and_its_size() {
        let p = temp("big.toml");
        let mut f = File::create(&p).unwrap();
        f.write_all(&vec![b'#'; 2000]).unwrap();
        drop(f);
        let e = read_bounded(&p, 1000, "configuration file").unwrap_err();
        assert!(
            e.to_string().ends_with(
                "big.toml: 2000 bytes, more than the 1000 bytes a configuration file may have"
            ),
            "{e}"
        );
        // Exactly at the limit is fine.
        assert_eq!(read_bounded(&p, 2000, "x").unwrap().len(), 2000);
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn a_file_reporting_size_zero_is_still_bounded_while_reading() {
        // /proc files report st_size 0 whatever they hold.
        let p = Path::new("/proc/self/maps");
        let e = read_bounded(p, 8, "configuration file").unwrap_err();
        assert!(
            matches!(e.reason, ReadRefusal::GrewTooLarge { limit: 8, .. }),
            "{e}"
        );
    }

    #[test]
    fn binary_text_is_refused_with_the_offset() {
        let p = temp("latin1.toml");
        std::fs::write(&p, b"robot = \"\xe9\"\n").unwrap();
        let e = read_input_to_string(&p, InputFile::Config).unwrap_err();
        assert!(
            e.to_string().ends_with(
                "latin1.toml: configuration file is not UTF-8 text (invalid byte at offset 9)"
            ),
            "{e}"
        );
        std::fs::remove_file(&p).unwrap();
    }

    #[test]
    fn the_trajectory_limit_is_a_million_points_of_256_bytes() {
        assert_eq!(InputFile::Trajectory.max_bytes(), 256_000_000);
        assert_eq!(InputFile::Config.max_bytes(), 1_048_576);
    }
}
