//! The validation worker: decodes, validates and builds submitted trajectories on a thread of
//! its own, so that neither the loop, nor the plant, nor a hold ever waits for a validation.
//!
//! The thread runs `SCHED_BATCH` at `[control] validation_nice` (19 by default) on the
//! housekeeping CPU: the real-time loop (SCHED_FIFO, its own CPU) and the plant's step thread
//! (SCHED_FIFO) always preempt it, and among the daemon's normal threads it takes the CPU only
//! when the others do not want it. One job at a time: the memory of a validation is bounded by
//! `[trajectory] max_points` (the control server refuses a longer request before it gets
//! here) and is freed when the job ends; nothing of it is locked (docs/runtime.md).
//!
//! Zero-copy: the worker reads the points straight from the request's shared memory, which
//! the control server keeps alive (the request stays borrowed) until the worker hands the job
//! back. Decoding copies them out first, so a client changing its memory afterwards changes
//! nothing that is validated.

use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError};
use std::sync::Arc;
use std::time::Instant;

use armd_core::control::kazerooni1990::{SubmissionBound, SubmittedBound};
use armd_core::model::{JVec, JointLimits, RobotModel};
use armd_core::trajectory::{Trajectory, TrajectoryError, ValidationConfig, Validator};
use armd_core::wire::{decode_reach, decode_trajectory, ControlPoint, ControlRequestHeader};

use crate::server::{spawn_thread, ServerError};

/// The points of a request, borrowed from its shared memory across threads.
pub struct PointsView {
    ptr: *const ControlPoint,
    len: usize,
}

// SAFETY: the view is only read (by the worker), and its creator guarantees the memory stays
// mapped and borrowed until the worker has handed the job back (see `PointsView::new`).
unsafe impl Send for PointsView {}

impl PointsView {
    /// # Safety
    /// `points` must stay valid (the iceoryx2 request that holds it must not be dropped) until
    /// the job that carries this view has come back from the worker ([`Done`]).
    pub unsafe fn new(points: &[ControlPoint]) -> Self {
        Self {
            ptr: points.as_ptr(),
            len: points.len(),
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn get(&self) -> &[ControlPoint] {
        if self.len == 0 {
            return &[];
        }
        // SAFETY: guaranteed by the creator (`PointsView::new`).
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

/// One submission to validate.
pub struct Job<const N: usize> {
    /// The control server's number for the submission (logs, matching the answer).
    pub ticket: u64,
    /// The id the trajectory gets if it is accepted.
    pub id: u64,
    pub header: ControlRequestHeader,
    pub points: PointsView,
    /// Measured position when the submission arrived (start check, approach segment).
    pub q_now: JVec<N>,
    /// The trajectory will run on the compliance controller: check the bound (14) along it.
    pub compliance: bool,
}

/// Why a job produced no trajectory.
#[derive(Clone, Debug, PartialEq)]
pub enum JobError {
    /// The submission is not a valid trajectory.
    Rejected(TrajectoryError),
    /// Decoding or validation panicked (a bug): the job is answered as an internal error and
    /// the worker goes on with the next one.
    Panicked(String),
}

/// A finished job. Once the control server has it, the request's memory is no longer read.
pub struct Done<const N: usize> {
    pub ticket: u64,
    pub points: usize,
    pub result: Result<Box<Trajectory<N>>, JobError>,
    /// The bound (14) along an accepted trajectory checked for the compliance controller.
    pub bound: Option<SubmittedBound<N>>,
    /// Wall time of decoding + validation + building, ms.
    pub validation_ms: f64,
}

/// Why a job could not be started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WorkerUnavailable {
    #[error("the validation worker is busy with another submission")]
    Busy,
    #[error("the validation worker has stopped")]
    Gone,
}

pub struct ValidationWorker<const N: usize> {
    jobs: Option<SyncSender<Job<N>>>,
    done: Receiver<Done<N>>,
    thread: Option<std::thread::JoinHandle<()>>,
    busy: bool,
}

/// Where and how the worker runs.
#[derive(Clone, Copy, Debug)]
pub struct WorkerPlacement {
    /// CPU to pin to (-1: no pinning).
    pub cpu: i32,
    /// Nice value (SCHED_BATCH).
    pub nice: i32,
}

impl<const N: usize> ValidationWorker<N> {
    pub fn spawn(
        model: Arc<dyn RobotModel<N>>,
        limits: JointLimits<N>,
        config: ValidationConfig,
        compliance: Option<SubmissionBound<N>>,
        placement: WorkerPlacement,
    ) -> Result<Self, ServerError> {
        let (jobs, job_rx) = mpsc::sync_channel::<Job<N>>(1);
        let (done_tx, done) = mpsc::sync_channel::<Done<N>>(1);
        let thread = spawn_thread("armd-validate", move || {
            if let Err(e) = armd_ipc::rt::pin_current_thread(placement.cpu) {
                tracing::debug!("validation worker not pinned: {e}");
            }
            if let Err(e) = armd_ipc::rt::set_current_thread_batch(placement.nice) {
                tracing::warn!("validation worker keeps normal priority: {e}");
            }
            let validator = Validator::new(model.as_ref(), limits, config);
            let checks = Checks {
                validator: &validator,
                model: model.as_ref(),
                compliance,
            };
            while let Ok(job) = job_rx.recv() {
                let (ticket, points) = (job.ticket, job.points.len());
                let started = Instant::now();
                // A panic must not take the worker (and every later submission) with it.
                let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run_job(&checks, job)
                }))
                .unwrap_or_else(|panic| {
                    let what = panic
                        .downcast_ref::<&str>()
                        .map(|s| s.to_string())
                        .or_else(|| panic.downcast_ref::<String>().cloned())
                        .unwrap_or_else(|| "unknown panic".into());
                    tracing::error!(submission = ticket, "validation panicked: {what}");
                    Done {
                        ticket,
                        points,
                        result: Err(JobError::Panicked(what)),
                        bound: None,
                        validation_ms: started.elapsed().as_secs_f64() * 1e3,
                    }
                });
                if done_tx.send(done).is_err() {
                    break;
                }
            }
        })?;
        Ok(Self {
            jobs: Some(jobs),
            done,
            thread: Some(thread),
            busy: false,
        })
    }

    /// Whether a job is being validated.
    pub fn busy(&self) -> bool {
        self.busy
    }

    /// Start `job`. Refused (and the job dropped) while another job runs or once the worker
    /// has gone.
    pub fn start(&mut self, job: Job<N>) -> Result<(), WorkerUnavailable> {
        if self.busy {
            return Err(WorkerUnavailable::Busy);
        }
        let jobs = self.jobs.as_ref().ok_or(WorkerUnavailable::Gone)?;
        match jobs.try_send(job) {
            Ok(()) => {
                self.busy = true;
                Ok(())
            }
            Err(mpsc::TrySendError::Full(_)) => Err(WorkerUnavailable::Busy),
            Err(mpsc::TrySendError::Disconnected(_)) => Err(WorkerUnavailable::Gone),
        }
    }

    /// The finished job, if any; `Err(Gone)` when the thread ended with a job running (it
    /// no longer reads that job's request).
    pub fn finished(&mut self) -> Option<Result<Done<N>, WorkerUnavailable>> {
        match self.done.try_recv() {
            Ok(d) => {
                self.busy = false;
                Some(Ok(d))
            }
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                let was_busy = std::mem::replace(&mut self.busy, false);
                self.jobs = None;
                was_busy.then_some(Err(WorkerUnavailable::Gone))
            }
        }
    }

    /// Wait for the running job (if any) to finish, then stop the thread.
    pub fn shutdown(&mut self) -> Option<Done<N>> {
        self.jobs = None;
        let last = if self.busy {
            self.busy = false;
            self.done.recv().ok()
        } else {
            None
        };
        if let Some(t) = self.thread.take() {
            // A panic was caught per job and answered (the thread itself ends cleanly); the
            // join only waits for it to end.
            let _ = t.join();
        }
        last
    }
}

impl<const N: usize> Drop for ValidationWorker<N> {
    fn drop(&mut self) {
        // Never leave the thread reading a request the caller is about to release.
        self.shutdown();
    }
}

/// What the worker checks a submission with.
struct Checks<'a, const N: usize> {
    validator: &'a Validator<'a, N>,
    model: &'a dyn RobotModel<N>,
    /// The bound (14) of the compliance controller, when it is registered.
    compliance: Option<SubmissionBound<N>>,
}

fn run_job<const N: usize>(checks: &Checks<'_, N>, job: Job<N>) -> Done<N> {
    let started = Instant::now();
    let points = job.points.len();
    tracing::info!(
        submission = job.ticket,
        points,
        "validating submission {}",
        job.ticket
    );
    // The view ends with this block: from here on the request's memory is not read again.
    let decoded = {
        let view = job.points;
        decode_trajectory(&job.header, view.get())
    };
    let validated = decoded
        .and_then(|w| Ok((w, decode_reach(&job.header)?)))
        .and_then(|(w, reach)| {
            checks
                .validator
                .validate_with_reach(job.id, &w, &job.q_now, reach)
        });
    // The bound (14) along the interpolated path, for a trajectory the compliance controller
    // will run (docs/kazerooni1990.md "The bound at submission").
    let mut bound = None;
    let result = validated
        .and_then(|traj| match (&checks.compliance, job.compliance) {
            (Some(c), true) => {
                bound = Some(c.check(checks.model, &traj)?);
                Ok(traj)
            }
            _ => Ok(traj),
        })
        .map(Box::new)
        .map_err(JobError::Rejected);
    let validation_ms = started.elapsed().as_secs_f64() * 1e3;
    match &result {
        Ok(_) => tracing::info!(
            submission = job.ticket,
            validation_ms,
            "validation of submission {} finished: valid",
            job.ticket
        ),
        Err(JobError::Rejected(e)) => tracing::info!(
            submission = job.ticket,
            validation_ms,
            code = e.code().name(),
            "validation of submission {} finished: rejected: {e}",
            job.ticket
        ),
        Err(JobError::Panicked(_)) => {}
    }
    Done {
        ticket: job.ticket,
        points,
        result,
        bound,
        validation_ms,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::model::{elbow2, RobotModel};
    use armd_core::trajectory::{JointWaypoint, RejectCode, Waypoints};
    use armd_core::wire::{encode_header, encode_point};

    fn worker() -> ValidationWorker<2> {
        let model: Arc<dyn RobotModel<2>> = Arc::new(elbow2());
        let limits = *model.limits();
        ValidationWorker::spawn(
            model,
            limits,
            ValidationConfig::default(),
            None,
            WorkerPlacement { cpu: -1, nice: 0 },
        )
        .unwrap()
    }

    fn run(w: &mut ValidationWorker<2>, ticket: u64, waypoints: &Waypoints) -> Done<2> {
        let points: Vec<ControlPoint> = (0..waypoints.len())
            .map(|i| encode_point(waypoints, i))
            .collect();
        let job = Job {
            ticket,
            id: 40 + ticket,
            header: encode_header(waypoints),
            // SAFETY: `points` outlives the job: we wait for it to come back below.
            points: unsafe { PointsView::new(&points) },
            q_now: JVec::<2>::zeros(),
            compliance: false,
        };
        w.start(job).unwrap();
        // One at a time: a second job is refused until the first comes back.
        let second = Job {
            ticket: 99,
            id: 99,
            header: encode_header(waypoints),
            // SAFETY: refused at once, never read.
            points: unsafe { PointsView::new(&points) },
            q_now: JVec::<2>::zeros(),
            compliance: false,
        };
        assert_eq!(w.start(second).err(), Some(WorkerUnavailable::Busy));
        loop {
            if let Some(done) = w.finished() {
                return done.unwrap();
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }

    #[test]
    fn validates_one_job_at_a_time_and_reports_rejections() {
        let mut w = worker();
        let ok = Waypoints::Joint(vec![
            JointWaypoint::new(0.0, &[0.0, 0.0]),
            JointWaypoint::new(2.0, &[0.3, -0.2]),
        ]);
        let done = run(&mut w, 1, &ok);
        assert_eq!((done.ticket, done.points), (1, 2));
        let traj = done.result.unwrap();
        assert_eq!(traj.id(), 41);
        let bad = Waypoints::Joint(vec![
            JointWaypoint::new(0.0, &[0.0, 0.0]),
            JointWaypoint::new(1.0, &[f64::NAN, 0.0]),
        ]);
        let done = run(&mut w, 2, &bad);
        match done.result {
            Err(JobError::Rejected(e)) => assert_eq!(e.code(), RejectCode::NotFinite),
            other => panic!("{:?}", other.map(|t| t.id())),
        }
        assert!(w.shutdown().is_none());
    }
}
