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
