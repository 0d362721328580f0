//! The drawn shape of the planar hybrid rigid-soft robot `hyriso` at one configuration
//! (issue 13 §2, §4: the robot drawn over its tip path, like the review's Fig. 4 and 5), from
//! the model's own forward kinematics.
//!
//! The shape is a polyline from the base: rigid link 1 to joint 2, rigid link 2 to joint 3,
//! then soft segment 3 as its constant-curvature arc to joint 4, soft segment 4 as its arc to
//! the tip. The joints and the arcs' base frames are the augmented chain's own link frames
//! (`RobotModel::frames_to` of `armd_core::model::Hyriso`: frame 0 ends rigid link 1 at joint
//! 2, frame 1 at joint 3, frame 2 is segment 3's base after θ3, frame 6 its tip tangent at
//! joint 4, frame 7 segment 4's base after θ4, frame 11 the tip); a point at arc length
//! fraction `u` of a segment of length L and curvature angle κ is the PCC tip of the sub-arc
//! of length u L and angle u κ (`armd_core::model::tip_position`) in that base
//! frame. So the drawn joints are the model's, and each arc ends exactly where the augmented
//! chain puts the segment's tip (the test checks both).

use armd_core::model::{hyriso_from, tip_position, Hyriso, HyrisoParams, JVec, RobotModel};
use nalgebra::{Isometry3, Point3};

/// Frames of the augmented chain used for the drawing (see the module docs).
const JOINT2: usize = 0;
const JOINT3: usize = 1;
const SEGMENT3_BASE: usize = 2;
const JOINT4: usize = 6;
const SEGMENT4_BASE: usize = 7;
const TIP: usize = 11;

/// One drawn configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarShape {
    /// The body as a polyline from the base to the tip, m (x, y).
    pub polyline: Vec<[f64; 2]>,
    /// Base, joint 2, joint 3, joint 4 and tip, m.
    pub joints: [[f64; 2]; 5],
}

/// Draws `hyriso` shapes: the robot built from `params` (its lengths and link frames).
pub struct HyrisoShape {
    robot: Hyriso,
    soft_length: [f64; 2],
    /// Points per soft segment's arc (besides its base).
    arc_samples: usize,
}

fn xy(f: &Isometry3<f64>, p: [f64; 2]) -> [f64; 2] {
    let w = f * Point3::new(p[0], p[1], 0.0);
    [w.x, w.y]
}

impl HyrisoShape {
    /// The shape of the robot with parameters `params`, each arc drawn with `arc_samples`
    /// straight pieces (at least 1).
    pub fn new(params: &HyrisoParams, arc_samples: usize) -> Self {
        Self {
            robot: hyriso_from(params),
            soft_length: params.soft_length,
            arc_samples: arc_samples.max(1),
        }
    }

    /// The nominal `hyriso` (`core/data/hyriso.toml`, the robot `armd --robot hyriso` runs).
    pub fn nominal() -> Self {
        Self::new(&HyrisoParams::nominal(), 24)
    }

    pub fn robot(&self) -> &Hyriso {
        &self.robot
    }

    /// The shape at `q` = [θ1, θ2, θ3, κ3, θ4, κ4].
    pub fn at(&self, q: &JVec<6>) -> PlanarShape {
        let mut frames = [Isometry3::identity(); 12];
        self.robot.frames_to(q, &mut frames);
        let origin = |k: usize| xy(&frames[k], [0.0, 0.0]);
        let mut polyline = vec![[0.0, 0.0], origin(JOINT2), origin(JOINT3)];
        for (segment, (base, kappa)) in [(SEGMENT3_BASE, q[3]), (SEGMENT4_BASE, q[5])]
            .into_iter()
            .enumerate()
        {
            let length = self.soft_length[segment];
            for i in 1..=self.arc_samples {
                let u = i as f64 / self.arc_samples as f64;
                polyline.push(xy(&frames[base], tip_position(u * length, u * kappa)));
            }
        }
        PlanarShape {
            polyline,
            joints: [
                [0.0, 0.0],
                origin(JOINT2),
                origin(JOINT3),
                origin(JOINT4),
                origin(TIP),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::control::hyriso::control_points;

    fn configurations() -> Vec<JVec<6>> {
        vec![
            // The spec's bent q0, straight soft segments, strong bends of both signs, and a
            // curvature at the series switch of the half-chord map.
            JVec::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]),
            JVec::from([0.3, -0.4, 0.2, 0.0, -0.1, 0.0]),
            JVec::from([1.1, -0.9, -0.6, -2.4, 0.8, 2.9]),
            JVec::from([0.0, 0.0, 0.0, 0.1, 0.0, -0.1]),
        ]
    }

    fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    }

    /// The drawn joints are the model's: joints 2, 3, 4 at the obstacle subtask's control
    /// points (the augmented chain's frames), the tip at the model's FK; each arc ends where
    /// the augmented chain (RPPR) puts the segment's tip, and starts at the previous joint.
    #[test]
    fn the_drawn_joints_and_arc_ends_are_the_models_forward_kinematics() {
        let shape = HyrisoShape::nominal();
        let robot = shape.robot();
        for q in configurations() {
            let s = shape.at(&q);
            let cp = control_points(robot, &q);
            let tip = robot.fk(&q).translation.vector;
            let model = [
                [0.0, 0.0],
                [cp[0].position.x, cp[0].position.y],
                [cp[1].position.x, cp[1].position.y],
                [cp[3].position.x, cp[3].position.y],
                [tip.x, tip.y],
            ];
            for (k, (drawn, m)) in s.joints.iter().zip(&model).enumerate() {
                assert!(
                    dist(*drawn, *m) < 1e-12,
                    "joint {k} at {q:?}: {drawn:?} vs {m:?}"
                );
            }
            // The polyline: base, joint 2, joint 3, then the arcs; the last point of arc 3 is
            // joint 4, the last of arc 4 the tip (PCC closed form vs the RPPR chain).
            let n = 24;
            assert_eq!(s.polyline.len(), 3 + 2 * n);
            for k in 0..3 {
                assert!(dist(s.polyline[k], model[k]) < 1e-12, "{q:?}");
            }
            assert!(dist(s.polyline[2 + n], model[3]) < 1e-12, "{q:?}");
            assert!(dist(s.polyline[2 + 2 * n], model[4]) < 1e-12, "{q:?}");
            // The chord midpoints (control points 2 and 4, where the segments' masses are
            // lumped) halve the arcs' chords.
            let mid = |a: [f64; 2], b: [f64; 2]| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
            let c3 = [cp[2].position.x, cp[2].position.y];
            let c4 = [cp[4].position.x, cp[4].position.y];
            assert!(dist(mid(model[2], model[3]), c3) < 1e-12, "{q:?}");
            assert!(dist(mid(model[3], model[4]), c4) < 1e-12, "{q:?}");
        }
    }

    /// The arcs are the segments (inextensible, constant curvature): the polyline's length
    /// over an arc tends to L, each sample is at the radius L/κ from the arc's centre.
    #[test]
    fn each_arc_has_the_segments_length_and_constant_curvature() {
        let params = HyrisoParams::nominal();
        let shape = HyrisoShape::new(&params, 400);
        let q = JVec::from([1.1, -0.9, -0.6, -2.4, 0.8, 2.9]);
        let s = shape.at(&q);
        let n = 400;
        for (segment, start) in [(0usize, 2usize), (1, 2 + n)] {
            let pts = &s.polyline[start..=start + n];
            let length: f64 = pts.windows(2).map(|w| dist(w[0], w[1])).sum();
            let l = params.soft_length[segment];
            // A chord polygon of n pieces is short of the arc by about L κ² / (24 n²).
            assert!(
                (length - l).abs() < 1e-5 * l,
                "segment {segment}: {length} vs {l}"
            );
            // Three points fix the circle; every sample lies on it.
            let (a, b, c) = (pts[0], pts[n / 2], pts[n]);
            let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
            let sq = |p: [f64; 2]| p[0] * p[0] + p[1] * p[1];
            let ux = (sq(a) * (b[1] - c[1]) + sq(b) * (c[1] - a[1]) + sq(c) * (a[1] - b[1])) / d;
            let uy = (sq(a) * (c[0] - b[0]) + sq(b) * (a[0] - c[0]) + sq(c) * (b[0] - a[0])) / d;
            let radius = l / q[if segment == 0 { 3 } else { 5 }].abs();
            for p in pts {
                assert!(
                    (dist(*p, [ux, uy]) - radius).abs() < 1e-9,
                    "segment {segment}"
                );
            }
        }
    }
}
