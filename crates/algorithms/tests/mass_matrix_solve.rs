//! `solve_mass_matrix` (ABA at rest without gravity) against M from CRBA solved densely
//! (nalgebra's Cholesky and LU), on random branching trees with revolute and prismatic
//! joints and on the shipped robots.
mod common;
use ambf_algorithms::*;
use ambf_model::Model;
use common::{random_chain, random_tree, shipped_model, Rng, SHIPPED};
use nalgebra::DVector;

fn models() -> Vec<(String, Model)> {
    let mut v: Vec<(String, Model)> = (1..=6)
        .map(|s| (format!("tree {s}"), random_tree(8, s + 10, true)))
        .collect();
    v.extend((1..=3).map(|s| (format!("chain {s}"), random_chain(6, s + 60, true))));
    v.push(("tree 30".into(), random_tree(30, 78, true)));
    v.extend(SHIPPED.iter().map(|n| (n.to_string(), shipped_model(n))));
    v
}

fn relative_error(x: &DVector<f64>, reference: &DVector<f64>) -> f64 {
    (x - reference).norm() / reference.norm()
}

#[test]
fn solve_matches_crba_and_dense_factorisations() {
    let mut rng = Rng::new(31);
    for (name, model) in models() {
        let mut data = Data::new(&model);
        for k in 0..10 {
            let n = model.nv;
            let q = rng.vec(n, 2.5);
            let b = DVector::from_vec(rng.vec(n, 10.0));
            let m = crba(&model, &mut data, &q).unwrap().clone();
            let by_cholesky = m
                .clone()
                .cholesky()
                .expect("M is positive definite")
                .solve(&b);
            let by_lu = m.clone().lu().solve(&b).expect("M is invertible");
            // A state with velocities in `data` first: the solve must not see it.
            let qd = rng.vec(n, 2.0);
            aba(&model, &mut data, &q, &qd, &qd).unwrap();
            let x = solve_mass_matrix(&model, &mut data, &q, b.as_slice())
                .unwrap()
                .clone();
            for (reference, how) in [(&by_cholesky, "Cholesky"), (&by_lu, "LU")] {
                let e = relative_error(&x, reference);
                assert!(
                    e <= 1e-10,
                    "{name}, state {k}, {how}: relative error {e:.3e}"
                );
            }
        }
    }
}

#[test]
fn wrong_sizes_are_errors() {
    let model = random_tree(4, 5, true);
    let mut data = Data::new(&model);
    assert!(matches!(
        solve_mass_matrix(&model, &mut data, &[0.0; 4], &[1.0; 3]),
        Err(DynamicsError::Dimension { what: "b", .. })
    ));
    assert!(matches!(
        solve_mass_matrix(&model, &mut data, &[0.0; 5], &[1.0; 4]),
        Err(DynamicsError::Dimension { what: "q", .. })
    ));
}
