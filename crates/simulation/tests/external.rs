//! External wrenches, compliant obstacles and the force/torque sensor.
mod common;
use ambf_algorithms::{forward_kinematics, Data};
use ambf_simulation::{Disturbance, Integrator, Obstacle, SimOptions, Simulator};
use ambf_spatial::{axis_angle, Force, Se3, Vec3};
use approx::assert_relative_eq;

/// World position of a link point and world rotation of the link at q.
fn point_and_rotation(
    model: &ambf_model::Model,
    q: &[f64],
    link: usize,
    p: &Vec3,
) -> (Vec3, ambf_spatial::Mat3) {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).unwrap();
    (data.o_m_i[link].act_point(p), data.o_m_i[link].rot)
}

/// τ_ext of a wrench at a point equals the virtual work by central finite differences:
/// `τ_j = f·∂p/∂q_j + n·ω_j`, with `[ω_j]× ≈ (R(q + h e_j) − R(q − h e_j)) Rᵀ / 2h`.
/// Checked through the dynamics: one step with the disturbance equals one step with that τ
/// commanded instead.
#[test]
fn disturbance_gives_the_virtual_work_generalised_force() {
    let model = common::kuka();
    let (link, point) = (6, Vec3::new(0.03, -0.02, 0.11));
    let wrench = Force::new(Vec3::new(3.0, -1.5, 2.0), Vec3::new(0.2, 0.4, -0.3));
    let q = [0.3, -0.6, 0.9, 1.2, -0.4, 0.7, 0.1];
    let h = 1e-6;
    let mut tau_fd = [0.0; 7];
    let (_, r0) = point_and_rotation(&model, &q, link, &point);
    for (j, tau) in tau_fd.iter_mut().enumerate() {
        let (mut qp, mut qm) = (q, q);
        qp[j] += h;
        qm[j] -= h;
        let (pp, rp) = point_and_rotation(&model, &qp, link, &point);
        let (pm, rm) = point_and_rotation(&model, &qm, link, &point);
        let dp = (pp - pm) / (2.0 * h);
        let w = (rp - rm) * r0.transpose() / (2.0 * h);
        let omega = Vec3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        *tau = wrench.lin.dot(&dp) + wrench.ang.dot(&omega);
    }
    // Joint 7 does not support link 6.
    assert!(tau_fd[6].abs() < 1e-8);
    let opts = SimOptions::ideal(Integrator::SemiImplicitEuler);
    let qd = [0.2, -0.1, 0.3, 0.0, 0.1, -0.2, 0.4];
    let mut with = Simulator::new(model.clone(), opts);
    with.add_disturbance(Disturbance {
        link,
        point,
        wrench,
        t_start: 0.0,
        t_end: 0.0015,
    })
    .unwrap();
    with.reset(&q, &qd).unwrap();
    let mut commanded = Simulator::new(model.clone(), opts);
    commanded.reset(&q, &qd).unwrap();
    with.step(&[0.0; 7]).unwrap();
    commanded.step(&tau_fd).unwrap();
    for j in 0..7 {
        assert_relative_eq!(with.qd()[j], commanded.qd()[j], epsilon = 1e-9);
    }
    // The sensor on link 6 sees the wrench moved to its origin; other links see nothing.
    let sensor = Se3::new(axis_angle(&Vec3::y(), 0.3), Vec3::new(0.0, 0.01, 0.05));
    let w = with.sensor_wrench(link, &sensor).unwrap();
    let (p_w, _) = point_and_rotation(&model, &q, link, &point);
    let (o_s, _) = point_and_rotation(&model, &q, link, &sensor.trans);
    assert_relative_eq!(w.lin, wrench.lin, epsilon = 1e-14);
    assert_relative_eq!(
        w.ang,
        wrench.ang + (p_w - o_s).cross(&wrench.lin),
        epsilon = 1e-12
    );
    assert_eq!(
        with.sensor_wrench(5, &Se3::identity()).unwrap(),
        Force::zero()
    );
    // Second step (t = 1 ms) still inside the window, third (t = 2 ms) outside.
    with.step(&[0.0; 7]).unwrap();
    assert_relative_eq!(
        with.sensor_wrench(link, &sensor).unwrap().lin,
        wrench.lin,
        epsilon = 1e-14
    );
    with.step(&[0.0; 7]).unwrap();
    assert_eq!(with.sensor_wrench(link, &sensor).unwrap(), Force::zero());
}

/// A body on a vertical slider dropped onto a plane settles where k·depth = m·g; the report
/// gives the total force and the depth, and a sensor on the body reads the contact force.
#[test]
fn plane_contact_reaches_static_equilibrium() {
    let (m, g, k): (f64, f64, f64) = (2.0, 9.81, 2.0e4);
    let c = 2.0 * (k * m).sqrt() * 0.7;
    let model = common::slider(m, Vec3::new(0.0, 0.0, -g));
    let mut sim = Simulator::new(model, SimOptions::default());
    let plane = Obstacle::plane(Vec3::new(0.0, 0.0, -0.01), Vec3::new(0.0, 0.0, 2.0), k, c)
        .with_probe(1, Vec3::zeros());
    let id = sim.add_obstacle(plane).unwrap();
    sim.reset(&[0.05], &[0.0]).unwrap();
    let mut max_depth = 0.0f64;
    for _ in 0..3000 {
        let r = sim.step(&[0.0]).unwrap();
        max_depth = max_depth.max(r.contacts[id].max_depth);
    }
    let depth = m * g / k;
    assert_relative_eq!(sim.q()[0], -0.01 - depth, epsilon = 1e-9);
    assert!(sim.qd()[0].abs() < 1e-9);
    let r = sim.contact_reports()[id];
    assert_eq!(r.active_probes, 1);
    assert_relative_eq!(r.max_depth, depth, epsilon = 1e-9);
    assert_relative_eq!(r.force, Vec3::new(0.0, 0.0, m * g), epsilon = 1e-6);
    assert!(max_depth > depth, "the drop overshoots first ({max_depth})");
    let w = sim.sensor_wrench(1, &Se3::identity()).unwrap();
    assert_relative_eq!(w.lin, Vec3::new(0.0, 0.0, m * g), epsilon = 1e-6);
    assert_relative_eq!(w.ang, Vec3::zeros(), epsilon = 1e-9);
}

/// The plane never pulls: a body moving away fast gets zero force even while inside.
#[test]
fn plane_does_not_pull() {
    let plane = Obstacle::plane(Vec3::zeros(), Vec3::z(), 1e3, 100.0);
    let (f, depth) = plane
        .contact_force(&Vec3::new(0.0, 0.0, -0.001), &Vec3::new(0.0, 0.0, 1.0))
        .unwrap();
    assert_eq!(f, Vec3::zeros());
    assert_relative_eq!(depth, 0.001);
    assert!(plane
        .contact_force(&Vec3::new(0.0, 0.0, 0.001), &Vec3::zeros())
        .is_none());
    let rough = plane.clone().with_friction(3.0);
    let (f, _) = rough
        .contact_force(&Vec3::new(0.0, 0.0, -0.001), &Vec3::new(0.5, 0.0, 0.0))
        .unwrap();
    assert_relative_eq!(f, Vec3::new(-1.5, 0.0, 1.0), epsilon = 1e-12);
}

/// The same drop onto a rotated box top: it rests on the nearest face, depth m·g/(k cos θ)
/// along the slider for a face tilted by θ.
#[test]
fn box_contact_on_its_nearest_face() {
    let (m, g, k): (f64, f64, f64) = (1.0, 9.81, 1.0e4);
    let c = 2.0 * (k * m).sqrt();
    let model = common::slider(m, Vec3::new(0.0, 0.0, -g));
    let mut sim = Simulator::new(model, SimOptions::default());
    let theta: f64 = 0.2;
    let pose = Se3::new(axis_angle(&Vec3::x(), theta), Vec3::new(0.0, 0.0, -0.2));
    let half = Vec3::new(0.5, 0.5, 0.2);
    let id = sim
        .add_obstacle(Obstacle::cuboid(pose, half, k, c).with_probe(1, Vec3::zeros()))
        .unwrap();
    sim.reset(&[0.05], &[0.0]).unwrap();
    for _ in 0..4000 {
        sim.step(&[0.0]).unwrap();
    }
    let r = sim.contact_reports()[id];
    // Frictionless tilted face: the normal force n·F balances m·g only along the slider:
    // F_n cos θ = m g, F_n = k·δ, and δ = (top − z) cos θ.
    let f_n = m * g / theta.cos();
    assert_relative_eq!(r.force.norm(), f_n, epsilon = 1e-6);
    assert_relative_eq!(r.max_depth, f_n / k, epsilon = 1e-9);
    let n = pose.rot * Vec3::z();
    assert_relative_eq!(r.force.normalize(), n, epsilon = 1e-9);
}
