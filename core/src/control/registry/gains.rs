//! The built-in default gains of each robot, so that every built-in robot runs without a
//! configuration file.

/// Default gains of the built-in controllers for one robot, per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotGains {
    /// `hold` position gain, N m/rad.
    pub hold_kp: &'static [f64],
    /// `hold` damping, N m s/rad.
    pub hold_kd: &'static [f64],
    /// `joint` (computed torque) gain on the position error, 1/s^2.
    pub joint_kp: &'static [f64],
    /// `joint` gain on the velocity error, 1/s.
    pub joint_kv: &'static [f64],
}

/// The built-in default gains of robot `robot` (a registry name), if it has any.
///
/// - `puma560`: `hold` as before (about 10-20 rad/s against the diagonal of M at Corke's
///   `qn`), `joint` the paper's KPq and KVq (Tan, Xi & Wang 2004, Section 5).
/// - `elbow2`, `ddarm`: `hold` from the diagonal of the mass matrix at the default pose,
///   `kp = M_ii w^2`, `kd = 2 zeta w M_ii` with w = 15 rad/s, zeta = 0.7, rounded to two
///   digits; `joint` kp = 400 1/s^2, kv = 40 1/s (w = 20 rad/s, critically damped).
/// - `hyriso`: its inertia is strongly coupled (M's smallest eigenvalue is 1.5e-5 kg m^2
///   at q = 0, the largest of M^-1 6.8e4), and a joint PD held over a 1 ms period is stable
///   only while `kd * T * lambda_max(M^-1) < 2`: the diagonal rule above diverges. `hold`
///   uses uniform kd = 0.014 N m s/rad (0.95 of that bound) and kp = 5 N m/rad; it holds the
///   pose but damps the light distal modes slowly (docs/runtime.md). `joint` (computed
///   torque, which multiplies by M) uses kp = 400, kv = 40 like the planar arms.
pub fn default_gains(robot: &str) -> Option<RobotGains> {
    match robot {
        "puma560" => Some(RobotGains {
            hold_kp: &[400.0, 600.0, 400.0, 40.0, 40.0, 40.0],
            hold_kd: &[40.0, 60.0, 40.0, 4.0, 4.0, 4.0],
            joint_kp: &[2400.0, 2400.0, 2400.0, 1100.0, 1100.0, 1100.0],
            joint_kv: &[50.2, 50.5, 50.1, 36.0, 36.0, 36.0],
        }),
        // M at q = 0: diag(24.25, 3.5) kg m^2.
        "elbow2" => Some(RobotGains {
            hold_kp: &[5500.0, 790.0],
            hold_kd: &[510.0, 74.0],
            joint_kp: &[400.0, 400.0],
            joint_kv: &[40.0, 40.0],
        }),
        // M at q = 0: diag(1.878, 0.1967) kg m^2.
        "ddarm" => Some(RobotGains {
            hold_kp: &[420.0, 44.0],
            hold_kd: &[39.0, 4.1],
            joint_kp: &[400.0, 400.0],
            joint_kv: &[40.0, 40.0],
        }),
        "hyriso" => Some(RobotGains {
            hold_kp: &[5.0; 6],
            hold_kd: &[0.014; 6],
            joint_kp: &[400.0; 6],
            joint_kv: &[40.0; 6],
        }),
        _ => None,
    }
}
