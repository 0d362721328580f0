//! `armctl model <robot> --q ...`: kinematics and dynamics of a robot model at one state.
//!
//! Exit codes (crate::exit_code): 0 on success; 3 on bad input (unknown robot, unreadable
//! robot file, wrong number of values, a non-numeric or non-finite value), with one line on
//! stderr naming the argument (2 stays clap's: a command line that does not parse).

use std::collections::BTreeMap;
use std::process::ExitCode;

use anyhow::Result;
use armd_core::model::{robot_by_name, AnyRobot, RobotModel, RobotVisitor};
use armd_ipc::bounded_read::{read_input_to_string, InputFile};
use clap::Args;

use crate::cli_error::CliError;
use nalgebra::DMatrix;
use serde::Serialize;

#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Robot name (puma560, elbow2, ddarm, hyriso) or a path to a robot file (*.toml).
    pub robot: String,
    /// Joint positions, comma-separated (rad; m for prismatic joints).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "Q1,Q2,...",
        required_unless_present = "bounds"
    )]
    pub q: Option<String>,
    /// Joint velocities, comma-separated (rad/s). Default: zeros.
    #[arg(long, allow_hyphen_values = true, value_name = "QD1,QD2,...")]
    pub qd: Option<String>,
    /// Joint accelerations for inverse dynamics, comma-separated (rad/s^2). Default: zeros.
    #[arg(long, allow_hyphen_values = true, value_name = "QDD1,QDD2,...")]
    pub qdd: Option<String>,
    /// Leave out armature (reflected motor inertia) and friction (for hyriso also the soft
    /// segments' stiffness and damping).
    #[arg(long)]
    pub rigid: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Kazerooni's (1990) stability bound at `--q`: σmin and σmax of J Kp⁻¹ Jᵀ (m/N) for the
    /// torque-level position gain `--kp`; σmin is the largest admissible H0 of a first-order
    /// compliance (planar arms: the task's position rows must be as many as the joints).
    #[arg(long, requires = "kp")]
    pub compliance_bound: bool,
    /// Diagonal position gain Kp, comma-separated (N m/rad), for `--compliance-bound`.
    #[arg(long, value_name = "KP1,KP2,...")]
    pub kp: Option<String>,
    #[command(flatten)]
    pub bounds: super::model_bounds::BoundsArgs,
}

/// Everything `armctl model` prints. Field names are the JSON keys.
#[derive(Debug, Clone, Serialize)]
pub struct ModelReport {
    pub robot: String,
    pub dof: usize,
    pub rigid: bool,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// Base-to-end-effector homogeneous transform, rows.
    pub fk: [[f64; 4]; 4],
    /// Geometric Jacobian in the base frame, 6 rows `[v; omega]` of `dof` columns.
    pub jacobian: Vec<Vec<f64>>,
    /// `Jdot(q, qd) qd`, `[a; alpha]`.
    pub jdot_qd: Vec<f64>,
    pub mass_matrix: Vec<Vec<f64>>,
    pub gravity: Vec<f64>,
    /// `C(q, qd) qd`.
    pub coriolis: Vec<f64>,
    /// Friction (and passive elastic) torque acting on the joints at `(q, qd)`.
    pub friction: Vec<f64>,
    /// `M qdd + C qd + g - friction`.
    pub inverse_dynamics: Vec<f64>,
    /// Named singular-condition values (empty when the robot defines none).
    pub singular: BTreeMap<String, f64>,
    /// Task-space rows of the Jacobian used for `det_jacobian` (indices into `[v; omega]`).
    pub task_rows: Vec<usize>,
    /// `det(J_t)` when the task Jacobian `J_t` is square, otherwise the manipulability
    /// `sqrt(det(J_t J_t^T))` (more joints than task coordinates) or `sqrt(det(J_t^T J_t))`.
    pub det_jacobian: f64,
    /// `"det"` or `"sqrt_det_jjt"` / `"sqrt_det_jtj"`: which of the above `det_jacobian` is.
    pub det_jacobian_kind: &'static str,
    /// With `--compliance-bound`: Kazerooni's bound at `q` (omitted otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compliance_bound: Option<ComplianceBoundReport>,
}

/// σmin, σmax of `J Kp⁻¹ Jᵀ` at one state (m/N).
#[derive(Debug, Clone, Serialize)]
pub struct ComplianceBoundReport {
    /// Kp, N m/rad (diagonal).
    pub kp: Vec<f64>,
    /// Task rows of `J` (indices into `[v; omega]`).
    pub rows: Vec<usize>,
    pub sigma_min_m_per_n: f64,
    pub sigma_max_m_per_n: f64,
    /// The largest σmax(Q) (H0 of a first-order compliance) the sufficient condition (14)
    /// admits at this state: σmin.
    pub max_admissible_h0_m_per_n: f64,
}

/// Bad command-line input: printed as one line, exit code 2.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("{0}")]
    UnknownRobot(String),
    #[error("robot file '{path}': {message}")]
    RobotFile { path: String, message: String },
    /// The robot file was refused before parsing (the message names the path).
    #[error("{0}")]
    Unreadable(String),
    #[error("{arg}: value {index} ('{text}') is not a number")]
    NotANumber {
        arg: &'static str,
        index: usize,
        text: String,
    },
    #[error("{arg}: value {index} ({text}) is not finite")]
    NotFinite {
        arg: &'static str,
        index: usize,
        text: String,
    },
    /// The bound calculator refused its settings or the model (the message says which).
    #[error("{0}")]
    Bounds(String),
    #[error("{arg}: expected {expected} comma-separated values for {robot}, got {found}")]
    Count {
        arg: &'static str,
        robot: String,
        expected: usize,
        found: usize,
    },
}

/// Parse a comma-separated list of finite numbers; `arg` names the option in errors.
pub fn parse_values(arg: &'static str, text: &str) -> Result<Vec<f64>, InputError> {
    text.split(',')
        .enumerate()
        .map(|(i, raw)| {
            let t = raw.trim();
            let v: f64 = t.parse().map_err(|_| InputError::NotANumber {
                arg,
                index: i + 1,
                text: t.to_string(),
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(InputError::NotFinite {
                    arg,
                    index: i + 1,
                    text: t.to_string(),
                })
            }
        })
        .collect()
}

/// Load the robot named (or the robot file at) `robot`.
pub fn load_robot(robot: &str) -> Result<AnyRobot, InputError> {
    if robot.ends_with(".toml") {
        // Bounded: a regular file of at most ROBOT_FILE_MAX_BYTES.
        let text = read_input_to_string(std::path::Path::new(robot), InputFile::RobotModel)
            .map_err(|e| InputError::Unreadable(e.to_string()))?;
        return AnyRobot::from_toml_str(&text).map_err(|e| InputError::RobotFile {
            path: robot.to_string(),
            message: e.to_string(),
        });
    }
    robot_by_name(robot).map_err(|e| InputError::UnknownRobot(e.to_string()))
}

/// Build the report for validated input (the vectors have the robot's length).
pub fn model_report(args: &ModelArgs) -> Result<ModelReport, InputError> {
    let mut robot = load_robot(&args.robot)?;
    if args.rigid {
        robot = robot.to_rigid();
    }
    let dof = robot.dof();
    let vector = |arg: &'static str, text: Option<&str>| -> Result<Vec<f64>, InputError> {
        let values = match text {
            Some(t) => parse_values(arg, t)?,
            None => vec![0.0; dof],
        };
        if values.len() != dof {
            return Err(InputError::Count {
                arg,
                robot: robot.name().to_string(),
                expected: dof,
                found: values.len(),
            });
        }
        Ok(values)
    };
    let q = vector("--q", args.q.as_deref())?;
    let qd = vector("--qd", args.qd.as_deref())?;
    let qdd = vector("--qdd", args.qdd.as_deref())?;
    let kp = match (&args.kp, args.compliance_bound) {
        (Some(text), true) => Some(vector("--kp", Some(text))?),
        _ => None,
    };
    robot.visit(Evaluate {
        q: &q,
        qd: &qd,
        qdd: &qdd,
        kp: kp.as_deref(),
    })
}

struct Evaluate<'a> {
    q: &'a [f64],
    qd: &'a [f64],
    qdd: &'a [f64],
    kp: Option<&'a [f64]>,
}

/// Kazerooni's bound at `q` for the diagonal gain `kp` (values checked finite).
fn compliance_bound_at<const N: usize>(
    m: &dyn RobotModel<N>,
    q: &armd_core::model::JVec<N>,
    kp: &[f64],
) -> Result<ComplianceBoundReport, InputError> {
    use armd_core::model::{cartesian_compliance, compliance_rows, GainInverse, JVec};
    let bad = |e: armd_core::model::ComplianceBoundError| InputError::Bounds(e.to_string());
    let rows = compliance_rows(m).map_err(bad)?;
    let inv = GainInverse::diagonal(&JVec::<N>::from_column_slice(kp)).map_err(bad)?;
    let c = cartesian_compliance(m, &rows, &inv, q);
    Ok(ComplianceBoundReport {
        kp: kp.to_vec(),
        rows: rows.to_vec(),
        sigma_min_m_per_n: c.sigma_min(),
        sigma_max_m_per_n: c.sigma_max(),
        max_admissible_h0_m_per_n: c.sigma_min(),
    })
}

fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|r| (0..C).map(|c| m[(r, c)]).collect())
        .collect()
}

/// `det(J_t)` for a square task Jacobian, otherwise the manipulability measure.
fn task_determinant(jt: &DMatrix<f64>) -> (f64, &'static str) {
    let (r, c) = jt.shape();
    if r == c {
        (jt.determinant(), "det")
    } else if r < c {
        (
            (jt * jt.transpose()).determinant().max(0.0).sqrt(),
            "sqrt_det_jjt",
        )
    } else {
        (
            (jt.transpose() * jt).determinant().max(0.0).sqrt(),
            "sqrt_det_jtj",
        )
    }
}

impl RobotVisitor for Evaluate<'_> {
    type Output = Result<ModelReport, InputError>;

    fn visit<const N: usize>(self, m: &dyn RobotModel<N>) -> Self::Output {
        let q = armd_core::model::JVec::<N>::from_column_slice(self.q);
        let qd = armd_core::model::JVec::<N>::from_column_slice(self.qd);
        let qdd = armd_core::model::JVec::<N>::from_column_slice(self.qdd);
        let pose = m.fk(&q).to_homogeneous();
        let mut fk = [[0.0; 4]; 4];
        for (r, row) in fk.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = pose[(r, c)];
            }
        }
        let jac = m.jacobian(&q);
        let task_rows: Vec<usize> = m.task_space().rows().to_vec();
        let jt = DMatrix::from_fn(task_rows.len(), N, |r, c| jac[(task_rows[r], c)]);
        let (det_jacobian, det_jacobian_kind) = task_determinant(&jt);
        let singular = m
            .singular_conditions(&q)
            .iter()
            .map(|(name, value)| (name.to_string(), value))
            .collect();
        let compliance_bound = match self.kp {
            Some(kp) => Some(compliance_bound_at(m, &q, kp)?),
            None => None,
        };
        Ok(ModelReport {
            robot: m.name().to_string(),
            dof: N,
            rigid: m.rigid(),
            q: self.q.to_vec(),
            qd: self.qd.to_vec(),
            qdd: self.qdd.to_vec(),
            fk,
            jacobian: rows(&jac),
            jdot_qd: m.jdot_qd(&q, &qd).iter().copied().collect(),
            mass_matrix: rows(&m.mass_matrix(&q)),
            gravity: m.gravity(&q).iter().copied().collect(),
            coriolis: m.coriolis(&q, &qd).iter().copied().collect(),
            friction: m.friction(&q, &qd).iter().copied().collect(),
            inverse_dynamics: m
                .inverse_dynamics(&q, &qd, &qdd, None)
                .iter()
                .copied()
                .collect(),
            singular,
            task_rows,
            det_jacobian,
            det_jacobian_kind,
            compliance_bound,
        })
    }
}

fn fmt_row(values: &[f64]) -> String {
    values
        .iter()
        // Print rounding noise such as -1e-17 as 0 rather than "-0.000000".
        .map(|v| if v.abs() < 5e-7 { 0.0 } else { *v })
        .map(|v| format!("{v:>12.6}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The human-readable table.
pub fn render_table(r: &ModelReport) -> String {
    let mut out = String::new();
    let mut line = |s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    line(format!(
        "robot {} ({} joints{})",
        r.robot,
        r.dof,
        if r.rigid {
            ", rigid: no armature, no friction"
        } else {
            ""
        }
    ));
    line(format!("{:<18}{}", "q", fmt_row(&r.q)));
    line(format!("{:<18}{}", "qd", fmt_row(&r.qd)));
    line(format!("{:<18}{}", "qdd", fmt_row(&r.qdd)));
    line("fk (base to end effector)".to_string());
    for row in &r.fk {
        line(format!("{:<18}{}", "", fmt_row(row)));
    }
    line("jacobian [v; w]".to_string());
    for (name, row) in ["vx", "vy", "vz", "wx", "wy", "wz"].iter().zip(&r.jacobian) {
        line(format!("  {:<16}{}", name, fmt_row(row)));
    }
    line(format!("{:<18}{}", "jdot_qd", fmt_row(&r.jdot_qd)));
    line("mass_matrix".to_string());
    for row in &r.mass_matrix {
        line(format!("{:<18}{}", "", fmt_row(row)));
    }
    line(format!("{:<18}{}", "gravity", fmt_row(&r.gravity)));
    line(format!("{:<18}{}", "coriolis", fmt_row(&r.coriolis)));
    line(format!("{:<18}{}", "friction", fmt_row(&r.friction)));
    line(format!(
        "{:<18}{}",
        "inverse_dynamics",
        fmt_row(&r.inverse_dynamics)
    ));
    if r.singular.is_empty() {
        line(format!("{:<18}{}", "singular", "(none defined)"));
    } else {
        for (name, value) in &r.singular {
            line(format!("{:<18}{:>12.6}", format!("singular.{name}"), value));
        }
    }
    line(format!(
        "{:<18}{:>12.6}  ({})",
        "det_jacobian", r.det_jacobian, r.det_jacobian_kind
    ));
    if let Some(b) = &r.compliance_bound {
        line(format!(
            "compliance bound (Kazerooni 1990, kp {:?} N m/rad): sigma_min(J Kp^-1 J^T) {:.6e} m/N, \
             sigma_max {:.6e} m/N; H0 must be below {:.6e} m/N here",
            b.kp, b.sigma_min_m_per_n, b.sigma_max_m_per_n, b.max_admissible_h0_m_per_n
        ));
    }
    out
}

pub fn run(args: &ModelArgs) -> Result<ExitCode> {
    if args.bounds.bounds {
        return super::model_bounds::run(args);
    }
    let report = model_report(args).map_err(|e| CliError::bad_input("model", e))?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", render_table(&report));
    }
    Ok(ExitCode::SUCCESS)
}
