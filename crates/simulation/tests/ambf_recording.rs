//! Agreement with AMBF itself: the KUKA LWR falling under gravity (tests/data, recorded by
//! AMBF 2.0 at a fixed 1 ms step; see tests/data/README.md).
mod common;
use ambf_simulation::{Integrator, SimOptions, Simulator};

/// The default simulator (body damping 0.95 on, semi-implicit Euler in Bullet's order:
/// damping, then q̇ += dt·q̈(q, q̇_d), then q += dt·q̇; 1 ms; zero efforts) against AMBF's q(t).
/// Measured max |q − q_AMBF| over all joints: 1.50e-4 rad up to 0.1 s, 3.82e-4 up to 0.25 s,
/// 2.27e-3 up to 0.5 s (other variants: docs/stepping.md §8). Asserted with
/// margin: 3e-4, 7e-4 and 4e-3 rad. The early error is Bullet's warm-started 10-iteration PGS
/// solver, which needs ~50 steps to reach the exact joint-space acceleration (see
/// `examples/ambf_variants.rs`); later the free fall is very sensitive to the damping rate
/// (±0.2 % in c changes the 0.5 s error threefold).
#[test]
fn kuka_free_fall_matches_ambf_recording() {
    let model = common::kuka();
    let n = model.nv;
    let rec = common::ambf_recording(n);
    assert!(rec.len() >= 500);
    let opts = SimOptions {
        integrator: Integrator::SemiImplicitEuler,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model, opts);
    let zero = vec![0.0; n];
    let mut err = vec![0.0f64; n];
    let mut report = Vec::new();
    for (k, row) in rec.iter().enumerate().take(500) {
        let r = sim.step(&zero).unwrap();
        assert!(!r.any_limit(), "no limit before 0.539 s (t = {})", r.t);
        for j in 0..n {
            err[j] = err[j].max((sim.q()[j] - row[j]).abs());
        }
        let steps = k + 1;
        if steps == 100 || steps == 250 || steps == 500 {
            report.push((steps, err.clone()));
        }
    }
    for (steps, e) in &report {
        let emax = e.iter().cloned().fold(0.0, f64::max);
        let per: Vec<String> = e.iter().map(|x| format!("{x:.2e}")).collect();
        println!(
            "max |q − q_AMBF| up to {steps} ms: {emax:.3e}, per joint [{}]",
            per.join(", ")
        );
        let bound = match steps {
            100 => 3e-4,
            250 => 7e-4,
            _ => 4e-3,
        };
        assert!(emax < bound, "{emax} ≥ {bound} up to {steps} ms");
    }
}
