//! Recording onto a filesystem that fills up mid-run (issue 9, section 8: recording stopped
//! after one log line and status showed no fault). A small tmpfs is mounted for the test (needs
//! root: the test says so and does nothing otherwise), filled while armd records into it;
//! then: `recorder_error` in status until recording is restarted, one log line, the first
//! file readable up to its last complete chunk, and the next file's metadata naming the event.
//! Waits are hang guards, never assertions.

use std::ffi::CString;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Duration;

use armctl::client::{ArmClient, Reply};
use armctl::recording::{read_recording, ReadReport, RecordingItem};
use armd_core::record::RecordingMetadata;
use armd_tests::{faults, spawn_daemon, spawn_plant, unique_instance, wait_status};

const GUARD: Duration = Duration::from_secs(30);

/// A tmpfs of `bytes` mounted on a directory of its own; unmounted (and the directory removed)
/// when dropped, also when the test fails.
struct SmallTmpfs {
    dir: PathBuf,
}

impl SmallTmpfs {
    fn mount(tag: &str, bytes: u64) -> std::io::Result<Self> {
        let dir = std::env::temp_dir().join(format!("armd-diskfull-{}-{tag}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let target = CString::new(dir.to_str().unwrap()).unwrap();
        let fstype = CString::new("tmpfs").unwrap();
        let data = CString::new(format!("size={bytes},mode=0755")).unwrap();
        // SAFETY: mount(2) with valid NUL-terminated strings; source "tmpfs" is a label.
        let rc = unsafe {
            libc::mount(
                fstype.as_ptr(),
                target.as_ptr(),
                fstype.as_ptr(),
                0,
                data.as_ptr().cast(),
            )
        };
        if rc != 0 {
            let e = std::io::Error::last_os_error();
            let _ = std::fs::remove_dir(&dir);
            return Err(e);
        }
        Ok(Self { dir })
    }
}

impl Drop for SmallTmpfs {
    fn drop(&mut self) {
        let target = CString::new(self.dir.to_str().unwrap()).unwrap();
        // SAFETY: umount2(2) on the directory this guard mounted; MNT_DETACH so that a file
        // still open by a killed daemon cannot keep it mounted.
        unsafe { libc::umount2(target.as_ptr(), libc::MNT_DETACH) };
        let _ = std::fs::remove_dir(&self.dir);
    }
}

/// Writes zeros into `path` until the filesystem is full.
fn fill(path: &Path) -> u64 {
    let mut f = std::fs::File::create(path).unwrap();
    let block = vec![0u8; 64 * 1024];
    let mut written = 0u64;
    loop {
        match f.write(&block) {
            Ok(0) => break,
            Ok(n) => written += n as u64,
            Err(e) if e.raw_os_error() == Some(libc::ENOSPC) => break,
            Err(e) => panic!("filling {}: {e}", path.display()),
        }
    }
    // Page-sized tails: keep writing single bytes until nothing fits.
    while f.write(&[0]).is_ok_and(|n| n == 1) {
        written += 1;
    }
    written
}

fn mcap_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn read(path: &Path) -> (Option<RecordingMetadata>, ReadReport) {
    let mut md = None;
    let report = read_recording(
        path,
        |item| {
            if let RecordingItem::Metadata(m) = item {
                md = Some(m.clone());
            }
            ControlFlow::Continue(())
        },
        |_, _| {},
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (md, report)
}

fn has_fault(s: &serde_json::Value, name: &str) -> bool {
    faults(s).iter().any(|f| f == name)
}

#[test]
fn regression_full_disk_stopped_recording_silently_recorder_error_until_restart() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("record_disk_full: SKIPPED: mounting a tmpfs needs root");
        return;
    }
    let fs = SmallTmpfs::mount("rec", 8 << 20).expect("mounting a tmpfs");
    let rec_dir = fs.dir.join("rec");
    let instance = unique_instance("diskfull");
    let _plant = spawn_plant(&instance, &[]);
    let mut daemon = spawn_daemon(
        &instance,
        &["--mode", "realtime", "--record", rec_dir.to_str().unwrap()],
    );
    wait_status(&instance, GUARD, |s| {
        s["state"] == "running" && s["cycles"].as_u64().unwrap_or(0) > 1500
    })
    .expect("daemon never ran");
    let first = mcap_files(&rec_dir);
    assert_eq!(first.len(), 1, "{first:?}");
    let first = first[0].clone();
    let before = std::fs::metadata(&first).unwrap().len();
    assert!(before > 0);
    let s = armd_tests::status(&instance).unwrap();
    assert!(!has_fault(&s, "recorder_error"), "{s}");

    // Mid-run: the filesystem fills up.
    let filler = fs.dir.join("filler");
    let filled = fill(&filler);
    println!("filled {filled} bytes; the recording had {before} bytes");
    let faulted = wait_status(&instance, GUARD, |s| has_fault(s, "recorder_error"))
        .expect("recorder_error never raised");
    assert_eq!(faulted["state"], "running", "control continues: {faulted}");
    // It stays raised (a few hundred cycles later), and the daemon keeps controlling.
    let at = faulted["cycles"].as_u64().unwrap();
    let later = wait_status(&instance, GUARD, |s| {
        s["cycles"].as_u64().unwrap_or(0) > at + 500
    })
    .expect("loop stopped");
    assert!(has_fault(&later, "recorder_error"), "{later}");
    assert!(daemon.alive());
    // Logged once, with the OS error once.
    let log = daemon.stderr_text();
    let lines: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("recording stopped, control continues"))
        .collect();
    assert_eq!(lines.len(), 1, "{log}");
    assert_eq!(
        lines[0].matches("No space left on device").count(),
        1,
        "{}",
        lines[0]
    );
    assert!(
        lines[0].contains(&first.display().to_string()),
        "{}",
        lines[0]
    );

    // The first file is readable up to its last complete chunk.
    let (md, report) = read(&first);
    assert_eq!(md.expect("metadata").previous_recorder_error, None);
    armd_tests::figure(
        "disk full mid-recording",
        &format!(
            "the file cut by the full disk: {} bytes, {} cycles readable, finished {}, truncated {:?}",
            report.file_bytes, report.cycles, report.finished, report.truncated
        ),
    );
    assert!(report.cycles > 500, "{report:?}");
    assert_eq!(report.decode_errors, 0, "{report:?}");

    // Space again, recording restarted: the fault clears, the new file says what happened.
    std::fs::remove_file(&filler).unwrap();
    let client = ArmClient::connect(&instance).unwrap();
    let reply = client
        .start_recording(Some(rec_dir.to_str().unwrap()))
        .unwrap();
    let Reply::Accepted {
        message: second, ..
    } = reply
    else {
        panic!("restart refused: {reply:?}")
    };
    let cleared = wait_status(&instance, GUARD, |s| !has_fault(s, "recorder_error"))
        .expect("recorder_error not cleared by the restart");
    let at = cleared["cycles"].as_u64().unwrap();
    wait_status(&instance, GUARD, |s| {
        s["cycles"].as_u64().unwrap_or(0) > at + 500
    })
    .expect("loop stopped");
    daemon.terminate();
    let status = daemon.wait_exit(GUARD).expect("armd did not stop");
    assert!(status.success(), "{status}");

    let second = PathBuf::from(second);
    assert_ne!(second, first);
    let (md, report) = read(&second);
    let note = md
        .expect("metadata")
        .previous_recorder_error
        .expect("the next file names the previous recording's fault");
    println!("next file's metadata: previous_recorder_error = {note}");
    assert!(
        note.starts_with(&format!(
            "cannot write recording file {}: ",
            first.display()
        )),
        "{note}"
    );
    assert!(note.contains("No space left on device"), "{note}");
    assert!(note.contains("recording stopped (cycle "), "{note}");
    assert!(report.finished, "{report:?}");
    assert!(report.cycles > 400, "{report:?}");
    drop(fs);
}
