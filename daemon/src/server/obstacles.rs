//! `SetObstacles` (issue 13): the checks a request passes before its obstacles go to the
//! loop. O(1): at most `MAX_OBSTACLES` points are looked at, and the count is compared before
//! any of them is read, so the control server answers it inline (no validation worker).
//!
//! Checked in this order: the count (at most [`MAX_OBSTACLES`]), the values per obstacle
//! (header `dof` 4), each obstacle (finite, 0 < r < R; the first bad one is named with its
//! 0-based index and its field), then the active controller (it must have an obstacle subtask:
//! the HyRiSo laws). A refused request changes nothing.

use armd_core::trajectory::RejectCode;
use armd_core::wire::{
    decode_obstacles, ControlPoint, ControlRequestHeader, ControlResponseHeader, ObstacleSet,
    MAX_OBSTACLES,
};

use crate::server::reply::Reply;

/// The obstacles of a `SetObstacles` request, or its rejection. `takes_obstacles[i]`: whether
/// controller `i` of the table has an obstacle subtask; `active` is the active controller's
/// index and `names` the table's names.
pub(crate) fn check_set_obstacles(
    h: &ControlRequestHeader,
    points: &[ControlPoint],
    names: &[&str],
    takes_obstacles: &[bool],
    active: usize,
) -> Result<ObstacleSet, Reply> {
    let set = decode_obstacles(h, points).map_err(|e| Reply {
        header: ControlResponseHeader::rejected(e.code(), e.obstacle(), e.field()),
        text: e.to_string(),
    })?;
    if !takes_obstacles.get(active).copied().unwrap_or(false) {
        let active_name = names.get(active).copied().unwrap_or("?");
        let with: Vec<&str> = names
            .iter()
            .zip(takes_obstacles)
            .filter(|(_, t)| **t)
            .map(|(n, _)| *n)
            .collect();
        let hint = if with.is_empty() {
            "no controller of this daemon has one".to_owned()
        } else {
            format!("switch to one that has: {}", with.join(", "))
        };
        return Err(Reply::rejected(
            RejectCode::NoObstacleSubtask,
            format!("the active controller {active_name} has no obstacle subtask; {hint}"),
        ));
    }
    Ok(set)
}

/// The accepted answer's text: what the loop will avoid from its next cycle.
pub(crate) fn accepted_text(set: &ObstacleSet) -> String {
    match set.len() {
        0 => "obstacles cleared".to_owned(),
        n => {
            let list: Vec<String> = set
                .as_slice()
                .iter()
                .map(|o| {
                    format!(
                        "({}, {}) m, R = {} m, r = {} m",
                        o.x, o.y, o.avoid_distance, o.safe_distance
                    )
                })
                .collect();
            let noun = if n == 1 { "obstacle" } else { "obstacles" };
            format!(
                "{n} {noun} set (of at most {MAX_OBSTACLES}): {}",
                list.join("; ")
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::wire::{encode_obstacle, encode_obstacles_header, Obstacle};

    const NAMES: [&str; 4] = ["hold", "joint", "hyriso-adaptive", "hyriso-robust"];
    const TAKES: [bool; 4] = [false, false, true, true];

    fn points(v: &[[f64; 4]]) -> Vec<ControlPoint> {
        v.iter()
            .map(|o| encode_obstacle(&Obstacle::new(o[0], o[1], o[2], o[3])))
            .collect()
    }

    fn check(v: &[[f64; 4]], active: usize) -> Result<ObstacleSet, Reply> {
        check_set_obstacles(
            &encode_obstacles_header(),
            &points(v),
            &NAMES,
            &TAKES,
            active,
        )
    }

    #[test]
    fn a_good_set_on_a_hyriso_law_is_taken() {
        let set = check(&[[0.62, 0.3, 0.06, 0.03], [0.2, 0.5, 0.1, 0.02]], 2).unwrap();
        assert_eq!(set.len(), 2);
        assert_eq!(
            accepted_text(&set),
            "2 obstacles set (of at most 8): (0.62, 0.3) m, R = 0.06 m, r = 0.03 m; (0.2, 0.5) m, R = 0.1 m, r = 0.02 m"
        );
        assert_eq!(accepted_text(&check(&[], 3).unwrap()), "obstacles cleared");
    }

    #[test]
    fn a_bad_obstacle_is_refused_with_its_index_and_field() {
        let r = check(&[[0.62, 0.3, 0.06, 0.03], [0.2, 0.5, 0.02, 0.1]], 2).unwrap_err();
        assert_eq!(r.header.code, RejectCode::InvalidObstacle as u32);
        assert_eq!((r.header.point, r.header.joint), (1, 3));
        assert_eq!(
            r.text,
            "obstacle 1: R = 0.02 m must be greater than r = 0.1 m (the avoidance distance encloses the minimum safe distance: 0 < r < R)"
        );
        let r = check(&[[f64::INFINITY, 0.3, 0.06, 0.03]], 2).unwrap_err();
        assert_eq!((r.header.point, r.header.joint), (0, 1));
        assert_eq!(r.text, "obstacle 0: x = inf, must be finite");
        let r = check(&[[0.62, 0.3, 0.06, 0.03]; 9], 2).unwrap_err();
        assert_eq!(r.header.code, RejectCode::InvalidObstacle as u32);
        assert_eq!((r.header.point, r.header.joint), (-1, -1));
        assert_eq!(r.text, "9 obstacles given, at most 8 can be set");
    }

    #[test]
    fn a_controller_without_an_obstacle_subtask_refuses_them() {
        let r = check(&[[0.62, 0.3, 0.06, 0.03]], 0).unwrap_err();
        assert_eq!(r.header.code, RejectCode::NoObstacleSubtask as u32);
        assert_eq!(
            r.text,
            "the active controller hold has no obstacle subtask; switch to one that has: hyriso-adaptive, hyriso-robust"
        );
        // Clearing is refused the same way (nothing would avoid them anyway).
        assert!(check(&[], 1).is_err());
        let r = check_set_obstacles(
            &encode_obstacles_header(),
            &[],
            &["hold", "joint"],
            &[false, false],
            1,
        )
        .unwrap_err();
        assert_eq!(
            r.text,
            "the active controller joint has no obstacle subtask; no controller of this daemon has one"
        );
        // The obstacles are checked first: a bad one is named whatever is active.
        let r = check(&[[0.62, 0.3, 0.06, -0.03]], 0).unwrap_err();
        assert_eq!(r.header.code, RejectCode::InvalidObstacle as u32);
    }
}
