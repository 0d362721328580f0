//! `--export csv DIR`: `cycles.csv` (one row per cycle, every recorded field) and
//! `events.csv`.

// `write!` into a `String` cannot fail: the `let _ =` below drop an `Ok`.
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use armd_core::record::CycleRecord;

use super::summary::Stats;

pub(super) struct CsvExport {
    dir: PathBuf,
    cycles: BufWriter<File>,
    header_written: bool,
}

impl CsvExport {
    pub(super) fn create(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("cycles.csv");
        let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        Ok(Self {
            dir: dir.to_owned(),
            cycles: BufWriter::new(f),
            header_written: false,
        })
    }

    pub(super) fn cycle(&mut self, r: &CycleRecord) -> Result<()> {
        let n = r.dof as usize;
        let w = &mut self.cycles;
        if !self.header_written {
            self.header_written = true;
            let mut h = String::from("cycle,t_s,state_seq,controller,mode,region,flags");
            for name in [
                "q",
                "qd",
                "tau_measured",
                "q_des",
                "qd_des",
                "qdd_des",
                "tau_controller",
                "tau_command",
            ] {
                for i in 1..=n {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",ee_x,ee_y,ee_z,ee_qw,ee_qx,ee_qy,ee_qz,ee_des_x,ee_des_y,ee_des_z");
            h.push_str(",ee_des_qw,ee_des_qx,ee_des_qy,ee_des_qz,fx,fy,fz,nx,ny,nz");
            h.push_str(",ms1,ms2,gamma1,gamma2,gamma3,lambda,task_error,joint_error");
            h.push_str(",trajectory_id,trajectory_progress,wake_latency_us,compute_us");
            for name in ["task_twist_des", "task_accel_des"] {
                for i in 1..=6 {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",goal_kind");
            for name in ["goal_q", "goal_qd", "goal_qdd"] {
                for i in 1..=n {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",goal_x,goal_y,goal_z,goal_qw,goal_qx,goal_qy,goal_qz");
            for name in ["goal_twist", "goal_accel"] {
                for i in 1..=6 {
                    let _ = write!(h, ",{name}{i}");
                }
            }
            h.push_str(",trajectory_state,abort_reason");
            writeln!(w, "{h}")?;
        }
        let mut line = format!(
            "{},{},{},{},{},{},{}",
            r.cycle,
            r.t_ns as f64 * 1e-9,
            r.state_seq,
            r.controller,
            r.diagnostics.mode as u8,
            r.diagnostics.region as u8,
            r.flags
        );
        for arr in [
            &r.q,
            &r.qd,
            &r.tau_measured,
            &r.q_des,
            &r.qd_des,
            &r.qdd_des,
            &r.tau_controller,
            &r.tau_command,
        ] {
            for v in &arr[..n] {
                let _ = write!(line, ",{v}");
            }
        }
        let d = &r.diagnostics;
        for v in r
            .ee_position
            .iter()
            .chain(&r.ee_orientation)
            .chain(&r.ee_position_des)
            .chain(&r.ee_orientation_des)
            .chain(&r.wrench)
            .chain(&[d.ms1, d.ms2])
            .chain(&d.gamma)
            .chain(&[d.lambda, d.task_error, d.joint_error])
        {
            let _ = write!(line, ",{v}");
        }
        let _ = write!(
            line,
            ",{},{},{},{}",
            r.trajectory_id,
            r.trajectory_progress,
            r.wake_latency_ns as f64 * 1e-3,
            r.compute_ns as f64 * 1e-3
        );
        for v in r.task_twist_des.iter().chain(&r.task_accel_des) {
            let _ = write!(line, ",{v}");
        }
        let _ = write!(line, ",{}", r.goal_kind as u8);
        for arr in [&r.goal_q, &r.goal_qd, &r.goal_qdd] {
            for v in &arr[..n] {
                let _ = write!(line, ",{v}");
            }
        }
        for v in r
            .goal_position
            .iter()
            .chain(&r.goal_orientation)
            .chain(&r.goal_twist)
            .chain(&r.goal_accel)
        {
            let _ = write!(line, ",{v}");
        }
        // Empty for recordings made before the state was recorded.
        let state = r.trajectory_state.map_or("", |s| s.name());
        let _ = write!(line, ",{state},{}", r.abort_reason.name());
        writeln!(w, "{line}")?;
        Ok(())
    }

    pub(super) fn finish(mut self, stats: &Stats) -> Result<()> {
        self.cycles.flush()?;
        let path = self.dir.join("events.csv");
        let mut w = BufWriter::new(
            File::create(&path).with_context(|| format!("creating {}", path.display()))?,
        );
        writeln!(w, "cycle,t_s,kind,detail")?;
        for e in &stats.events {
            let detail = e.detail.replace('"', "\"\"");
            writeln!(
                w,
                "{},{},{},\"{detail}\"",
                e.cycle,
                e.t_ns as f64 * 1e-9,
                e.kind
            )?;
        }
        w.flush()?;
        Ok(())
    }
}
