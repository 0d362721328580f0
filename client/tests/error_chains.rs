//! Regression for "File exists (os error 17): File exists (os error 17)" in the client's error
//! types (the daemon's and the plant's are in daemon/tests/error_chains.rs): no error repeats
//! the message of its own `source()`, so anyhow's `{:#}` prints every cause once.

use std::error::Error;
use std::path::Path;

use armctl::recording::{read_recording, RecordingError};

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

fn open(path: &str) -> RecordingError {
    read_recording(
        Path::new(path),
        |_| std::ops::ControlFlow::Continue(()),
        |_, _| {},
    )
    .expect_err("refused")
}

#[test]
fn regression_file_exists_printed_twice_recording_errors() {
    let e = open("/nonexistent/a.mcap");
    assert_cause_printed_once(&e);
    assert_eq!(
        format!("{:#}", anyhow::Error::new(e)),
        "cannot open recording /nonexistent/a.mcap: No such file or directory (os error 2)"
    );
}

#[test]
fn regression_recording_fifo_blocked_the_reader_forever() {
    let e = open("/dev/zero");
    assert_eq!(
        e.to_string(),
        "cannot open recording /dev/zero: is a character device, not a regular file; a recording must be a regular file"
    );
}
