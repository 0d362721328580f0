//! `--export csv DIR`: `cycles.csv` (one row per cycle, every recorded field) and
//! `events.csv`.
//!
//! The controllers' own diagnostic slots (`/controller` `extra`) become the last columns, one
//! per distinct slot name of the recording's controller table (metadata
//! `controller_diagnostics`), in table order; a row fills the columns of the controller that
//! ran that cycle and leaves the others empty.

// `write!` into a `String` cannot fail: the `let _ =` below drop an `Ok`.
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use armd_core::record::{CycleRecord, RecordingMetadata};

use super::summary::Stats;

pub(super) struct CsvExport {
    dir: PathBuf,
    cycles: BufWriter<File>,
    header_written: bool,
    /// Column (among the diagnostic columns) of each controller's slot `i`, by controller index.
    slot_columns: Vec<Vec<usize>>,
    diagnostic_columns: usize,
}

/// The diagnostic columns' names and, per controller index, the column of each of its slots.
fn diagnostic_columns(metadata: Option<&RecordingMetadata>) -> (Vec<String>, Vec<Vec<usize>>) {
    let mut names: Vec<String> = Vec::new();
    let mut slots = Vec::new();
    for group in metadata.map_or(&[][..], |m| &m.controller_diagnostics[..]) {
        let columns = group
            .iter()
            .map(|n| match names.iter().position(|x| x == n) {
                Some(i) => i,
                None => {
                    names.push(n.clone());
                    names.len() - 1
                }
            })
            .collect();
        slots.push(columns);
    }
    (names, slots)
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
            slot_columns: Vec::new(),
            diagnostic_columns: 0,
        })
    }

    /// Writes one row; `metadata` (the recording's, read before its first cycle) names the
    /// diagnostic columns when the header is written.
    pub(super) fn cycle(
        &mut self,
        r: &CycleRecord,
        metadata: Option<&RecordingMetadata>,
    ) -> Result<()> {
        let n = r.dof as usize;
        let w = &mut self.cycles;
        if !self.header_written {
            self.header_written = true;
            let (names, slots) = diagnostic_columns(metadata);
            self.slot_columns = slots;
            self.diagnostic_columns = names.len();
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
            for name in &names {
                let _ = write!(h, ",{name}");
            }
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
        let mut cells = vec![None; self.diagnostic_columns];
        if let Some(columns) = self.slot_columns.get(r.controller as usize) {
            for (slot, &c) in columns.iter().enumerate() {
                cells[c] = r.diagnostics.extra.get(slot).copied();
            }
        }
        for cell in cells {
            match cell {
                Some(v) => {
                    let _ = write!(line, ",{v}");
                }
                None => line.push(','),
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diagnostic_columns_are_the_distinct_slot_names_in_table_order() {
        let metadata = RecordingMetadata {
            controllers: vec!["hold".into(), "a".into(), "b".into()],
            controller_diagnostics: vec![
                vec![],
                vec!["w1_nm".into(), "z_norm".into()],
                vec!["z_norm".into(), "phi".into()],
            ],
            ..Default::default()
        };
        let (names, slots) = diagnostic_columns(Some(&metadata));
        assert_eq!(names, ["w1_nm", "z_norm", "phi"]);
        assert_eq!(slots, vec![vec![], vec![0, 1], vec![1, 2]]);
        assert_eq!(diagnostic_columns(None), (vec![], vec![]));
    }

    #[test]
    fn a_row_fills_the_columns_of_its_controller_and_leaves_the_others_empty() {
        let dir = std::env::temp_dir().join(format!("armctl-csv-{}", std::process::id()));
        let metadata = RecordingMetadata {
            controllers: vec!["a".into(), "b".into()],
            controller_diagnostics: vec![vec!["x".into()], vec!["y".into(), "x".into()]],
            ..Default::default()
        };
        let mut export = CsvExport::create(&dir).unwrap();
        let mut r = CycleRecord {
            dof: 1,
            controller: 1,
            ..Default::default()
        };
        r.diagnostics.extra[..2].copy_from_slice(&[2.5, -1.0]);
        export.cycle(&r, Some(&metadata)).unwrap();
        r.controller = 0;
        r.diagnostics.extra[0] = 7.0;
        export.cycle(&r, Some(&metadata)).unwrap();
        export.finish(&Stats::default()).unwrap();
        let text = std::fs::read_to_string(dir.join("cycles.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].ends_with(",trajectory_state,abort_reason,x,y"),
            "{}",
            lines[0]
        );
        assert!(lines[1].ends_with(",-1,2.5"), "{}", lines[1]);
        assert!(lines[2].ends_with(",7,"), "{}", lines[2]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
