//! Stepping semantics: command latency, joint limits, input errors, divergence.
mod common;
use ambf_simulation::{Integrator, SimError, SimOptions, Simulator};
use ambf_spatial::Vec3;
use approx::assert_relative_eq;

fn slider_sim(latency: usize) -> Simulator {
    let opts = SimOptions {
        latency_steps: latency,
        ..SimOptions::ideal(Integrator::SemiImplicitEuler)
    };
    Simulator::new(common::slider(2.0, Vec3::zeros()), opts)
}

/// With one step of latency (AMBF over ROS) a force given to step k acts during step k + 1.
#[test]
fn command_acts_one_step_later() {
    let (f, m, dt) = (4.0, 2.0, 0.001);
    let mut sim = slider_sim(1);
    let r = sim.step(&[f]).unwrap();
    assert_eq!(r.applied_tau, &[0.0]);
    assert_eq!(sim.qd(), &[0.0]);
    let r = sim.step(&[0.0]).unwrap();
    assert_eq!(r.applied_tau, &[f]);
    assert_relative_eq!(sim.qd()[0], f / m * dt, epsilon = 1e-15);
    assert_relative_eq!(sim.q()[0], f / m * dt * dt, epsilon = 1e-18);
    sim.step(&[0.0]).unwrap();
    assert_eq!(sim.applied_tau(), &[0.0]);
    assert_relative_eq!(sim.qd()[0], f / m * dt, epsilon = 1e-15);

    // Ideal actuator: immediate.
    let mut ideal = slider_sim(0);
    ideal.step(&[f]).unwrap();
    assert_relative_eq!(ideal.qd()[0], f / m * dt, epsilon = 1e-15);

    // Two steps: the first command acts in the third step; reset clears pending commands.
    let mut slow = slider_sim(2);
    slow.step(&[f]).unwrap();
    slow.step(&[0.0]).unwrap();
    assert_eq!(slow.qd(), &[0.0]);
    slow.step(&[0.0]).unwrap();
    assert_relative_eq!(slow.qd()[0], f / m * dt, epsilon = 1e-15);
    slow.step(&[f]).unwrap();
    slow.reset(&[0.0], &[0.0]).unwrap();
    for _ in 0..3 {
        slow.step(&[0.0]).unwrap();
    }
    assert_eq!(slow.qd(), &[0.0]);
    assert_eq!(slow.t(), 0.003);
}

/// A pendulum falling onto its lower limit stops there (inelastic), the step reports the
/// joint, and it rests at the limit; with limits off it swings through.
#[test]
fn joint_limit_is_an_inelastic_stop() {
    let model = common::pendulum(1.0, 0.3, (-0.5, 0.5));
    let opts = SimOptions {
        latency_steps: 0,
        body_damping: false,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model.clone(), opts);
    // The joint axis is world y; gravity drives q towards one sign from q = 0 horizontal.
    sim.reset(&[0.0], &[0.0]).unwrap();
    let mut first_hit = None;
    for k in 0..2000 {
        let r = sim.step(&[0.0]).unwrap();
        let hit = r.any_limit();
        if hit && first_hit.is_none() {
            first_hit = Some(k);
            assert_eq!(r.limited_joints().collect::<Vec<_>>(), vec![0]);
        }
        assert!(sim.q()[0] >= -0.5 && sim.q()[0] <= 0.5);
    }
    let k = first_hit.expect("the pendulum reaches a limit");
    let q = sim.q()[0];
    assert!(q == 0.5 || q == -0.5, "rests at the limit, q = {q}");
    assert_eq!(sim.qd()[0], 0.0, "no velocity out of the range at rest");
    // Inelastic: no bounce — after the first hit it never leaves the limit.
    let mut again = Simulator::new(model.clone(), opts);
    for i in 0..2000 {
        again.step(&[0.0]).unwrap();
        if i > k {
            assert_eq!(again.q()[0], q);
        }
    }
    // A torque pulling back into the range moves it off the limit.
    let pull = if q > 0.0 { -10.0 } else { 10.0 };
    sim.step(&[pull]).unwrap();
    assert!(sim.q()[0].abs() < 0.5);
    assert!(!sim.limits_hit()[0]);

    let mut free = Simulator::new(
        model,
        SimOptions {
            joint_limits: false,
            ..opts
        },
    );
    let mut max_q = 0.0f64;
    for _ in 0..1000 {
        free.step(&[0.0]).unwrap();
        max_q = max_q.max(free.q()[0].abs());
    }
    assert!(max_q > 1.0, "without limits it swings through ({max_q})");
}

#[test]
fn wrong_sizes_and_non_finite_inputs_are_errors() {
    let model = common::kuka();
    let mut sim = Simulator::new(model, SimOptions::default());
    assert!(matches!(
        sim.step(&[0.0; 6]),
        Err(SimError::Dimension {
            what: "tau",
            expected: 7,
            got: 6
        })
    ));
    let mut tau = [0.0; 7];
    tau[3] = f64::NAN;
    assert!(matches!(
        sim.step(&tau),
        Err(SimError::NotFinite {
            what: "tau",
            index: 3
        })
    ));
    tau[3] = f64::INFINITY;
    assert!(sim.step(&tau).is_err());
    assert!(matches!(
        sim.reset(&[0.0; 8], &[0.0; 7]),
        Err(SimError::Dimension { what: "q", .. })
    ));
    assert!(matches!(
        sim.reset(&[0.0; 7], &[f64::NAN; 7]),
        Err(SimError::NotFinite { what: "qd", .. })
    ));
    // A rejected command neither advances time nor enters the latency queue.
    assert_eq!(sim.t(), 0.0);
    sim.step(&[0.0; 7]).unwrap();
    assert_eq!(sim.applied_tau(), &[0.0; 7]);
    assert!(matches!(
        sim.add_disturbance(ambf_simulation::Disturbance::force(
            8,
            Vec3::zeros(),
            Vec3::x(),
            0.0,
            1.0
        )),
        Err(SimError::UnknownLink(8))
    ));
    assert!(sim
        .add_disturbance(ambf_simulation::Disturbance::force(
            7,
            Vec3::new(f64::NAN, 0.0, 0.0),
            Vec3::x(),
            0.0,
            1.0
        ))
        .is_err());
    let bad_plane = ambf_simulation::Obstacle::plane(Vec3::zeros(), Vec3::zeros(), 1e3, 1.0);
    assert!(sim.add_obstacle(bad_plane).is_err());
    let bad_probe = ambf_simulation::Obstacle::plane(Vec3::zeros(), Vec3::z(), 1e3, 1.0)
        .with_probe(0, Vec3::zeros());
    assert!(matches!(
        sim.add_obstacle(bad_probe),
        Err(SimError::UnknownLink(0))
    ));
    assert!(sim
        .sensor_wrench(9, &ambf_spatial::Se3::identity())
        .is_err());
}

/// A state that overflows is an error, and the last finite state is kept.
#[test]
fn divergence_keeps_the_last_finite_state() {
    let model = common::kuka();
    let mut sim = Simulator::new(model, SimOptions::ideal(Integrator::SemiImplicitEuler));
    let q0 = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
    let qd0 = [1e200; 7];
    sim.reset(&q0, &qd0).unwrap();
    let e = sim.step(&[0.0; 7]).unwrap_err();
    assert!(matches!(e, SimError::Diverged { .. }), "{e}");
    // The message names the time, the first joint and what went into the step.
    let shown = e.to_string();
    assert!(
        shown.contains("at t = 0 s, first at joint 'base-link1'"),
        "{shown}"
    );
    assert!(
        shown.contains("velocities before the step up to 1e200"),
        "{shown}"
    );
    assert_eq!(sim.q(), &q0);
    assert_eq!(sim.qd(), &qd0);
    assert_eq!(sim.t(), 0.0);
    // It recovers after a reset.
    sim.reset(&q0, &[0.0; 7]).unwrap();
    sim.step(&[0.0; 7]).unwrap();
    assert!(sim.q().iter().all(|x| x.is_finite()));
}

/// A primed pipeline applies the held command for the first `latency_steps` steps.
#[test]
fn held_command_fills_the_latency_pipeline() {
    let mut sim = slider_sim(2);
    sim.hold_command(&[3.0]).unwrap();
    assert_eq!(sim.step(&[5.0]).unwrap().applied_tau, &[3.0]);
    assert_eq!(sim.step(&[6.0]).unwrap().applied_tau, &[3.0]);
    assert_eq!(sim.step(&[7.0]).unwrap().applied_tau, &[5.0]);
    assert!(sim.hold_command(&[1.0, 2.0]).is_err());
    assert!(sim.hold_command(&[f64::NAN]).is_err());
}
