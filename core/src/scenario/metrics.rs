//! What a scenario run measured, as written to `metrics.json`.

use serde::{Deserialize, Serialize};

/// Time spent in each region of the hybrid automaton (or, for controllers without regions,
/// in the region the switching functions would select), s.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct TimeInRegion {
    pub omega0: f64,
    pub omega1: f64,
    pub omega2: f64,
}

/// Scenario-run metrics. Lengths in m, angles in rad, torques in N m, times in s.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioMetrics {
    pub scenario: String,
    pub controller: String,
    /// Simulated time the run was meant to last and the time actually simulated.
    pub duration_s: f64,
    pub simulated_s: f64,
    /// The run reached its end (false when aborted).
    pub completed: bool,
    /// The run was aborted because the state or torque ran away (see `abort_reason`).
    pub diverged: bool,
    pub abort_reason: Option<String>,
    /// Some |γ| went below its μ at some time, and when that first happened.
    pub reached_singular: bool,
    pub reached_singular_at_s: Option<f64>,
    /// Time with some |γ| below its μ.
    pub time_at_singular_s: f64,
    /// Smallest and final |γ| per condition (γ_b, γ_i, γ_w).
    pub min_abs_gamma: [f64; 3],
    pub final_abs_gamma: [f64; 3],
    /// Some commanded torque exceeded its limit (and was clamped), and when first.
    pub torque_limit_hit: bool,
    pub torque_limit_hit_at_s: Option<f64>,
    /// Cycles in which at least one joint was clamped.
    pub saturated_cycles: u64,
    /// Largest |commanded torque| per joint, before clamping.
    pub max_abs_torque: Vec<f64>,
    pub torque_limits: Vec<f64>,
    /// Largest |joint velocity| per joint.
    pub max_abs_joint_velocity: Vec<f64>,
    /// Task position error against the scenario's reference.
    pub max_position_error_m: f64,
    pub final_position_error_m: f64,
    pub rms_position_error_m: f64,
    /// Orientation error (rotation-vector norm).
    pub max_orientation_error_rad: f64,
    pub final_orientation_error_rad: f64,
    /// Final distance of the end effector from the path's end point.
    pub final_goal_error_m: f64,
    /// Number of changes of the active continuous law (task, DLS, joint).
    pub switches: u32,
    /// Number of changes of ms2 (into and out of joint-level control).
    pub joint_level_switches: u32,
    pub time_in_region_s: TimeInRegion,
    /// Sign reversals of the end-effector velocity along the path direction during the last
    /// second (oscillation indicator).
    pub final_velocity_reversals: u32,
}
