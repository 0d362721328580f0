//! What the armctl process tests share: running the binary built for the test.

use std::process::Command;

/// Run `armctl ARGS`: (exit code, stdout, stderr); -1 when it was killed by a signal.
pub fn armctl(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_armctl"))
        .args(args)
        .output()
        .expect("armctl runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
