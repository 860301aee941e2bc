//! The shipped gravity-hold scenarios on the restated AMBF world (`--plant bullet`: AMBF's
//! Bullet world with its default 10 solver iterations, driven as AMBF is in lock-step),
//! with the exact gravity torques and with the ones AMBF's solver needs
//! (`controller.ambf_solver_iterations: 10`), 2 s each.
use ambf_scenario::{Prepared, RunOptions, Scenario};
use ambf_simulation::BulletPlant;
use std::path::{Path, PathBuf};

/// The largest joint drift of a 2 s run of `name` on the restated world, the law with
/// `ambf_solver_iterations` when given, after an approach of `approach` s when given.
fn drift(name: &str, ambf_solver_iterations: Option<usize>, approach: Option<f64>) -> f64 {
    let p: PathBuf =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.yaml"));
    let mut o = vec![("duration".to_string(), "2".to_string())];
    if let Some(n) = ambf_solver_iterations {
        o.push((
            "controller.ambf_solver_iterations".to_string(),
            n.to_string(),
        ));
    }
    let s = Scenario::load_with(&p, &o).unwrap_or_else(|e| panic!("{e}"));
    let plant = BulletPlant::new((*s.model).clone(), 10).unwrap();
    let opts = RunOptions::default();
    let mut prepared = Prepared::with_plant(s, plant, &opts).unwrap();
    if let Some(seconds) = approach {
        prepared.approach(seconds).unwrap();
    }
    prepared.run(&opts).unwrap().summary.drift
}

/// The KUKA at the scenario's bent pose, approached first. Measured: the exact torques let
/// it creep 8.5e-2 rad (AMBF itself at 10 iterations: 8.0e-2), the holding efforts 5.4e-4
/// (AMBF: 8.5e-4).
#[test]
fn on_the_restated_world_only_the_solver_aware_law_holds_the_kuka() {
    let exact = drift("kuka_gravity_hold", None, Some(2.0));
    let aware = drift("kuka_gravity_hold", Some(10), Some(2.0));
    assert!(exact > 3e-2, "exact gravity torques: {exact:.2e} rad");
    assert!(aware < 1e-3, "AMBF's holding efforts: {aware:.2e} rad");
}

/// The full MTM (closed, 3 loop closures), approached to the scenario's pose first.
/// Measured: the exact closed-model torques let it creep 4.7e-2 rad, the holding efforts
/// 4.2e-4 (AMBF itself at 10 iterations: 5.9e-4). Straight from the reset (no approach), the
/// unforced first step sets the light arm moving, and the holding efforts end 1.1e-2 rad from
/// the start (AMBF: 1.1e-2 as well).
#[test]
fn on_the_restated_world_only_the_solver_aware_law_holds_the_full_mtm() {
    let exact = drift("mtm_full_gravity_hold", None, Some(2.0));
    let aware = drift("mtm_full_gravity_hold", Some(10), Some(2.0));
    assert!(exact > 1e-2, "exact gravity torques: {exact:.2e} rad");
    assert!(aware < 1e-3, "AMBF's holding efforts: {aware:.2e} rad");
}
