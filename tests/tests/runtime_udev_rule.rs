//! The shipped udev rule grants the CPU idle-latency device to the group the units run as.
//! (`udevadm verify` is not available with this machine's systemd 252; the rule's syntax is
//! checked here as udev reads it: comma-separated `KEY=="match"` / `KEY="assignment"` pairs.)

use std::collections::BTreeMap;

const RULE: &str = include_str!("../../systemd/99-armd-cpu-dma-latency.rules");
const DAEMON_UNIT: &str = include_str!("../../systemd/armd.service");
const PLANT_UNIT: &str = include_str!("../../systemd/armd-plant.service");

/// The rule's (key, operator) -> value pairs.
fn pairs(line: &str) -> BTreeMap<(String, String), String> {
    let mut out = BTreeMap::new();
    for item in line.split(',') {
        let item = item.trim();
        let (op_at, op) = ["==", "!=", "+=", ":=", "="]
            .iter()
            .filter_map(|op| item.find(op).map(|i| (i, *op)))
            .min_by_key(|(i, op)| (*i, usize::MAX - op.len()))
            .unwrap_or_else(|| panic!("no operator in {item:?}"));
        let key = item[..op_at].trim().to_owned();
        let value = item[op_at + op.len()..].trim();
        assert!(
            value.len() >= 2 && value.starts_with('"') && value.ends_with('"'),
            "value of {key} not quoted: {value:?}"
        );
        assert!(
            key.chars().all(|c| c.is_ascii_uppercase() || c == '_'),
            "bad key {key:?}"
        );
        out.insert((key, op.to_owned()), value[1..value.len() - 1].to_owned());
    }
    out
}

#[test]
fn the_rule_gives_the_device_to_group_armd_mode_0660() {
    let lines: Vec<&str> = RULE
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .collect();
    assert_eq!(lines.len(), 1, "one rule: {lines:?}");
    let p = pairs(lines[0]);
    let get = |k: &str, op: &str| p.get(&(k.to_owned(), op.to_owned())).map(String::as_str);
    assert_eq!(get("KERNEL", "=="), Some("cpu_dma_latency"));
    assert_eq!(get("SUBSYSTEM", "=="), Some("misc"));
    assert_eq!(get("GROUP", "="), Some("armd"));
    assert_eq!(get("MODE", "="), Some("0660"));
    // The kernel's name and subsystem for the device match the rule (where it exists).
    if let Ok(link) = std::fs::read_link("/sys/class/misc/cpu_dma_latency/subsystem") {
        assert!(link.ends_with("misc"), "{link:?}");
    }
}

#[test]
fn both_units_run_in_the_group_the_rule_grants() {
    for unit in [DAEMON_UNIT, PLANT_UNIT] {
        assert!(unit.lines().any(|l| l.trim() == "Group=armd"), "{unit}");
        assert!(unit.lines().any(|l| l.trim() == "User=armd"), "{unit}");
        // A private /dev would hide the device from the service.
        assert!(
            !unit.lines().any(|l| l.trim() == "PrivateDevices=yes"),
            "{unit}"
        );
    }
}
