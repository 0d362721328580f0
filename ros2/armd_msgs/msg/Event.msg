# Something that happened in the daemon: trajectory_accepted, trajectory_finished,
# trajectory_aborted, fault, fault_cleared, controller_switch, recording_started,
# recording_stopped, recorder_drops.
std_msgs/Header header
uint64 cycle
string kind
string detail
