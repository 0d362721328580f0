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
