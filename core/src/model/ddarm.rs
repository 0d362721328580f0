//! Planar direct-drive arm standing in for the Minnesota direct-drive robot of Kazerooni
//! 1990 (motor 2 locked: two joints in the horizontal plane, peak torques 118 and 58 N m).
//! Lengths and masses are chosen (the paper gives none): see `core/data/ddarm.toml` and
//! docs/models.md.

use super::{RobotFile, SerialChain};

/// The project's ddarm definition.
pub const DDARM_TOML: &str = include_str!("../../data/ddarm.toml");

/// The parsed ddarm robot file (named configurations `zero`, `ready`).
pub fn ddarm_file() -> RobotFile {
    RobotFile::from_toml_str(DDARM_TOML).expect("embedded ddarm.toml is valid")
}

/// The direct-drive arm with rotor inertia and its (small) friction.
pub fn ddarm() -> SerialChain<2> {
    ddarm_file()
        .to_chain::<2>()
        .expect("embedded ddarm.toml is valid")
}
