//! Events a recording derives from its cycle records: what changed between one cycle and the
//! next (a controller switch, a fault hold raised or cleared, a trajectory that started or
//! ended). A pure function of two consecutive records, so that the recorder writes them and a
//! test can check them without a recorder.
//!
//! Trajectory events follow the state each record carries (`trajectory_state`,
//! `abort_reason`), not its progress: a trajectory is *finished* when it succeeded (reached
//! its goal within the tolerance), *aborted* when it was aborted (with the reason), cancelled,
//! or replaced while it was executing (preempted).

use super::cycle::CycleRecord;
use super::message::{event_kind, RecordEvent};
use crate::wire::{ObstacleSet, TrajectoryState};

/// The `obstacles_set` event of cycle `rec`: the obstacles in effect there (issue 13).
pub fn obstacles_event(rec: &CycleRecord) -> RecordEvent {
    let set = &rec.obstacles;
    let detail = match set.len() {
        0 => "0 obstacles (cleared)".to_owned(),
        1 => format!("1 obstacle (x,y,R,r m): {}", set.to_text()),
        n => format!("{n} obstacles (x,y,R,r m): {}", set.to_text()),
    };
    RecordEvent::new(rec.t_ns, rec.cycle, event_kind::OBSTACLES_SET, detail)
}

/// The obstacles of an `obstacles_set` event's detail ([`obstacles_event`]), bit for bit.
pub fn obstacles_of_event(detail: &str) -> Result<ObstacleSet, String> {
    let bad = |why: &str| format!("obstacles_set event {detail:?}: {why}");
    let (count, rest) = detail
        .split_once(' ')
        .ok_or_else(|| bad("no obstacle count"))?;
    let count: usize = count.parse().map_err(|_| bad("no obstacle count"))?;
    let set = match rest.split_once("): ") {
        Some((_, list)) => ObstacleSet::parse(list).map_err(|e| bad(&e))?,
        None => ObstacleSet::empty(),
    };
    if set.len() != count {
        return Err(bad(&format!("{} obstacles listed", set.len())));
    }
    Ok(set)
}

/// The name of controller `index` of a recording's table (`#index` when it is not in it).
pub fn controller_name(names: &[String], index: u8) -> String {
    names
        .get(index as usize)
        .cloned()
        .unwrap_or_else(|| format!("#{index}"))
}

/// The events cycle `rec` implies after cycle `prev`, stamped with `rec`'s time and cycle, in
/// this order: obstacles set, controller switch, fault hold edge, the replaced trajectory's
/// end, the new trajectory's start, the trajectory's end. `controllers` are the recording's controller
/// names, by table index.
pub fn derived_events(
    prev: &CycleRecord,
    rec: &CycleRecord,
    controllers: &[String],
) -> Vec<RecordEvent> {
    let mut out = Vec::new();
    // First: the loop applies a SetObstacles before it steps the controller of this cycle.
    if prev.obstacles_applied != rec.obstacles_applied {
        out.push(obstacles_event(rec));
    }
    let mut event = |kind: &str, detail: String| {
        out.push(RecordEvent::new(rec.t_ns, rec.cycle, kind, detail));
    };
    if prev.controller != rec.controller {
        event(
            event_kind::CONTROLLER_SWITCH,
            format!(
                "{} -> {}",
                controller_name(controllers, prev.controller),
                controller_name(controllers, rec.controller)
            ),
        );
    }
    // Stale samples (late or missing) are counted per cycle in /timing, not evented: a
    // realtime run against a stepped plant has many.
    let was_held = prev.flags & CycleRecord::FLAG_FAULT_HOLD != 0;
    let is_held = rec.flags & CycleRecord::FLAG_FAULT_HOLD != 0;
    if is_held != was_held {
        let kind = if is_held {
            event_kind::FAULT
        } else {
            event_kind::FAULT_CLEARED
        };
        event(kind, "fault_hold".into());
    }
    // The wrench guard's compliant stop, with the measured wrench that raised or released it.
    let was_stopped = prev.flags & CycleRecord::FLAG_WRENCH_STOP != 0;
    let is_stopped = rec.flags & CycleRecord::FLAG_WRENCH_STOP != 0;
    if is_stopped != was_stopped {
        let w = &rec.wrench;
        let force = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let moment = (w[3] * w[3] + w[4] * w[4] + w[5] * w[5]).sqrt();
        let (kind, what) = if is_stopped {
            (event_kind::FAULT, "compliant stop")
        } else {
            (event_kind::FAULT_CLEARED, "released by resume")
        };
        event(
            kind,
            format!("wrench_limit: {what} at |f| = {force:.2} N, |n| = {moment:.3} N m"),
        );
    }
    let (pid, id) = (prev.trajectory_id, rec.trajectory_id);
    let percent = |r: &CycleRecord| 100.0 * r.trajectory_progress;
    if pid != id && pid != 0 && prev.trajectory_state == Some(TrajectoryState::Executing) {
        event(
            event_kind::TRAJECTORY_ABORTED,
            format!("trajectory {pid} preempted at {:.1} %", percent(prev)),
        );
    }
    if pid != id && id != 0 {
        event(
            event_kind::TRAJECTORY_ACCEPTED,
            format!("trajectory {id} started"),
        );
    }
    // The state this trajectory had before this cycle (none: it is new).
    let before = if pid == id {
        prev.trajectory_state
    } else {
        None
    };
    if id != 0 && rec.trajectory_state != before {
        match rec.trajectory_state {
            Some(TrajectoryState::Succeeded) => {
                event(event_kind::TRAJECTORY_FINISHED, format!("trajectory {id}"));
            }
            Some(TrajectoryState::Aborted) => event(
                event_kind::TRAJECTORY_ABORTED,
                format!(
                    "trajectory {id} aborted ({}) at {:.1} %",
                    rec.abort_reason.name(),
                    percent(rec)
                ),
            ),
            Some(TrajectoryState::Cancelled) => event(
                event_kind::TRAJECTORY_ABORTED,
                format!("trajectory {id} cancelled at {:.1} %", percent(rec)),
            ),
            Some(TrajectoryState::Preempted) => event(
                event_kind::TRAJECTORY_ABORTED,
                format!("trajectory {id} preempted at {:.1} %", percent(rec)),
            ),
            Some(TrajectoryState::Executing | TrajectoryState::None) | None => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::AbortReason;

    fn names() -> Vec<String> {
        vec!["hold".into(), "joint".into()]
    }

    fn rec(cycle: u64, id: u64, state: TrajectoryState, progress: f64) -> CycleRecord {
        CycleRecord {
            cycle,
            t_ns: cycle * 1_000_000,
            trajectory_id: id,
            trajectory_progress: progress,
            trajectory_state: Some(state),
            ..Default::default()
        }
    }

    fn kinds(events: &[RecordEvent]) -> Vec<(&str, &str)> {
        events
            .iter()
            .map(|e| (e.kind.as_str(), e.detail.as_str()))
            .collect()
    }

    #[test]
    fn a_trajectory_starts_and_succeeds() {
        let idle = rec(0, 0, TrajectoryState::None, 0.0);
        let mut start = rec(1, 4, TrajectoryState::Executing, 0.0);
        start.controller = 1;
        assert_eq!(
            kinds(&derived_events(&idle, &start, &names())),
            [
                ("controller_switch", "hold -> joint"),
                ("trajectory_accepted", "trajectory 4 started")
            ]
        );
        // Progress reaching 1 is not the end: the goal must be reached.
        let at_end = CycleRecord {
            controller: 1,
            ..rec(2, 4, TrajectoryState::Executing, 1.0)
        };
        assert!(derived_events(&start, &at_end, &names()).is_empty());
        let done = CycleRecord {
            controller: 1,
            ..rec(3, 4, TrajectoryState::Succeeded, 1.0)
        };
        let events = derived_events(&at_end, &done, &names());
        assert_eq!(kinds(&events), [("trajectory_finished", "trajectory 4")]);
        assert_eq!((events[0].cycle, events[0].t_ns), (3, 3_000_000));
        let after = CycleRecord { cycle: 4, ..done };
        assert!(derived_events(&done, &after, &names()).is_empty());
    }

    #[test]
    fn the_wrench_stop_is_evented_with_the_measured_wrench() {
        let idle = rec(0, 0, TrajectoryState::None, 0.0);
        let stopped = CycleRecord {
            flags: CycleRecord::FLAG_WRENCH_STOP,
            wrench: [0.0, 3.0, -40.0, 0.0, 0.0, 0.5],
            ..rec(1, 0, TrajectoryState::None, 0.0)
        };
        assert_eq!(
            kinds(&derived_events(&idle, &stopped, &names())),
            [(
                "fault",
                "wrench_limit: compliant stop at |f| = 40.11 N, |n| = 0.500 N m"
            )]
        );
        let still = CycleRecord {
            cycle: 2,
            ..stopped
        };
        assert!(derived_events(&stopped, &still, &names()).is_empty());
        let released = CycleRecord {
            flags: 0,
            wrench: [0.0; 6],
            ..rec(3, 0, TrajectoryState::None, 0.0)
        };
        assert_eq!(
            kinds(&derived_events(&still, &released, &names())),
            [(
                "fault_cleared",
                "wrench_limit: released by resume at |f| = 0.00 N, |n| = 0.000 N m"
            )]
        );
    }

    #[test]
    fn regression_goal_tolerance_abort_was_reported_as_finished() {
        // Inferred from progress, a trajectory that ran to its end time and then missed its
        // goal was "finished"; the recorded state says it was aborted, and why.
        let running = rec(10, 2, TrajectoryState::Executing, 1.0);
        let mut missed = rec(11, 2, TrajectoryState::Aborted, 1.0);
        missed.abort_reason = AbortReason::GoalTolerance;
        assert_eq!(
            kinds(&derived_events(&running, &missed, &names())),
            [(
                "trajectory_aborted",
                "trajectory 2 aborted (goal_tolerance) at 100.0 %"
            )]
        );
    }

    #[test]
    fn preemption_cancel_and_an_at_once_refusal_are_ends_too() {
        let running = rec(5, 1, TrajectoryState::Executing, 0.25);
        let next = rec(6, 2, TrajectoryState::Executing, 0.0);
        assert_eq!(
            kinds(&derived_events(&running, &next, &names())),
            [
                ("trajectory_aborted", "trajectory 1 preempted at 25.0 %"),
                ("trajectory_accepted", "trajectory 2 started")
            ]
        );
        let cancelled = rec(7, 2, TrajectoryState::Cancelled, 0.5);
        assert_eq!(
            kinds(&derived_events(&next, &cancelled, &names())),
            [("trajectory_aborted", "trajectory 2 cancelled at 50.0 %")]
        );
        // Refused by the loop in the cycle it arrived (a fault): started and aborted at once.
        let mut refused = rec(8, 3, TrajectoryState::Aborted, 0.0);
        refused.abort_reason = AbortReason::Fault;
        refused.flags = CycleRecord::FLAG_FAULT_HOLD;
        assert_eq!(
            kinds(&derived_events(&cancelled, &refused, &names())),
            [
                ("fault", "fault_hold"),
                ("trajectory_accepted", "trajectory 3 started"),
                (
                    "trajectory_aborted",
                    "trajectory 3 aborted (fault) at 0.0 %"
                )
            ]
        );
    }

    #[test]
    fn an_obstacle_change_is_evented_with_its_exact_values() {
        use crate::wire::Obstacle;
        let before = rec(9, 0, TrajectoryState::None, 0.0);
        let set = ObstacleSet::new(&[
            Obstacle::new(0.62, 0.1 + 0.2, 0.06, 0.03),
            Obstacle::new(-0.1, 0.45, 0.5, 1.0 / 3.0),
        ])
        .unwrap();
        let after = CycleRecord {
            obstacles_applied: 1,
            obstacles: set,
            ..rec(10, 0, TrajectoryState::None, 0.0)
        };
        let events = derived_events(&before, &after, &names());
        assert_eq!(
            kinds(&events),
            [(
                "obstacles_set",
                "2 obstacles (x,y,R,r m): 0.62,0.30000000000000004,0.06,0.03; -0.1,0.45,0.5,0.3333333333333333"
            )]
        );
        assert_eq!(events[0].cycle, 10);
        assert_eq!(obstacles_of_event(&events[0].detail).unwrap(), set);
        // The same set again is no event; a clear is.
        let still = CycleRecord { cycle: 11, ..after };
        assert!(derived_events(&after, &still, &names()).is_empty());
        let cleared = CycleRecord {
            obstacles_applied: 2,
            obstacles: ObstacleSet::empty(),
            ..still
        };
        let events = derived_events(&still, &cleared, &names());
        assert_eq!(kinds(&events), [("obstacles_set", "0 obstacles (cleared)")]);
        assert!(obstacles_of_event(&events[0].detail).unwrap().is_empty());
        let one = CycleRecord {
            obstacles_applied: 3,
            obstacles: ObstacleSet::new(&[Obstacle::new(0.5, 0.2, 0.3, 0.01)]).unwrap(),
            ..still
        };
        assert_eq!(
            obstacles_event(&one).detail,
            "1 obstacle (x,y,R,r m): 0.5,0.2,0.3,0.01"
        );
        assert_eq!(
            obstacles_of_event("3 obstacles (x,y,R,r m): 0.5,0.2,0.3,0.01").unwrap_err(),
            "obstacles_set event \"3 obstacles (x,y,R,r m): 0.5,0.2,0.3,0.01\": 1 obstacles listed"
        );
    }

    #[test]
    fn unknown_controllers_are_numbered() {
        assert_eq!(controller_name(&names(), 1), "joint");
        assert_eq!(controller_name(&names(), 7), "#7");
    }
}
