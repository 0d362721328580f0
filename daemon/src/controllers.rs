//! The controller table, built once before the loop starts (switching selects an index and
//! never allocates). Controllers from other components are added here, after `hold` and
//! `joint`; `hold` must stay in the table (it is the fault hold).

use anyhow::{anyhow, Result};
use armd_core::control::{
    ControllerTable, Hold, HoldGains, JointComputedTorque, JointGains, Tan2004Params,
};
use armd_core::model::JVec;

use crate::config::{per_joint, ControllersConfig};

fn jvec<const N: usize>(field: &str, v: &[f64]) -> Result<JVec<N>> {
    let v = per_joint(field, v, N).map_err(|e| anyhow!("config: {e}"))?;
    if v.iter().any(|x| !x.is_finite() || *x < 0.0) {
        return Err(anyhow!("config: {field}: gains must be finite and >= 0"));
    }
    Ok(JVec::<N>::from_column_slice(&v))
}

pub fn build_table<const N: usize>(cfg: &ControllersConfig) -> Result<ControllerTable<N>> {
    let mut table = ControllerTable::default();
    table.push(Box::new(Hold::new(HoldGains {
        kp: jvec("controllers.hold.kp", &cfg.hold.kp)?,
        kd: jvec("controllers.hold.kd", &cfg.hold.kd)?,
    })));
    table.push(Box::new(JointComputedTorque::new(JointGains {
        kp: jvec("controllers.joint.kp", &cfg.joint.kp)?,
        kv: jvec("controllers.joint.kv", &cfg.joint.kv)?,
    })));
    // Tan, Xi & Wang (2004): `hybrid`, `task` (u_t) and `dls` (u_d), parameters from
    // [controllers.hybrid] (the paper's values by default). Meant for the PUMA 560.
    let hybrid: Tan2004Params = match cfg.extra.get("hybrid") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e| anyhow!("config: [controllers.hybrid]: {e}"))?,
        None => Tan2004Params::default(),
    };
    hybrid
        .validate()
        .map_err(|e| anyhow!("config: [controllers.hybrid]: {e}"))?;
    armd_core::control::tan2004::register(&mut table, &hybrid);
    crate::tracking_switch::select_tracking_controller(&mut table, &cfg.tracking)?;
    Ok(table)
}
