//! The base parameters: analytic counts on one- and two-link arms, and on random trees and the
//! KUKA the defining property — every torque at new states is the base regressor times the
//! base parameters, for any π — with the rank checked against an SVD of the same stack.
mod common;
use ambf_algorithms::*;
use ambf_model::{JointKind, LinkSpec, Model};
use ambf_spatial::{Inertia, Mat3, Se3, Vec3};
use common::{random_tree, Rng};
use nalgebra::{DMatrix, DVector};

fn states(model: &Model, rng: &mut Rng, k: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    (0..k)
        .map(|_| {
            (
                rng.vec(model.nv, 2.0),
                rng.vec(model.nv, 2.0),
                rng.vec(model.nv, 2.0),
            )
        })
        .collect()
}

fn link(name: &str, parent: usize, placement: Se3) -> LinkSpec {
    LinkSpec {
        name: name.into(),
        parent,
        kind: JointKind::Revolute,
        joint_placement: placement,
        inertia: Inertia::from_com(1.0, Vec3::new(0.2, 0.05, 0.1), Mat3::identity() * 0.01),
        limits: (-3.0, 3.0),
    }
}

#[test]
fn one_revolute_link_has_the_analytic_base_parameters() {
    let mut rng = Rng::new(1);
    // Axis (z) along gravity: only the inertia about the axis is seen, τ = I_zz q̈.
    let vertical =
        Model::from_links(&[link("a", 0, Se3::identity())], Vec3::new(0.0, 0.0, -9.81)).unwrap();
    let mut d = Data::new(&vertical);
    let b = base_parameters(&vertical, &mut d, &states(&vertical, &mut rng, 30), 1e-8).unwrap();
    assert_eq!(b.len(), 1);
    assert_eq!(b.describe(&vertical, 0), "Izz[a]");
    // Axis across gravity: τ = I_zz q̈ + g (m x sin q + m y cos q)-like terms: I_zz, mx, my.
    let horizontal =
        Model::from_links(&[link("a", 0, Se3::identity())], Vec3::new(-9.81, 0.0, 0.0)).unwrap();
    let mut d = Data::new(&horizontal);
    let b = base_parameters(
        &horizontal,
        &mut d,
        &states(&horizontal, &mut rng, 30),
        1e-8,
    )
    .unwrap();
    let mut names: Vec<String> = (0..b.len()).map(|i| b.describe(&horizontal, i)).collect();
    names.sort();
    assert_eq!(names, ["Izz[a]", "mx[a]", "my[a]"]);
}

#[test]
fn two_parallel_links_fold_the_second_mass_into_the_first() {
    // A planar two-link arm (parallel z axes, 0.5 m apart, gravity in the plane): 3 + 3 base
    // parameters; the second link's mass folds into the first's Izz and mx (ℓ² m₂, ℓ m₂).
    let mut rng = Rng::new(2);
    let l = 0.5;
    let m = Model::from_links(
        &[
            link("a", 0, Se3::identity()),
            link("b", 1, Se3::from_translation(Vec3::new(l, 0.0, 0.0))),
        ],
        Vec3::new(0.0, -9.81, 0.0),
    )
    .unwrap();
    let mut d = Data::new(&m);
    let b = base_parameters(&m, &mut d, &states(&m, &mut rng, 40), 1e-8).unwrap();
    assert_eq!(
        b.len(),
        6,
        "{:?}",
        (0..b.len()).map(|i| b.describe(&m, i)).collect::<Vec<_>>()
    );
    // β for the unit mass of link b alone: its weight in each base parameter.
    let mut pi = vec![0.0; 20];
    pi[10] = 1.0;
    let beta = b.of(&pi);
    let mut weights: Vec<f64> = beta.iter().copied().filter(|w| w.abs() > 1e-9).collect();
    weights.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(weights.len(), 2, "{beta:?}");
    assert!(
        (weights[0] - l * l).abs() < 1e-9 && (weights[1] - l).abs() < 1e-9,
        "{weights:?}"
    );
}

#[test]
fn the_base_regressor_reproduces_every_torque() {
    let mut rng = Rng::new(3);
    let mut models: Vec<Model> = (0..4).map(|s| random_tree(6, 10 + s, true)).collect();
    models.push(common::shipped_model("kuka"));
    for model in models {
        let mut d = Data::new(&model);
        let (n, np) = (model.nv, LINK_PARAMETERS * model.nv);
        let fit = states(&model, &mut rng, 6 * LINK_PARAMETERS);
        let b = base_parameters(&model, &mut d, &fit, 1e-8).unwrap();
        // The rank by a second algorithm: the singular values of the same stack.
        let mut w = DMatrix::zeros(n * fit.len(), np);
        for (k, (q, qd, qdd)) in fit.iter().enumerate() {
            let y = joint_torque_regressor(&model, &mut d, q, qd, qdd).unwrap();
            w.view_mut((k * n, 0), (n, np)).copy_from(y);
        }
        let sv = w.singular_values();
        let top = sv.max();
        let rank = sv.iter().filter(|&&s| s > 1e-8 * top).count();
        assert_eq!(b.len(), rank, "QR and SVD ranks");
        // Any π: Y π = Y[:, independent] (K π) at states not used for the fit.
        for (q, qd, qdd) in states(&model, &mut rng, 5) {
            let y = joint_torque_regressor(&model, &mut d, &q, &qd, &qdd)
                .unwrap()
                .clone();
            let pi = rng.vec(np, 1.0);
            let beta = b.of(&pi);
            let tau = &y * DVector::from_vec(pi.clone());
            for r in 0..n {
                let base: f64 = b
                    .independent
                    .iter()
                    .zip(&beta)
                    .map(|(&c, bi)| y[(r, c)] * bi)
                    .sum();
                let scale = 1.0 + tau[r].abs();
                assert!(
                    (base - tau[r]).abs() < 1e-8 * scale,
                    "row {r}: {base} vs {}",
                    tau[r]
                );
            }
        }
        println!("{} joints: {} base parameters of {np}", n, b.len());
    }
}
