//! sd_notify as systemd would see it: a datagram socket in $NOTIFY_SOCKET receives READY=1
//! once the loop controls the plant and WATCHDOG=1 while it runs.

use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

use armd_tests::{spawn_plant, unique_instance, Proc};

#[test]
fn ready_then_watchdog_pets_on_the_notify_socket() {
    let instance = unique_instance("notify");
    let dir = std::env::temp_dir().join("armd-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{instance}.notify"));
    let _ = std::fs::remove_file(&path);
    let socket = UnixDatagram::bind(&path).unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();

    let path_s = path.to_string_lossy().into_owned();
    let args: Vec<String> = ["--instance", &instance, "--mode", "realtime"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    // No plant yet: the daemon must not claim readiness.
    let mut daemon = Proc::spawn_with_env(
        "armd",
        &args,
        &instance,
        &[("NOTIFY_SOCKET", &path_s), ("WATCHDOG_USEC", "200000")],
    );
    let mut messages = Vec::new();
    let mut buf = [0u8; 256];
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(500) {
        if let Ok(n) = socket.recv(&mut buf) {
            messages.push(String::from_utf8_lossy(&buf[..n]).into_owned());
        }
    }
    assert!(
        !messages.iter().any(|m| m.contains("READY=1")),
        "READY before any plant sample: {messages:?}"
    );

    let _plant = spawn_plant(&instance, &[]);
    let start = Instant::now();
    let mut ready_at = None;
    let mut pets_after_ready = 0;
    while start.elapsed() < Duration::from_secs(20) && pets_after_ready < 3 {
        if let Ok(n) = socket.recv(&mut buf) {
            let m = String::from_utf8_lossy(&buf[..n]).into_owned();
            if m.contains("READY=1") {
                ready_at = Some(messages.len());
            }
            if ready_at.is_some() && m.contains("WATCHDOG=1") {
                pets_after_ready += 1;
            }
            messages.push(m);
        }
    }
    assert!(ready_at.is_some(), "no READY=1: {messages:?}");
    assert!(pets_after_ready >= 3, "watchdog not petted: {messages:?}");
    daemon.terminate();
    assert!(daemon
        .wait_exit(Duration::from_secs(20))
        .is_some_and(|s| s.success()));
    let _ = std::fs::remove_file(&path);
}
