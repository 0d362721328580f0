//! Regression for "File exists (os error 17): File exists (os error 17)": an error whose
//! message includes its cause must not also return that cause from `source()`, or anyhow's
//! `{:#}` (used by every binary's `main`) prints the cause twice. Every error type of the
//! daemon that wraps another error is checked here (the client's in client/tests/error_chains.rs,
//! the plant's configuration error in plant/src/config.rs).

use std::error::Error;
use std::io;
use std::path::Path;

use armd_core::record::cdr::CdrError;
use armd_core::record::MessageError;
use armd_daemon::config::{ConfigError, DaemonConfig};
use armd_daemon::recorder::{RecorderError, RecordingConfig};
use armd_ipc::bounded_read::{read_input, InputFile};
use armd_ipc::config_file::ConfigFileError;

/// No error in the chain repeats the message of its own source.
fn assert_cause_printed_once(e: &(dyn Error + 'static)) {
    let mut cur = e;
    while let Some(src) = cur.source() {
        let (outer, inner) = (cur.to_string(), src.to_string());
        assert!(
            !outer.contains(&inner),
            "{outer:?} contains its source's message {inner:?}"
        );
        cur = src;
    }
}

fn exists() -> io::Error {
    io::Error::from_raw_os_error(libc::EEXIST)
}

#[test]
fn regression_file_exists_printed_twice_recorder_errors() {
    let e = RecorderError::CreateDir {
        dir: "/tmp/x".into(),
        error: exists(),
    };
    assert_cause_printed_once(&e);
    assert_eq!(
        format!("{:#}", anyhow::Error::new(e)),
        "cannot create recording directory /tmp/x: File exists (os error 17)"
    );
    let e = RecorderError::CreateFile {
        path: "/tmp/x/a.mcap".into(),
        error: exists(),
    };
    assert_cause_printed_once(&e);
    assert_eq!(
        format!("{:#}", anyhow::Error::new(e).context("starting the recorder")),
        "starting the recorder: cannot create recording file /tmp/x/a.mcap: File exists (os error 17)"
    );
    let e = RecorderError::Write {
        path: "/tmp/x/a.mcap".into(),
        error: mcap::McapError::Io(io::Error::from_raw_os_error(libc::ENOSPC)),
    };
    assert_cause_printed_once(&e);
    let text = format!("{:#}", anyhow::Error::new(e));
    assert_eq!(text.matches("No space left on device").count(), 1, "{text}");
}

#[test]
fn regression_file_exists_printed_twice_config_and_file_errors() {
    let e = read_input(Path::new("/nonexistent/armd.toml"), InputFile::Config).unwrap_err();
    assert_cause_printed_once(&e);
    let e = ConfigError::from(ConfigFileError::from(e));
    assert_cause_printed_once(&e);
    assert_eq!(
        format!("{:#}", anyhow::Error::new(e)),
        "/nonexistent/armd.toml: cannot open configuration file: No such file or directory (os error 2)"
    );

    let cfg = DaemonConfig::from_toml("[recording]\nrotate_secs = 1\n").unwrap();
    let e = RecordingConfig::from_section(cfg.extra.get("recording")).unwrap_err();
    assert_cause_printed_once(&e);
    let text = format!("{:#}", anyhow::Error::new(e));
    assert_eq!(text.matches("rotate_secs").count(), 1, "{text}");
}

#[test]
fn regression_file_exists_printed_twice_message_errors() {
    let e = MessageError::Cdr {
        topic: "/joint_states",
        error: CdrError::Truncated {
            field: "position",
            at: 12,
            need: 8,
            len: 16,
        },
    };
    assert_cause_printed_once(&e);
}
