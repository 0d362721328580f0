//! `armctl bench ...`: in-process benchmarks.
//!
//! `armctl bench dynamics --robot <robot>` times the model functions one control cycle uses,
//! on a fixed set of varied states: each batch calls the function once per state (inputs
//! and results through `black_box`), the per-call time of a batch is its wall time over its
//! call count, and the figure reported is the median over batches. Speed is measured here
//! and by the criterion benches in core/benches; tests never time anything.

use std::hint::black_box;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use armd_core::model::{JVec, RobotModel, RobotVisitor};
use clap::{Args, Subcommand};
use serde::Serialize;

use super::model::load_robot;
use crate::cli_error::CliError;

#[derive(Subcommand, Debug, Clone)]
pub enum BenchCommand {
    /// Median time per call of RNEA, CRBA, forward dynamics, Jacobian and the cycle terms.
    Dynamics(DynamicsArgs),
}

#[derive(Args, Debug, Clone)]
pub struct DynamicsArgs {
    /// Robot name (puma560, elbow2, ddarm, hyriso) or robot file (*.toml).
    #[arg(long, default_value = "puma560")]
    pub robot: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Number of timed batches (the median is reported).
    #[arg(long, default_value_t = 41)]
    pub batches: usize,
}

/// Median nanoseconds per call.
#[derive(Debug, Clone, Serialize)]
pub struct DynamicsBench {
    pub robot: String,
    pub dof: usize,
    pub states: usize,
    pub batches: usize,
    pub calls_per_batch: usize,
    /// Inverse dynamics (RNEA with gravity, armature and friction).
    pub rnea_ns: f64,
    /// Joint-space inertia matrix (CRBA).
    pub crba_ns: f64,
    /// Forward dynamics (CRBA + bias RNEA + Cholesky solve).
    pub aba_ns: f64,
    /// End-effector geometric Jacobian (includes forward kinematics).
    pub jacobian_ns: f64,
    /// FK + Jacobian + Jdot qd + M + C qd + g in one pass.
    pub cycle_terms_ns: f64,
}

/// Pinocchio 4.1 (C++, -O3) on the PUMA 560 on this VM, as given in issue 2.
const PINOCCHIO_TARGET_NS: [(&str, f64); 5] = [
    ("rnea_ns", 900.0),
    ("crba_ns", 570.0),
    ("aba_ns", 2000.0),
    ("jacobian_ns", 380.0),
    ("cycle_terms_ns", 2400.0),
];

const STATES: usize = 64;

/// Deterministic pseudo-random numbers in [-1, 1) (xorshift64*), so every run times the
/// same states.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Median over `batches` of the per-call time of `f` applied to every state `reps` times.
fn median_ns<S, R>(states: &[S], batches: usize, reps: usize, mut f: impl FnMut(&S) -> R) -> f64 {
    // Warm-up: caches, branch predictors, CPU frequency.
    for s in states.iter().cycle().take(states.len() * reps) {
        black_box(f(black_box(s)));
    }
    let mut per_call: Vec<f64> = (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                for s in states {
                    black_box(f(black_box(s)));
                }
            }
            start.elapsed().as_nanos() as f64 / (reps * states.len()) as f64
        })
        .collect();
    per_call.sort_by(|a, b| a.total_cmp(b));
    per_call[per_call.len() / 2]
}

struct Measure {
    batches: usize,
}

#[derive(Clone, Copy)]
struct State<const N: usize> {
    q: JVec<N>,
    qd: JVec<N>,
    qdd: JVec<N>,
    tau: JVec<N>,
}

impl RobotVisitor for Measure {
    type Output = (usize, [f64; 5]);

    fn visit<const N: usize>(self, m: &dyn RobotModel<N>) -> (usize, [f64; 5]) {
        let mut rng = Lcg(0x9E37_79B9_7F4A_7C15);
        let limits = *m.limits();
        let states: Vec<State<N>> = (0..STATES)
            .map(|_| {
                // Positions spread over the joint range (or +-pi where unlimited).
                let q = JVec::<N>::from_fn(|i, _| {
                    let (lo, hi) = (limits.q_min[i].max(-3.0), limits.q_max[i].min(3.0));
                    0.5 * (lo + hi) + 0.5 * (hi - lo) * rng.next()
                });
                State {
                    q,
                    qd: JVec::from_fn(|_, _| 2.0 * rng.next()),
                    qdd: JVec::from_fn(|_, _| 5.0 * rng.next()),
                    tau: JVec::from_fn(|_, _| 10.0 * rng.next()),
                }
            })
            .collect();
        // About 0.5 ms per batch at ~1 us per call.
        let reps = 8;
        let b = self.batches.max(1);
        let rnea = median_ns(&states, b, reps, |s| {
            m.inverse_dynamics(&s.q, &s.qd, &s.qdd, None)
        });
        let crba = median_ns(&states, b, reps, |s| m.mass_matrix(&s.q));
        let aba = median_ns(&states, b, reps, |s| {
            m.forward_dynamics(&s.q, &s.qd, &s.tau, None)
        });
        let jac = median_ns(&states, b, reps, |s| m.jacobian(&s.q));
        let cycle = median_ns(&states, b, reps, |s| m.cycle_terms(&s.q, &s.qd));
        (reps * STATES, [rnea, crba, aba, jac, cycle])
    }
}

/// Run the dynamics benchmark (an unknown robot: the `bad_input` error, exit 3).
pub fn bench_dynamics(args: &DynamicsArgs) -> Result<DynamicsBench> {
    let robot = load_robot(&args.robot)
        .map_err(|e| CliError::bad_input("bench dynamics", format!("--robot: {e}")))?;
    let (calls, [rnea, crba, aba, jac, cycle]) = robot.visit(Measure {
        batches: args.batches,
    });
    Ok(DynamicsBench {
        robot: robot.name().to_string(),
        dof: robot.dof(),
        states: STATES,
        batches: args.batches.max(1),
        calls_per_batch: calls,
        rnea_ns: rnea,
        crba_ns: crba,
        aba_ns: aba,
        jacobian_ns: jac,
        cycle_terms_ns: cycle,
    })
}

pub fn run(command: &BenchCommand) -> Result<ExitCode> {
    match command {
        BenchCommand::Dynamics(args) => {
            let report = bench_dynamics(args)?;
            if args.json {
                println!("{}", serde_json::to_string(&report)?);
            } else {
                println!(
                    "bench dynamics: {} ({} joints), {} states, median of {} batches of {} calls",
                    report.robot, report.dof, report.states, report.batches, report.calls_per_batch
                );
                let values = [
                    report.rnea_ns,
                    report.crba_ns,
                    report.aba_ns,
                    report.jacobian_ns,
                    report.cycle_terms_ns,
                ];
                let puma = report.robot == "puma560";
                println!(
                    "{:<16}{:>12}{}",
                    "figure",
                    "ns/call",
                    if puma {
                        "   Pinocchio 4.1 target (issue 2)"
                    } else {
                        ""
                    }
                );
                for ((name, target), value) in PINOCCHIO_TARGET_NS.iter().zip(values) {
                    if puma {
                        println!("{name:<16}{value:>12.1}{target:>12.0}");
                    } else {
                        println!("{name:<16}{value:>12.1}");
                    }
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
