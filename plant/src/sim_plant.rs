//! The simulated robot without any IPC: state, zero-order-hold torque, brake, sensor model.
//!
//! Separate from the process loop so that tests (and the daemon's in-process tests) can drive
//! it directly.

use armd_core::model::{JVec, RobotModel};
use armd_core::sim::{integrate_period, PlantState};
use armd_core::wire::{to_wire_array, JointState, TorqueCommand, WireError, PROTOCOL_VERSION};
use armd_core::MAX_DOF;

use crate::config::PlantConfig;
use crate::environment::PlantEnvironment;
use crate::noise::Noise;

/// A fresh plant session id (`JointState::session`): 64 random bits from the kernel
/// (`getrandom`), never 0. Without them (no entropy yet, an old kernel) the pid, the clocks
/// and a per-process counter are mixed instead: unique enough to tell two plants apart, which
/// is all the daemon needs.
pub fn new_session_id() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut bytes = [0u8; 8];
    // SAFETY: getrandom(2) writes at most `bytes.len()` bytes into the buffer.
    let n = unsafe { libc::getrandom(bytes.as_mut_ptr().cast(), bytes.len(), libc::GRND_NONBLOCK) };
    let mut id = u64::from_le_bytes(bytes);
    if n != bytes.len() as isize || id == 0 {
        let mut x = (std::process::id() as u64) << 32
            ^ armd_ipc::clock::monotonic_ns()
            ^ std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
            ^ COUNTER
                .fetch_add(1, Ordering::Relaxed)
                .wrapping_mul(0x9E37_79B9_7F4A_7C15);
        // splitmix64 finaliser: spreads the bits.
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        id = x ^ (x >> 31);
    }
    id.max(1)
}

/// What happened on a period without a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IdleOutcome {
    /// Still inside the command timeout: time stands still (stepped) / latest torque held.
    Waiting,
    /// The brake engaged on this period.
    BrakeEngaged,
    /// Braking continues.
    Braking,
}

pub struct SimPlant<const N: usize> {
    model: Box<dyn RobotModel<N>>,
    env: PlantEnvironment,
    state: PlantState<N>,
    /// Latest commanded torque (zero-order hold).
    tau: JVec<N>,
    /// Torque actually applied during the last period (commanded or brake).
    tau_applied: JVec<N>,
    brake_damping: JVec<N>,
    /// A_true A_nom⁻¹ per row: commands are nominal generalised forces (A_nom p), the plant
    /// applies A_true p (`PlantConfig::actuation_ratio`; 1 for exact actuators).
    actuation_ratio: JVec<N>,
    period: f64,
    substeps: usize,
    brake_after_periods: u32,
    fast_brake_after_periods: u32,
    /// The newest command came from a fast-mode daemon (`fast_brake_after` applies).
    fast_driver: bool,
    periods_without_command: u32,
    /// A command has arrived at least once.
    started: bool,
    braking: bool,
    last_command_seq: u64,
    seq: u64,
    /// `JointState::session` of every sample.
    session: u64,
    noise: Noise,
    noise_seed: u64,
    /// Periods integrated so far.
    steps: u64,
    noise_q: f64,
    noise_qd: f64,
    /// Force-sensor noise bounds per force (N) and moment (N m) component.
    noise_force: f64,
    noise_moment: f64,
    fault_injection: bool,
}

/// Salt of the force sensor's noise stream (keeps it independent of the joint noise).
const FORCE_SENSOR_STREAM: u64 = 0xF05E_450A_0000_0001;

impl<const N: usize> SimPlant<N> {
    pub fn new(model: Box<dyn RobotModel<N>>, q0: JVec<N>, cfg: &PlantConfig) -> Self {
        let env = PlantEnvironment::from_config(&cfg.environment);
        let d = &cfg.brake_damping;
        let brake_damping = JVec::<N>::from_fn(|i, _| {
            if d.len() == 1 {
                d[0]
            } else {
                d.get(i).copied().unwrap_or(0.0)
            }
        });
        let mut state = PlantState::at_rest(q0);
        state.wrench = armd_core::sim::Environment::<N>::wrench(
            &env,
            model.as_ref(),
            0.0,
            &state.q,
            &state.qd,
        );
        let f = &cfg.faults;
        Self {
            model,
            env,
            state,
            tau: JVec::zeros(),
            tau_applied: JVec::zeros(),
            brake_damping,
            actuation_ratio: {
                let r = cfg.actuation_ratio();
                JVec::<N>::from_fn(|i, _| r.get(i).copied().unwrap_or(1.0))
            },
            period: cfg.period,
            substeps: cfg.substeps(),
            brake_after_periods: cfg.brake_after_periods(),
            fast_brake_after_periods: cfg.fast_brake_after_periods(),
            fast_driver: false,
            periods_without_command: 0,
            started: false,
            braking: true,
            last_command_seq: u64::MAX,
            seq: 0,
            session: new_session_id(),
            noise: Noise::new(f.noise_seed),
            noise_seed: f.noise_seed,
            steps: 0,
            noise_q: f.noise_q,
            noise_qd: f.noise_qd,
            noise_force: f.noise_force,
            noise_moment: f.noise_moment,
            fault_injection: f.noise_q > 0.0
                || f.noise_qd > 0.0
                || f.noise_force > 0.0
                || f.noise_moment > 0.0
                || f.delay > 0.0
                || f.drop_every > 0,
        }
    }

    pub fn model(&self) -> &dyn RobotModel<N> {
        self.model.as_ref()
    }
    pub fn state(&self) -> &PlantState<N> {
        &self.state
    }
    pub fn braking(&self) -> bool {
        self.braking
    }
    pub fn started(&self) -> bool {
        self.started
    }
    /// Periods without a command after which the plant brakes now: `brake_after`, or
    /// `fast_brake_after` while a fast-mode daemon drives it.
    pub fn brake_after_periods(&self) -> u32 {
        if self.fast_driver {
            self.fast_brake_after_periods
        } else {
            self.brake_after_periods
        }
    }

    pub fn last_command_seq(&self) -> u64 {
        self.last_command_seq
    }
    /// The integrated state is no longer finite (a NaN or infinite environment force or an
    /// unstable integration): the simulation cannot go on.
    pub fn diverged(&self) -> bool {
        !self
            .state
            .q
            .iter()
            .chain(self.state.qd.iter())
            .all(|v| v.is_finite())
    }
    /// The session id every sample carries (`JointState::session`).
    pub fn session(&self) -> u64 {
        self.session
    }

    /// Take a command as the new held torque. Refused commands leave the torque unchanged.
    pub fn accept(&mut self, cmd: &TorqueCommand) -> Result<(), WireError> {
        cmd.validate(N)?;
        self.tau = JVec::<N>::from_fn(|i, _| cmd.tau[i] * self.actuation_ratio[i]);
        self.fast_driver = cmd.flags & TorqueCommand::FLAG_DAEMON_SPINNING != 0;
        self.last_command_seq = cmd.seq;
        self.periods_without_command = 0;
        self.started = true;
        self.braking = false;
        Ok(())
    }

    /// The brake's torque for this period: the viscous damping B = diag(`brake_damping`) in
    /// its backward-Euler form over the period, −(B⁻¹ + T M(q)⁻¹)⁻¹ q̇ = −(B q̇ − T B (M + T B)⁻¹
    /// B q̇). Held for the period it takes the arm's velocity, alone, to (I + T M⁻¹B)⁻¹ q̇
    /// (eigenvalues in (0, 1]): stable by construction, for any B and any inertia. The plain
    /// −B q̇ held for the period (the first brake) diverges once T λ_max(M⁻¹B) > 2, which on
    /// hyriso (λ_min(M) ~ 1e-5 kg m² near straight segments) was every B from about
    /// 0.1 N m s/rad up, the default 200 included. Where T B ≪ M (the rigid robots' heavy
    /// joints) this is B q̇ to within T B / M.
    fn brake_torque(&self) -> JVec<N> {
        let b = &self.brake_damping;
        let w = b.component_mul(&self.state.qd);
        let mut a = self.model.mass_matrix(&self.state.q);
        for i in 0..N {
            a[(i, i)] += self.period * b[i];
        }
        let x = armd_core::model::solve_spd(a, w);
        -(w - b.component_mul(&x) * self.period)
    }

    /// Integrate one period under the held torque (or the brake, while braking).
    pub fn advance(&mut self) {
        self.tau_applied = if self.braking {
            self.brake_torque()
        } else {
            self.tau
        };
        integrate_period(
            self.model.as_ref(),
            &self.env,
            &mut self.state,
            &self.tau_applied,
            self.period,
            self.substeps,
        );
        self.steps += 1;
    }

    /// One period of the plant's own clock passed without a command. While braking the plant
    /// moves under the brake torque (after having started at least once: before the first
    /// command it stands locked at its initial pose, so that every run starts identically).
    pub fn idle_period(&mut self) -> IdleOutcome {
        self.periods_without_command = self.periods_without_command.saturating_add(1);
        let outcome = if self.braking {
            IdleOutcome::Braking
        } else if self.periods_without_command >= self.brake_after_periods() {
            self.braking = true;
            IdleOutcome::BrakeEngaged
        } else {
            IdleOutcome::Waiting
        };
        if self.braking && self.started {
            self.advance();
        }
        outcome
    }

    /// The sample a sensor would publish now; advances the sample sequence.
    pub fn sample(&mut self, freerun: bool) -> JointState {
        let mut s = JointState {
            protocol: PROTOCOL_VERSION,
            dof: N as u32,
            seq: self.seq,
            session: self.session,
            t_ns: (self.state.t * 1e9).round() as u64,
            command_seq: self.last_command_seq,
            flags: 0,
            periods_without_command: self.periods_without_command,
            q: to_wire_array(self.state.q.as_slice()),
            qd: to_wire_array(self.state.qd.as_slice()),
            tau: to_wire_array(self.tau_applied.as_slice()),
            wrench: [0.0; 6],
        };
        s.wrench.copy_from_slice(self.state.wrench.as_slice());
        if self.noise_q > 0.0 || self.noise_qd > 0.0 {
            // Noise drawn from (seed, integrated periods), not from the publication count: the
            // number of samples published before the first command depends on start-up timing,
            // and a reproducible run must not.
            self.noise =
                Noise::new(self.noise_seed ^ self.steps.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            for i in 0..N.min(MAX_DOF) {
                s.q[i] += self.noise_q * self.noise.gaussian();
                s.qd[i] += self.noise_qd * self.noise.gaussian();
            }
        }
        if self.noise_force > 0.0 || self.noise_moment > 0.0 {
            // The force sensor's own generator, drawn from (seed, integrated periods) like the
            // joint noise (and independent of it): uniform per component, bounded.
            let mut noise = Noise::new(
                self.noise_seed
                    ^ self.steps.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ FORCE_SENSOR_STREAM,
            );
            for i in 0..3 {
                s.wrench[i] += noise.uniform_bounded(self.noise_force);
                s.wrench[i + 3] += noise.uniform_bounded(self.noise_moment);
            }
        }
        if self.braking {
            s.flags |= JointState::FLAG_BRAKING;
        }
        if freerun || self.braking {
            s.flags |= JointState::FLAG_FREERUN;
        }
        if self.state.wrench.fixed_rows::<3>(0).norm() > 0.0 && self.env.wall.is_some() {
            let f = self
                .env
                .wall_force(self.model.as_ref(), &self.state.q, &self.state.qd);
            if f.norm() > 0.0 {
                s.flags |= JointState::FLAG_CONTACT;
            }
        }
        if self.fault_injection {
            s.flags |= JointState::FLAG_FAULT_INJECTION;
        }
        self.seq += 1;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armd_core::model::puma560;

    fn plant() -> SimPlant<6> {
        let q0 = JVec::<6>::from([0.0, 0.6, -2.2, 0.0, 0.6, 0.0]);
        SimPlant::new(Box::new(puma560()), q0, &PlantConfig::default())
    }

    /// The actuator map: a command is the nominal generalised force A_nom p; a plant whose
    /// actuators differ applies A_true p (soft rows × 0.7, revolute × 1.1 here), and with
    /// exact actuators exactly the command.
    #[test]
    fn a_hyriso_plant_applies_its_own_actuator_gains() {
        let q0 = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        let mut cmd = TorqueCommand::zeroed(6);
        cmd.tau[..6].copy_from_slice(&[0.1, -0.2, 0.05, 0.3, -0.01, 0.02]);
        for (toml, ratio) in [
            ("robot = \"hyriso\"\n", [1.0; 6]),
            (
                "robot = \"hyriso\"\n[uncertainty]\njoint_actuation = 1.1\nsoft_actuation = 0.7\n",
                [1.1, 1.1, 1.1, 0.7, 1.1, 0.7],
            ),
        ] {
            let cfg = PlantConfig::from_toml(toml).unwrap();
            let armd_core::model::AnyRobot::Hyriso(model) = cfg.plant_robot().unwrap() else {
                panic!("hyriso has six variables")
            };
            let mut p = SimPlant::new(model, q0, &cfg);
            p.accept(&cmd).unwrap();
            p.advance();
            for i in 0..6 {
                assert_eq!(p.tau_applied[i], cmd.tau[i] * ratio[i], "row {i}");
            }
        }
    }

    #[test]
    fn the_force_sensor_noise_is_uniform_bounded_per_component_and_reproducible() {
        let mut cfg = PlantConfig::default();
        cfg.environment.wrench = Some([0.0, 0.0, -20.0, 0.0, 0.0, 0.0]);
        cfg.faults.noise_force = 0.5;
        cfg.faults.noise_moment = 0.05;
        cfg.faults.noise_seed = 9;
        let q0 = JVec::<6>::from([0.0, 0.6, -2.2, 0.0, 0.6, 0.0]);
        let run = || {
            let mut p = SimPlant::new(Box::new(puma560()), q0, &cfg);
            let mut cmd = TorqueCommand::zeroed(6);
            let g = p.model().gravity(&p.state().q);
            cmd.tau[..6].copy_from_slice(g.as_slice());
            let mut out = Vec::new();
            for k in 0..2000 {
                cmd.seq = k;
                p.accept(&cmd).unwrap();
                p.advance();
                // The integrated wrench is the true one; only the published one is noisy.
                assert_eq!(p.state().wrench[2], -20.0);
                out.push(p.sample(false).wrench);
            }
            out
        };
        let a = run();
        let truth = [0.0, 0.0, -20.0, 0.0, 0.0, 0.0];
        for w in &a {
            for i in 0..6 {
                let bound = if i < 3 { 0.5 } else { 0.05 };
                assert!((w[i] - truth[i]).abs() <= bound, "{w:?}");
            }
        }
        // Every component varies and fills most of its range; the run is reproducible.
        for i in 0..6 {
            let bound = if i < 3 { 0.5 } else { 0.05 };
            let spread = a.iter().map(|w| w[i]).fold(f64::MIN, f64::max)
                - a.iter().map(|w| w[i]).fold(f64::MAX, f64::min);
            assert!(spread > 1.9 * bound, "component {i}: spread {spread}");
        }
        assert_eq!(a, run());
        assert!(a[0] != a[1]);
    }

    /// The bug: on hyriso the plant's brake (−B q̇ held for the period) diverged for the
    /// default B = 200 N m s/rad (T λ_max(M⁻¹B) ~ 1e4 ≫ 2): a moving arm that lost its daemon
    /// ended in a non-finite state. Now the default brake stops it: finite every period, the
    /// speed below 1e-3 rad/s after 2 s (measured 3.48 → 1.1e-5 rad/s).
    #[test]
    fn regression_the_default_brake_diverged_hyriso() {
        let cfg = PlantConfig::from_toml("robot = \"hyriso\"\n").unwrap();
        assert_eq!(cfg.brake_damping, vec![200.0]);
        let armd_core::model::AnyRobot::Hyriso(model) = cfg.plant_robot().unwrap() else {
            panic!("hyriso has six variables")
        };
        let q0 = JVec::<6>::from([-0.2966, 0.4820, 0.5247, 0.6474, 0.5419, 0.5335]);
        let mut p = SimPlant::new(model, q0, &cfg);
        // Set it moving: 50 ms of a torque on every row.
        let mut cmd = TorqueCommand::zeroed(6);
        cmd.tau[..6].copy_from_slice(&[0.5, -0.3, 0.05, 0.02, -0.02, 0.01]);
        for k in 0..50 {
            cmd.seq = k;
            p.accept(&cmd).unwrap();
            p.advance();
        }
        let moving = p.state().qd.norm();
        assert!(moving > 0.1, "{moving}");
        // The daemon is gone: 20 periods of the held torque, then the brake.
        let mut outcome = IdleOutcome::Waiting;
        while outcome == IdleOutcome::Waiting {
            outcome = p.idle_period();
        }
        assert_eq!(outcome, IdleOutcome::BrakeEngaged);
        let mut speeds = vec![p.state().qd.norm()];
        for _ in 0..2000 {
            assert_eq!(p.idle_period(), IdleOutcome::Braking);
            assert!(
                !p.diverged(),
                "the braked hyriso diverged: {:?}",
                p.state().qd
            );
            speeds.push(p.state().qd.norm());
        }
        let end = *speeds.last().unwrap();
        println!(
            "hyriso braked from {:.3} rad/s to {end:.2e} rad/s in 2 s",
            speeds[0]
        );
        assert!(end < 1e-3, "{end}");
    }

    #[test]
    fn locked_before_the_first_command() {
        let mut p = plant();
        let q0 = p.state().q;
        for _ in 0..50 {
            p.idle_period();
        }
        assert_eq!(p.state().q, q0);
        let s = p.sample(false);
        assert!(s.braking());
        assert_eq!(s.command_seq, u64::MAX);
    }

    #[test]
    fn brakes_after_the_timeout_and_resumes_on_a_command() {
        let mut p = plant();
        let mut cmd = TorqueCommand::zeroed(6);
        let g = p.model().gravity(&p.state().q);
        cmd.tau[..6].copy_from_slice(g.as_slice());
        p.accept(&cmd).unwrap();
        p.advance();
        for k in 1..20 {
            assert_eq!(p.idle_period(), IdleOutcome::Waiting, "period {k}");
        }
        assert_eq!(p.idle_period(), IdleOutcome::BrakeEngaged);
        assert!(p.sample(false).braking());
        cmd.seq = 1;
        p.accept(&cmd).unwrap();
        assert!(!p.braking());
        assert!(!p.sample(false).braking());
    }

    #[test]
    fn regression_a_stall_longer_than_brake_after_braked_a_fast_mode_run() {
        // Under load a fast-mode run stalled for more than 20 ms between two commands, the
        // plant braked on its wall clock and the run's digest differed from an undisturbed one.
        // A fast-mode daemon's commands switch the plant to `fast_brake_after` (1 s).
        let mut p = plant();
        let mut cmd = TorqueCommand::zeroed(6);
        let g = p.model().gravity(&p.state().q);
        cmd.tau[..6].copy_from_slice(g.as_slice());
        cmd.flags = TorqueCommand::FLAG_DAEMON_SPINNING;
        p.accept(&cmd).unwrap();
        p.advance();
        let q = p.state().q;
        for k in 1..1000 {
            assert_eq!(p.idle_period(), IdleOutcome::Waiting, "period {k}");
        }
        // Simulated time did not pass while it waited.
        assert_eq!(p.state().q, q);
        assert_eq!(p.idle_period(), IdleOutcome::BrakeEngaged);
        // A realtime daemon's command brings back `brake_after`.
        cmd.seq = 1;
        cmd.flags = 0;
        p.accept(&cmd).unwrap();
        for _ in 1..20 {
            assert_eq!(p.idle_period(), IdleOutcome::Waiting);
        }
        assert_eq!(p.idle_period(), IdleOutcome::BrakeEngaged);
    }

    #[test]
    fn refuses_bad_commands() {
        let mut p = plant();
        let mut cmd = TorqueCommand::zeroed(6);
        cmd.tau[1] = f64::NAN;
        assert_eq!(p.accept(&cmd), Err(WireError::NonFinite));
        assert!(!p.started());
        let cmd = TorqueCommand::zeroed(2);
        assert!(matches!(p.accept(&cmd), Err(WireError::DofMismatch { .. })));
    }

    #[test]
    fn a_non_finite_environment_force_is_reported_as_divergence() {
        let mut cfg = PlantConfig::default();
        cfg.environment.wrench = Some([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let q0 = JVec::<6>::from([0.0, 0.6, -2.2, 0.0, 0.6, 0.0]);
        let mut p = SimPlant::new(Box::new(puma560()), q0, &cfg);
        assert!(!p.diverged());
        p.accept(&TorqueCommand::zeroed(6)).unwrap();
        p.advance();
        assert!(p.diverged());
    }

    #[test]
    fn gravity_torque_keeps_it_still() {
        let mut p = plant();
        let q0 = p.state().q;
        let mut cmd = TorqueCommand::zeroed(6);
        cmd.tau[..6].copy_from_slice(p.model().gravity(&q0).as_slice());
        for k in 0..100 {
            cmd.seq = k;
            p.accept(&cmd).unwrap();
            p.advance();
        }
        assert!(
            (p.state().q - q0).norm() < 1e-9,
            "drift {}",
            (p.state().q - q0).norm()
        );
    }
}
