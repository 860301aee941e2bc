//! The actuation map B(q) of AMBF's sliders against virtual work: the generalized force of
//! the force pair `+â` at the child body's COM and `−â` at the parent body's is
//! `τ_j = â·∂c_child/∂q_j − â·∂c_parent/∂q_j`, here by central differences of the two COMs'
//! world positions (â held at q); and the inverses `solve`, `solve_closed` against B itself.
use ambf_algorithms::*;
use ambf_model::{EffortApplication, JointKind, LinkPoint, Model};
use ambf_spatial::Vec3;
use ambf_test_support::rng::Lcg;
use nalgebra::DMatrix;

fn load(name: &str) -> Model {
    ambf_test_support::models::shipped(name)
}

fn random_q(m: &Model, r: &mut Lcg) -> Vec<f64> {
    (0..m.nv)
        .map(|k| {
            let (lo, hi) = (m.lower[k].max(-1.5), m.upper[k].min(1.5));
            lo + (hi - lo) * r.u()
        })
        .collect()
}

fn world_point(m: &Model, d: &mut Data, q: &[f64], p: &LinkPoint) -> Vec3 {
    forward_kinematics(m, d, q).unwrap();
    d.o_m_i[p.link].act_point(&p.point)
}

/// B's column k by virtual work (central differences, step 1e-6).
fn column_by_virtual_work(m: &Model, q: &[f64], k: usize) -> Vec<f64> {
    let EffortApplication::CentralForces { parent, child } = m.effort_application[k] else {
        let mut e = vec![0.0; m.nv];
        e[k] = 1.0;
        return e;
    };
    let mut d = Data::new(m);
    forward_kinematics(m, &mut d, q).unwrap();
    let axis = d.o_m_i[k + 1].rot * Vec3::z();
    let h = 1e-6;
    (0..m.nv)
        .map(|j| {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[j] += h;
            qm[j] -= h;
            let dc = world_point(m, &mut d, &qp, &child) - world_point(m, &mut d, &qm, &child);
            let dp = world_point(m, &mut d, &qp, &parent) - world_point(m, &mut d, &qm, &parent);
            axis.dot(&(dc - dp)) / (2.0 * h)
        })
        .collect()
}

#[test]
fn the_dvrk_sliders_push_at_their_bodies_coms_and_hinges_are_generalized() {
    for name in ["psm", "ecm"] {
        let m = load(name);
        let sliders = (0..m.nv)
            .filter(|&k| m.kinds[k + 1] == JointKind::Prismatic)
            .collect::<Vec<_>>();
        assert!(!sliders.is_empty(), "{name} has a slider");
        for k in 0..m.nv {
            let central = matches!(
                m.effort_application[k],
                EffortApplication::CentralForces { .. }
            );
            assert_eq!(central, sliders.contains(&k), "{name} joint {k}");
        }
        assert!(!ActuationMap::new(&m).is_identity());
        assert!(ActuationMap::new(&m.with_generalized_efforts()).is_identity());
    }
    for name in ["kuka", "mtm"] {
        assert!(ActuationMap::new(&load(name)).is_identity(), "{name}");
    }
}

#[test]
fn b_equals_virtual_work_of_the_force_pair() {
    let mut r = Lcg(7);
    for name in ["psm", "ecm"] {
        let m = load(name);
        let mut map = ActuationMap::new(&m);
        let mut d = Data::new(&m);
        let mut largest_couple: f64 = 0.0;
        for _ in 0..20 {
            let q = random_q(&m, &mut r);
            map.update(&m, &mut d, &q).unwrap();
            let b = map.matrix(m.nv);
            for k in 0..m.nv {
                let reference = column_by_virtual_work(&m, &q, k);
                for j in 0..m.nv {
                    let err = (b[(j, k)] - reference[j]).abs();
                    assert!(
                        err < 1e-7,
                        "{name} B[{j},{k}] = {} vs {}",
                        b[(j, k)],
                        reference[j]
                    );
                    if j != k {
                        largest_couple = largest_couple.max(b[(j, k)].abs());
                    }
                }
            }
        }
        // The PSM's and ECM's insertion COMs are off the slider's line: the couple is real
        // (6 mm of lever on the ECM, more on the PSM), which is why the map matters.
        assert!(
            largest_couple > 5e-3,
            "{name}: largest couple {largest_couple} m"
        );
    }
}

#[test]
fn solve_inverts_apply_on_the_tree() {
    let mut r = Lcg(11);
    for name in ["psm", "ecm"] {
        let m = load(name);
        let mut map = ActuationMap::new(&m);
        let mut d = Data::new(&m);
        for _ in 0..20 {
            let q = random_q(&m, &mut r);
            map.update(&m, &mut d, &q).unwrap();
            let u: Vec<f64> = (0..m.nv).map(|_| 2.0 * r.u() - 1.0).collect();
            let mut tau = vec![0.0; m.nv];
            map.apply(&u, &mut tau);
            let dense = map.matrix(m.nv) * nalgebra::DVector::from_column_slice(&u);
            let mut back = vec![0.0; m.nv];
            map.solve(&tau, &mut back).unwrap();
            for j in 0..m.nv {
                assert!((tau[j] - dense[j]).abs() < 1e-14, "{name} apply");
                assert!((back[j] - u[j]).abs() < 1e-12, "{name} solve");
            }
        }
    }
}

#[test]
fn solve_closed_gives_commands_whose_actuated_forces_are_the_target() {
    let mut r = Lcg(13);
    for name in ["psm", "ecm"] {
        let m = load(name);
        let mut ld = LoopData::new(&m);
        let mut map = ActuationMap::new(&m);
        let mut d = Data::new(&m);
        let na = ld.actuated.len();
        for _ in 0..10 {
            let mut q = m.neutral();
            for &k in &ld.actuated.clone() {
                let (lo, hi) = (m.lower[k].max(-1.0), m.upper[k].min(1.0));
                q[k] = lo + (hi - lo) * (0.25 + 0.5 * r.u());
            }
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-12, 50).unwrap();
            let g: DMatrix<f64> = velocity_map(&m, &mut d, &mut ld, &q).unwrap().clone();
            map.update(&m, &mut d, &q).unwrap();
            let tau_a: Vec<f64> = (0..na).map(|_| 2.0 * r.u() - 1.0).collect();
            let mut u_a = vec![0.0; na];
            map.solve_closed(&g, &ld.actuated, &tau_a, &mut u_a)
                .unwrap();
            // Gᵀ B S_a u_a, with dense matrices.
            let mut u_tree = nalgebra::DVector::zeros(m.nv);
            for (c, &k) in ld.actuated.iter().enumerate() {
                u_tree[k] = u_a[c];
            }
            let produced = g.transpose() * map.matrix(m.nv) * u_tree;
            for c in 0..na {
                assert!(
                    (produced[c] - tau_a[c]).abs() < 1e-12,
                    "{name}: {} vs {}",
                    produced[c],
                    tau_a[c]
                );
            }
            // The commands differ from the target where the couple acts.
            let diff: f64 = u_a.iter().zip(&tau_a).map(|(a, b)| (a - b).abs()).sum();
            assert!(diff > 1e-6, "{name}: the map changed nothing");
        }
    }
}
