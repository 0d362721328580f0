//! Live runs shared by `armctl demo` and `armctl scenario run --live`: start `armd-plant` and
//! `armd` as child processes (realtime, PUMA 560, recording to MCAP), wait until the daemon
//! controls the plant, connect, and stop the children with SIGTERM (then SIGKILL) when done.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use armd_core::wire::Status;

use crate::client::ArmClient;
use crate::cmd::status::StatusReader;

/// A sibling binary of the running armctl.
pub fn sibling(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating armctl")?;
    let dir = exe
        .parent()
        .ok_or_else(|| anyhow!("armctl has no parent directory"))?;
    let p = dir.join(name);
    if !p.exists() {
        build_siblings(dir);
    }
    if !p.exists() {
        bail!(
            "{name} not found next to armctl (in {}): build all binaries first, e.g. `cargo build --release --workspace --bins` \
             (then `cargo run --release --bin armctl -- demo`)",
            dir.display()
        );
    }
    Ok(p)
}

/// Under `cargo run` (the README's `cargo run --release --bin armctl -- demo` builds only
/// armctl), build the daemon and plant binaries of the same profile next to it.
fn build_siblings(dir: &Path) {
    let Ok(cargo) = std::env::var("CARGO") else {
        return;
    };
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let release = dir.file_name().is_some_and(|n| n == "release");
    let mut cmd = Command::new(cargo);
    cmd.current_dir(&workspace)
        .args(["build", "--bin", "armd", "--bin", "armd-plant"]);
    if release {
        cmd.arg("--release");
    }
    eprintln!(
        "building armd and armd-plant ({}) ...",
        if release { "release" } else { "debug" }
    );
    // A failed build leaves the binary missing, which the caller reports with what to do;
    // say here why it is missing.
    match cmd.status() {
        Ok(status) if status.success() => {}
        Ok(status) => eprintln!("armctl: building armd and armd-plant failed ({status})"),
        Err(e) => eprintln!("armctl: cannot run cargo to build armd and armd-plant: {e}"),
    }
}

/// Children started by a live run, stopped with SIGTERM (then SIGKILL) on drop.
#[derive(Default)]
pub struct Children(Vec<(String, Child)>);

impl Children {
    pub fn spawn(&mut self, name: &str, args: &[String], log: &Path) -> Result<()> {
        let file =
            std::fs::File::create(log).with_context(|| format!("creating {}", log.display()))?;
        let child = Command::new(sibling(name)?)
            .args(args)
            .stdin(Stdio::null())
            .stdout(file.try_clone()?)
            .stderr(file)
            .spawn()
            .with_context(|| format!("starting {name}"))?;
        self.0.push((name.to_string(), child));
        Ok(())
    }

    pub fn stop(&mut self) -> Vec<String> {
        let mut report = Vec::new();
        // Daemon first (it holds and flushes the recording), then the plant.
        for (name, child) in self.0.iter_mut().rev() {
            // SAFETY: kill(2) with a pid we own; no memory is involved.
            unsafe {
                libc::kill(child.id() as libc::pid_t, libc::SIGTERM);
            }
            let start = Instant::now();
            let status = loop {
                match child.try_wait() {
                    Ok(Some(s)) => break Some(s),
                    Ok(None) if start.elapsed() < Duration::from_secs(5) => {
                        std::thread::sleep(Duration::from_millis(20))
                    }
                    _ => break None,
                }
            };
            match status {
                Some(s) => report.push(format!("{name}: exited ({s})")),
                None => {
                    // Already gone between the wait and the kill: nothing left to stop.
                    let _ = child.kill();
                    let _ = child.wait();
                    report.push(format!(
                        "{name}: did not stop within 5 s after SIGTERM, killed"
                    ));
                }
            }
        }
        self.0.clear();
        report
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The first status saying `running` within `timeout` (the service may not exist yet).
pub fn running_status(instance: &str, timeout: Duration) -> Option<Status> {
    let start = Instant::now();
    let mut reader = None;
    while start.elapsed() < timeout {
        if reader.is_none() {
            // Not there yet (the daemon is starting): try again until the timeout.
            reader = StatusReader::open(instance).ok();
        }
        match &reader {
            Some(r) => {
                if let Ok(Some(s)) = r.next(Duration::from_millis(200)) {
                    if armd_core::wire::DaemonState::from_u8(s.state)
                        == Some(armd_core::wire::DaemonState::Running)
                    {
                        return Some(s);
                    }
                }
            }
            None => std::thread::sleep(Duration::from_millis(100)),
        }
    }
    None
}

pub fn connect(instance: &str) -> Result<ArmClient> {
    let start = Instant::now();
    loop {
        match ArmClient::connect(instance) {
            Ok(c) => return Ok(c),
            Err(e) if start.elapsed() > Duration::from_secs(5) => return Err(e.into()),
            Err(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
}

/// Settings for [`start_plant_and_daemon`].
pub struct LiveSetup<'a> {
    pub instance: &'a str,
    /// Robot of both processes (`--robot`).
    pub robot: &'a str,
    /// The daemon's `--mode` (`realtime` or `fast`; fast steps the plant in simulated time).
    pub mode: &'a str,
    /// Initial joint positions of the plant, rad (one per joint of `robot`).
    pub q0: &'a [f64],
    /// Directory for the logs, the daemon config and (under `recordings/`) the MCAP files.
    pub out: &'a Path,
    /// Controller the daemon starts with (`armd --controller`), or its default.
    pub controller: Option<&'a str>,
    /// File name of the daemon config written into `out`.
    pub config_name: &'a str,
    /// TOML appended to that config (e.g. a scenario's controller parameters), or "".
    pub extra_config: &'a str,
    /// The daemon's `[executor]` section (TOML, with its header), or "" for the daemon's
    /// defaults (the product's goal tolerance: no special case for the demo, issue 16).
    pub executor_config: &'a str,
    /// The plant's configuration (TOML, e.g. a scenario's patient wrench and sensor noise),
    /// written into `out/armd-plant.toml` and passed with `--config`; "" = its defaults.
    pub plant_config: &'a str,
}

/// Start `armd-plant` at `q0` and `armd` (realtime, recording into `out/recordings`), and wait
/// until the daemon reports `running`. Returns the recordings directory.
pub fn start_plant_and_daemon(children: &mut Children, setup: &LiveSetup) -> Result<PathBuf> {
    let out = setup.out;
    let q0: Vec<String> = setup.q0.iter().map(|v| format!("{v}")).collect();
    let q0 = q0.join(",");
    eprintln!(
        "starting armd-plant and armd (instance {:?}, {}, {}); logs in {}",
        setup.instance,
        setup.mode,
        setup.robot,
        out.display()
    );
    let mut plant = vec![
        "--instance".to_string(),
        setup.instance.into(),
        "--robot".into(),
        setup.robot.into(),
        "--q0".into(),
        q0,
    ];
    if !setup.plant_config.is_empty() {
        let path = out.join("armd-plant.toml");
        std::fs::write(&path, setup.plant_config)
            .with_context(|| format!("writing {}", path.display()))?;
        plant.extend(["--config".to_string(), path.display().to_string()]);
    }
    children.spawn("armd-plant", &plant, &out.join("armd-plant.log"))?;
    let recordings = out.join("recordings");
    std::fs::create_dir_all(&recordings)?;
    // plant_lost_after = 20 (the daemon's default since issue 11, 5 before; kept explicit
    // here): on a small shared VM the plant's core is stalled for 5-10 ms many times a
    // minute; 20 ms matches the plant's own brake timeout. Missing samples are still counted
    // and printed in the summary. The executor runs with the product's defaults (the demo's
    // goal_tolerance_m = 0.025 special case is gone: the boundary line is sent with
    // reach = boundary and its tolerance applies to the reachable projection, issue 16).
    let config = out.join(setup.config_name);
    let executor = setup.executor_config;
    std::fs::write(
        &config,
        format!(
            "[loop]\nplant_lost_after = 20\n\n{executor}{}",
            setup.extra_config
        ),
    )?;
    let mut armd = vec![
        "--instance".to_string(),
        setup.instance.into(),
        "--robot".into(),
        setup.robot.into(),
        "--mode".into(),
        setup.mode.into(),
        "--config".into(),
        config.display().to_string(),
    ];
    if let Some(c) = setup.controller {
        armd.extend(["--controller".to_string(), c.to_string()]);
    }
    armd.extend(["--record".to_string(), recordings.display().to_string()]);
    children.spawn("armd", &armd, &out.join("armd.log"))?;
    if running_status(setup.instance, Duration::from_secs(15)).is_none() {
        let log = std::fs::read_to_string(out.join("armd.log")).unwrap_or_default();
        bail!("armd did not start controlling the plant within 15 s; its log:\n{log}");
    }
    Ok(recordings)
}

/// The output directory of a live scenario run: `out`, or `default` under the working
/// directory; created, made absolute. Refuses an `instance` that is already running (a live
/// run starts its own plant and daemon).
pub fn live_out_dir(out: Option<&Path>, default: &str, instance: &str) -> Result<PathBuf> {
    let out = out.map_or_else(|| PathBuf::from(default), Path::to_path_buf);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let out = out.canonicalize().unwrap_or(out);
    if running_status(instance, Duration::from_millis(600)).is_some() {
        bail!(
            "armd instance {instance:?} is already running: scenario run --live starts its own \
             plant and daemon; pick another --instance or stop that one"
        );
    }
    Ok(out)
}

/// Follow trajectory `id` (`total_s` long) to its end, then wait until the daemon's loop time
/// has passed that end, so the recording holds all of it. The status the loop time comes
/// from is published at a wall-clock rate, so in fast mode it can lag the loop by seconds of
/// simulated time (regression: a fast run's recording ended 2 s into its window); the
/// trajectory's end, seen in a status that says it ended, is a safe mark. Returns why the
/// trajectory did not succeed (None: it did).
pub fn follow_to_end(client: &ArmClient, id: u64, total_s: f64) -> Result<Option<String>> {
    use armd_core::trajectory::AbortReason;
    use armd_core::wire::TrajectoryState;
    let loop_time =
        || -> Result<f64> { Ok(client.status(Duration::from_secs(2))?.t_ns as f64 * 1e-9) };
    let started = loop_time()?;
    let (state, last) = crate::cmd::scenario_live::follow(client, id, total_s + 60.0)?;
    let abort_reason = match state {
        TrajectoryState::Succeeded => None,
        TrajectoryState::Aborted => Some(format!(
            "trajectory {id} aborted by the daemon: {}",
            last.map(|s| AbortReason::from_u8(s.trajectory.abort_reason).name())
                .unwrap_or("?")
        )),
        TrajectoryState::None => Some(format!("trajectory {id} did not finish in time")),
        other => Some(format!("trajectory {id} ended {}", other.name())),
    };
    let ended = loop_time()?.max(started + total_s);
    let wall = Instant::now();
    while abort_reason.is_none() && loop_time()? < ended + 0.3 {
        if wall.elapsed().as_secs_f64() > total_s + 60.0 {
            bail!(
                "the daemon's loop time did not pass the trajectory's end within its length + 60 s"
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(abort_reason)
}

/// A live run's recording, read whole after the processes stopped.
pub struct LiveRecording {
    pub file: PathBuf,
    pub cycles: Vec<armd_core::record::CycleRecord>,
    /// Index of trajectory `id`'s first cycle.
    pub first: usize,
}

/// Stop the plant and the daemon (their exit lines printed), read the newest recording in
/// `recordings` and find trajectory `id`'s first cycle in it.
pub fn stop_and_load(children: &mut Children, recordings: &Path, id: u64) -> Result<LiveRecording> {
    for line in children.stop() {
        eprintln!("{line}");
    }
    let file = crate::cmd::scenario_live::newest_mcap(recordings)?;
    let loaded = crate::recording::load_recording(&file).map_err(|e| anyhow!("{e}"))?;
    if let Some(w) = &loaded.report.truncated {
        eprintln!("warning: recording {}: {w}", file.display());
    }
    let first = loaded
        .cycles
        .iter()
        .position(|r| r.trajectory_id == id)
        .ok_or_else(|| {
            anyhow!(
                "recording {} has no cycle of trajectory {id}",
                file.display()
            )
        })?;
    Ok(LiveRecording {
        file,
        cycles: loaded.cycles,
        first,
    })
}

/// The `cycles` cycles from `records[from]` on, by cycle number: a cycle the recorder dropped
/// (a full ring) is a gap in the series, not a shift of the ones after it.
pub fn cycle_window(
    records: &[armd_core::record::CycleRecord],
    from: usize,
    cycles: usize,
) -> &[armd_core::record::CycleRecord] {
    let c_end = records[from].cycle + cycles as u64;
    let to = from + records[from..].partition_point(|r| r.cycle < c_end);
    &records[from..to]
}
