//! H1 (adaptive converges) and H2 (robust within 2δ) on HY1a (spec §4), with the gains the
//! spec allows to tune ("starting values, tune and record"; H3 is never tuned). The runs are
//! the scenario's (`hyriso-circle`: the spec's nominal model, actuators × 1.1 / × 0.7 applied
//! through A_true p). `tuning_sweep_reported` prints every setting tried (docs/hyriso.md has
//! the table); it is `#[ignore]`d for its length (`cargo test -p armd-core --test
//! hyriso_tuning -- --ignored --nocapture`).

use armd_core::control::hyriso::{PassivityLaw, SampledDamping};
use armd_core::scenario::hyriso::CIRCLE;
use armd_core::scenario::hyriso_run::{run_hyriso, HyrisoRun, HyrisoSetup};

const SPEC_KS: [f64; 6] = [1.0, 0.5, 0.1, 2.5, 0.05, 1.0];

#[derive(Clone, Copy, Debug)]
struct Gains {
    lambda: f64,
    ks_scale: f64,
    gamma: f64,
    rho: f64,
    epsilon: f64,
}

fn setup(law: PassivityLaw, damping: SampledDamping, g: Gains) -> HyrisoSetup {
    let mut s = CIRCLE.spec_setup(law);
    s.damping = damping;
    s.params.lambda = g.lambda;
    s.params.ks = SPEC_KS.map(|k| k * g.ks_scale);
    s.params.gamma = g.gamma;
    s.params.rho = g.rho;
    s.params.epsilon = g.epsilon;
    s
}

fn window(r: &HyrisoRun, series: &[f64], from: f64, to: f64) -> Vec<f64> {
    r.t.iter()
        .zip(series)
        .filter(|(t, _)| **t >= from && **t <= to)
        .map(|(_, v)| *v)
        .collect()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// What H1 and H2 look at.
#[derive(Debug)]
struct Outcome {
    completed: bool,
    abort: Option<String>,
    rms_early: f64,
    rms_late: f64,
    rms_edot_late: f64,
    max_e_after_2: f64,
    estimate_max: f64,
    rms_5_10: f64,
    max_s_5_10: f64,
    delta: f64,
}

impl Outcome {
    fn h1(&self) -> bool {
        self.completed
            && self.rms_late <= 1e-3
            && self.rms_late <= 0.25 * self.rms_early
            && self.rms_edot_late <= 5e-3
            && self.estimate_max.is_finite()
            && self.estimate_max <= 10.0 * 96f64.sqrt()
    }

    fn h2(&self) -> bool {
        self.completed && self.max_s_5_10 <= 2.0 * self.delta && self.rms_5_10 <= 3e-3
    }
}

fn outcome(s: &HyrisoSetup) -> Outcome {
    let r = run_hyriso(s).unwrap();
    let n = r.t.len();
    // ė by central differences of e = X − X_d.
    let mut edot = vec![0.0; n];
    for k in 1..n.saturating_sub(1) {
        let de = (r.x[k + 1] - r.x_d[k + 1]) - (r.x[k - 1] - r.x_d[k - 1]);
        edot[k] = de.norm() / (2.0 * s.dt);
    }
    let end = s.duration;
    Outcome {
        completed: r.abort_reason.is_none(),
        abort: r.abort_reason.clone(),
        rms_early: rms(&window(&r, &r.error, 1.0, 3.0)),
        rms_late: rms(&window(&r, &r.error, end - 2.0, end)),
        rms_edot_late: rms(&window(&r, &edot, end - 2.0, end - 2.0 * s.dt)),
        max_e_after_2: max(&window(&r, &r.error, 2.0, end)),
        estimate_max: r.estimate_norm.iter().copied().fold(0.0, f64::max),
        rms_5_10: rms(&window(&r, &r.error, 5.0, end)),
        max_s_5_10: max(&window(&r, &r.sliding, 5.0, end)),
        delta: r.ultimate_bound,
    }
}

fn row(law: PassivityLaw, d: SampledDamping, g: Gains, o: &Outcome) -> String {
    format!(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.2} | {:.3} | {:.2} | {:.3} | {:.3} / {:.3} | {} |",
        law.name(),
        d.name(),
        g.lambda,
        g.ks_scale,
        g.gamma,
        g.rho,
        g.epsilon,
        if o.completed { "yes".to_string() } else { format!("no: {}", o.abort.as_deref().unwrap_or("")) },
        o.rms_early * 1e3,
        o.rms_late * 1e3,
        o.rms_edot_late * 1e3,
        o.max_e_after_2 * 1e3,
        o.estimate_max,
        o.rms_5_10 * 1e3,
        o.max_s_5_10,
        2.0 * o.delta,
        match law {
            PassivityLaw::Adaptive => if o.h1() { "H1 holds" } else { "H1 no" },
            PassivityLaw::Robust => if o.h2() { "H2 holds" } else { "H2 no" },
        }
    )
}

const fn g(lambda: f64, ks_scale: f64, gamma: f64, rho: f64, epsilon: f64) -> Gains {
    Gains {
        lambda,
        ks_scale,
        gamma,
        rho,
        epsilon,
    }
}

/// Every setting tried, printed as the docs' table (columns: law, damping, Λ, K_s / spec,
/// γ, ρ, ε, completed, RMS‖e‖ [1,3] mm, RMS‖e‖ [8,10] mm, RMS‖ė‖ [8,10] mm/s, max‖e‖
/// [2,10] mm, max‖Θ̂‖, RMS‖e‖ [5,10] mm, max‖s‖ [5,10] / 2δ, verdict).
#[test]
#[ignore]
fn tuning_sweep_reported() {
    use PassivityLaw::{Adaptive, Robust};
    use SampledDamping::{Explicit, Implicit};
    let rho_spec = 1.2 * {
        let mut s = setup(Robust, Implicit, g(5.0, 1.0, 1.0, 0.1, 0.05));
        s.duration = 0.002;
        run_hyriso(&s).unwrap().nominal_distance
    };
    let mut cases = vec![
        (Adaptive, Explicit, g(5.0, 1.0, 1.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(5.0, 1.0, 1.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(5.0, 1.0, 10.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(5.0, 3.0, 1.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(5.0, 10.0, 1.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(5.0, 10.0, 10.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(10.0, 1.0, 1.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(10.0, 10.0, 10.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(20.0, 10.0, 10.0, 0.0, 0.05)),
        (Adaptive, Implicit, g(20.0, 30.0, 30.0, 0.0, 0.05)),
        (Robust, Explicit, g(5.0, 1.0, 0.0, 0.1, 0.05)),
        (Robust, Implicit, g(5.0, 1.0, 0.0, 0.1, 0.05)),
        (Robust, Implicit, g(5.0, 1.0, 0.0, 1.0, 0.05)),
        (Robust, Implicit, g(5.0, 1.0, 0.0, rho_spec, 0.05)),
        (Robust, Implicit, g(5.0, 10.0, 0.0, rho_spec, 0.05)),
        (Robust, Implicit, g(10.0, 10.0, 0.0, rho_spec, 0.05)),
        (Robust, Implicit, g(10.0, 10.0, 0.0, rho_spec, 0.005)),
        (Robust, Implicit, g(20.0, 30.0, 0.0, rho_spec, 0.05)),
    ];
    // Other settings without a rebuild: HYRISO_CASES="a,i,5,1,1,0,0.05;r,i,5,1,0,spec,0.05"
    // (law a|r, damping i|e, Λ, K_s scale, γ, ρ or `spec`, ε).
    if let Ok(text) = std::env::var("HYRISO_CASES") {
        cases = text
            .split(';')
            .map(|c| {
                let f: Vec<&str> = c.split(',').map(str::trim).collect();
                let n = |i: usize| -> f64 {
                    if f[i] == "spec" {
                        rho_spec
                    } else {
                        f[i].parse().unwrap()
                    }
                };
                (
                    if f[0] == "a" { Adaptive } else { Robust },
                    if f[1] == "e" { Explicit } else { Implicit },
                    g(n(2), n(3), n(4), n(5), n(6)),
                )
            })
            .collect();
    }
    println!("rho_spec = 1.2 |Theta_0 - Theta_2| = {rho_spec:.4}");
    println!("| law | damping | Λ | K_s / spec | γ | ρ | ε | completed | RMS‖e‖ [1,3] mm | RMS‖e‖ [8,10] mm | RMS‖ė‖ [8,10] mm/s | max‖e‖ [2,10] mm | max‖Θ̂‖ | RMS‖e‖ [5,10] mm | max‖s‖ [5,10] / 2δ | verdict |");
    // Two at a time (the machine's two cores); the order of the printed rows is the list's.
    let mut rows = vec![String::new(); cases.len()];
    let chunks: Vec<_> = cases.drain(..).enumerate().collect();
    for pair in chunks.chunks(2) {
        std::thread::scope(|scope| {
            let handles: Vec<_> = pair
                .iter()
                .map(|(i, (law, d, gains))| {
                    let s = setup(*law, *d, *gains);
                    (*i, scope.spawn(move || row(*law, *d, *gains, &outcome(&s))))
                })
                .collect();
            for (i, h) in handles {
                rows[i] = h.join().unwrap();
            }
        });
        for r in pair.iter().map(|(i, _)| &rows[*i]) {
            println!("{r}");
        }
    }
}

/// H2 (spec §4) with the spec's ρ = 1.2 ‖Θ_0 − Θ_2‖ (3.94 for its model), ε = 0.05 and the
/// tuned Λ = 10 s⁻¹, K_s = 10 × the spec's (the tuning the spec allows, docs/hyriso.md): with
/// the damping's backward-Euler form the run completes (the published law as sampled
/// diverges at 1 ms with these gains), max ‖s‖ over [5, 10] s ≤ 2δ (δ = √(ερ/(4 λ_min(Q))),
/// Q = D_0 + K_s in actuator units) and RMS ‖e‖ over [5, 10] s ≤ 3 mm. Measured: 0.300 ≤
/// 0.628, 0.517 mm.
#[test]
fn h2_the_robust_law_stays_within_twice_its_ultimate_bound_with_the_specs_rho() {
    let rho_spec = 1.2 * {
        let mut s = setup(
            PassivityLaw::Robust,
            SampledDamping::Implicit,
            g(5.0, 1.0, 0.0, 0.1, 0.05),
        );
        s.duration = 0.002;
        run_hyriso(&s).unwrap().nominal_distance
    };
    let gains = g(10.0, 10.0, 0.0, rho_spec, 0.05);
    let o = outcome(&setup(
        PassivityLaw::Robust,
        SampledDamping::Implicit,
        gains,
    ));
    println!(
        "H2: rho {rho_spec:.3}, max |s| [5, 10] s {:.3} vs 2 delta {:.3}, rms |e| [5, 10] s {:.3} mm",
        o.max_s_5_10,
        2.0 * o.delta,
        o.rms_5_10 * 1e3
    );
    assert!(o.h2(), "{o:?}");
    let explicit = outcome(&setup(
        PassivityLaw::Robust,
        SampledDamping::Explicit,
        gains,
    ));
    assert!(!explicit.completed, "{explicit:?}");
}
