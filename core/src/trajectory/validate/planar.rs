//! Planar task-space trajectories (`t, x, y`): the robot's task space must be the x-y plane
//! without orientation (elbow2, ddarm); every point must lie in the arm's workspace annulus
//! ([`PlanarWorkspace`]), checked before inverse kinematics so that the first point outside is
//! named with its time, position, radius and the bound it breaks. The points are then
//! validated as task-space points in the plane of the end effector (z of the current pose,
//! identity orientation, which a `planar_xy` robot ignores) by [`Validator::validate_task`],
//! with every check that applies to task space.

use super::super::error::TrajectoryError;
use super::super::number::Compact;
use super::super::validated::Trajectory;
use super::super::waypoint::{PlanarWaypoint, TaskWaypoint};
use super::super::workspace::PlanarWorkspace;
use super::Validator;
use crate::model::{JVec, TaskSpace};

/// Identity orientation `(w, x, y, z)`.
const IDENTITY: [f64; 4] = [1.0, 0.0, 0.0, 0.0];

impl<const N: usize> Validator<'_, N> {
    /// Validates planar waypoints (see the module docs).
    pub fn validate_planar(
        &self,
        id: u64,
        pts: &[PlanarWaypoint],
        q_now: &JVec<N>,
    ) -> Result<Trajectory<N>, TrajectoryError> {
        let robot = self.model.name();
        match self.model.task_space() {
            TaskSpace::Planar { orientation: false } => {}
            TaskSpace::Planar { orientation: true } => {
                return Err(TrajectoryError::UnsupportedSpace(format!(
                    "a planar (x, y) trajectory was sent to {robot}, whose task space is the \
                     plane with orientation (x, y, angle about z): send a task trajectory \
                     (t,x,y,z,qw,qx,qy,qz) or a joint one"
                )))
            }
            TaskSpace::Spatial => {
                return Err(TrajectoryError::UnsupportedSpace(format!(
                    "a planar (x, y) trajectory was sent to {robot}, whose task space is the \
                     6-D pose: send a task trajectory (t,x,y,z,qw,qx,qy,qz) or a joint one"
                )))
            }
        }
        if let Some(w) = PlanarWorkspace::of(self.model) {
            // Points with a non-finite coordinate are left to the task checks, which name
            // the coordinate.
            let outside = pts
                .iter()
                .enumerate()
                .find(|(_, p)| p.position.iter().all(|v| v.is_finite()) && !w.contains(p.position));
            if let Some((i, p)) = outside {
                let r = w.radius(p.position);
                let bound = if r > w.outer_radius {
                    format!(
                        "farther than the outer radius {:.3} m",
                        Compact(w.outer_radius)
                    )
                } else {
                    format!(
                        "nearer than the inner radius {:.3} m",
                        Compact(w.inner_radius)
                    )
                };
                return Err(TrajectoryError::Unreachable {
                    point: i,
                    joint: None,
                    reason: format!(
                        "(x, y) = ({:.3}, {:.3}) m at t = {:.3} s is {:.3} m from joint 1's axis \
                         at ({:.3}, {:.3}) m, {bound} of {robot}'s workspace \
                         ({:.3} m <= r <= {:.3} m)",
                        Compact(p.position[0]),
                        Compact(p.position[1]),
                        Compact(p.t),
                        Compact(r),
                        Compact(w.center[0]),
                        Compact(w.center[1]),
                        Compact(w.inner_radius),
                        Compact(w.outer_radius),
                    ),
                });
            }
        }
        let z = self.model.fk(q_now).translation.vector[2];
        let task: Vec<TaskWaypoint> = pts
            .iter()
            .map(|p| TaskWaypoint {
                t: p.t,
                position: [p.position[0], p.position[1], z],
                orientation: IDENTITY,
                velocity: p.velocity.map(|v| [v[0], v[1], 0.0]),
                acceleration: p.acceleration.map(|a| [a[0], a[1], 0.0]),
            })
            .collect();
        self.validate_task(id, &task, q_now)
    }

    /// A 3-D task trajectory (position and orientation) for a robot whose task space is the
    /// x-y plane without orientation is refused: its z and orientation could not be followed.
    pub(super) fn refuse_spatial_on_planar(&self) -> Result<(), TrajectoryError> {
        if self.model.task_space() == (TaskSpace::Planar { orientation: false }) {
            return Err(TrajectoryError::UnsupportedSpace(format!(
                "a 3-D task trajectory (x, y, z, orientation) was sent to {}, whose task space \
                 is the x-y plane: send a planar trajectory (CSV t,x,y or JSON \"space\": \
                 \"planar\") or a joint one",
                self.model.name()
            )));
        }
        Ok(())
    }
}
