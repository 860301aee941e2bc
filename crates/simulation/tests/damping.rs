//! Body damping: the scalar fast path, the general O(n) projection against a dense
//! computation, and what the projection keeps.
mod common;
use ambf_algorithms::{
    crba, forward_kinematics, frame_jacobian_from_kinematics, Data, ReferenceFrame,
};
use ambf_model::Model;
use ambf_simulation::damping::damping_factor;
use ambf_simulation::{BodyDamping, SimOptions, Simulator};
use ambf_spatial::{Mat6, Vec3};
use approx::assert_relative_eq;
use nalgebra::DVector;

/// Dense `M⁻¹ Σ_i J_iᵀ I_i D_i J_i q̇` with COM Jacobians in world-aligned COM frames and
/// `I_i = diag(m 1, R I_c Rᵀ)`, using each body's own factors or (d_lin, d_ang).
fn dense(model: &Model, q: &[f64], qd: &[f64], dt: f64, factors: Option<(f64, f64)>) -> Vec<f64> {
    let n = model.nv;
    let mut data = Data::new(model);
    let m = crba(model, &mut data, q).unwrap().clone();
    forward_kinematics(model, &mut data, q).unwrap();
    let v = DVector::from_column_slice(qd);
    let mut rhs = DVector::zeros(n);
    for b in model.bodies.iter().filter(|b| b.link >= 1) {
        let j = frame_jacobian_from_kinematics(
            model,
            &mut data,
            b.link,
            &b.com_placement,
            ReferenceFrame::LocalWorldAligned,
        )
        .unwrap()
        .clone();
        let r = data.o_m_i[b.link].rot * b.com_placement.rot;
        let mut inertia = Mat6::zeros();
        inertia
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ambf_spatial::Mat3::identity() * b.mass));
        inertia
            .fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(r * b.inertia * r.transpose()));
        let (dl, da) = factors.unwrap_or((b.damping_linear, b.damping_angular));
        let (sl, sa) = (damping_factor(dl, dt), damping_factor(da, dt));
        let d = Mat6::from_diagonal(&nalgebra::Vector6::new(sl, sl, sl, sa, sa, sa));
        let jt = j.transpose();
        rhs += &jt * (inertia * (d * (&j * &v)));
    }
    let sol = m.cholesky().unwrap().solve(&rhs);
    sol.iter().copied().collect()
}

#[test]
fn uniform_factors_take_the_scalar_path_and_the_general_path_agrees() {
    let model = common::kuka();
    let dt = 0.001;
    let mut damping = BodyDamping::new(&model, dt);
    let s = (1.0f64 - 0.95).powf(dt);
    assert_eq!(damping.uniform_factor(), Some(s));
    let mut data = Data::new(&model);
    let mut rng = common::Rng::new(7);
    for _ in 0..20 {
        let q = rng.vec(7, 2.0);
        let qd = rng.vec(7, 3.0);
        let (mut fast, mut general) = (vec![0.0; 7], vec![0.0; 7]);
        damping
            .apply(&model, &mut data, &q, &qd, &mut fast)
            .unwrap();
        damping
            .apply_general(&model, &mut data, &q, &qd, &mut general)
            .unwrap();
        for j in 0..7 {
            assert_relative_eq!(fast[j], s * qd[j], epsilon = 1e-15);
            assert_relative_eq!(general[j], fast[j], epsilon = 1e-12, max_relative = 1e-11);
        }
        let d = dense(&model, &q, &qd, dt, None);
        for j in 0..7 {
            assert_relative_eq!(general[j], d[j], epsilon = 1e-11, max_relative = 1e-10);
        }
    }
}

#[test]
fn unequal_factors_match_the_dense_projection_and_never_add_energy() {
    let model = common::kuka();
    let dt = 0.001;
    let mut data = Data::new(&model);
    let mut rng = common::Rng::new(11);
    for (dl, da) in [(0.95, 0.2), (0.0, 0.99), (0.5, 0.0)] {
        // A large step makes the factors far from 1 so the difference is visible.
        for dt in [dt, 0.2] {
            let mut damping = BodyDamping::with_factors(&model, dt, dl, da);
            assert_eq!(damping.uniform_factor(), None);
            let q = rng.vec(7, 2.0);
            let qd = rng.vec(7, 3.0);
            let mut out = vec![0.0; 7];
            damping.apply(&model, &mut data, &q, &qd, &mut out).unwrap();
            let d = dense(&model, &q, &qd, dt, Some((dl, da)));
            for j in 0..7 {
                assert_relative_eq!(out[j], d[j], epsilon = 1e-11, max_relative = 1e-10);
            }
            // Projection in the mass metric: T(q̇⁺) ≤ Σ ½ (D v)ᵀ I (D v) ≤ T(q̇).
            let t0 = ambf_algorithms::kinetic_energy(&model, &mut data, &q, &qd).unwrap();
            let t1 = ambf_algorithms::kinetic_energy(&model, &mut data, &q, &out).unwrap();
            assert!(t1 <= t0 * (1.0 + 1e-12), "{t1} > {t0}");
            // And it is not the scalar fast path with either factor.
            let s_l = damping_factor(dl, dt);
            let s_a = damping_factor(da, dt);
            if dt > 0.1 {
                let differs =
                    |s: f64| (0..7).any(|j| (out[j] - s * qd[j]).abs() > 1e-6 * qd[j].abs());
                assert!(differs(s_l) && differs(s_a));
            }
        }
    }
}

/// A pure translation only feels the linear factor; a rotation about a body's own COM only the
/// angular one.
#[test]
fn translation_feels_only_linear_and_spin_about_com_only_angular_damping() {
    let dt = 0.01;
    let slider = common::slider(2.0, Vec3::zeros());
    let mut data = Data::new(&slider);
    let mut d = BodyDamping::with_factors(&slider, dt, 0.9, 0.3);
    let mut out = [0.0];
    d.apply(&slider, &mut data, &[0.1], &[1.5], &mut out)
        .unwrap();
    assert_relative_eq!(out[0], 1.5 * damping_factor(0.9, dt), epsilon = 1e-14);

    let spinner = common::pendulum(2.0, 0.0, (f64::NEG_INFINITY, f64::INFINITY));
    let mut data = Data::new(&spinner);
    let mut d = BodyDamping::with_factors(&spinner, dt, 0.9, 0.3);
    d.apply(&spinner, &mut data, &[0.4], &[2.0], &mut out)
        .unwrap();
    assert_relative_eq!(out[0], 2.0 * damping_factor(0.3, dt), epsilon = 1e-14);
}

/// The simulator picks the general path by itself when a file gives unequal factors, and a
/// damped free KUKA loses energy monotonically.
#[test]
fn simulator_uses_each_bodys_factors() {
    let mut model = common::kuka();
    for (k, b) in model.bodies.iter_mut().enumerate() {
        b.damping_linear = 0.9;
        b.damping_angular = if k % 2 == 0 { 0.5 } else { 0.95 };
    }
    let opts = SimOptions {
        latency_steps: 0,
        joint_limits: false,
        ..SimOptions::default()
    };
    let mut sim = Simulator::new(model.clone(), opts);
    let mut plain = Simulator::new(model.clone(), opts);
    let q0 = [0.4, 2.9, 0.3, 0.4, -0.5, 0.3, 0.2];
    let qd0 = [0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5];
    sim.reset(&q0, &qd0).unwrap();
    plain.reset(&q0, &qd0).unwrap();
    // Reference: one step by hand with the dense projection, q̇⁺ = D q̇ + dt·q̈(q, q̇) (the
    // acceleration at the velocity before the damping).
    let d = dense(&model, &q0, &qd0, 0.001, None);
    let mut data = Data::new(&model);
    let a = ambf_algorithms::aba(&model, &mut data, &q0, &qd0, &[0.0; 7])
        .unwrap()
        .clone();
    sim.step(&[0.0; 7]).unwrap();
    for j in 0..7 {
        let qd1 = d[j] + 0.001 * a[j];
        assert_relative_eq!(sim.qd()[j], qd1, epsilon = 1e-12);
        assert_relative_eq!(sim.q()[j], q0[j] + 0.001 * qd1, epsilon = 1e-12);
    }
    let mut e_prev = sim.energy();
    for _ in 0..500 {
        sim.step(&[0.0; 7]).unwrap();
        let e = sim.energy();
        assert!(e <= e_prev + 1e-9 * e_prev.abs(), "{e} > {e_prev}");
        e_prev = e;
    }
}
