//! The full (closed-loop) MTM, PSM and ECM in the closed-loop simulator: gravity
//! compensation holds each arm, the loops stay closed, and the undamped mechanism
//! conserves energy.
use ambf_control::{ClosedGravityCompensation, Controller, RobotState};
use ambf_model::Model;
use ambf_simulation::{ClosedLoopSimulator, Integrator};
use ambf_spatial::Vec3;
use std::sync::Arc;

fn load(name: &str) -> Model {
    ambf_test_support::models::shipped(name)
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

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The soft closure's Baumgarte law on a hinge loop (CFM 0): each step sets
/// `K q̇⁺ = −(ERP/dt) φ`, so an opened loop at rest without gravity closes geometrically,
/// `φ_k ≈ (1 − ERP)^k φ_0` (to first order in φ). The MTM's loop is a hinge.
#[test]
fn soft_closure_closes_an_opened_loop_at_the_erp_rate() {
    use ambf_simulation::{LoopMode, SimOptions, Simulator, SoftClosure};
    let mut model = load("mtm");
    model.gravity = Vec3::zeros();
    for erp in [0.1, 0.3] {
        let soft = SoftClosure {
            erp,
            ..SoftClosure::default()
        };
        let mut sim = Simulator::new(
            model.clone(),
            SimOptions {
                loops: LoopMode::Soft(soft),
                ..SimOptions::ideal(Integrator::SemiImplicitEuler)
            },
        );
        // A closed pose from the exact plant, then the passive joints moved by 1 mrad.
        let exact =
            ClosedLoopSimulator::new(model.clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let mut q = exact.q().to_vec();
        for (k, qk) in q.iter_mut().enumerate() {
            if !exact.actuated().contains(&k) {
                *qk += 1e-3;
            }
        }
        sim.reset(&q, &vec![0.0; model.nv]).unwrap();
        let phi0 = sim.closure_residual();
        assert!(phi0 > 1e-5, "the loop was opened: {phi0}");
        let zero = vec![0.0; model.nv];
        for _ in 0..10 {
            sim.step(&zero).unwrap();
        }
        let ratio = sim.closure_residual() / phi0;
        let expected = (1.0 - erp).powi(10);
        eprintln!("erp {erp}: residual ratio after 10 steps {ratio:.4} (expected {expected:.4})");
        assert!(
            (ratio - expected).abs() < 0.02 * expected,
            "{ratio} vs {expected}"
        );
    }
}

/// AMBF's soft closure with the closed-loop gravity compensation: at the equilibrium the
/// impulse carries the loop forces exactly, so the arm holds its pose for 2 s and the loops
/// stay closed; without compensation it falls.
#[test]
fn soft_closure_holds_the_compensated_arms() {
    use ambf_simulation::{LoopMode, SimOptions, Simulator, SoftClosure};
    for name in ["mtm", "psm", "ecm"] {
        let model = load(name);
        let exact =
            ClosedLoopSimulator::new(model.clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let actuated = exact.actuated().to_vec();
        let mut closed = exact;
        closed
            .reset(&pose(&model, &actuated), &vec![0.0; actuated.len()])
            .unwrap();
        let q0 = closed.q().to_vec();
        let run = |compensate: bool| {
            let mut sim = Simulator::new(
                model.clone(),
                SimOptions {
                    loops: LoopMode::Soft(SoftClosure::default()),
                    latency_steps: 0,
                    joint_limits: false,
                    ..SimOptions::default()
                },
            );
            sim.reset(&q0, &vec![0.0; model.nv]).unwrap();
            let mut ctl = ClosedGravityCompensation::new(Arc::new(model.clone()));
            let mut tau = vec![0.0; model.nv];
            let mut residual: f64 = 0.0;
            for _ in 0..2000 {
                let (q, qd) = (sim.q().to_vec(), sim.qd().to_vec());
                if compensate {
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
                }
                sim.step(&tau).unwrap();
                residual = residual.max(sim.closure_residual());
            }
            (max_abs_diff(sim.q(), &q0), residual)
        };
        let (drift, residual) = run(true);
        let (fall, _) = run(false);
        eprintln!("{name}: soft closure, drift {drift:.2e} rad in 2 s, residual ≤ {residual:.1e} m; uncompensated {fall:.2e}");
        assert!(drift < 1e-6, "{name}: drift {drift}");
        assert!(residual < 1e-9, "{name}: residual {residual}");
        assert!(
            fall > 1e-2,
            "{name}: the uncompensated arm did not fall ({fall})"
        );
    }
}

/// Body damping on the rigidly closed plant: the damped momentum projected with the closed
/// inertia never adds energy, the loops stay closed, and the motion decays.
#[test]
fn body_damping_on_the_closed_plant_dissipates() {
    use ambf_simulation::SimOptions;
    let mut model = load("mtm");
    model.gravity = Vec3::zeros();
    for (k, b) in model.bodies.iter_mut().enumerate() {
        b.damping_linear = 0.05 * (k % 3) as f64;
        b.damping_angular = 0.3;
    }
    let mut sim = ClosedLoopSimulator::with_options(
        model.clone(),
        SimOptions {
            latency_steps: 0,
            joint_limits: false,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let actuated = sim.actuated().to_vec();
    let va: Vec<f64> = (0..actuated.len()).map(|c| 0.5 - 0.1 * c as f64).collect();
    sim.reset(&pose(&model, &actuated), &va).unwrap();
    let zero = vec![0.0; model.nv];
    let mut e = sim.energy();
    let e0 = e;
    for _ in 0..2000 {
        sim.step(&zero).unwrap();
        let e1 = sim.energy();
        assert!(e1 <= e * (1.0 + 1e-9), "energy grew: {e} -> {e1}");
        assert!(sim.closure_residual() < 1e-9);
        e = e1;
    }
    eprintln!("closed MTM with body damping: kinetic energy {e0:.3e} -> {e:.3e} J in 2 s");
    assert!(e < 0.9 * e0, "no dissipation: {e0} -> {e}");
}

/// The soft closure follows the rigid one while the arm falls freely: the Baumgarte impulse
/// keeps the loop error at O(dt) and the motion within a small distance of the exact plant's.
#[test]
fn soft_closure_tracks_the_exact_plant_in_free_fall() {
    use ambf_simulation::{LoopMode, SimOptions, Simulator, SoftClosure};
    for name in ["mtm", "psm", "ecm"] {
        let model = load(name);
        let mut exact =
            ClosedLoopSimulator::new(model.clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let actuated = exact.actuated().to_vec();
        exact
            .reset(&pose(&model, &actuated), &vec![0.0; actuated.len()])
            .unwrap();
        let mut soft = Simulator::new(
            model.clone(),
            SimOptions {
                loops: LoopMode::Soft(SoftClosure::default()),
                ..SimOptions::ideal(Integrator::SemiImplicitEuler)
            },
        );
        soft.reset(exact.q(), &vec![0.0; model.nv]).unwrap();
        let q_start = exact.q().to_vec();
        let zero = vec![0.0; model.nv];
        let mut residual: f64 = 0.0;
        for _ in 0..300 {
            exact.step(&zero).unwrap();
            soft.step(&zero).unwrap();
            residual = residual.max(soft.closure_residual());
        }
        let (gap, moved) = (
            max_abs_diff(soft.q(), exact.q()),
            max_abs_diff(exact.q(), &q_start),
        );
        eprintln!("{name}: after 0.3 s of free fall the soft plant is {gap:.2e} rad from the exact one (which moved {moved:.2e}); soft residual ≤ {residual:.1e} m");
        assert!(moved > 1e-2, "{name}: the arm did not fall");
        assert!(gap < 0.05 * moved, "{name}: gap {gap} vs motion {moved}");
        assert!(residual < 1e-3, "{name}: residual {residual}");
    }
}
