//! Robot definition files (TOML).
//!
//! The format is the one of `core/data/puma560.toml`: a `name`, a `gravity` vector, one
//! `[[link]]` table per joint with standard-DH parameters (`a`, `d`, `alpha`, `offset`),
//! inertial parameters (`m`, `r`, `I` = `[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` about the centre of
//! mass in the link frame), drive parameters (`Jm`, `G`, `B`, `Tc`) and position limits
//! `qlim`; an optional `[limits]` table with per-joint `qd_max`, `qdd_max`, `tau_max`; an
//! optional `task_space` (`"spatial"`, `"planar"`, `"planar_xy"`); and `[configurations]`.

use super::chain::{Dh, Drive, Inertial, Joint, SerialChain};
use super::{JVec, JointLimits, TaskSpace};
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::BTreeMap;

/// Why a robot file could not be turned into a model.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum RobotFileError {
    #[error("robot file: {0}")]
    Parse(String),
    #[error("robot file '{name}': has {found} links, this model needs {expected}")]
    JointCount {
        name: String,
        expected: usize,
        found: usize,
    },
    #[error("robot file '{name}': [limits] {field} has {found} values, expected {expected}")]
    LimitCount {
        name: String,
        field: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("robot file '{name}': link {link}: {what}")]
    Invalid {
        name: String,
        link: usize,
        what: String,
    },
    #[error("robot file: unknown task_space '{0}' (expected spatial, planar or planar_xy)")]
    TaskSpace(String),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkEntry {
    pub a: f64,
    pub d: f64,
    pub alpha: f64,
    #[serde(default)]
    pub offset: f64,
    #[serde(default)]
    pub m: f64,
    #[serde(default)]
    pub r: [f64; 3],
    #[serde(rename = "I", default)]
    pub inertia: [f64; 6],
    #[serde(rename = "Jm", default)]
    pub jm: f64,
    #[serde(rename = "G", default = "one")]
    pub g: f64,
    #[serde(rename = "B", default)]
    pub b: f64,
    #[serde(rename = "Tc", default)]
    pub tc: [f64; 2],
    pub qlim: Option<[f64; 2]>,
}

fn one() -> f64 {
    1.0
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsEntry {
    pub qd_max: Option<Vec<f64>>,
    pub qdd_max: Option<Vec<f64>>,
    pub tau_max: Option<Vec<f64>>,
}

/// A parsed robot file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub name: String,
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    pub task_space: Option<String>,
    #[serde(rename = "link")]
    pub links: Vec<LinkEntry>,
    #[serde(default)]
    pub limits: LimitsEntry,
    #[serde(default)]
    pub configurations: BTreeMap<String, Vec<f64>>,
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl RobotFile {
    pub fn from_toml_str(text: &str) -> Result<Self, RobotFileError> {
        toml::from_str(text).map_err(|e| RobotFileError::Parse(e.message().to_string()))
    }

    /// Number of joints described.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// A named configuration (`qz`, `qr`, ...), if present with the right length.
    pub fn configuration<const N: usize>(&self, name: &str) -> Option<JVec<N>> {
        let v = self.configurations.get(name)?;
        (v.len() == N).then(|| JVec::<N>::from_column_slice(v))
    }

    /// Build the chain (all joints revolute standard-DH).
    pub fn to_chain<const N: usize>(&self) -> Result<SerialChain<N>, RobotFileError> {
        if self.links.len() != N {
            return Err(RobotFileError::JointCount {
                name: self.name.clone(),
                expected: N,
                found: self.links.len(),
            });
        }
        let mut limits = JointLimits::<N>::unlimited();
        let joints: [Joint; N] = std::array::from_fn(|i| {
            let l = &self.links[i];
            Joint::revolute_dh(
                Dh {
                    a: l.a,
                    d: l.d,
                    alpha: l.alpha,
                    offset: l.offset,
                },
                Inertial::from_parts(l.m, l.r, l.inertia),
                Drive {
                    jm: l.jm,
                    g: l.g,
                    b: l.b,
                    tc: l.tc,
                },
            )
        });
        for (i, l) in self.links.iter().enumerate() {
            let finite = [l.a, l.d, l.alpha, l.offset, l.m, l.jm, l.g, l.b]
                .iter()
                .chain(l.r.iter())
                .chain(l.inertia.iter())
                .chain(l.tc.iter())
                .all(|x| x.is_finite());
            if !finite {
                return Err(self.invalid(i, "non-finite parameter"));
            }
            if l.m < 0.0 {
                return Err(self.invalid(i, "negative mass"));
            }
            if let Some([lo, hi]) = l.qlim {
                if lo.is_nan() || hi.is_nan() || lo >= hi {
                    return Err(self.invalid(i, "qlim must be [low, high] with low < high"));
                }
                limits.q_min[i] = lo;
                limits.q_max[i] = hi;
            }
        }
        for (field, values, target) in [
            ("qd_max", &self.limits.qd_max, &mut limits.qd_max),
            ("qdd_max", &self.limits.qdd_max, &mut limits.qdd_max),
            ("tau_max", &self.limits.tau_max, &mut limits.tau_max),
        ] {
            if let Some(v) = values {
                if v.len() != N {
                    return Err(RobotFileError::LimitCount {
                        name: self.name.clone(),
                        field,
                        expected: N,
                        found: v.len(),
                    });
                }
                if let Some(i) = v.iter().position(|x| x.is_nan() || *x <= 0.0) {
                    return Err(self.invalid(i, &format!("[limits] {field} must be positive")));
                }
                target.copy_from_slice(v);
            }
        }
        let task_space = match self.task_space.as_deref() {
            None | Some("spatial") => TaskSpace::Spatial,
            Some("planar") => TaskSpace::Planar { orientation: true },
            Some("planar_xy") => TaskSpace::Planar { orientation: false },
            Some(other) => return Err(RobotFileError::TaskSpace(other.to_string())),
        };
        Ok(
            SerialChain::new(self.name.clone(), joints, Vector3::from(self.gravity))
                .with_limits(limits)
                .with_task_space(task_space),
        )
    }

    fn invalid(&self, link: usize, what: &str) -> RobotFileError {
        RobotFileError::Invalid {
            name: self.name.clone(),
            link,
            what: what.to_string(),
        }
    }
}
