//! The real-time set-up of both processes (issue 11 §1, §2): the CPU idle-latency request
//! (`/dev/cpu_dma_latency`) held by the daemon and the plant while they run, the `rt_degraded`
//! status flag and the warning when it cannot be had, `--strict-rt` refusing, and the plant's
//! step thread as a real-time peer (pinned to `[rt] cpu`, SCHED_FIFO `[rt] priority`).
//!
//! SCHED_FIFO and mlockall need root (or the capabilities); without them every test here
//! would see `rt_unavailable` instead, so they skip with a message (CI runs as root). A missing
//! device is simulated with `ARMD_CPU_DMA_LATENCY_DEVICE` pointing at a path that does not exist.

use std::time::Duration;

use armd_tests::{faults, spawn_plant, unique_instance, wait_log, wait_status, Proc};

const NO_DEVICE: &str = "/nonexistent/cpu_dma_latency";

fn root() -> bool {
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("skipped: needs root for SCHED_FIFO and mlockall");
        return false;
    }
    true
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Does process `pid` hold `/dev/cpu_dma_latency` open?
fn holds_device(pid: u32) -> bool {
    let Ok(dir) = std::fs::read_dir(format!("/proc/{pid}/fd")) else {
        return false;
    };
    dir.flatten().any(|e| {
        std::fs::read_link(e.path())
            .is_ok_and(|p| p == std::path::Path::new("/dev/cpu_dma_latency"))
    })
}

/// (scheduling policy, real-time priority, allowed CPUs) of the thread `tid` of `pid`.
fn thread_sched(pid: u32, tid: u32) -> (u32, u32, String) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/stat")).unwrap();
    // Fields after the command name (which may contain spaces) start at field 3.
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // proc(5): rt_priority is field 40, policy field 41 (1-based), i.e. rest[37], rest[38].
    let rt_priority = f[37].parse().unwrap();
    let policy = f[38].parse().unwrap();
    let status = std::fs::read_to_string(format!("/proc/{pid}/task/{tid}/status")).unwrap();
    let cpus = status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .unwrap()
        .trim()
        .to_owned();
    (policy, rt_priority, cpus)
}

#[test]
fn daemon_and_plant_hold_the_idle_latency_request_and_the_plant_runs_fifo_70_on_cpu_0() {
    if !root() {
        return;
    }
    if !std::path::Path::new("/dev/cpu_dma_latency").exists() {
        eprintln!("skipped: no /dev/cpu_dma_latency on this kernel");
        return;
    }
    let instance = unique_instance("rtsetup");
    let plant = spawn_plant(&instance, &[]);
    let daemon = Proc::spawn(
        "armd",
        &args(&["--instance", &instance, "--mode", "realtime"]),
        &instance,
    );
    let s = wait_status(&instance, Duration::from_secs(20), |s| {
        s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 200
    })
    .expect("the daemon runs");
    assert_eq!(s["rt_active"], true);
    let f = faults(&s);
    assert!(
        !f.iter()
            .any(|f| f == "rt_degraded" || f == "rt_unavailable"),
        "{f:?}"
    );
    assert!(
        holds_device(daemon.pid()),
        "armd holds /dev/cpu_dma_latency open"
    );
    assert!(
        holds_device(plant.pid()),
        "armd-plant holds /dev/cpu_dma_latency open"
    );
    // The plant's step thread is its main thread (tid = pid): SCHED_FIFO (1), priority 70, CPU 0.
    let (policy, prio, cpus) = thread_sched(plant.pid(), plant.pid());
    assert_eq!((policy, prio, cpus.as_str()), (1, 70, "0"));
    assert!(
        wait_log(
            &plant,
            "step thread: SCHED_FIFO, pinned, memory locked",
            Duration::from_secs(1)
        )
        .is_some(),
        "{}",
        plant.stderr_text()
    );
}

#[test]
fn without_the_idle_latency_request_the_daemon_warns_and_reports_rt_degraded() {
    if !root() {
        return;
    }
    let instance = unique_instance("rtdegraded");
    let _plant = spawn_plant(&instance, &[]);
    let daemon = Proc::spawn_with_env(
        "armd",
        &args(&["--instance", &instance, "--mode", "realtime"]),
        &instance,
        &[("ARMD_CPU_DMA_LATENCY_DEVICE", NO_DEVICE)],
    );
    let s = wait_status(&instance, Duration::from_secs(20), |s| {
        s["state"] == "running" && faults(s).iter().any(|f| f == "rt_degraded")
    })
    .unwrap_or_else(|| panic!("rt_degraded in status; log:\n{}", daemon.stderr_text()));
    // Still real-time otherwise, and still controlling.
    assert_eq!(s["rt_active"], true);
    assert!(!faults(&s).iter().any(|f| f == "rt_unavailable"));
    let line = wait_log(
        &daemon,
        "running without full real-time scheduling",
        Duration::from_secs(2),
    )
    .unwrap();
    assert!(
        line.ends_with(&format!(
            "running without full real-time scheduling: CPU idle-latency request: opening \
             {NO_DEVICE}: No such file or directory (os error 2)"
        )),
        "{line}"
    );
    assert!(
        wait_log(&daemon, "fault raised: rt_degraded", Duration::from_secs(2)).is_some(),
        "{}",
        daemon.stderr_text()
    );
}

#[test]
fn strict_rt_refuses_without_the_idle_latency_request_daemon_and_plant() {
    if !root() {
        return;
    }
    let instance = unique_instance("rtstrict");
    let _plant = spawn_plant(&instance, &[]);
    let mut daemon = Proc::spawn_with_env(
        "armd",
        &args(&["--instance", &instance, "--mode", "realtime", "--strict-rt"]),
        &instance,
        &[("ARMD_CPU_DMA_LATENCY_DEVICE", NO_DEVICE)],
    );
    let status = daemon
        .wait_exit(Duration::from_secs(20))
        .expect("armd exits");
    assert_eq!(status.code(), Some(1));
    assert!(
        daemon.stderr_text().contains(&format!(
            "armd: real-time scheduling not available (CPU idle-latency request: opening \
             {NO_DEVICE}: No such file or directory (os error 2)); refusing to run (--strict-rt)"
        )),
        "{}",
        daemon.stderr_text()
    );

    let other = unique_instance("rtstrictp");
    let mut plant = Proc::spawn_with_env(
        "armd-plant",
        &args(&["--instance", &other, "--strict-rt"]),
        &other,
        &[("ARMD_CPU_DMA_LATENCY_DEVICE", NO_DEVICE)],
    );
    let status = plant
        .wait_exit(Duration::from_secs(20))
        .expect("armd-plant exits");
    assert_eq!(status.code(), Some(1));
    assert!(
        plant.stderr_text().contains(&format!(
            "armd-plant: real-time set-up incomplete (CPU idle-latency request: opening \
             {NO_DEVICE}: No such file or directory (os error 2)); refusing to run (--strict-rt)"
        )),
        "{}",
        plant.stderr_text()
    );
}

/// DESIGN: a thread that spins must not be SCHED_FIFO. Driven by a fast-mode daemon the plant
/// spins for the next command: its step thread runs at normal priority then, and returns to
/// SCHED_FIFO 70 once nobody drives it fast (the daemon ended).
#[test]
fn the_plant_leaves_sched_fifo_while_a_fast_daemon_drives_it_and_returns_after() {
    if !root() {
        return;
    }
    let instance = unique_instance("rtfastplant");
    let plant = spawn_plant(&instance, &["--config", &brake_config(&instance)]);
    let pid = plant.pid();
    // Wait for the plant's real-time set-up (logged once it is done).
    assert!(wait_log(&plant, "step thread: SCHED_FIFO", Duration::from_secs(10)).is_some());
    assert_eq!(thread_sched(pid, pid).0, 1, "SCHED_FIFO before any daemon");
    let mut daemon = Proc::spawn(
        "armd",
        &args(&[
            "--instance",
            &instance,
            "--mode",
            "fast",
            "--duration",
            "1000",
        ]),
        &format!("{instance}-fast"),
    );
    // While the fast run goes on, the plant's policy is SCHED_OTHER (0).
    let start = std::time::Instant::now();
    let mut seen_other = false;
    while start.elapsed() < Duration::from_secs(20) && !seen_other {
        seen_other = thread_sched(pid, pid).0 == 0;
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        seen_other,
        "the plant stayed SCHED_FIFO while spinning for a fast daemon"
    );
    daemon.terminate();
    daemon
        .wait_exit(Duration::from_secs(20))
        .expect("armd exits");
    let start = std::time::Instant::now();
    let mut back = false;
    while start.elapsed() < Duration::from_secs(20) && !back {
        back = thread_sched(pid, pid).0 == 1;
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(
        back,
        "the plant did not return to SCHED_FIFO after the fast daemon ended"
    );
    assert_eq!(thread_sched(pid, pid).1, 70);
}

/// A plant configuration that keeps the brake off the run (as the fast-mode tests do).
fn brake_config(instance: &str) -> String {
    let path = std::env::temp_dir().join(format!("armd-{instance}-plant.toml"));
    std::fs::write(&path, "brake_after = 5.0\n").unwrap();
    path.to_string_lossy().into_owned()
}
