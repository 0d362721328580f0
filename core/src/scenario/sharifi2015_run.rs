//! The offline closed loop of the Sharifi et al. (2015) scenarios (spec SH1-SH3): the PUMA
//! 560 plant (friction included) under a constant patient wrench, the `sharifi2015`
//! controller on the nominal model, optional bounded force-sensor noise, and the series the
//! claims are checked on.
//!
//! Per cycle the impedance error (7) `w = M_d ë + C_d ė + G_d e + τ_d` is computed from the
//! plant's true state: `ë` is the plant's mean acceleration over the period,
//! `(q̇_{k+1} − q̇_k)/T` (not the instantaneous one: the plant's Coulomb friction is a pure
//! sign, so at rest the instantaneous acceleration flips by ±F_c/M_ii within a period while
//! the motion does not), `τ_d = −Jᵀ(q) w_patient` the true interaction torque.
//! Noise: each force component of the sensed wrench gets an independent uniform value in
//! `[−noise, noise]` N (SplitMix64 from `seed`), so ‖τ̃_d‖ ≤ ‖J_vᵀ‖₂ √3 noise; the run
//! reports `k_d` as the largest value of that bound over the run.

use crate::control::sharifi2015::{Sharifi2015, Sharifi2015Error, Sharifi2015Params};
use crate::control::{ControlInput, Reference, Region, Tan2004Params};
use crate::model::{spectral_norm, JVec, RobotModel, SerialChain};
use crate::scenario::closed_loop::{run_closed_loop, Cycle, LoopHooks, LoopSettings};
use crate::scenario::ScenarioPath;
use crate::sim::{ConstantWrench, PlantState};
use nalgebra::Vector6;

/// What to run.
#[derive(Clone, Debug)]
pub struct Sharifi2015Setup {
    /// Start (at rest), rad; the rest posture when `path` is None.
    pub q0: JVec<6>,
    /// Task path for the rest trajectory (composition A); None: rest at `q0`.
    pub path: Option<ScenarioPath>,
    /// Patient wrench `[f; n]`, N and N m, base frame, constant from t = 0.
    pub wrench: Vector6<f64>,
    /// Run length, s.
    pub duration: f64,
    /// Force-sensor noise bound per force component, N (0 = none).
    pub noise: f64,
    pub seed: u64,
    pub params: Sharifi2015Params,
    pub tan: Tan2004Params,
    /// Control period, s, and RK4 substeps.
    pub dt: f64,
    pub substeps: usize,
}

impl Sharifi2015Setup {
    /// SH1: rest at `q0` under `wrench` for `duration`, the spec's parameters.
    pub fn rest(q0: JVec<6>, wrench: Vector6<f64>, duration: f64) -> Self {
        Self {
            q0,
            path: None,
            wrench,
            duration,
            noise: 0.0,
            seed: 1,
            params: Sharifi2015Params::default(),
            tan: Tan2004Params::default(),
            dt: 1e-3,
            substeps: 2,
        }
    }
}

/// The recorded series (one entry per control cycle).
#[derive(Clone, Debug, Default)]
pub struct Sharifi2015Run {
    pub t: Vec<f64>,
    pub q: Vec<JVec<6>>,
    pub qd: Vec<JVec<6>>,
    /// Rest trajectory.
    pub q_d: Vec<JVec<6>>,
    pub qd_d: Vec<JVec<6>>,
    /// w of (7) from the true state, N m, and its norm.
    pub w: Vec<JVec<6>>,
    pub w_norm: Vec<f64>,
    pub z_bar: Vec<JVec<6>>,
    /// Commanded and applied (clamped) torque, N m.
    pub tau: Vec<JVec<6>>,
    pub tau_applied: Vec<JVec<6>>,
    /// Region of the rest trajectory (Γ(q_d)).
    pub region: Vec<Region>,
    /// ‖τ_d‖ (true interaction torque), N m.
    pub tau_d_norm: Vec<f64>,
    /// Predicted steady deflection G_d⁻¹ Jᵀ(q) w at the final state, rad.
    pub predicted_deflection: JVec<6>,
    /// k_d of Assumption 1 for the configured noise (max over the run of ‖J_vᵀ‖ √3 noise).
    pub k_d: f64,
    /// ‖M_d‖₂ (M_d diagonal: its largest entry), kg m².
    pub md_norm: f64,
    /// Joint paths the rest trajectory planned.
    pub replans: u64,
    pub abort_reason: Option<String>,
}

struct SplitMix64(u64);

impl SplitMix64 {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct Hooks<'a> {
    model: &'a SerialChain<6>,
    setup: &'a Sharifi2015Setup,
    rng: SplitMix64,
    run: Sharifi2015Run,
    /// (7) without the M_d q̈ term, per cycle.
    w_partial: Vec<JVec<6>>,
}

impl LoopHooks<6, Sharifi2015<6>> for Hooks<'_> {
    fn input(&mut self, input: &mut ControlInput<6>, _state: &PlantState<6>) {
        if let Some(path) = &self.setup.path {
            input.reference = Reference::Task(path.task_reference(self.model, input.t));
            input.goal = path.goal(self.model, input.t, false);
        } else {
            let rest = Reference::Joint(crate::control::JointReference::at_rest(self.setup.q0));
            input.reference = rest;
            input.goal = rest;
        }
        if self.setup.noise > 0.0 {
            for i in 0..3 {
                input.wrench[i] += self.setup.noise * (2.0 * self.rng.next_unit() - 1.0);
            }
            let jv = self
                .model
                .jacobian(&input.q)
                .fixed_rows::<3>(0)
                .into_owned();
            let jvt_norm = spectral_norm(&jv);
            self.run.k_d = self.run.k_d.max(jvt_norm * 3f64.sqrt() * self.setup.noise);
        }
    }

    fn record(&mut self, c: &Sharifi2015<6>, cycle: &Cycle<6>) {
        let m = self.model;
        let s = cycle.state;
        let z = c.impedance();
        let rest = c.rest_reference();
        let w_true = self.setup.wrench;
        let tau_d = -(m.jacobian(&s.q).transpose() * w_true);
        let e = s.q - rest.q;
        let ed = s.qd - rest.qd;
        // ë's part is added when the next state is known (see `finish_impedance_error`).
        let w_partial = z.md.component_mul(&-rest.qdd)
            + z.cd.component_mul(&ed)
            + z.gd.component_mul(&e)
            + tau_d;
        let run = &mut self.run;
        self.w_partial.push(w_partial);
        run.t.push(cycle.t);
        run.q.push(s.q);
        run.qd.push(s.qd);
        run.q_d.push(rest.q);
        run.qd_d.push(rest.qd);
        run.z_bar
            .push(c.signals().map(|x| x.z_bar).unwrap_or_default());
        run.tau.push(cycle.output.tau);
        run.tau_applied.push(*cycle.tau_applied);
        run.region.push(cycle.output.diagnostics.region);
        run.tau_d_norm.push(tau_d.norm());
    }

    fn check(&mut self, cycle: &Cycle<6>) -> Option<String> {
        crate::scenario::closed_loop::velocity_divergence(
            cycle.state,
            self.model.limits(),
            3.0,
            cycle.t,
        )
    }
}

/// Run a setup on the PUMA 560 (plant and nominal model the same).
pub fn run_sharifi2015(
    model: &SerialChain<6>,
    setup: &Sharifi2015Setup,
) -> Result<Sharifi2015Run, Sharifi2015Error> {
    let mut controller = Sharifi2015::<6>::for_model(&setup.params, &setup.tan, model)?;
    let mut hooks = Hooks {
        model,
        setup,
        rng: SplitMix64(setup.seed),
        run: Sharifi2015Run::default(),
        w_partial: Vec::new(),
    };
    let settings = LoopSettings {
        dt: setup.dt,
        cycles: (setup.duration / setup.dt).round() as usize,
        substeps: setup.substeps,
    };
    let env = ConstantWrench(setup.wrench);
    let end = run_closed_loop(
        model,
        model,
        &env,
        &mut controller,
        &mut hooks,
        setup.q0,
        &settings,
    );
    let mut run = hooks.run;
    let md = controller.impedance().md;
    let n = run.t.len();
    run.w = (0..n)
        .map(|k| {
            let qd_next = if k + 1 < n {
                run.qd[k + 1]
            } else {
                end.state.qd
            };
            let qdd = (qd_next - run.qd[k]) / setup.dt;
            hooks.w_partial[k] + md.component_mul(&qdd)
        })
        .collect();
    run.w_norm = run.w.iter().map(|w| w.norm()).collect();
    let q = end.state.q;
    let z = controller.impedance();
    run.predicted_deflection = (m_jt_w(model, &q, &setup.wrench)).component_div(&z.gd);
    run.md_norm = z.md.amax();
    run.replans = controller.replans();
    run.abort_reason = end.abort_reason;
    Ok(run)
}

fn m_jt_w(model: &SerialChain<6>, q: &JVec<6>, w: &Vector6<f64>) -> JVec<6> {
    model.jacobian(q).transpose() * w
}
