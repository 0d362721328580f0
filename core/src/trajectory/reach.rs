//! Reach policy of a task-space trajectory: what the validator does with poses beyond the
//! workspace (issue 16). `strict` (the default) rejects them; `boundary` accepts them and
//! checks the limits on the reachable projection the controllers drive to instead.

/// What a task-space trajectory declares about poses outside the workspace.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum ReachPolicy {
    /// Every pose must be reachable (`unreachable` rejection otherwise).
    #[default]
    Strict = 0,
    /// Poses beyond the workspace are accepted: their joint-space companion is the closest
    /// reachable configuration (for the PUMA's boundary: the stretched arm pointing at the
    /// pose), the limits are checked along that path, and the goal tolerance applies to the
    /// projection of the goal. The Tan, Xi & Wang (2004) boundary experiment.
    Boundary = 1,
}

impl ReachPolicy {
    /// The name used in files, on the command line and in messages.
    pub fn name(self) -> &'static str {
        match self {
            ReachPolicy::Strict => "strict",
            ReachPolicy::Boundary => "boundary",
        }
    }

    /// The policy with this name (`strict`, `boundary`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "strict" => Some(ReachPolicy::Strict),
            "boundary" => Some(ReachPolicy::Boundary),
            _ => None,
        }
    }

    /// The policy carried on the wire (`ControlRequestHeader::reach`).
    pub fn from_u8(v: u8) -> Option<Self> {
        match v {
            0 => Some(ReachPolicy::Strict),
            1 => Some(ReachPolicy::Boundary),
            _ => None,
        }
    }
}

/// What the validator found beyond the workspace in a `reach = "boundary"` trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryReach {
    /// First client point (0-based) whose pose is beyond the workspace.
    pub first_unreachable: usize,
    /// Number of client points beyond the workspace.
    pub unreachable_points: usize,
    /// Largest position distance between a commanded pose and its reachable projection, m.
    pub max_distance_m: f64,
    /// The client point where that distance occurs.
    pub max_distance_point: usize,
    /// Position distance of the goal (last point) from its projection, m: the smallest
    /// residual the arm can end with.
    pub goal_distance_m: f64,
}

impl std::fmt::Display for BoundaryReach {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use super::number::Compact;
        write!(
            f,
            "reach = boundary: {} points beyond the workspace from point {}; largest distance outside {:.4} m at point {}; the goal is {:.4} m outside (its reachable projection is the goal the executor's tolerance applies to)",
            self.unreachable_points,
            self.first_unreachable,
            Compact(self.max_distance_m),
            self.max_distance_point,
            Compact(self.goal_distance_m)
        )
    }
}
