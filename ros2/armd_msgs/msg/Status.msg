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
