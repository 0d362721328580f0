//! Bad configuration as processes (issue 9, section 7): every refused configuration exits
//! with code 2 and one line naming the file or key, without hanging, panicking or aborting;
//! SIGTERM stops a daemon at any point of start-up. Waits are hang guards, never assertions.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use armd_tests::{bin, faults, spawn_daemon, spawn_plant, unique_instance, wait_log, wait_status};

const GUARD: Duration = Duration::from_secs(20);

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armd-config-tests-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn write(name: &str, text: &str) -> String {
    let p = temp(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A FIFO nobody writes to: opening it for reading the usual way blocks forever.
fn fifo(name: &str) -> String {
    let p = temp(name);
    let _ = std::fs::remove_file(&p);
    let c = std::ffi::CString::new(p.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo with a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    p.display().to_string()
}

/// Runs `binary args` to its end (hang guard: killed after GUARD).
fn run(binary: &str, args: &[&str]) -> Output {
    let mut child = Command::new(bin(binary))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > GUARD {
            let _ = child.kill();
            panic!("{binary} {args:?} did not exit (hang guard)");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// Exit code 2 and exactly `line` on stderr.
fn assert_bad_config(binary: &str, args: &[&str], line: &str) {
    let out = run(binary, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{binary} {args:?}: {err}");
    assert_eq!(err.trim_end(), line, "{binary} {args:?}");
}

#[test]
fn regression_dev_zero_config_was_read_until_the_oom_killer() {
    let instance = unique_instance("cfgzero");
    assert_bad_config(
        "armd",
        &["--instance", &instance, "--config", "/dev/zero"],
        "armd: config: /dev/zero: is a character device, not a regular file; a configuration file must be a regular file",
    );
    assert_bad_config(
        "armd-plant",
        &["--instance", &instance, "--config", "/dev/zero"],
        "armd-plant: config: /dev/zero: is a character device, not a regular file; a configuration file must be a regular file",
    );
}

#[test]
fn regression_fifo_config_without_writer_blocked_forever() {
    let instance = unique_instance("cfgfifo");
    let f = fifo("armd.fifo");
    assert_bad_config(
        "armd",
        &["--instance", &instance, "--config", &f],
        &format!("armd: config: {f}: is a FIFO, not a regular file; a configuration file must be a regular file"),
    );
    assert_bad_config(
        "armd-plant",
        &["--instance", &instance, "--config", &f],
        &format!("armd-plant: config: {f}: is a FIFO, not a regular file; a configuration file must be a regular file"),
    );
}

#[test]
fn regression_huge_rings_aborted_with_an_allocation_failure() {
    let instance = unique_instance("cfgring");
    let f = write("ring.toml", "[loop]\nrecorder_ring = 1000000000000\n");
    assert_bad_config(
        "armd",
        &["--instance", &instance, "--config", &f],
        "armd: config: loop.recorder_ring: must be in 2..=65536 records, got 1000000000000",
    );
    let f = write("cring.toml", "[loop]\ncommand_ring = 4611686018427387904\n");
    assert_bad_config(
        "armd",
        &["--instance", &instance, "--config", &f],
        "armd: config: loop.command_ring: must be in 2..=4096 commands, got 4611686018427387904",
    );
}

#[test]
fn regression_fast_sample_timeout_1e308_panicked() {
    let instance = unique_instance("cfgfst");
    let f = write("fst.toml", "[loop]\nfast_sample_timeout = 1e308\n");
    assert_bad_config(
        "armd",
        &["--instance", &instance, "--mode", "fast", "--config", &f],
        "armd: config: loop.fast_sample_timeout: must be in [0.001, 10] s, got 1e308",
    );
}

#[test]
fn settings_that_disable_a_safety_function_are_refused() {
    let instance = unique_instance("cfgsafe");
    let cases = [
        (
            "[guard]\ntau_max = [1e308]\n",
            "armd: config: guard.tau_max: must be in [0.001, 100000] N m, got 1e308",
        ),
        (
            "[guard]\ntau_max = [100]\n",
            "armd: config: guard.tau_max: joint 1: 100 N m is above robot puma560's limit of 97.6 N m \
             (set [guard] allow_beyond_robot_limits = true to allow it)",
        ),
        (
            "[loop]\nplant_lost_after = 4294967295\n",
            "armd: config: loop.plant_lost_after: must be in 1..=1000 cycles (at most 1 s at loop.period = 0.001 s), got 4294967295",
        ),
        (
            "[status]\nwatchdog_fraction = 5\n",
            "armd: config: status.watchdog_fraction: must be in [0.05, 0.9], got 5",
        ),
        (
            "[guard]\nwrench_max = { force = nan, moment = 5 }\n",
            "armd: config: guard.wrench_max.force: must be in [0.1, 10000] N, got NaN",
        ),
        (
            "[guard]\nwrench_max = { force = 40, moment = 5 }\nwrench_stop_damping = [0]\n",
            "armd: config: guard.wrench_stop_damping: must be in [0.001, 100000] N m s/rad, got 0",
        ),
    ];
    for (i, (toml, line)) in cases.iter().enumerate() {
        let f = write(&format!("safe{i}.toml"), toml);
        assert_bad_config("armd", &["--instance", &instance, "--config", &f], line);
    }
    let f = write("plant.toml", "brake_damping = [0]\n");
    assert_bad_config(
        "armd-plant",
        &["--instance", &instance, "--config", &f],
        "armd-plant: config: brake_damping[1]: must be in [1e-6, 10000] N m s/rad, got 0",
    );
    let f = write("noise.toml", "[faults]\nnoise_force = -0.5\n");
    assert_bad_config(
        "armd-plant",
        &["--instance", &instance, "--config", &f],
        "armd-plant: config: faults.noise_force: must be in [0, 1000] N, got -0.5",
    );
}

#[test]
fn a_wrong_type_is_a_parse_error_naming_the_file_and_key() {
    let instance = unique_instance("cfgtype");
    let f = write("type.toml", "[loop]\nplant_lost_after = \"five\"\n");
    let out = run("armd", &["--instance", &instance, "--config", &f]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.starts_with(&format!("armd: config: {f}: ")), "{err}");
    assert!(err.contains("plant_lost_after"), "{err}");
}

#[test]
fn regression_armctl_send_dev_zero_read_without_bound() {
    let out = run("armctl", &["send", "/dev/zero"]);
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "armctl: /dev/zero: is a character device, not a regular file; a trajectory file must be a regular file"
    );
    let f = fifo("traj.fifo");
    let out = run("armctl", &["send", &f]);
    assert_eq!(out.status.code(), Some(3));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        format!(
            "armctl: {f}: is a FIFO, not a regular file; a trajectory file must be a regular file"
        )
    );
}

#[test]
fn regression_file_exists_os_error_17_printed_twice() {
    let instance = unique_instance("exists");
    let not_a_dir = write("a-file", "x");
    let out = run(
        "armd",
        &[
            "--instance",
            &instance,
            "--mode",
            "fast",
            "--record",
            &not_a_dir,
        ],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(
        err.lines().last().unwrap(),
        format!("armd: cannot create recording directory {not_a_dir}: File exists (os error 17)")
    );
}

#[test]
fn sigterm_stops_a_daemon_waiting_for_its_plant() {
    for mode in ["realtime", "fast"] {
        let instance = unique_instance("termwait");
        // The longest fast-mode wait for a sample: SIGTERM is seen between two waits.
        let f = write(
            &format!("wait-{mode}.toml"),
            "[loop]\nfast_sample_timeout = 10.0\n",
        );
        let mut daemon = spawn_daemon(&instance, &["--mode", mode, "--config", &f]);
        wait_status(&instance, GUARD, |s| s["state"] == "waiting_for_plant")
            .expect("no status while waiting for a plant");
        daemon.terminate();
        let status = daemon.wait_exit(GUARD).expect("armd ignored SIGTERM");
        assert!(status.success(), "{mode}: {status}");
    }
}

#[test]
fn sigterm_stops_a_daemon_and_a_plant_right_after_they_start() {
    // Wherever in start-up the signal lands (before the handler is installed the default
    // action ends the process), the process ends.
    let instance = unique_instance("termearly");
    let mut daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    let mut plant = spawn_plant(&instance, &[]);
    daemon.terminate();
    plant.terminate();
    for p in [&mut daemon, &mut plant] {
        let status = p.wait_exit(GUARD).expect("ignored SIGTERM during start-up");
        use std::os::unix::process::ExitStatusExt;
        assert!(
            status.success() || status.signal() == Some(libc::SIGTERM),
            "{}: {status}",
            p.name
        );
    }
}

#[test]
fn the_safety_override_is_logged_and_shown_in_status() {
    let instance = unique_instance("override");
    let f = write(
        "override.toml",
        "[guard]\ntau_max = [97.6, 250, 89.4, 24.2, 20.1, 21.3]\nallow_beyond_robot_limits = true\n",
    );
    let _plant = spawn_plant(&instance, &[]);
    let daemon = spawn_daemon(&instance, &["--mode", "realtime", "--config", &f]);
    let s = wait_status(&instance, GUARD, |s| s["state"] == "running").expect("daemon never ran");
    assert!(faults(&s).iter().any(|f| f == "safety_override"), "{s}");
    let line = wait_log(&daemon, "safety override", GUARD).expect("override not logged");
    assert!(
        line.contains(
            "safety override: guard.tau_max: joint 2: 250 N m above robot puma560's limit of \
             186.4 N m, allowed by [guard] allow_beyond_robot_limits = true"
        ),
        "{line}"
    );
    // Without the override the same daemon has no such flag.
    let instance = unique_instance("nooverride");
    let _plant = spawn_plant(&instance, &[]);
    let _daemon = spawn_daemon(&instance, &["--mode", "realtime"]);
    let s = wait_status(&instance, GUARD, |s| s["state"] == "running").expect("daemon never ran");
    assert!(!faults(&s).iter().any(|f| f == "safety_override"), "{s}");
}

#[test]
fn regression_a_plant_starting_inside_its_wall_is_refused_naming_the_penetration() {
    // ddarm stretched along x (q0 = [0, 0]) puts the end effector beyond a wall at x = 0.65 m:
    // the plant would start under a 1e6 N/m penalty force. Refused at start (exit code 2).
    let instance = unique_instance("cfgwall");
    let f = write(
        "wall.toml",
        "robot = \"ddarm\"\nq0 = [0, 0]\n[environment.wall]\npoint = [0.65, 0, 0]\nnormal = [-1, 0, 0]\nstiffness = 1e6\n",
    );
    assert_bad_config(
        "armd-plant",
        &["--instance", &instance, "--config", &f],
        EXPECTED_INSIDE_WALL,
    );
    // The wall path's start (3 cm before the wall) is accepted: the plant's unit test
    // `the_wall_paths_start_is_outside_the_wall` (same validation).
}

/// l1 + l2 = 0.9 m along x against the wall at 0.65 m: 250 mm inside.
const EXPECTED_INSIDE_WALL: &str = "armd-plant: config: q0: the start pose puts the end effector \
     250.000 mm inside [environment.wall] (end effector at [0.9000, 0.0000, 0.0000] m; wall point \
     [0.6500, 0.0000, 0.0000] m, normal [-1.0000, 0.0000, 0.0000]): start outside the wall";
