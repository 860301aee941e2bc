//! Rough per-step cost of the KUKA in each configuration.
//! `cargo run --release -p ambf-simulation --example step_cost`
use ambf_description::LoadOptions;
use ambf_model::Model;
use ambf_simulation::{Disturbance, Integrator, Obstacle, SimOptions, Simulator};
use ambf_spatial::Vec3;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let kuka = Model::from_adf(
        &root.join("../../models/blender-kuka.yaml"),
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .expect("KUKA model");
    let mut general = kuka.clone();
    general.bodies[3].damping_angular = 0.5;
    let cases: Vec<(&str, Model, SimOptions, bool)> = vec![
        (
            "semi-implicit Euler, AMBF defaults",
            kuka.clone(),
            SimOptions::default(),
            false,
        ),
        (
            "  + general (unequal) damping",
            general,
            SimOptions::default(),
            false,
        ),
        (
            "  + 1 disturbance, plane with 7 probes",
            kuka.clone(),
            SimOptions::default(),
            true,
        ),
        (
            "RK4, ideal",
            kuka.clone(),
            SimOptions::ideal(Integrator::Rk4),
            false,
        ),
    ];
    for (name, model, opts, external) in cases {
        let n = model.nv;
        let mut sim = Simulator::new(model, opts);
        if external {
            sim.add_disturbance(Disturbance::force(7, Vec3::zeros(), Vec3::x(), 0.0, 1e9))
                .unwrap();
            let mut plane = Obstacle::plane(Vec3::new(0.0, 0.0, -1.0), Vec3::z(), 1e4, 10.0);
            for l in 1..=n {
                plane = plane.with_probe(l, Vec3::zeros());
            }
            sim.add_obstacle(plane).unwrap();
        }
        let tau = vec![0.0; n];
        let steps = 200_000;
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            sim.reset(&vec![0.0; n], &vec![0.0; n]).unwrap();
            let t0 = Instant::now();
            for _ in 0..steps {
                if sim.step(&tau).is_err() {
                    break;
                }
            }
            best = best.min(t0.elapsed().as_secs_f64() * 1e9 / steps as f64);
        }
        println!("{name:45} {best:8.0} ns/step");
    }
}
