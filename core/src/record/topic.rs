//! The recorded topics and the message type on each.

use super::schema::{
    MessageType, CONTROLLER_STATE_TYPE, CYCLE_TIMING_TYPE, EVENT_TYPE, JOINT_REFERENCE_TYPE,
    JOINT_STATE_TYPE, POSE_STAMPED_TYPE, STATUS_TYPE, WRENCH_STAMPED_TYPE,
};

/// One MCAP channel of a recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Topic {
    /// Measured q, qd and the torque the plant reports as applied (`sensor_msgs/JointState`).
    JointStates = 0,
    /// Desired q, qd, qdd (`armd_msgs/JointReference`).
    JointDesired = 1,
    /// Torque sent to the plant after the guard (`sensor_msgs/JointState`, effort only).
    JointCommand = 2,
    /// Measured end-effector pose.
    EePose = 3,
    /// Desired end-effector pose.
    EePoseDesired = 4,
    /// Wrench measured by the force sensor.
    Wrench = 5,
    /// Controller diagnostics.
    Controller = 6,
    /// Cycle timing.
    Timing = 7,
    /// Daemon events (not per cycle).
    Events = 8,
    /// Daemon status (not per cycle, ~10 Hz).
    Status = 9,
}

impl Topic {
    /// Every topic, in channel order.
    pub const ALL: [Topic; 10] = [
        Topic::JointStates,
        Topic::JointDesired,
        Topic::JointCommand,
        Topic::EePose,
        Topic::EePoseDesired,
        Topic::Wrench,
        Topic::Controller,
        Topic::Timing,
        Topic::Events,
        Topic::Status,
    ];

    /// The topics written once per cycle, in the order they are written.
    pub const PER_CYCLE: [Topic; 8] = [
        Topic::JointStates,
        Topic::JointDesired,
        Topic::JointCommand,
        Topic::EePose,
        Topic::EePoseDesired,
        Topic::Wrench,
        Topic::Controller,
        Topic::Timing,
    ];

    /// Bit mask with one bit per per-cycle topic set.
    pub const PER_CYCLE_MASK: u16 = (1 << 8) - 1;

    pub fn name(self) -> &'static str {
        match self {
            Topic::JointStates => "/joint_states",
            Topic::JointDesired => "/joint_desired",
            Topic::JointCommand => "/joint_command",
            Topic::EePose => "/ee_pose",
            Topic::EePoseDesired => "/ee_pose_desired",
            Topic::Wrench => "/wrench",
            Topic::Controller => "/controller",
            Topic::Timing => "/timing",
            Topic::Events => "/events",
            Topic::Status => "/status",
        }
    }

    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    pub fn message_type(self) -> MessageType {
        match self {
            Topic::JointStates | Topic::JointCommand => JOINT_STATE_TYPE,
            Topic::JointDesired => JOINT_REFERENCE_TYPE,
            Topic::EePose | Topic::EePoseDesired => POSE_STAMPED_TYPE,
            Topic::Wrench => WRENCH_STAMPED_TYPE,
            Topic::Controller => CONTROLLER_STATE_TYPE,
            Topic::Timing => CYCLE_TIMING_TYPE,
            Topic::Events => EVENT_TYPE,
            Topic::Status => STATUS_TYPE,
        }
    }

    /// This topic's bit in a per-cycle completeness mask.
    pub fn bit(self) -> u16 {
        1 << (self as u8)
    }
}
