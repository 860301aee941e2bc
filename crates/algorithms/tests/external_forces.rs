//! RNEA with external forces and the link-wrench map `τ = Σ_i J_iᵀ f_i` against the same
//! sums assembled from each link's own-frame Jacobian (`frame_jacobian`, `Local`: a column
//! per joint from the world axes, a different route from RNEA's backward pass), on random
//! branching trees with revolute and prismatic joints and on the shipped robots.
mod common;
use ambf_algorithms::*;
use ambf_model::Model;
use ambf_spatial::{Force, Se3};
use common::{random_chain, random_tree, shipped_model, Rng, SHIPPED};
use nalgebra::DVector;

fn models() -> Vec<(String, Model)> {
    let mut v: Vec<(String, Model)> = (1..=6)
        .map(|s| (format!("tree {s}"), random_tree(8, s, true)))
        .collect();
    v.extend((1..=3).map(|s| (format!("chain {s}"), random_chain(6, s + 40, true))));
    v.push(("tree 30".into(), random_tree(30, 77, true)));
    v.extend(SHIPPED.iter().map(|n| (n.to_string(), shipped_model(n))));
    v
}

/// `Σ_i J_i(q)ᵀ f_i` with `J_i` the 6 × n Jacobian of link i's frame in its own axes.
fn jacobian_transpose_sum(model: &Model, data: &mut Data, q: &[f64], f: &[Force]) -> DVector<f64> {
    let mut tau = DVector::zeros(model.nv);
    for (i, fi) in f.iter().enumerate().skip(1) {
        let j = frame_jacobian(model, data, q, i, &Se3::identity(), ReferenceFrame::Local).unwrap();
        tau += j.transpose() * fi.to_vec6();
    }
    tau
}

fn random_wrenches(rng: &mut Rng, model: &Model) -> Vec<Force> {
    // Entry 0 (the world) is set too: it must be ignored.
    (0..=model.nv)
        .map(|_| Force::new(rng.vec3(20.0), rng.vec3(5.0)))
        .collect()
}

fn assert_vec_close(a: &DVector<f64>, b: &DVector<f64>, what: &str) {
    let scale = 1.0 + b.amax();
    let err = (a - b).amax();
    assert!(
        err <= 1e-10 * scale,
        "{what}: error {err:.3e} (scale {scale:.3e})\n{a}\n{b}"
    );
}

#[test]
fn rnea_with_external_forces_is_rnea_minus_jacobian_transpose_wrenches() {
    let mut rng = Rng::new(2024);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        for k in 0..10 {
            let n = model.nv;
            let (q, qd, qdd) = (rng.vec(n, 2.0), rng.vec(n, 2.0), rng.vec(n, 2.0));
            let fext = random_wrenches(&mut rng, &model);
            let expected = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone()
                - jacobian_transpose_sum(&model, &mut data, &q, &fext);
            let got = rnea_with_external_forces(&model, &mut data, &q, &qd, &qdd, &fext)
                .unwrap()
                .clone();
            assert_vec_close(&got, &expected, &format!("{name}, state {k}"));
        }
    }
}

#[test]
fn link_wrench_torques_are_the_jacobian_transpose_sum() {
    let mut rng = Rng::new(7);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        for k in 0..10 {
            let q = rng.vec(model.nv, 2.5);
            let f = random_wrenches(&mut rng, &model);
            let expected = jacobian_transpose_sum(&model, &mut data, &q, &f);
            // Whatever an earlier pass left in `data` must not matter.
            let qd = rng.vec(model.nv, 1.0);
            aba(&model, &mut data, &rng.vec(model.nv, 2.0), &qd, &qd).unwrap();
            let got = link_wrench_torques(&model, &mut data, &q, &f)
                .unwrap()
                .clone();
            assert_vec_close(&got, &expected, &format!("{name}, state {k}"));
        }
    }
}

#[test]
fn a_wrench_that_gravity_would_exert_cancels_gravity() {
    // Independent of any Jacobian: the wrench −m_i g at each link's COM (link frame) is the
    // weight's reaction, so with q̇ = q̈ = 0, RNEA with it is zero; without, it is g(q).
    let mut rng = Rng::new(99);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        let q = rng.vec(model.nv, 2.0);
        let zeros = vec![0.0; model.nv];
        forward_kinematics(&model, &mut data, &q).unwrap();
        let support: Vec<Force> = (0..=model.nv)
            .map(|i| {
                let y = &model.inertias[i];
                let w = data.o_m_i[i].rot.transpose() * (-model.gravity * y.mass);
                Force::new(w, y.com().cross(&w))
            })
            .collect();
        let tau = rnea_with_external_forces(&model, &mut data, &q, &zeros, &zeros, &support)
            .unwrap()
            .clone();
        let g = gravity(&model, &mut data, &q).unwrap().clone();
        assert!(tau.amax() <= 1e-10 * (1.0 + g.amax()), "{name}: {tau}");
        let pushed = link_wrench_torques(&model, &mut data, &q, &support)
            .unwrap()
            .clone();
        assert_vec_close(&pushed, &g, &name);
    }
}

#[test]
fn wrong_sizes_are_errors() {
    let model = random_tree(5, 3, true);
    let mut data = Data::new(&model);
    let (q, f) = (vec![0.1; 5], vec![Force::zero(); 6]);
    let short = vec![Force::zero(); 5];
    assert!(matches!(
        rnea_with_external_forces(&model, &mut data, &q, &q, &q, &short),
        Err(DynamicsError::LinkCount {
            expected: 6,
            got: 5,
            ..
        })
    ));
    assert!(matches!(
        link_wrench_torques(&model, &mut data, &q, &short),
        Err(DynamicsError::LinkCount { .. })
    ));
    assert!(matches!(
        link_wrench_torques(&model, &mut data, &q[..4], &f),
        Err(DynamicsError::Dimension { what: "q", .. })
    ));
    assert!(matches!(
        rnea_with_external_forces(&model, &mut data, &q, &q[..3], &q, &f),
        Err(DynamicsError::Dimension { what: "qd", .. })
    ));
}
