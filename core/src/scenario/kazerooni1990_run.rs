//! The offline closed loop of the Kazerooni (1990) wall experiment on `ddarm` (spec §3.2):
//! the direct-drive arm, a stiff frictionless wall at `x = wall_x` (normal −x, free space
//! `x < wall_x`), the compliance controller of [`crate::control::kazerooni1990`] and the
//! approach-and-slide command r(t):
//!
//! 1. `t ∈ [0, 1] s`: (wall_x − 0.03, −0.15) → (wall_x + depth, −0.15) (quintic: "r extends a
//!    small distance beyond the solid environment");
//! 2. `t ∈ [1, 4] s`: (wall_x + depth, −0.15) → (wall_x + depth, +0.15) (slide while pressed);
//! 3. hold to the end (5 s).
//!
//! Start at rest at kin⁻¹ of r(0) on the elbow branch q2 > 0. Also recorded: the bound (14)
//! along the commanded path (σmin, σmax of J Kp⁻¹ Jᵀ at kin⁻¹(r(t)) every 10 ms).

use crate::control::kazerooni1990::{Compliance, ComplianceError, ComplianceParams};
use crate::control::{ControlInput, Reference, TaskReference};
use crate::model::{
    cartesian_compliance, compliance_rows, ddarm, path_compliance_bound, GainInverse, JVec,
    PathBound, RobotModel, SerialChain,
};
use crate::scenario::closed_loop::{
    run_closed_loop, velocity_divergence, Cycle, LoopHooks, LoopSettings,
};
use crate::scenario::path::quintic;
use crate::scenario::soltanpour2009_run::planar_ik;
use crate::sim::{FreeSpace, PlantState, Wall, WallContact};
use crate::trajectory::PlanarWaypoint;
use nalgebra::{Isometry3, Translation3, Vector2, Vector3, Vector6};

/// Where the approach starts in front of the wall, m.
pub const APPROACH_OFFSET_M: f64 = 0.03;
/// The slide's ends along y, m.
pub const SLIDE_Y: [f64; 2] = [-0.15, 0.15];
/// Segment ends, s: approach [0, 1], slide [1, 4], hold after.
pub const APPROACH_END_S: f64 = 1.0;
pub const SLIDE_END_S: f64 = 4.0;

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct WallSetup {
    pub params: ComplianceParams,
    /// Wall surface x, m; stiffness N/m; damping N s/m.
    pub wall_x: f64,
    pub wall_stiffness: f64,
    pub wall_damping: f64,
    /// How far r goes beyond the wall, m.
    pub depth: f64,
    pub duration: f64,
    /// No wall (free-space tracking of the same r, claim K8).
    pub free_space: bool,
    pub dt: f64,
    pub substeps: usize,
}

impl WallSetup {
    /// The spec's reproduction (§3.2) with `h0` (m/N).
    pub fn spec(h0: f64) -> Self {
        Self {
            params: ComplianceParams {
                h0,
                ..ComplianceParams::default()
            },
            wall_x: 0.65,
            wall_stiffness: 1e6,
            wall_damping: 0.0,
            depth: 0.01,
            duration: 5.0,
            free_space: false,
            dt: 1e-3,
            substeps: 4,
        }
    }

    /// The wall (normal −x).
    pub fn wall(&self) -> Wall {
        Wall {
            point: Vector3::new(self.wall_x, 0.0, 0.0),
            normal: Vector3::new(-1.0, 0.0, 0.0),
            stiffness: self.wall_stiffness,
            damping: self.wall_damping,
        }
    }

    /// Commanded position, velocity, acceleration at `t`, m, m/s, m/s².
    pub fn command(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let x0 = self.wall_x - APPROACH_OFFSET_M;
        let x1 = self.wall_x + self.depth;
        let (sx, dsx, ddsx) = quintic(t, 0.0, APPROACH_END_S);
        let (sy, dsy, ddsy) = quintic(t, APPROACH_END_S, SLIDE_END_S);
        let (dx, dy) = (x1 - x0, SLIDE_Y[1] - SLIDE_Y[0]);
        (
            Vector2::new(x0 + dx * sx, SLIDE_Y[0] + dy * sy),
            Vector2::new(dx * dsx, dy * dsy),
            Vector2::new(dx * ddsx, dy * ddsy),
        )
    }

    /// The commanded path r as planar waypoints (`t,x,y` with velocity and acceleration)
    /// every `every` s from 0 to the end: what a client submits to the daemon for this run.
    pub fn planar_waypoints(&self, every: f64) -> Vec<PlanarWaypoint> {
        let n = (self.duration / every).round().max(1.0) as usize;
        (0..=n)
            .map(|k| {
                let t = (k as f64 * every).min(self.duration);
                let (x, v, a) = self.command(t);
                PlanarWaypoint {
                    t,
                    position: [x[0], x[1]],
                    velocity: Some([v[0], v[1]]),
                    acceleration: Some([a[0], a[1]]),
                }
            })
            .collect()
    }

    /// Start posture: kin⁻¹ of r(0) on the elbow branch q2 > 0 (from `ready`).
    pub fn q0(&self, model: &SerialChain<2>) -> JVec<2> {
        let (x, _, _) = self.command(0.0);
        planar_ik(
            model,
            &x,
            JVec::<2>::new(-std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_2),
        )
    }
}

/// The recorded series (one entry per control cycle).
#[derive(Clone, Debug, Default)]
pub struct WallRun {
    pub t: Vec<f64>,
    /// Commanded r and actual end-effector positions, m.
    pub r: Vec<Vector2<f64>>,
    pub x: Vec<Vector2<f64>>,
    /// Normal contact force (the sensor's wrench along the wall normal), N.
    pub force_normal: Vec<f64>,
    /// The controller's online σmin at the measured q and its margin inf σmin / H0.
    pub sigma_min_measured: Vec<f64>,
    pub margin: Vec<f64>,
    pub tau: Vec<[f64; 2]>,
    pub qd: Vec<[f64; 2]>,
    pub abort_reason: Option<String>,
    pub torque_limits: [f64; 2],
    /// Final state.
    pub q_end: JVec<2>,
    /// The bound (14) along the commanded path: sample times, σmin and σmax of J Kp⁻¹ Jᵀ at
    /// kin⁻¹(r(t)), m/N, and their extremes.
    pub path_t: Vec<f64>,
    pub path_sigma_min: Vec<f64>,
    pub path_sigma_max: Vec<f64>,
    pub bound: Option<PathBound<2>>,
}

fn tip(model: &dyn RobotModel<2>, q: &JVec<2>) -> Vector2<f64> {
    model.fk(q).translation.vector.xy()
}

struct Hooks<'a> {
    setup: &'a WallSetup,
    plant: &'a SerialChain<2>,
    run: WallRun,
}

impl LoopHooks<2, Compliance<2>> for Hooks<'_> {
    fn input(&mut self, input: &mut ControlInput<2>, _: &PlantState<2>) {
        let (x, v, a) = self.setup.command(input.t);
        let r = Reference::Task(TaskReference {
            pose: Isometry3::from_parts(Translation3::new(x.x, x.y, 0.0), Default::default()),
            twist: Vector6::new(v.x, v.y, 0.0, 0.0, 0.0, 0.0),
            accel: Vector6::new(a.x, a.y, 0.0, 0.0, 0.0, 0.0),
        });
        input.reference = r;
        input.goal = r;
    }

    fn record(&mut self, _: &Compliance<2>, c: &Cycle<2>) {
        let run = &mut self.run;
        let (r, _, _) = self.setup.command(c.t);
        run.t.push(c.t);
        run.r.push(r);
        run.x.push(tip(self.plant, &c.state.q));
        let d = &c.output.diagnostics.extra;
        run.force_normal.push(d[0]);
        run.sigma_min_measured.push(d[2]);
        run.margin.push(d[4]);
        run.tau.push([c.output.tau[0], c.output.tau[1]]);
        run.qd.push([c.state.qd[0], c.state.qd[1]]);
    }

    fn check(&mut self, c: &Cycle<2>) -> Option<String> {
        velocity_divergence(c.state, self.plant.limits(), 4.0, c.t)
    }
}

/// σmin, σmax of J Kp⁻¹ Jᵀ along the commanded path, m/N, sampled at `t` (s), and the bound.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandedPathBound {
    pub t: Vec<f64>,
    pub sigma_min: Vec<f64>,
    pub sigma_max: Vec<f64>,
    pub bound: PathBound<2>,
}

/// The bound along the commanded path: kin⁻¹(r(t)) every 10 ms (warm-started, same branch).
pub fn commanded_path_bound(
    setup: &WallSetup,
    model: &SerialChain<2>,
) -> Result<CommandedPathBound, ComplianceError> {
    let kp = setup.params.kp::<2>()?;
    let rows = compliance_rows(model)?;
    let inv = GainInverse::diagonal(&kp)?;
    let mut q = setup.q0(model);
    let n = (setup.duration / 0.01).round() as usize;
    let (mut ts, mut qs) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    for k in 0..=n {
        let t = k as f64 * 0.01;
        q = planar_ik(model, &setup.command(t).0, q);
        ts.push(t);
        qs.push(q);
    }
    let (mut smin, mut smax) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    for q in &qs {
        let c = cartesian_compliance(model, &rows, &inv, q);
        smin.push(c.sigma_min());
        smax.push(c.sigma_max());
    }
    let bound = path_compliance_bound(model, &kp, qs)?;
    Ok(CommandedPathBound {
        t: ts,
        sigma_min: smin,
        sigma_max: smax,
        bound,
    })
}

/// Run the wall experiment for `setup`.
pub fn run_wall(setup: &WallSetup) -> Result<WallRun, ComplianceError> {
    let plant = ddarm();
    let mut controller = Compliance::<2>::new(&setup.params, &plant, setup.dt)?;
    let cycles = (setup.duration / setup.dt).round() as usize;
    let q0 = setup.q0(&plant);
    let path = commanded_path_bound(setup, &plant)?;
    let mut hooks = Hooks {
        setup,
        plant: &plant,
        run: WallRun {
            torque_limits: [plant.limits().tau_max[0], plant.limits().tau_max[1]],
            path_t: path.t,
            path_sigma_min: path.sigma_min,
            path_sigma_max: path.sigma_max,
            bound: Some(path.bound),
            ..WallRun::default()
        },
    };
    let settings = LoopSettings {
        dt: setup.dt,
        cycles,
        substeps: setup.substeps.max(1),
    };
    let end = if setup.free_space {
        run_closed_loop(
            &plant,
            &plant,
            &FreeSpace,
            &mut controller,
            &mut hooks,
            q0,
            &settings,
        )
    } else {
        let env = WallContact(setup.wall());
        run_closed_loop(
            &plant,
            &plant,
            &env,
            &mut controller,
            &mut hooks,
            q0,
            &settings,
        )
    };
    hooks.run.abort_reason = end.abort_reason;
    hooks.run.q_end = end.state.q;
    Ok(hooks.run)
}

/// The closed-form static contact force against a frictionless wall with the arm at rest at
/// `q` (no gravity torque in the plane): `f_n = depth / (nᵀ J Kp⁻¹ Jᵀ n + H0 + 1/k_w)`, N
/// (claim K9; spec §3.2).
pub fn predicted_static_force(
    setup: &WallSetup,
    model: &SerialChain<2>,
    q: &JVec<2>,
) -> Result<f64, ComplianceError> {
    let kp = setup.params.kp::<2>()?;
    let rows = compliance_rows(model)?;
    let c = cartesian_compliance(model, &rows, &GainInverse::diagonal(&kp)?, q);
    let c_nn = c.along(&JVec::<2>::new(1.0, 0.0));
    Ok(setup.depth / (c_nn + setup.params.h0 + 1.0 / setup.wall_stiffness))
}
