//! How long the plant's integration of one 1 ms period takes (PUMA 560, RK4, 4 substeps).
//! `cargo run --release -p armd-plant --example integrate_speed`
use armd_core::model::RobotModel;
use armd_core::wire::TorqueCommand;
use armd_plant::{PlantConfig, SimPlant};

fn main() {
    let model = armd_core::model::puma560();
    let q0 = armd_core::model::JVec::<6>::from(armd_core::model::PUMA560_DEFAULT_POSE);
    let mut p = SimPlant::new(Box::new(model.clone()), q0, &PlantConfig::default());
    let mut cmd = TorqueCommand::zeroed(6);
    cmd.tau[..6].copy_from_slice(model.gravity(&q0).as_slice());
    let n = 10_000;
    let t = std::time::Instant::now();
    for k in 0..n {
        cmd.seq = k;
        p.accept(&cmd).unwrap();
        p.advance();
        std::hint::black_box(p.sample(false));
    }
    let dt = t.elapsed();
    println!(
        "{n} periods in {:.3} s: {:.1} us per period",
        dt.as_secs_f64(),
        dt.as_secs_f64() / n as f64 * 1e6
    );
}
