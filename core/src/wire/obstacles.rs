//! Run-time point obstacles (issue 13 §1): the payload of a `SetObstacles` request, the set
//! the loop applies between cycles, and its text in the recording's `obstacles_set` events.
//!
//! On the wire a `SetObstacles` request carries one [`ControlPoint`] per obstacle with
//! `values[..4]` = x, y (m, base frame, planar), R (the avoidance distance, m: the barrier
//! starts there) and r (the minimum safe distance, m); the header's `dof` is 4 (the values per
//! obstacle). Every other field of the point is ignored. No point at all clears the set.
//!
//! Numbering follows the protocol's: obstacles are 0-based like points (the first obstacle
//! given is obstacle 0), their fields 1-based like joints (1 x, 2 y, 3 R, 4 r), so that a
//! rejection's `point` and `joint` name the obstacle and the field.

use super::{ControlPoint, ControlRequestHeader, RequestKind};
use crate::trajectory::RejectCode;

/// Most obstacles in a set (the HyRiSo laws' fixed capacity,
/// `armd_core::control::hyriso::MAX_OBSTACLES`).
pub const MAX_OBSTACLES: usize = 8;

/// Values per obstacle on the wire (`ControlRequestHeader::dof` of a `SetObstacles`).
pub const OBSTACLE_VALUES: u32 = 4;

/// The fields of an obstacle, in wire order (`values[0..4]`), as messages name them.
pub const OBSTACLE_FIELDS: [&str; 4] = ["x", "y", "R", "r"];

/// One point obstacle with its avoidance band (the review's (24)).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Obstacle {
    /// Centre, m (base frame, planar).
    pub x: f64,
    pub y: f64,
    /// R: the avoidance distance, m (the barrier is zero beyond it).
    pub avoid_distance: f64,
    /// r: the minimum safe distance, m (0 < r < R; the barrier grows without bound at r).
    pub safe_distance: f64,
}

impl Obstacle {
    pub fn new(x: f64, y: f64, avoid_distance: f64, safe_distance: f64) -> Self {
        Self {
            x,
            y,
            avoid_distance,
            safe_distance,
        }
    }

    /// x, y, R, r.
    pub fn values(&self) -> [f64; 4] {
        [self.x, self.y, self.avoid_distance, self.safe_distance]
    }

    /// Checked as obstacle `index` of a set: finite, r > 0, R > r.
    pub fn check(&self, index: usize) -> Result<(), ObstacleError> {
        for (field, value) in self.values().into_iter().enumerate() {
            if !value.is_finite() {
                return Err(ObstacleError::NotFinite {
                    index,
                    field,
                    name: OBSTACLE_FIELDS[field],
                    value,
                });
            }
        }
        if self.safe_distance <= 0.0 {
            return Err(ObstacleError::SafeDistance {
                index,
                safe: self.safe_distance,
            });
        }
        if self.avoid_distance <= self.safe_distance {
            return Err(ObstacleError::AvoidDistance {
                index,
                avoid: self.avoid_distance,
                safe: self.safe_distance,
            });
        }
        Ok(())
    }
}

/// Why a set of obstacles is refused. `index` is 0-based, `field` 0-based into
/// [`OBSTACLE_FIELDS`] (reported 1-based in a rejection's `joint`).
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ObstacleError {
    #[error("{given} obstacles given, at most {max} can be set", max = MAX_OBSTACLES)]
    TooMany { given: usize },
    #[error("obstacle {index}: {name} = {value}, must be finite")]
    NotFinite {
        index: usize,
        field: usize,
        /// `OBSTACLE_FIELDS[field]`.
        name: &'static str,
        value: f64,
    },
    #[error("obstacle {index}: r = {safe} m, the minimum safe distance must be > 0")]
    SafeDistance { index: usize, safe: f64 },
    #[error(
        "obstacle {index}: R = {avoid} m must be greater than r = {safe} m (the avoidance distance encloses the minimum safe distance: 0 < r < R)"
    )]
    AvoidDistance { index: usize, avoid: f64, safe: f64 },
    #[error(
        "a set_obstacles request carries {values} values per obstacle (x, y, R, r), the header says {dof}",
        values = OBSTACLE_VALUES
    )]
    ValuesPerObstacle { dof: u32 },
}

impl ObstacleError {
    /// The rejection code: `invalid_obstacle` for every content error.
    pub fn code(&self) -> RejectCode {
        match self {
            ObstacleError::ValuesPerObstacle { .. } => RejectCode::Malformed,
            _ => RejectCode::InvalidObstacle,
        }
    }

    /// The obstacle at fault (0-based), if one is.
    pub fn obstacle(&self) -> Option<usize> {
        match self {
            ObstacleError::NotFinite { index, .. }
            | ObstacleError::SafeDistance { index, .. }
            | ObstacleError::AvoidDistance { index, .. } => Some(*index),
            ObstacleError::TooMany { .. } | ObstacleError::ValuesPerObstacle { .. } => None,
        }
    }

    /// The field at fault, 1-based (1 x, 2 y, 3 R, 4 r), if one is.
    pub fn field(&self) -> Option<usize> {
        match self {
            ObstacleError::NotFinite { field, .. } => Some(field + 1),
            ObstacleError::SafeDistance { .. } => Some(4),
            ObstacleError::AvoidDistance { .. } => Some(3),
            ObstacleError::TooMany { .. } | ObstacleError::ValuesPerObstacle { .. } => None,
        }
    }
}

/// At most [`MAX_OBSTACLES`] checked obstacles. `Copy` with a fixed capacity: the loop holds
/// one and the command ring carries one without allocating.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ObstacleSet {
    items: [Obstacle; MAX_OBSTACLES],
    count: u8,
}

impl ObstacleSet {
    /// No obstacle.
    pub fn empty() -> Self {
        Self::default()
    }

    /// These obstacles, each checked ([`Obstacle::check`]), at most [`MAX_OBSTACLES`].
    pub fn new(obstacles: &[Obstacle]) -> Result<Self, ObstacleError> {
        if obstacles.len() > MAX_OBSTACLES {
            return Err(ObstacleError::TooMany {
                given: obstacles.len(),
            });
        }
        let mut set = Self::empty();
        for (i, o) in obstacles.iter().enumerate() {
            o.check(i)?;
            set.items[i] = *o;
        }
        set.count = obstacles.len() as u8;
        Ok(set)
    }

    pub fn as_slice(&self) -> &[Obstacle] {
        &self.items[..self.count as usize]
    }

    pub fn len(&self) -> usize {
        self.count as usize
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The set as text, one `x,y,R,r` per obstacle separated by `; ` (empty: none). Rust
    /// prints an `f64` as the shortest text that reads back to the same bits, so
    /// [`ObstacleSet::parse`] of this text gives back this set exactly (the re-simulation of
    /// `armctl replay --verify` depends on it).
    pub fn to_text(&self) -> String {
        self.as_slice()
            .iter()
            .map(|o| format!("{},{},{},{}", o.x, o.y, o.avoid_distance, o.safe_distance))
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// The set of a text written by [`ObstacleSet::to_text`] (also what `armctl obstacles set`
    /// and the scenarios' `obstacles` take, with `;` between obstacles), checked.
    pub fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if text.is_empty() {
            return Ok(Self::empty());
        }
        let obstacles = text
            .split(';')
            .enumerate()
            .map(|(i, o)| parse_obstacle(o, i))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(&obstacles).map_err(|e| e.to_string())
    }
}

/// Obstacle `index` of `x,y,R,r` (m), not yet checked for R > r > 0.
pub fn parse_obstacle(text: &str, index: usize) -> Result<Obstacle, String> {
    let values: Vec<&str> = text.trim().split(',').map(str::trim).collect();
    if values.len() != 4 {
        return Err(format!(
            "obstacle {index}: {:?} has {} values, expected 4: x,y,R,r (m)",
            text.trim(),
            values.len()
        ));
    }
    let mut v = [0.0; 4];
    for (field, (slot, s)) in v.iter_mut().zip(&values).enumerate() {
        *slot = s.parse::<f64>().map_err(|_| {
            format!(
                "obstacle {index}: {} = {s:?} is not a number",
                OBSTACLE_FIELDS[field]
            )
        })?;
    }
    Ok(Obstacle::new(v[0], v[1], v[2], v[3]))
}

/// The header of a `SetObstacles` request for `set` (its points: [`encode_obstacle`]).
pub fn encode_obstacles_header() -> ControlRequestHeader {
    ControlRequestHeader {
        kind: RequestKind::SetObstacles as u32,
        dof: OBSTACLE_VALUES,
        ..ControlRequestHeader::default()
    }
}

/// Obstacle `o` as a request point (`values[..4]` = x, y, R, r).
pub fn encode_obstacle(o: &Obstacle) -> ControlPoint {
    let mut p = ControlPoint::default();
    p.values[..4].copy_from_slice(&o.values());
    p
}

/// The checked set of a received `SetObstacles` request: its count first (before anything
/// is read), then the values per obstacle, then each obstacle in order.
pub fn decode_obstacles(
    h: &ControlRequestHeader,
    points: &[ControlPoint],
) -> Result<ObstacleSet, ObstacleError> {
    if points.len() > MAX_OBSTACLES {
        return Err(ObstacleError::TooMany {
            given: points.len(),
        });
    }
    if h.dof != OBSTACLE_VALUES {
        return Err(ObstacleError::ValuesPerObstacle { dof: h.dof });
    }
    let mut obstacles = [Obstacle::default(); MAX_OBSTACLES];
    for (slot, p) in obstacles.iter_mut().zip(points) {
        *slot = Obstacle::new(p.values[0], p.values[1], p.values[2], p.values[3]);
    }
    ObstacleSet::new(&obstacles[..points.len()])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(obstacles: &[[f64; 4]]) -> (ControlRequestHeader, Vec<ControlPoint>) {
        let points = obstacles
            .iter()
            .map(|v| encode_obstacle(&Obstacle::new(v[0], v[1], v[2], v[3])))
            .collect();
        (encode_obstacles_header(), points)
    }

    fn refused(obstacles: &[[f64; 4]]) -> (String, RejectCode, Option<usize>, Option<usize>) {
        let (h, p) = request(obstacles);
        let e = decode_obstacles(&h, &p).unwrap_err();
        (e.to_string(), e.code(), e.obstacle(), e.field())
    }

    #[test]
    fn a_set_round_trips_through_the_wire() {
        let (h, p) = request(&[[0.62, 0.3, 0.06, 0.03], [-0.1, 0.45, 0.1, 0.02]]);
        assert_eq!(h.kind, RequestKind::SetObstacles as u32);
        let set = decode_obstacles(&h, &p).unwrap();
        assert_eq!(set.len(), 2);
        assert_eq!(set.as_slice()[1], Obstacle::new(-0.1, 0.45, 0.1, 0.02));
        // No point: the empty set (clear).
        assert!(decode_obstacles(&h, &[]).unwrap().is_empty());
    }

    #[test]
    fn bad_obstacles_are_refused_naming_the_obstacle_and_the_field() {
        let good = [0.6, 0.3, 0.06, 0.03];
        assert_eq!(
            refused(&[good, [0.6, f64::NAN, 0.06, 0.03]]),
            (
                "obstacle 1: y = NaN, must be finite".into(),
                RejectCode::InvalidObstacle,
                Some(1),
                Some(2)
            )
        );
        assert_eq!(
            refused(&[[0.6, 0.3, 0.06, 0.0]]),
            (
                "obstacle 0: r = 0 m, the minimum safe distance must be > 0".into(),
                RejectCode::InvalidObstacle,
                Some(0),
                Some(4)
            )
        );
        assert_eq!(
            refused(&[good, good, [0.1, 0.2, 0.03, 0.06]]),
            (
                "obstacle 2: R = 0.03 m must be greater than r = 0.06 m (the avoidance distance encloses the minimum safe distance: 0 < r < R)".into(),
                RejectCode::InvalidObstacle,
                Some(2),
                Some(3)
            )
        );
        assert_eq!(
            refused(&[good; 9]),
            (
                "9 obstacles given, at most 8 can be set".into(),
                RejectCode::InvalidObstacle,
                None,
                None
            )
        );
        let (mut h, p) = request(&[good]);
        h.dof = 3;
        let e = decode_obstacles(&h, &p).unwrap_err();
        assert_eq!(e.code(), RejectCode::Malformed);
        assert_eq!(
            e.to_string(),
            "a set_obstacles request carries 4 values per obstacle (x, y, R, r), the header says 3"
        );
    }

    #[test]
    fn the_text_reads_back_to_the_same_bits() {
        let set = ObstacleSet::new(&[
            Obstacle::new(0.1 + 0.2, -1.0 / 3.0, 0.06, 0.03),
            Obstacle::new(1e-300, 5e300, 2.0f64.sqrt(), 0.5),
        ])
        .unwrap();
        let text = set.to_text();
        let back = ObstacleSet::parse(&text).unwrap();
        for (a, b) in set.as_slice().iter().zip(back.as_slice()) {
            for (x, y) in a.values().iter().zip(b.values()) {
                assert_eq!(x.to_bits(), y.to_bits(), "{text}");
            }
        }
        assert_eq!(back, set);
        assert_eq!(ObstacleSet::parse("").unwrap(), ObstacleSet::empty());
        assert_eq!(ObstacleSet::empty().to_text(), "");
    }

    #[test]
    fn parsing_names_what_is_wrong() {
        assert_eq!(
            ObstacleSet::parse("0.6,0.3,0.06").unwrap_err(),
            "obstacle 0: \"0.6,0.3,0.06\" has 3 values, expected 4: x,y,R,r (m)"
        );
        assert_eq!(
            ObstacleSet::parse("0.6,0.3,0.06,0.03; 0.1,abc,0.06,0.03").unwrap_err(),
            "obstacle 1: y = \"abc\" is not a number"
        );
        assert_eq!(
            ObstacleSet::parse("0.6,0.3,0.03,0.06").unwrap_err(),
            "obstacle 0: R = 0.03 m must be greater than r = 0.06 m (the avoidance distance encloses the minimum safe distance: 0 < r < R)"
        );
    }
}
