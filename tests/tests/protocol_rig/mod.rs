//! The rig of the protocol process tests: armd-plant (stepped) + armd + armctl, one rig at a
//! time per test binary, with helpers to run armctl and write trajectory files.

#![allow(dead_code)] // each test binary uses a different part of it

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use armd_tests::{
    bin, f64s, spawn_daemon, spawn_plant, status, unique_instance, wait_status, Proc,
};
use serde_json::Value;

/// One rig at a time: a fast-mode daemon and its plant keep two cores busy, and several at
/// once on this 2-core VM starve each other's status thread.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

pub struct Rig {
    pub instance: String,
    pub dir: PathBuf,
    // Daemon first: it stops commanding before its plant goes; the lock is released last.
    pub daemon: Proc,
    pub plant: Proc,
    plant_cfg: PathBuf,
    _serial: std::sync::MutexGuard<'static, ()>,
}

impl Rig {
    /// Fast mode, `joint` controller, default settings.
    pub fn start(tag: &str) -> Rig {
        Rig::start_with(tag, "")
    }

    /// Fast mode with extra daemon config (TOML sections other than `[loop]`).
    pub fn start_with(tag: &str, armd_toml: &str) -> Rig {
        Rig::start_mode(
            tag,
            "fast",
            &format!("[loop]\nfast_sample_timeout = 5.0\n{armd_toml}\n"),
        )
    }

    /// Realtime mode (plant loss is detected within milliseconds) with extra daemon config
    /// (TOML sections other than `[loop]`). `plant_lost_after = 50` rides through the stalls
    /// of a loaded VM and a debug-build plant.
    pub fn start_realtime(tag: &str, armd_toml: &str) -> Rig {
        Rig::start_mode(
            tag,
            "realtime",
            &format!("[loop]\nplant_lost_after = 50\n{armd_toml}\n"),
        )
    }

    fn start_mode(tag: &str, mode: &str, armd_toml: &str) -> Rig {
        let serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let instance = unique_instance(tag);
        let dir = std::env::temp_dir().join("armd-tests").join(&instance);
        std::fs::create_dir_all(&dir).unwrap();
        let plant_cfg = dir.join("plant.toml");
        std::fs::write(&plant_cfg, "brake_after = 5.0\n").unwrap();
        let armd_cfg = dir.join("armd.toml");
        std::fs::write(&armd_cfg, armd_toml).unwrap();
        let plant = spawn_plant(&instance, &["--config", plant_cfg.to_str().unwrap()]);
        let daemon = spawn_daemon(
            &instance,
            &[
                "--mode",
                mode,
                "--controller",
                "joint",
                "--config",
                armd_cfg.to_str().unwrap(),
            ],
        );
        let rig = Rig {
            instance,
            dir,
            daemon,
            plant,
            plant_cfg,
            _serial: serial,
        };
        rig.wait_running();
        rig
    }

    /// A new plant (after the old one was killed), at the pose the arm was left in.
    pub fn restart_plant(&mut self, q: &[f64]) {
        let q0 = q
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",");
        self.plant = spawn_plant(
            &self.instance,
            &["--config", self.plant_cfg.to_str().unwrap(), "--q0", &q0],
        );
    }

    pub fn wait_running(&self) -> Value {
        wait_status(&self.instance, Duration::from_secs(30), |s| {
            s["state"] == "running"
        })
        .unwrap_or_else(|| panic!("daemon not running; stderr:\n{}", self.daemon.stderr_text()))
    }

    pub fn q(&self) -> Vec<f64> {
        f64s(&self.wait_running()["q"])
    }

    /// `armctl --instance I ARGS...`: (exit code, stdout lines, stderr).
    pub fn armctl_full(&self, args: &[&str]) -> (i32, Vec<String>, String) {
        let out = Command::new(bin("armctl"))
            .arg("--instance")
            .arg(&self.instance)
            .args(args)
            .stdin(Stdio::null())
            .output()
            .expect("running armctl");
        let lines = String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(String::from)
            .collect();
        (
            out.status.code().unwrap_or(-1),
            lines,
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    }

    /// `armctl --instance I ARGS...`: (exit code, stdout lines).
    pub fn armctl(&self, args: &[&str]) -> (i32, Vec<String>) {
        let (code, lines, _) = self.armctl_full(args);
        (code, lines)
    }

    pub fn json(&self, args: &[&str]) -> (i32, Vec<Value>) {
        let (code, lines) = self.armctl(args);
        (code, parse_lines(&lines))
    }

    /// `armctl --instance I ARGS...` started in the background, stdout piped.
    pub fn armctl_spawn(&self, args: &[&str]) -> Child {
        Command::new(bin("armctl"))
            .arg("--instance")
            .arg(&self.instance)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting armctl")
    }

    pub fn write(&self, name: &str, content: &[u8]) -> String {
        let p = self.dir.join(name);
        std::fs::write(&p, content).unwrap();
        p.to_string_lossy().into_owned()
    }

    /// CSV of a rest-to-rest motion of joint 1 by `delta` rad over `seconds`, from `q`.
    pub fn sweep(&self, name: &str, q: &[f64], delta: f64, seconds: f64, rows: usize) -> String {
        let mut text = String::from("t,q1,q2,q3,q4,q5,q6\n");
        for i in 0..rows {
            let t = seconds * i as f64 / (rows - 1) as f64;
            let mut p = q.to_vec();
            p[0] += delta * 0.5 * (1.0 - (std::f64::consts::PI * t / seconds).cos());
            text.push_str(&format!(
                "{t},{}\n",
                p.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            ));
        }
        self.write(name, text.as_bytes())
    }

    pub fn assert_alive(&mut self) {
        assert!(
            self.daemon.alive(),
            "armd died:\n{}",
            self.daemon.stderr_text()
        );
        let s = status(&self.instance).expect("status");
        assert_eq!(s["state"], "running", "{s}");
    }

    /// Wait (hang guard) until the daemon's log has a line containing `needle`; its index.
    pub fn wait_log_line(&self, needle: &str, timeout: Duration) -> usize {
        let start = Instant::now();
        loop {
            if let Some(i) = self.log_line(needle) {
                return i;
            }
            assert!(
                start.elapsed() < timeout,
                "no log line {needle:?} within {timeout:?}; stderr:\n{}",
                self.daemon.stderr_text()
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Index of the first line of the daemon's log containing `needle`.
    pub fn log_line(&self, needle: &str) -> Option<usize> {
        self.daemon
            .stderr_text()
            .lines()
            .position(|l| l.contains(needle))
    }

    /// Kibibytes of `VmRSS`, `VmHWM` and `VmLck` of the daemon (for reports, never asserted).
    pub fn daemon_memory(&self) -> (u64, u64, u64) {
        let text = std::fs::read_to_string(format!("/proc/{}/status", self.daemon.pid()))
            .unwrap_or_default();
        let field = |name: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(name))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
                .unwrap_or(0)
        };
        (field("VmRSS:"), field("VmHWM:"), field("VmLck:"))
    }
}

pub fn parse_lines(lines: &[String]) -> Vec<Value> {
    lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// The armctl output must never carry iceoryx2 type names or Debug dumps.
pub fn assert_clean(text: &str) {
    for bad in [
        "Error::",
        "Exceeds",
        "Failure::",
        "{ ",
        "Some(",
        "LoanError",
        "iceoryx2::",
    ] {
        assert!(
            !text.contains(bad),
            "internal name {bad:?} in armctl output: {text}"
        );
    }
}
