//! What a recording carries for viewers (issue 18 §2): the robot's URDF on
//! `/robot_description`, its fixed frames on `/tf_static` (both once per file, latched) and
//! every link frame on `/tf`, at a configurable rate.
//!
//! Frames and transforms are those of the URDF ([`crate::model::robot_urdf`]): `world ->
//! base_link` and `link{N} -> tool0` are fixed (`/tf_static`); `/tf` has one transform per
//! joint, `base_link -> link1`, `link1 -> link2`, ..., `link{N-1} -> link{N}`, each the joint's
//! URDF origin times its motion at the recorded joint value ([`crate::model::joint_origins`]),
//! as ROS's `robot_state_publisher` publishes them. Composing the chain from `world` to
//! `tool0` gives the pose `armctl model ROBOT --fk` reports. A hybrid rigid-soft robot is its
//! augmented rigid chain, as in its URDF: `/tf` then carries the augmented coordinates
//! `xi = m(q)` of the recorded configuration (12 joints for `hyriso`).
//!
//! Pure and allocation-free per message once built (the encoder writes into the caller's
//! reused buffer); run on the recorder thread, never on the loop.

use nalgebra::{Isometry3, Vector3};

use super::cdr::CdrWriter;
use super::message::stamp_from_ns;
use super::schema::{MessageType, STRING_TYPE, TF_MESSAGE_TYPE};
use crate::model::{
    joint_motion, joint_origins, robot_by_name, AnyRobot, Hyriso, JVec, JointKind, SerialChain,
    UnknownRobotError,
};

/// A viewer topic of a recording (not per cycle; readers that replay cycles skip them).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewerTopic {
    /// The URDF (`std_msgs/msg/String`), once per file, latched.
    RobotDescription,
    /// The fixed frames (`tf2_msgs/msg/TFMessage`), once per file, latched.
    TfStatic,
    /// Every joint's frame from the recorded q (`tf2_msgs/msg/TFMessage`), at `tf_rate_hz`.
    Tf,
}

impl ViewerTopic {
    pub const ALL: [ViewerTopic; 3] = [
        ViewerTopic::RobotDescription,
        ViewerTopic::TfStatic,
        ViewerTopic::Tf,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ViewerTopic::RobotDescription => "/robot_description",
            ViewerTopic::TfStatic => "/tf_static",
            ViewerTopic::Tf => "/tf",
        }
    }

    pub fn message_type(self) -> MessageType {
        match self {
            ViewerTopic::RobotDescription => STRING_TYPE,
            ViewerTopic::TfStatic | ViewerTopic::Tf => TF_MESSAGE_TYPE,
        }
    }

    /// Published once per file and kept for late subscribers (transient-local QoS).
    pub fn latched(self) -> bool {
        !matches!(self, ViewerTopic::Tf)
    }
}

/// One transform of a TF tree: `parent -> child`.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTransform {
    pub parent: String,
    pub child: String,
    pub transform: Isometry3<f64>,
}

/// One moving joint of the tree: `parent -> child` = `origin * motion(value)`.
#[derive(Clone, Debug)]
struct TfJoint {
    parent: String,
    child: String,
    origin: Isometry3<f64>,
    kind: JointKind,
    axis: Vector3<f64>,
}

/// The robot's URDF and frame tree, built once per recorder.
#[derive(Clone, Debug)]
pub struct ViewerModel {
    urdf: String,
    statics: Vec<FrameTransform>,
    joints: Vec<TfJoint>,
    /// The map from the recorded configuration to the tree's joint values, for hybrid robots.
    hybrid: Option<Box<Hyriso>>,
    /// Joint values of the tree, reused per message.
    values: Vec<f64>,
}

impl ViewerModel {
    /// The viewer model of the registry robot `name` (the daemon's `robot` setting).
    pub fn for_robot_name(name: &str) -> Result<Self, UnknownRobotError> {
        Ok(Self::new(&robot_by_name(name)?))
    }

    pub fn new(robot: &AnyRobot) -> Self {
        let urdf = crate::model::robot_urdf(robot);
        let (statics, joints, hybrid) = match robot {
            AnyRobot::Serial2(c) => {
                let (s, j) = chain_tree(c);
                (s, j, None)
            }
            AnyRobot::Serial6(c) => {
                let (s, j) = chain_tree(c);
                (s, j, None)
            }
            AnyRobot::Hyriso(h) => {
                let (s, j) = chain_tree(h.augmented());
                (s, j, Some(h.clone()))
            }
        };
        let values = vec![0.0; joints.len()];
        Self {
            urdf,
            statics,
            joints,
            hybrid,
            values,
        }
    }

    /// The URDF written on `/robot_description`.
    pub fn urdf(&self) -> &str {
        &self.urdf
    }

    /// The fixed transforms (`/tf_static`).
    pub fn static_transforms(&self) -> &[FrameTransform] {
        &self.statics
    }

    /// Number of transforms in each `/tf` message (the tree's moving joints).
    pub fn moving_joints(&self) -> usize {
        self.joints.len()
    }

    /// The moving transforms at configuration `q` (the recorded joint positions).
    pub fn transforms(&mut self, q: &[f64]) -> Vec<FrameTransform> {
        self.joint_values(q);
        self.joints
            .iter()
            .zip(&self.values)
            .map(|(j, &v)| FrameTransform {
                parent: j.parent.clone(),
                child: j.child.clone(),
                transform: j.origin * joint_motion(j.kind, &j.axis, v),
            })
            .collect()
    }

    /// `/robot_description`: the URDF as `std_msgs/msg/String`.
    pub fn encode_description(&self, buf: &mut Vec<u8>) {
        let mut w = CdrWriter::new(buf);
        w.string(&self.urdf);
    }

    /// `/tf_static` stamped `stamp_ns`.
    pub fn encode_tf_static(&self, stamp_ns: u64, buf: &mut Vec<u8>) {
        let mut w = CdrWriter::new(buf);
        w.u32(self.statics.len() as u32);
        for s in &self.statics {
            write_transform(&mut w, stamp_ns, &s.parent, &s.child, &s.transform);
        }
    }

    /// `/tf` at configuration `q`, stamped `stamp_ns`.
    pub fn encode_tf(&mut self, q: &[f64], stamp_ns: u64, buf: &mut Vec<u8>) {
        self.joint_values(q);
        let mut w = CdrWriter::new(buf);
        w.u32(self.joints.len() as u32);
        for (j, &v) in self.joints.iter().zip(&self.values) {
            let t = j.origin * joint_motion(j.kind, &j.axis, v);
            write_transform(&mut w, stamp_ns, &j.parent, &j.child, &t);
        }
    }

    /// The tree's joint values at configuration `q`: q itself for a serial chain, the
    /// augmented coordinates `m(q)` for a hybrid robot. Missing entries read as 0.
    fn joint_values(&mut self, q: &[f64]) {
        match &self.hybrid {
            None => {
                for (i, v) in self.values.iter_mut().enumerate() {
                    *v = q.get(i).copied().unwrap_or(0.0);
                }
            }
            Some(h) => {
                let q = JVec::<6>::from_fn(|i, _| q.get(i).copied().unwrap_or(0.0));
                let xi = h.augmented_state(&q, &JVec::<6>::zeros()).xi;
                self.values.copy_from_slice(xi.as_slice());
            }
        }
    }
}

/// The fixed and moving transforms of a chain, with the URDF's frame names.
fn chain_tree<const N: usize>(chain: &SerialChain<N>) -> (Vec<FrameTransform>, Vec<TfJoint>) {
    let origins = joint_origins(chain);
    let link = |i: usize| {
        if i == 0 {
            "base_link".to_owned()
        } else {
            format!("link{i}")
        }
    };
    let joints = chain
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| TfJoint {
            parent: link(i),
            child: link(i + 1),
            origin: origins.joints[i],
            kind: j.kind,
            axis: j.axis,
        })
        .collect();
    let statics = vec![
        FrameTransform {
            parent: "world".into(),
            child: "base_link".into(),
            transform: chain.base,
        },
        FrameTransform {
            parent: link(N),
            child: "tool0".into(),
            transform: origins.tool0,
        },
    ];
    (statics, joints)
}

/// One `geometry_msgs/TransformStamped`.
fn write_transform(
    w: &mut CdrWriter<'_>,
    stamp_ns: u64,
    parent: &str,
    child: &str,
    t: &Isometry3<f64>,
) {
    let (sec, nanosec) = stamp_from_ns(stamp_ns);
    w.i32(sec);
    w.u32(nanosec);
    w.string(parent);
    w.string(child);
    let p = &t.translation.vector;
    w.f64(p.x);
    w.f64(p.y);
    w.f64(p.z);
    let r = t.rotation.quaternion();
    w.f64(r.i);
    w.f64(r.j);
    w.f64(r.k);
    w.f64(r.w);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{puma560, RobotModel};

    /// Composes world -> tool0 from the static and moving transforms.
    fn tool0(vm: &mut ViewerModel, q: &[f64]) -> Isometry3<f64> {
        let s = vm.static_transforms().to_vec();
        let mut t = s[0].transform;
        for m in vm.transforms(q) {
            t *= m.transform;
        }
        t * s[1].transform
    }

    #[test]
    fn the_tf_chain_composes_to_the_models_forward_kinematics() {
        let chain = puma560();
        let mut vm = ViewerModel::new(&AnyRobot::Serial6(chain.clone()));
        let q = [0.3, -0.7, 1.1, 0.4, -0.9, 2.0];
        let fk = chain.fk(&JVec::<6>::from_row_slice(&q));
        let t = tool0(&mut vm, &q);
        assert!((t.translation.vector - fk.translation.vector).norm() < 1e-12);
        assert!(t.rotation.angle_to(&fk.rotation) < 1e-12);
        let names: Vec<_> = vm.transforms(&q).into_iter().map(|m| m.child).collect();
        assert_eq!(
            names,
            ["link1", "link2", "link3", "link4", "link5", "link6"]
        );
    }

    #[test]
    fn hyriso_tf_is_its_augmented_chain() {
        let robot = robot_by_name("hyriso").unwrap();
        let mut vm = ViewerModel::new(&robot);
        assert_eq!(vm.moving_joints(), 12);
        let q = [0.2, 0.5, -0.3, 0.1, 0.4, -0.6];
        let AnyRobot::Hyriso(h) = &robot else {
            unreachable!()
        };
        let fk = h.fk(&JVec::<6>::from_row_slice(&q));
        let t = tool0(&mut vm, &q);
        assert!((t.translation.vector - fk.translation.vector).norm() < 1e-12);
    }

    #[test]
    fn tf_encodes_one_transform_per_joint() {
        let mut vm = ViewerModel::for_robot_name("puma560").unwrap();
        let mut buf = Vec::new();
        vm.encode_tf(&[0.0; 6], 1_766_000_000_000_000_001, &mut buf);
        let mut r = crate::record::cdr::CdrReader::new(&buf).unwrap();
        assert_eq!(r.u32("n").unwrap(), 6);
        assert_eq!(r.i32("sec").unwrap(), 1_766_000_000);
        assert_eq!(r.u32("nsec").unwrap(), 1);
        assert_eq!(r.string("frame").unwrap(), "base_link");
        assert_eq!(r.string("child").unwrap(), "link1");
        assert!(ViewerModel::for_robot_name("nope").is_err());
    }
}
