//! Process-test harness: start armd-plant, armd and armctl as child processes with unique
//! instance names, read status, kill.
//!
//! The binaries must be built first (`cargo build --workspace --bins`, which the README's test
//! command `scripts/test.sh` does): a test binary in `target/<profile>/deps/` looks for them in
//! `target/<profile>/`. Timeouts here are safety nets against hangs, never assertions.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use serde_json::Value;

pub mod local_user;

/// `target/<profile>/` of the running test binary.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe.parent().expect("test binary directory");
    if deps.file_name().is_some_and(|n| n == "deps") {
        deps.parent().expect("profile directory").to_path_buf()
    } else {
        deps.to_path_buf()
    }
}

/// Path of a workspace binary; panics with the command to run when it is missing.
pub fn bin(name: &str) -> PathBuf {
    let p = bin_dir().join(name);
    assert!(p.exists(), "{} not found: build the binaries first with `cargo build --workspace --bins` (scripts/test.sh does)", p.display());
    p
}

/// An instance name no other test (or test run) uses.
pub fn unique_instance(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "t{}-{}-{}",
        tag,
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

/// An empty directory `<temp>/armd-<prefix>-<pid>-<tag>` (removed first if it exists).
pub fn fresh_dir(prefix: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("armd-{prefix}-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("creating a test directory");
    d
}

/// The `.mcap` files in `dir`, sorted by name.
pub fn mcap_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("reading a recording directory")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `armctl ARGS...` (stdin closed): its exit code, the stdout lines that parse as JSON, and
/// everything it printed (stdout, then stderr).
pub fn armctl_json(args: &[&str]) -> (i32, Vec<Value>, String) {
    let out = Command::new(bin("armctl"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("running armctl");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let json = stdout
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let all = format!("{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    (out.status.code().unwrap_or(-1), json, all)
}

/// Planar waypoints as the `t,x,y,vx,vy,ax,ay` CSV `armctl send` reads (shortest
/// round-trip decimals: the daemon gets the very f64s; velocity and acceleration 0 where a
/// waypoint has none).
pub fn planar_csv(points: &[armd_core::trajectory::PlanarWaypoint]) -> String {
    let mut text = String::from("t,x,y,vx,vy,ax,ay\n");
    for p in points {
        let (v, a) = (
            p.velocity.unwrap_or([0.0; 2]),
            p.acceleration.unwrap_or([0.0; 2]),
        );
        text.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            p.t, p.position[0], p.position[1], v[0], v[1], a[0], a[1]
        ));
    }
    text
}

/// Print a figure of the fault suite (`scripts/faults.sh` collects these lines into its
/// table): `FIGURE <case>: <text>`. Figures are reported, never asserted.
pub fn figure(case: &str, text: &str) {
    println!("FIGURE {case}: {text}");
}

fn log_dir() -> PathBuf {
    let d = std::env::temp_dir().join("armd-tests");
    std::fs::create_dir_all(&d).expect("creating the test log directory");
    d
}

/// A child process, killed (SIGKILL) when dropped. stderr goes to a log file.
pub struct Proc {
    pub name: String,
    child: Child,
    log: PathBuf,
    stdout: PathBuf,
}

impl Proc {
    pub fn spawn(binary: &str, args: &[String], tag: &str) -> Proc {
        Self::spawn_with_env(binary, args, tag, &[])
    }

    pub fn spawn_with_env(binary: &str, args: &[String], tag: &str, env: &[(&str, &str)]) -> Proc {
        Self::spawn_full(binary, args, tag, env, None)
    }

    /// `binary ARGS...` with `env` added, in the working directory `cwd` (None: the test's).
    pub fn spawn_full(
        binary: &str,
        args: &[String],
        tag: &str,
        env: &[(&str, &str)],
        cwd: Option<&Path>,
    ) -> Proc {
        let log = log_dir().join(format!("{tag}.{binary}.stderr"));
        let stdout = log_dir().join(format!("{tag}.{binary}.stdout"));
        let mut cmd = Command::new(bin(binary));
        if let Some(dir) = cwd {
            cmd.current_dir(dir);
        }
        let child = cmd
            .args(args)
            .stdin(Stdio::null())
            .stdout(std::fs::File::create(&stdout).expect("stdout log"))
            .stderr(std::fs::File::create(&log).expect("stderr log"))
            .env("RUST_LOG", "info")
            .envs(env.iter().copied())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {binary}: {e}"));
        Proc {
            name: binary.into(),
            child,
            log,
            stdout,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    fn signal(&self, sig: libc::c_int) {
        // SAFETY: plain kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as libc::pid_t, sig) };
    }

    pub fn kill9(&mut self) {
        self.signal(libc::SIGKILL);
        let _ = self.child.wait();
    }

    pub fn terminate(&self) {
        self.signal(libc::SIGTERM);
    }

    /// Whether the process is still running.
    pub fn alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Wait for the exit (None: still running after `timeout`).
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let start = Instant::now();
        loop {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Some(s);
            }
            if start.elapsed() > timeout {
                return None;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    pub fn stderr_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
    pub fn stdout_text(&self) -> String {
        std::fs::read_to_string(&self.stdout).unwrap_or_default()
    }
    pub fn log_path(&self) -> &Path {
        &self.log
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.alive() {
            self.signal(libc::SIGKILL);
            let _ = self.child.wait();
        }
    }
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Nanoseconds since the Unix epoch: tags a process's logs (a restarted one gets its own).
fn start_stamp() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos()
}

/// `BINARY ARGS...` started in the working directory `cwd`.
pub fn spawn_in(cwd: &Path, binary: &str, args: &[&str]) -> Proc {
    let tag = format!("cwd-{}", start_stamp());
    Proc::spawn_full(binary, &strings(args), &tag, &[], Some(cwd))
}

/// `BINARY --instance NAME ARGS...`, its logs tagged with the instance and the start time (a
/// restarted process gets logs of its own).
fn spawn_for_instance(binary: &str, instance: &str, args: &[&str]) -> Proc {
    let mut a = strings(&["--instance", instance]);
    a.extend(strings(args));
    Proc::spawn(binary, &a, &format!("{instance}-{}", start_stamp()))
}

/// `armd-plant --instance NAME ARGS...`
pub fn spawn_plant(instance: &str, args: &[&str]) -> Proc {
    spawn_for_instance("armd-plant", instance, args)
}

/// `armd --instance NAME ARGS...`
pub fn spawn_daemon(instance: &str, args: &[&str]) -> Proc {
    spawn_for_instance("armd", instance, args)
}

/// `armctl --instance NAME status --json`, parsed; None when no daemon answers.
pub fn status(instance: &str) -> Option<Value> {
    let out = Command::new(bin("armctl"))
        .args([
            "--instance",
            instance,
            "status",
            "--json",
            "--timeout",
            "0.5",
        ])
        .stdin(Stdio::null())
        .output()
        .expect("running armctl");
    if !out.status.success() {
        return None;
    }
    serde_json::from_slice(&out.stdout).ok()
}

/// Poll the status until `pred` holds (None: not within `timeout`, a hang guard).
pub fn wait_status(
    instance: &str,
    timeout: Duration,
    pred: impl Fn(&Value) -> bool,
) -> Option<Value> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if let Some(s) = status(instance) {
            if pred(&s) {
                return Some(s);
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Poll a process's stderr until it contains `needle`.
pub fn wait_log(p: &Proc, needle: &str, timeout: Duration) -> Option<String> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        let text = p.stderr_text();
        if let Some(line) = text.lines().find(|l| l.contains(needle)) {
            return Some(line.to_string());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    None
}

pub fn faults(s: &Value) -> Vec<String> {
    s["faults"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

pub fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// Run a stepped plant (extra config `plant_toml`, TOML) and a fast-mode daemon for `duration`
/// s of simulated time; returns the daemon's `--summary`.
pub fn run_fast(
    tag: &str,
    duration: f64,
    plant_toml: &str,
    plant_args: &[&str],
    daemon_args: &[&str],
) -> Value {
    let instance = unique_instance(tag);
    // A long brake timeout: on a loaded machine a scheduling stall must not engage the brake
    // mid-run (the plant counts its own wall-clock periods).
    let cfg = log_dir().join(format!("{instance}.plant.toml"));
    std::fs::write(&cfg, format!("brake_after = 5.0\n{plant_toml}\n")).unwrap();
    let cfg = cfg.to_string_lossy().into_owned();
    let mut pa = vec!["--config", cfg.as_str()];
    pa.extend_from_slice(plant_args);
    let _plant = spawn_plant(&instance, &pa);
    let d = duration.to_string();
    let dcfg = log_dir().join(format!("{instance}.armd.toml"));
    std::fs::write(&dcfg, "[loop]\nfast_sample_timeout = 5.0\n").unwrap();
    let dcfg = dcfg.to_string_lossy().into_owned();
    let mut da = vec![
        "--mode",
        "fast",
        "--duration",
        d.as_str(),
        "--summary",
        "--config",
        dcfg.as_str(),
    ];
    da.extend_from_slice(daemon_args);
    let mut daemon = spawn_daemon(&instance, &da);
    let status = daemon
        .wait_exit(Duration::from_secs(120))
        .expect("fast run did not finish (hang guard)");
    assert!(
        status.success(),
        "armd failed: {}\n{}",
        status,
        daemon.stderr_text()
    );
    let out = daemon.stdout_text();
    let line = out
        .lines()
        .last()
        .unwrap_or_else(|| panic!("no summary on stdout; stderr:\n{}", daemon.stderr_text()));
    serde_json::from_str(line).expect("summary is JSON")
}

/// `armctl --instance INSTANCE scenario run NAME --live EXTRA... --json --out OUT`: the metrics
/// JSON it prints; panics (with its output) unless it exits 0 with metrics on stdout.
pub fn run_live_scenario(instance: &str, name: &str, extra: &[&str], out: &Path) -> Value {
    let run = Command::new(bin("armctl"))
        .args(["--instance", instance, "scenario", "run", name, "--live"])
        .args(extra)
        .args(["--json", "--out"])
        .arg(out)
        .stdin(Stdio::null())
        .output()
        .expect("running armctl scenario run --live");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    let metrics: Value = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!("stdout is not the metrics JSON ({e}):\n{stdout}\nstderr:\n{stderr}")
    });
    assert_eq!(run.status.code(), Some(0), "{metrics}\nstderr:\n{stderr}");
    // Into a pipe the progress is plain lines (docs/cli.md).
    assert!(
        !stderr.contains('\r') && !stderr.contains('\x1b'),
        "escape codes in the piped progress: {stderr:?}"
    );
    metrics
}
