//! Fault bits reported in [`super::Status`], with their names.

/// One fault condition of the daemon.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Fault {
    /// No joint state for `plant_lost_after` consecutive cycles; the daemon holds.
    PlantLost = 1 << 0,
    /// The controller produced NaN or infinity; the daemon switched to a fault hold.
    NonFiniteTorque = 1 << 1,
    /// The plant sent a non-finite state, another protocol version, or the wrong joint count.
    BadState = 1 << 2,
    /// Real-time scheduling (SCHED_FIFO, mlockall or affinity) was refused; running without.
    RtUnavailable = 1 << 3,
    /// The recorder stopped on an I/O error; control continues.
    RecorderError = 1 << 4,
    /// The recorder ring overflowed at least once (cycle records were dropped).
    RecorderDrops = 1 << 5,
    /// A warning flag, not a fault: the configuration sets a safety limit beyond the robot's
    /// own (`[guard] allow_beyond_robot_limits = true` with a `guard.tau_max` above the
    /// model's); raised for the daemon's lifetime and logged at start.
    SafetyOverride = 1 << 10,
    /// A warning flag, not a fault: the loop runs SCHED_FIFO with its memory locked, but a
    /// lesser part of the real-time set-up is missing: the CPU idle-latency request
    /// (`/dev/cpu_dma_latency`, `rt.cpu_dma_latency_us`) or the pinning to `rt.cpu`. The
    /// daemon logs which at start; wake-ups are slower than the machine allows.
    RtDegraded = 1 << 11,
    /// The measured end-effector wrench exceeded `[guard] wrench_max` (force or moment): the
    /// loop is in the compliant stop (gravity compensation and joint damping, no stiffness)
    /// until `armctl resume` with the wrench back under the release level.
    WrenchLimit = 1 << 12,
}

impl Fault {
    pub const ALL: [Fault; 9] = [
        Fault::PlantLost,
        Fault::NonFiniteTorque,
        Fault::BadState,
        Fault::RtUnavailable,
        Fault::RecorderError,
        Fault::RecorderDrops,
        Fault::SafetyOverride,
        Fault::RtDegraded,
        Fault::WrenchLimit,
    ];

    /// snake_case name, as printed by `armctl status`.
    pub fn name(self) -> &'static str {
        match self {
            Fault::PlantLost => "plant_lost",
            Fault::NonFiniteTorque => "nonfinite_torque",
            Fault::BadState => "bad_state",
            Fault::RtUnavailable => "rt_unavailable",
            Fault::RecorderError => "recorder_error",
            Fault::RecorderDrops => "recorder_drops",
            Fault::SafetyOverride => "safety_override",
            Fault::RtDegraded => "rt_degraded",
            Fault::WrenchLimit => "wrench_limit",
        }
    }

    pub fn bit(self) -> u32 {
        self as u32
    }
}

/// A set of [`Fault`]s as a bitset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Faults(pub u32);

impl Faults {
    pub fn contains(self, f: Fault) -> bool {
        self.0 & f.bit() != 0
    }
    pub fn insert(&mut self, f: Fault) {
        self.0 |= f.bit();
    }
    pub fn remove(&mut self, f: Fault) {
        self.0 &= !f.bit();
    }
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
    /// Names of the faults present, in bit order.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Fault::ALL
            .into_iter()
            .filter(move |f| self.contains(*f))
            .map(Fault::name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_bits() {
        let mut f = Faults::default();
        f.insert(Fault::PlantLost);
        f.insert(Fault::RecorderError);
        assert_eq!(
            f.names().collect::<Vec<_>>(),
            ["plant_lost", "recorder_error"]
        );
        f.remove(Fault::PlantLost);
        assert!(!f.contains(Fault::PlantLost));
    }
}
