//! The `offered_qos_profiles` channel metadata that the MCAP `ros2` profile requires.
//!
//! rosbag2 stores, per channel, the QoS profiles the topic's publishers offered, as a YAML list
//! of rmw QoS structs with the rmw enum values (`history` 3 = unknown and `depth` 0, as rosbag2
//! writes for recorded topics; `reliability` 1 = reliable; `durability` 2 = volatile or 1 =
//! transient local; `liveliness` 1 = automatic; durations infinite =
//! {2147483647 s, 4294967295 ns}). `ros2 bag play` re-publishes each topic with these, and
//! tools that follow the profile (Foxglove's ROS 2 bridge) read a latched topic's last message
//! for late subscribers. Every topic armd records is a stream (volatile); latched (transient
//! local) is for topics published once per file, such as a robot description.

/// Channel metadata key of the `ros2` profile.
pub const OFFERED_QOS_PROFILES: &str = "offered_qos_profiles";

const INFINITE: &str = "    sec: 2147483647\n    nsec: 4294967295\n";

/// The YAML of one offered profile: reliable; transient local when `latched`, else volatile.
pub fn offered_qos_profiles(latched: bool) -> String {
    let durability = if latched { 1 } else { 2 };
    format!(
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  \
         deadline:\n{INFINITE}  lifespan:\n{INFINITE}  liveliness: 1\n  \
         liveliness_lease_duration:\n{INFINITE}  avoid_ros_namespace_conventions: false\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_is_rosbag2s_yaml_with_the_durability_asked_for() {
        let v = offered_qos_profiles(false);
        assert!(v.starts_with("- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n"));
        assert!(v.contains("  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"));
        assert!(v.ends_with("  avoid_ros_namespace_conventions: false\n"));
        assert!(offered_qos_profiles(true).contains("  durability: 1\n"));
    }
}
