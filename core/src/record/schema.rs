//! ros2msg schema texts of every recorded message.
//!
//! MCAP's `ros2msg` schema encoding is the message definition followed by the definitions of
//! every type it uses, each introduced by a line of 80 `=` and a `MSG: pkg/Type` line (the
//! format `ros2 bag` writes and that Foxglove and `mcap-ros2-support` parse). Types are always
//! written fully qualified (`std_msgs/Header`, never `Header`) so that no reader has to resolve
//! names relative to a package.

/// Schema encoding name for MCAP.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding name for MCAP.
pub const MESSAGE_ENCODING: &str = "cdr";

const TIME: &str = "int32 sec\nuint32 nanosec\n";
const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const POINT: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const QUATERNION: &str = "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
const POSE: &str = "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n";
const VECTOR3: &str = "float64 x\nfloat64 y\nfloat64 z\n";
const WRENCH: &str = "geometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n";

const JOINT_STATE: &str = "\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
";

const POSE_STAMPED: &str = "std_msgs/Header header\ngeometry_msgs/Pose pose\n";
const WRENCH_STAMPED: &str = "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n";

const JOINT_REFERENCE: &str = "\
# Desired joint motion sampled for one control cycle (rad, rad/s, rad/s^2; m for prismatic
# joints). NaN when the active reference is in task space.
uint8 GOAL_NOT_RECORDED=0
uint8 GOAL_JOINT=1
uint8 GOAL_TASK=2
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] acceleration
# Desired task twist [v; omega] (m/s, rad/s) and acceleration [a; alpha] (m/s^2, rad/s^2)
# of a task-space reference (its pose is on /ee_pose_desired); NaN for joint references.
float64[6] task_twist
float64[6] task_accel
# The goal handed to the controller (end point of the active trajectory; the reference
# itself when holding): GOAL_* kind, then the joint goal (NaN for a task goal) or the task
# goal pose, twist and acceleration (NaN for a joint goal).
uint8 goal_kind
float64[] goal_position
float64[] goal_velocity
float64[] goal_acceleration
geometry_msgs/Pose goal_pose
float64[6] goal_twist
float64[6] goal_accel
";

const CONTROLLER_STATE: &str = "\
# What the active controller reported in one control cycle.
uint8 MODE_HOLD=0
uint8 MODE_JOINT=1
uint8 MODE_TASK=2
uint8 MODE_DAMPED_LEAST_SQUARES=3
uint8 REGION_NONE=0
uint8 REGION_OMEGA0=1
uint8 REGION_OMEGA1=2
uint8 REGION_OMEGA2=3
uint8 TRAJECTORY_NONE=0
uint8 TRAJECTORY_EXECUTING=1
uint8 TRAJECTORY_SUCCEEDED=2
uint8 TRAJECTORY_ABORTED=3
uint8 TRAJECTORY_PREEMPTED=4
uint8 TRAJECTORY_CANCELLED=5
uint8 TRAJECTORY_UNKNOWN=255
uint8 ABORT_NONE=0
uint8 ABORT_PLANT_LOST=1
uint8 ABORT_FAULT=2
uint8 ABORT_SHUTDOWN=3
uint8 ABORT_PATH_TOLERANCE=4
uint8 ABORT_GOAL_TOLERANCE=5
std_msgs/Header header
# Registry name of the active controller and its index in the daemon's controller table.
string controller
uint8 controller_index
# Continuous control law (MODE_*) and workspace region (REGION_*).
uint8 mode
uint8 region
# Switching variables of the hybrid controller (1 = damping on, 1 = joint-level control).
float64 ms1
float64 ms2
# Singular-condition values gamma_b, gamma_i, gamma_w (NaN if unused).
float64[3] gamma
# Damping factor lambda of the damped least-squares inverse (named dls_lambda: `lambda` is a
# Python keyword, which the ROS 2 Python generator cannot use as a field name).
float64 dls_lambda
# Norms of the task position error (m) and joint position error (rad); NaN if not computed.
float64 task_error
float64 joint_error
# Torque the controller asked for, N m, before the daemon's torque guard.
float64[] tau_requested
# Active trajectory (0 = none) and its progress in [0, 1].
uint64 trajectory_id
float64 trajectory_progress
# Where that trajectory stands (TRAJECTORY_*; UNKNOWN only in files re-written from a
# recording that did not record it) and, when aborted, why (ABORT_*). Recordings made before
# these were recorded end after trajectory_progress.
uint8 trajectory_state
uint8 abort_reason
# Controller-specific diagnostics, in the order the recording metadata's
# controller_diagnostics names them for this controller_index (empty when it names none).
# Recordings made before these were recorded end after abort_reason.
float64[] extra
";

const CYCLE_TIMING: &str = "\
# Timing of one control cycle.
std_msgs/Header header
# Cycle number since the daemon started (the MCAP sequence is this number modulo 2^32).
uint64 cycle
# Sequence number of the joint-state sample used.
uint64 state_seq
# Wake-up latency after the cycle's deadline and compute time of the cycle, ns.
uint32 wake_latency_ns
uint32 compute_ns
bool deadline_miss
# Bit 0 deadline missed, 1 state sample stale, 2 torque clamped, 3 torque rate-limited,
# 4 fault hold, 5 the active controller was reset before this cycle's step, 6 the joint
# state received this cycle was refused (bad_state).
uint32 flags
# Deadlines missed just before this cycle (control periods in which no cycle started); the
# daemon's deadline_misses is their sum. Absent in recordings made before it was recorded.
uint32 deadline_misses
# Loop time of the cycle, ns (CLOCK_MONOTONIC since the loop's first cycle in realtime mode,
# simulated time in fast mode); the header stamp is Unix time = the metadata's
# loop_epoch_unix_ns + this. Absent in recordings made before stamps were Unix time (their
# stamps are the loop time).
uint64 loop_time_ns
";

const EVENT: &str = "\
# Something that happened in the daemon: trajectory_accepted, trajectory_finished,
# trajectory_aborted, fault, fault_cleared, controller_switch, recording_started,
# recording_stopped, recorder_drops.
std_msgs/Header header
uint64 cycle
string kind
string detail
";

const STATUS: &str = "\
# Daemon status at a lower rate than the cycle topics.
std_msgs/Header header
uint64 cycles
string state
string controller
string[] faults
uint64 deadline_misses
uint64 recorder_drops
uint64 trajectory_id
float64 trajectory_progress
";

/// One recorded message type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MessageType {
    /// Fully qualified ROS 2 name, `pkg/msg/Type`.
    pub name: &'static str,
    /// Its own definition.
    definition: &'static str,
    /// The types it uses, transitively, as (`pkg/Type`, definition).
    dependencies: &'static [(&'static str, &'static str)],
}

impl MessageType {
    /// Its own definition (the `.msg` file of an `armd_msgs` type, `ros2/armd_msgs/msg/`).
    pub fn definition(&self) -> &'static str {
        self.definition
    }

    /// The type's name without the package and `msg/` (`CycleTiming`).
    pub fn short_name(&self) -> &'static str {
        self.name.rsplit('/').next().unwrap_or(self.name)
    }

    /// The concatenated ros2msg schema text: own definition, then every dependency.
    pub fn schema_text(&self) -> String {
        let mut s = String::from(self.definition);
        for (name, def) in self.dependencies {
            s.push_str(&"=".repeat(80));
            s.push('\n');
            s.push_str("MSG: ");
            s.push_str(name);
            s.push('\n');
            s.push_str(def);
        }
        s
    }
}

const HEADER_DEPS: [(&str, &str); 2] = [
    ("std_msgs/Header", HEADER),
    ("builtin_interfaces/Time", TIME),
];

pub const JOINT_STATE_TYPE: MessageType = MessageType {
    name: "sensor_msgs/msg/JointState",
    definition: JOINT_STATE,
    dependencies: &HEADER_DEPS,
};

pub const POSE_STAMPED_TYPE: MessageType = MessageType {
    name: "geometry_msgs/msg/PoseStamped",
    definition: POSE_STAMPED,
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUATERNION),
    ],
};

pub const WRENCH_STAMPED_TYPE: MessageType = MessageType {
    name: "geometry_msgs/msg/WrenchStamped",
    definition: WRENCH_STAMPED,
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Wrench", WRENCH),
        ("geometry_msgs/Vector3", VECTOR3),
    ],
};

pub const JOINT_REFERENCE_TYPE: MessageType = MessageType {
    name: "armd_msgs/msg/JointReference",
    definition: JOINT_REFERENCE,
    dependencies: &[
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Pose", POSE),
        ("geometry_msgs/Point", POINT),
        ("geometry_msgs/Quaternion", QUATERNION),
    ],
};

pub const CONTROLLER_STATE_TYPE: MessageType = MessageType {
    name: "armd_msgs/msg/ControllerState",
    definition: CONTROLLER_STATE,
    dependencies: &HEADER_DEPS,
};

pub const CYCLE_TIMING_TYPE: MessageType = MessageType {
    name: "armd_msgs/msg/CycleTiming",
    definition: CYCLE_TIMING,
    dependencies: &HEADER_DEPS,
};

pub const EVENT_TYPE: MessageType = MessageType {
    name: "armd_msgs/msg/Event",
    definition: EVENT,
    dependencies: &HEADER_DEPS,
};

pub const STATUS_TYPE: MessageType = MessageType {
    name: "armd_msgs/msg/Status",
    definition: STATUS,
    dependencies: &HEADER_DEPS,
};

const STRING: &str = "string data\n";
const TF_MESSAGE: &str = "geometry_msgs/TransformStamped[] transforms\n";
const TRANSFORM_STAMPED: &str =
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n";
const TRANSFORM: &str = "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n";

/// `/robot_description`: the URDF.
pub const STRING_TYPE: MessageType = MessageType {
    name: "std_msgs/msg/String",
    definition: STRING,
    dependencies: &[],
};

/// `/tf` and `/tf_static`.
pub const TF_MESSAGE_TYPE: MessageType = MessageType {
    name: "tf2_msgs/msg/TFMessage",
    definition: TF_MESSAGE,
    dependencies: &[
        ("geometry_msgs/TransformStamped", TRANSFORM_STAMPED),
        ("std_msgs/Header", HEADER),
        ("builtin_interfaces/Time", TIME),
        ("geometry_msgs/Transform", TRANSFORM),
        ("geometry_msgs/Vector3", VECTOR3),
        ("geometry_msgs/Quaternion", QUATERNION),
    ],
};
