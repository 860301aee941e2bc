//! Agreement with AMBF itself: the KUKA LWR falling under gravity, and under a step of joint
//! efforts with Bullet's solver converged (tests/data, recorded by AMBF 2.0 at a fixed 1 ms
//! step; see tests/data/README.md).
mod common;
use ambf_simulation::{Integrator, SimOptions, Simulator};

/// The default simulator (body damping 0.95 on, semi-implicit Euler in Bullet's order:
/// q̇⁺ = s·q̇ + dt·q̈(q, q̇), then q += dt·q̇⁺; 1 ms; zero efforts) against AMBF's q(t).
/// Measured max |q − q_AMBF| over all joints: 1.50e-4 rad up to 0.1 s, 4.16e-4 up to 0.25 s,
/// 1.89e-3 up to 0.5 s, 2.07e-3 up to 0.538 s, before the first joint limit (other variants:
/// docs/stepping.md §8; AMBF's own step restated follows it to 1.2e-7: tests/bullet_world.rs). Asserted with margin: 3e-4, 7e-4, 3e-3 and 3e-3 rad. The early error is Bullet's 10-iteration PGS
/// solver, which needs ~50 steps to reach the exact joint-space acceleration (see
/// `examples/ambf_variants.rs`); later the free fall is very sensitive to the damping rate
/// (±0.2 % in c changes the 0.5 s error threefold).
#[test]
fn kuka_free_fall_matches_ambf_recording() {
    free_fall_within(
        "kuka_gravity_free_fall_nofloor.csv",
        &[(100, 3e-4), (250, 7e-4), (500, 3e-3), (538, 3e-3)],
    );
}

/// The same free fall, AMBF re-recorded with Bullet's solver at 200 iterations instead of its
/// default 10 (`ambf_plugins/solver_iterations`; tests/data/README.md). Measured: 7.1e-6 rad
/// up to 0.1 s, 1.1e-5 up to 0.25 s, 6.9e-4 up to 0.5 s and 9.5e-4 up to 0.538 s, before the
/// first joint limit (the early error of the 10-iteration recording was the solver's; the
/// order of damping and acceleration decides later: `examples/ambf_variants.rs --recording
/// kuka_gravity_free_fall_200_iterations.csv`; with the acceleration at the damped velocity,
/// 1.4e-3 up to 0.5 s). Asserted: 2e-5, 3e-5, 1e-3 and issue 12's 1e-3 rad up to the limit.
#[test]
fn kuka_free_fall_matches_ambf_with_a_converged_solver() {
    free_fall_within(
        "kuka_gravity_free_fall_200_iterations.csv",
        &[(100, 2e-5), (250, 3e-5), (500, 1e-3), (538, 1e-3)],
    );
}

/// The default simulator falls from q = 0 with zero efforts beside `recording`; the max
/// |q − q_AMBF| over all joints up to each (steps, bound) stays below the bound.
fn free_fall_within(recording: &str, bounds: &[(usize, f64)]) {
    let model = common::kuka();
    let n = model.nv;
    let rec = common::ambf_recording_file(recording, n);
    let last = bounds.iter().map(|(s, _)| *s).max().unwrap_or(0);
    assert!(rec.len() >= last);
    let opts = SimOptions {
        integrator: Integrator::SemiImplicitEuler,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model, opts);
    let zero = vec![0.0; n];
    let mut err = vec![0.0f64; n];
    let mut report = Vec::new();
    for (k, row) in rec.iter().enumerate().take(last) {
        let r = sim.step(&zero).unwrap();
        assert!(!r.any_limit(), "no limit before 0.538 s (t = {})", r.t);
        for j in 0..n {
            err[j] = err[j].max((sim.q()[j] - row[j]).abs());
        }
        let steps = k + 1;
        if bounds.iter().any(|(s, _)| *s == steps) {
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
        let bound = bounds
            .iter()
            .find(|(s, _)| s == steps)
            .map(|(_, b)| *b)
            .expect("a bound per reported step");
        assert!(
            emax < bound,
            "{recording}: {emax} ≥ {bound} up to {steps} ms"
        );
    }
}

/// The KUKA under a step of constant joint efforts, no gravity (the file's own), against AMBF
/// 2.0 with Bullet's solver given 200 iterations instead of AMBF's default 10
/// (`ambf_plugins/solver_iterations`; tests/data/README.md): the default simulator, replaying
/// the efforts that acted. Measured max |q − q_AMBF| over all joints: 7.9e-5 rad up to 0.1 s
/// and 1.1e-4 rad up to 0.278 s, just before the first joint limit (0.279 s). Asserted with
/// margin: 1.5e-4 and 4e-4 rad. Against the same experiment recorded with AMBF's 10
/// iterations the model is 2.6e-3 and 6.4e-3 rad away: asserted above 1e-3 (the difference
/// is the solver's, not the model's).
#[test]
fn kuka_effort_step_matches_ambf_with_a_converged_solver() {
    let (at_100_ms, worst) = effort_step_error("kuka_effort_step_200_iterations.csv");
    println!("max |q − q_AMBF(200 iterations)|: {at_100_ms:.2e} rad up to 0.1 s, {worst:.2e} up to 0.278 s");
    assert!(at_100_ms < 1.5e-4, "{at_100_ms} up to 0.1 s");
    assert!(worst < 4e-4, "{worst} up to 0.278 s");
    let (at_100_ms, worst) = effort_step_error("kuka_effort_step_10_iterations.csv");
    println!("max |q − q_AMBF(10 iterations)|: {at_100_ms:.2e} rad up to 0.1 s, {worst:.2e} up to 0.278 s");
    assert!(at_100_ms > 1e-3 && worst > 1e-3, "{at_100_ms}, {worst}");
}

/// The default simulator replays a recorded effort step (tests/data): the max |q − q_AMBF|
/// over all joints up to 0.1 s and up to 0.278 s (no joint limit reached).
fn effort_step_error(recording: &str) -> (f64, f64) {
    let model = ambf_model::Model::from_adf(
        &common::manifest().join("../../models/blender-kuka.yaml"),
        &ambf_description::LoadOptions::default(),
    )
    .expect("KUKA model");
    assert_eq!(model.gravity, ambf_spatial::Vec3::zeros());
    let n = model.nv;
    let csv = std::fs::read_to_string(common::manifest().join("tests/data").join(recording))
        .expect("recording");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let column = |prefix: &str, name: &str| {
        header
            .iter()
            .position(|c| *c == format!("{prefix}_{name}"))
            .unwrap_or_else(|| panic!("no column {prefix}_{name}"))
    };
    let names: Vec<&str> = model.joint_names().collect();
    let (qc, tc): (Vec<usize>, Vec<usize>) = names
        .iter()
        .map(|name| (column("q", name), column("tau", name)))
        .unzip();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    assert_eq!(rows.len(), 1500);
    let opts = SimOptions {
        integrator: Integrator::SemiImplicitEuler,
        latency_steps: 0,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model, opts);
    // Row k's efforts act over (t_k, t_k + 1 ms]; the first step had none.
    let mut acting = vec![0.0; n];
    let mut worst = 0.0f64;
    let mut at_100_ms = f64::NAN;
    for row in &rows {
        let t = row[0];
        if t > 0.2785 {
            break;
        }
        let r = sim.step(&acting).unwrap();
        assert!(!r.any_limit(), "no limit before 0.279 s (t = {})", r.t);
        let err = (0..n)
            .map(|j| (sim.q()[j] - row[qc[j]]).abs())
            .fold(0.0, f64::max);
        worst = worst.max(err);
        if (t - 0.1).abs() < 1e-6 {
            at_100_ms = worst;
        }
        for j in 0..n {
            acting[j] = row[tc[j]];
        }
    }
    (at_100_ms, worst)
}
