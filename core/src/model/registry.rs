//! Robots by name, and a way to run code that is generic over the joint count on any of
//! them.
//!
//! [`AnyRobot`] holds one model per shape (joint count and kind of model), so generic code
//! is instantiated once per shape, not once per robot:
//!
//! ```
//! use armd_core::model::{robot_by_name, RobotModel};
//! use armd_core::with_robot;
//!
//! fn dof<const N: usize>(m: &impl RobotModel<N>) -> usize { N }
//! let robot = robot_by_name("elbow2").unwrap();
//! assert_eq!(with_robot!(&robot, m => dof(m)), 2);
//! ```

use super::{
    ddarm, elbow2, hyriso, puma560, puma560_singular_conditions, Hyriso, HyrisoFile,
    HyrisoFileError, JVec, RobotFile, RobotFileError, RobotModel, SerialChain,
};

/// One built-in robot: its name, its model, and its documented default pose (if it has one).
struct Registered {
    name: &'static str,
    build: fn() -> AnyRobot,
    default_pose: Option<&'static [f64]>,
}

/// The built-in robots, in the order listed in errors and help texts.
const REGISTRY: [Registered; 4] = [
    Registered {
        name: "puma560",
        build: || AnyRobot::Serial6(puma560()),
        default_pose: Some(&PUMA560_DEFAULT_POSE),
    },
    Registered {
        name: "elbow2",
        build: || AnyRobot::Serial2(elbow2()),
        default_pose: None,
    },
    Registered {
        name: "ddarm",
        build: || AnyRobot::Serial2(ddarm()),
        default_pose: None,
    },
    Registered {
        name: "hyriso",
        build: || AnyRobot::Hyriso(Box::new(hyriso())),
        default_pose: None,
    },
];

/// Every name [`robot_by_name`] accepts, in the order listed in errors and help texts.
pub const ROBOT_NAMES: [&str; REGISTRY.len()] = {
    let mut names = [""; REGISTRY.len()];
    let mut i = 0;
    while i < REGISTRY.len() {
        names[i] = REGISTRY[i].name;
        i += 1;
    }
    names
};

/// A robot name that is not in [`ROBOT_NAMES`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown robot '{name}' (known robots: {})", ROBOT_NAMES.join(", "))]
pub struct UnknownRobotError {
    pub name: String,
}

/// Why [`AnyRobot::from_toml_str`] failed.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum AnyRobotFileError {
    #[error(transparent)]
    File(#[from] RobotFileError),
    #[error(transparent)]
    Hybrid(#[from] HyrisoFileError),
    #[error("robot file '{name}': {links} links; supported serial chains have 2 or 6 links")]
    UnsupportedJointCount { name: String, links: usize },
}

/// One robot model of any supported shape.
// Built once at start-up and matched once per call: the size difference between variants
// costs nothing, while boxing the chains would put the hot-path model behind a pointer.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyRobot {
    /// Two-joint serial chains (elbow2, ddarm, planar two-link robot files).
    Serial2(SerialChain<2>),
    /// Six-joint serial chains (puma560, six-link robot files).
    Serial6(SerialChain<6>),
    /// The 2R2S hybrid rigid-soft robot (6 configuration variables).
    Hyriso(Box<Hyriso>),
}

/// The model registered under `name`.
pub fn robot_by_name(name: &str) -> Result<AnyRobot, UnknownRobotError> {
    REGISTRY
        .iter()
        .find(|r| r.name == name)
        .map(|r| (r.build)())
        .ok_or_else(|| UnknownRobotError {
            name: name.to_string(),
        })
}

/// Code generic over the joint count, run by [`AnyRobot::visit`].
pub trait RobotVisitor {
    type Output;
    fn visit<const N: usize>(self, model: &dyn RobotModel<N>) -> Self::Output;
}

/// Code generic over the joint count that takes the model, run by [`AnyRobot::into_visit`]
/// (a process that keeps the model for its lifetime: the plant, the daemon).
pub trait OwnedRobotVisitor {
    type Output;
    fn visit_owned<const N: usize>(self, model: Box<dyn RobotModel<N>>) -> Self::Output;
}

/// The PUMA 560's default pose: Corke's nominal configuration `qn` = [0, pi/4, -pi, 0, pi/4,
/// 0] (arm bent, wrist bent: away from the boundary, interior and wrist singularities).
pub const PUMA560_DEFAULT_POSE: [f64; 6] = [
    0.0,
    std::f64::consts::FRAC_PI_4,
    -std::f64::consts::PI,
    0.0,
    std::f64::consts::FRAC_PI_4,
    0.0,
];

/// The pose a robot starts in when none is configured: its documented default pose in the
/// registry (the PUMA 560's `qn`), or, for robots without one, zero moved inside the joint
/// limits.
pub fn default_pose<const N: usize>(model: &dyn RobotModel<N>) -> JVec<N> {
    let documented = REGISTRY
        .iter()
        .find(|r| r.name == model.name())
        .and_then(|r| r.default_pose)
        .and_then(joint_vector::<N>);
    documented.unwrap_or_else(|| {
        let l = model.limits();
        JVec::<N>::from_fn(|i, _| 0.0f64.clamp(l.q_min[i], l.q_max[i]))
    })
}

impl AnyRobot {
    /// A robot from a robot file: a serial chain in the format of `core/data/puma560.toml`
    /// (2 or 6 revolute DH links; a six-link file named `puma560` gets the PUMA's singular
    /// conditions), or a hybrid rigid-soft robot in the format of `core/data/hyriso.toml`
    /// (recognised by its top-level `kind` key).
    pub fn from_toml_str(text: &str) -> Result<AnyRobot, AnyRobotFileError> {
        // Text that is no TOML table is no hybrid file: the serial-chain parser below reports
        // the syntax error with its position.
        let has_kind = text
            .parse::<toml::Table>()
            .map(|t| t.contains_key("kind"))
            .unwrap_or(false);
        if has_kind {
            let file = HyrisoFile::from_toml_str(text)?;
            return Ok(AnyRobot::Hyriso(Box::new(file.to_robot())));
        }
        let file = RobotFile::from_toml_str(text)?;
        match file.dof() {
            2 => Ok(AnyRobot::Serial2(file.to_chain::<2>()?)),
            6 => {
                let chain = file.to_chain::<6>()?;
                Ok(AnyRobot::Serial6(if file.name == "puma560" {
                    chain.with_singular_conditions(puma560_singular_conditions)
                } else {
                    chain
                }))
            }
            links => Err(AnyRobotFileError::UnsupportedJointCount {
                name: file.name,
                links,
            }),
        }
    }

    /// Registry name of the robot.
    pub fn name(&self) -> &str {
        crate::with_robot!(self, m => m.name())
    }

    /// Number of configuration variables (joints).
    pub fn dof(&self) -> usize {
        match self {
            AnyRobot::Serial2(_) => 2,
            AnyRobot::Serial6(_) | AnyRobot::Hyriso(_) => 6,
        }
    }

    /// The same robot without armature and friction (and, for hyriso, without the soft
    /// segments' stiffness and damping).
    pub fn to_rigid(&self) -> AnyRobot {
        match self {
            AnyRobot::Serial2(m) => AnyRobot::Serial2(m.to_rigid()),
            AnyRobot::Serial6(m) => AnyRobot::Serial6(m.to_rigid()),
            AnyRobot::Hyriso(m) => AnyRobot::Hyriso(Box::new(m.to_rigid())),
        }
    }

    /// Run generic code on the model.
    pub fn visit<V: RobotVisitor>(&self, visitor: V) -> V::Output {
        match self {
            AnyRobot::Serial2(m) => visitor.visit::<2>(m),
            AnyRobot::Serial6(m) => visitor.visit::<6>(m),
            AnyRobot::Hyriso(m) => visitor.visit::<6>(m.as_ref()),
        }
    }

    /// Run generic code that takes the model (boxed: the one place where the shape becomes a
    /// trait object).
    pub fn into_visit<V: OwnedRobotVisitor>(self, visitor: V) -> V::Output {
        match self {
            AnyRobot::Serial2(m) => visitor.visit_owned::<2>(Box::new(m)),
            AnyRobot::Serial6(m) => visitor.visit_owned::<6>(Box::new(m)),
            AnyRobot::Hyriso(m) => visitor.visit_owned::<6>(m),
        }
    }
}

/// `with_robot!(robot_ref, m => expr)`: evaluate `expr` with `m` bound to the concrete model
/// inside an `&AnyRobot` (a `&SerialChain<N>` or `&Hyriso`, both `RobotModel<N>`). `expr` is
/// compiled once per shape, so it may call functions generic over `const N: usize`.
#[macro_export]
macro_rules! with_robot {
    ($robot:expr, $m:ident => $body:expr) => {
        match $robot {
            $crate::model::AnyRobot::Serial2($m) => $body,
            $crate::model::AnyRobot::Serial6($m) => $body,
            $crate::model::AnyRobot::Hyriso(boxed) => {
                let $m: &$crate::model::Hyriso = &**boxed;
                $body
            }
        }
    };
}

/// Parse-free helper for callers holding a slice: the joint vector of a robot with `N`
/// joints, or `None` when the slice has the wrong length.
pub fn joint_vector<const N: usize>(values: &[f64]) -> Option<JVec<N>> {
    (values.len() == N).then(|| JVec::<N>::from_column_slice(values))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Pose;
    impl RobotVisitor for Pose {
        type Output = Vec<f64>;
        fn visit<const N: usize>(self, model: &dyn RobotModel<N>) -> Vec<f64> {
            default_pose(model).as_slice().to_vec()
        }
    }

    #[test]
    fn default_poses_are_the_documented_ones_or_zero_inside_the_limits() {
        let puma = robot_by_name("puma560").unwrap();
        assert_eq!(puma.visit(Pose), PUMA560_DEFAULT_POSE);
        for name in ["elbow2", "ddarm", "hyriso"] {
            let robot = robot_by_name(name).unwrap();
            let q = robot.visit(Pose);
            assert_eq!(q.len(), robot.dof(), "{name}");
            assert!(q.iter().all(|v| *v == 0.0), "{name}: {q:?}");
        }
    }

    struct Dof;
    impl OwnedRobotVisitor for Dof {
        type Output = (usize, String);
        fn visit_owned<const N: usize>(self, model: Box<dyn RobotModel<N>>) -> (usize, String) {
            (N, model.name().to_owned())
        }
    }

    #[test]
    fn an_owned_visit_hands_over_the_model_of_each_shape() {
        for name in ROBOT_NAMES {
            let robot = robot_by_name(name).unwrap();
            let dof = robot.dof();
            assert_eq!(robot.into_visit(Dof), (dof, name.to_owned()));
        }
    }
}
