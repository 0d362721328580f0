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
