//! Per-cycle controller diagnostics: recorded to `/controller`, shown in plots.

/// Which continuous control law produced the torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum ControlMode {
    #[default]
    Hold = 0,
    Joint = 1,
    Task = 2,
    DampedLeastSquares = 3,
}

/// Workspace region of the hybrid controller (Tan, Xi & Wang 2004, Fig. 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Region {
    /// Not applicable (controller has no notion of regions).
    #[default]
    None = 0,
    /// Omega_0: away from every singularity.
    Omega0 = 1,
    /// Omega_1: near a singularity (damping active).
    Omega1 = 2,
    /// Omega_2: at a singularity (joint-level control).
    Omega2 = 3,
}

/// Number of controller-specific diagnostic slots in [`ControlDiagnostics::extra`].
pub const DIAGNOSTIC_SLOTS: usize = 16;

/// The diagnostic name a controller gives its stability margin (1 = at the bound, below 1
/// the sufficient condition fails); the loop puts the active controller's value into the
/// status (`Status::contact_margin`) and raises the `contact_margin` warning below 1.
pub const CONTACT_MARGIN_DIAGNOSTIC: &str = "contact_margin";

/// Values a controller reports each cycle. Plain data, `Copy`, no allocation.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ControlDiagnostics {
    pub mode: ControlMode,
    pub region: Region,
    /// Switching variable ms1 (1 = damping on).
    pub ms1: f64,
    /// Switching variable ms2 (1 = joint-level control).
    pub ms2: f64,
    /// Singular-condition values (gamma_b, gamma_i, gamma_w for the PUMA 560), NaN if unused.
    pub gamma: [f64; 3],
    /// Damping factor lambda of the damped least-squares inverse.
    pub lambda: f64,
    /// Norm of the task position error, m (NaN if not computed).
    pub task_error: f64,
    /// Norm of the joint position error, rad (NaN if not computed).
    pub joint_error: f64,
    /// Controller-specific values: slot `i` is named by the controller's
    /// [`Controller::diagnostic_names`](crate::control::Controller::diagnostic_names)`[i]`
    /// (its unit in the name, e.g. `w1_nm`); slots past those names are not recorded.
    pub extra: [f64; DIAGNOSTIC_SLOTS],
}
