//! The full (closed-loop) MTM, PSM and ECM in the closed-loop simulator: gravity
//! compensation holds each arm, the loops stay closed, and the undamped mechanism
//! conserves energy.
use ambf_control::{ClosedGravityCompensation, Controller, RobotState};
use ambf_description::LoadOptions;
use ambf_model::Model;
use ambf_simulation::{ClosedLoopSimulator, Integrator};
use ambf_spatial::Vec3;
use std::path::PathBuf;
use std::sync::Arc;

fn load(name: &str) -> Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(format!("blender-{name}.yaml"));
    Model::from_adf(
        &p,
        &LoadOptions {
            gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
            ..Default::default()
        },
    )
    .unwrap()
}

/// A non-trivial pose: every actuated joint a quarter of the way to its upper limit.
fn pose(m: &Model, actuated: &[usize]) -> Vec<f64> {
    let mut q = vec![0.0; m.nv];
    for &k in actuated {
        let (lo, hi) = (m.lower[k].max(-1.5), m.upper[k].min(1.5));
        q[k] = 0.5 * (lo + hi) + 0.25 * (hi - lo) * 0.5;
    }
    q
}

#[test]
fn gravity_compensation_holds_the_full_arms() {
    let seconds = 10.0;
    for name in ["mtm", "psm", "ecm"] {
        let model = load(name);
        let mut ctl = ClosedGravityCompensation::new(Arc::new(model.clone()));
        let mut sim =
            ClosedLoopSimulator::new(model.clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let actuated = sim.actuated().to_vec();
        sim.reset(&pose(&model, &actuated), &vec![0.0; actuated.len()])
            .unwrap();
        let q0 = sim.q().to_vec();
        let mut tau = vec![0.0; model.nv];
        let steps = (seconds / 1e-3) as usize;
        let mut residual: f64 = 0.0;
        for _ in 0..steps {
            let (q, qd) = (sim.q().to_vec(), sim.qd().to_vec());
            ctl.update(
                &RobotState {
                    t: sim.t(),
                    q: &q,
                    qd: &qd,
                    wrench_ext: None,
                },
                &mut tau,
            )
            .unwrap();
            sim.step(&tau).unwrap();
            residual = residual.max(sim.closure_residual());
        }
        let drift = sim
            .q()
            .iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: drift {drift:.2e} rad over {seconds} s, closure residual ≤ {residual:.1e} m"
        );
        assert!(drift < 1e-6, "{name}: drift {drift}");
        assert!(residual < 1e-9, "{name}: closure residual {residual}");
        // Without compensation the same arm falls: the test can fail.
        let mut free =
            ClosedLoopSimulator::new(model.clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        free.reset(&pose(&model, &actuated), &vec![0.0; actuated.len()])
            .unwrap();
        for _ in 0..200 {
            free.step(&vec![0.0; model.nv]).unwrap();
        }
        let fall = free
            .q()
            .iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            fall > 1e-3,
            "{name}: uncompensated arm did not move ({fall})"
        );
    }
}

#[test]
fn undamped_closed_arms_conserve_energy_with_rk4() {
    let seconds = 10.0;
    for name in ["mtm", "psm", "ecm"] {
        let model = load(name);
        let mut sim = ClosedLoopSimulator::new(model.clone(), 1e-3, Integrator::Rk4).unwrap();
        let actuated = sim.actuated().to_vec();
        let va: Vec<f64> = (0..actuated.len())
            .map(|c| 0.3 * ((c as f64) * 1.7).sin())
            .collect();
        sim.reset(&pose(&model, &actuated), &va).unwrap();
        let e0 = sim.energy();
        let zero = vec![0.0; model.nv];
        let mut worst: f64 = 0.0;
        for _ in 0..(seconds / 1e-3) as usize {
            sim.step(&zero).unwrap();
            worst = worst.max((sim.energy() - e0).abs() / e0.abs().max(1e-9));
        }
        eprintln!("{name}: relative energy drift {worst:.2e} over {seconds} s");
        assert!(worst < 1e-5, "{name}: {worst}");
    }
}
