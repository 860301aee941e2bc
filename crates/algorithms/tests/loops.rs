//! Closed loops of the shipped dVRK arms: the number of independent constraints (the
//! mechanism's DOF), the position closure, and — independent of the constraint Jacobian —
//! the actuated gravity torques against finite differences of the potential energy along
//! the constraint manifold.
use ambf_algorithms::*;
use ambf_model::Model;
use ambf_spatial::Vec3;
use ambf_test_support::rng::Lcg;

fn load(name: &str) -> Model {
    ambf_test_support::models::shipped(name)
}

/// Random actuated coordinates in the middle half of their ranges (passive ones from 0).
fn random_pose(m: &Model, ld: &LoopData, r: &mut Lcg) -> Vec<f64> {
    let mut q = vec![0.0; m.nv];
    for &k in &ld.actuated {
        let (lo, hi) = (m.lower[k].max(-1.5), m.upper[k].min(1.5));
        let mid = 0.5 * (lo + hi);
        q[k] = mid + 0.5 * (hi - lo) * (r.u() - 0.5);
    }
    q
}

#[test]
fn mechanism_degrees_of_freedom() {
    // MTM: 9 tree joints, one planar hinge closure (2 independent rows of 5) → 7 DOF.
    // PSM: 11 tree joints, two planar hinges and the RCM point (consistent with them) → 7.
    // ECM: 8 tree joints, the same structure → 4.
    for (name, dof) in [("mtm", 7), ("psm", 7), ("ecm", 4)] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut q = vec![0.0; m.nv];
        solve_closure(&m, &mut d, &mut ld, &mut q, 1e-12, 50).unwrap();
        let rank = constraint_rank(&m, &mut d, &mut ld, &q).unwrap();
        assert_eq!(m.nv - rank, dof, "{name}: rank {rank}");
        assert_eq!(
            ld.actuated.len(),
            dof,
            "{name}: actuated set from the ADF's passive flags"
        );
    }
}

#[test]
fn closure_converges_from_far_starts_and_reports_failure() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut r = Lcg(11);
        for _ in 0..20 {
            let mut q = random_pose(&m, &ld, &mut r);
            let qa: Vec<f64> = ld.actuated.iter().map(|&k| q[k]).collect();
            let rep = solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 50)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(
                rep.pivot_residual < 1e-10 && rep.iterations <= 12,
                "{name}: {rep:?}"
            );
            // The actuated coordinates are untouched.
            assert!(ld.actuated.iter().zip(&qa).all(|(&k, &v)| q[k] == v));
        }
    }
    // A loop that cannot close: move a closure's pivot 1 m away.
    let mut m = load("mtm");
    m.loops[0].frame_b.trans += Vec3::new(1.0, 0.0, 0.0);
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    let mut q = vec![0.0; m.nv];
    match solve_closure(&m, &mut d, &mut ld, &mut q, 1e-10, 30) {
        Err(LoopError::NotClosed { pivot_residual, .. }) => {
            assert!(pivot_residual.is_finite() && pivot_residual > 0.1)
        }
        other => panic!("expected NotClosed, got {other:?}"),
    }
    assert!(q.iter().all(|x| x.is_finite()));
}

#[test]
fn actuated_gravity_is_the_gradient_of_potential_energy_on_the_manifold() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut r = Lcg(5);
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        for _ in 0..100 {
            let mut q = random_pose(&m, &ld, &mut r);
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-13, 50).unwrap();
            let u = actuated_gravity(&m, &mut d, &mut ld, &q).unwrap().clone();
            let scale = u.amax().max(1e-3);
            for (c, &k) in ld.actuated.clone().iter().enumerate() {
                let mut energy = |s: f64| {
                    let mut qs = q.clone();
                    qs[k] += s;
                    solve_closure(&m, &mut d, &mut ld, &mut qs, 1e-13, 50).unwrap();
                    potential_energy(&m, &mut d, &qs).unwrap()
                };
                let dv = (energy(h) - energy(-h)) / (2.0 * h);
                let err = (u[c] - dv).abs() / scale;
                worst = worst.max(err);
                assert!(
                    err < 1e-6,
                    "{name}: coordinate {k}: Gᵀg = {} vs dV/dq = {dv}",
                    u[c]
                );
            }
        }
        eprintln!("{name}: worst relative error of Gᵀ g against dV/dq_a: {worst:.2e}");
    }
}

#[test]
fn constraint_jacobian_matches_finite_differences() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut d = Data::new(&m);
        let mut ld = LoopData::new(&m);
        let mut r = Lcg(3);
        let q: Vec<f64> = (0..m.nv).map(|_| r.u() - 0.5).collect();
        loop_constraints(&m, &mut d, &mut ld, &q).unwrap();
        let (k1, k2) = (ld.k_pos.clone(), ld.k_rot.clone());
        let h = 1e-6;
        for k in 0..m.nv {
            let mut qp = q.clone();
            qp[k] += h;
            loop_constraints(&m, &mut d, &mut ld, &qp).unwrap();
            let (p1, p2) = (ld.phi_pos.clone(), ld.phi_rot.clone());
            qp[k] -= 2.0 * h;
            loop_constraints(&m, &mut d, &mut ld, &qp).unwrap();
            let fd1 = (p1 - &ld.phi_pos) / (2.0 * h);
            let fd2 = (p2 - &ld.phi_rot) / (2.0 * h);
            for rr in 0..fd1.len() {
                assert!(
                    (fd1[rr] - k1[(rr, k)]).abs() < 1e-6,
                    "{name} pivot row {rr} col {k}: {} vs {}",
                    k1[(rr, k)],
                    fd1[rr]
                );
            }
            for rr in 0..fd2.len() {
                // Orientation rows of prismatic/fixed closures are exact only when closed.
                assert!(
                    (fd2[rr] - k2[(rr, k)]).abs() < 1e-6,
                    "{name} axis row {rr} col {k}: {} vs {}",
                    k2[(rr, k)],
                    fd2[rr]
                );
            }
        }
    }
}

/// Closes the loops at actuated coordinates `qa` (warm start `q`).
fn closed_at(m: &Model, d: &mut Data, ld: &mut LoopData, q: &[f64], qa: &[f64]) -> Vec<f64> {
    let mut q = q.to_vec();
    for (c, &k) in ld.actuated.iter().enumerate() {
        q[k] = qa[c];
    }
    solve_closure(m, d, ld, &mut q, 1e-14, 50).unwrap();
    q
}

#[test]
fn a_warm_closure_a_step_away_lands_where_a_cold_one_does() {
    // A simulator's step: from a closed q, the actuated coordinates move by Δt q̇_a and the
    // passive ones by Δt G q̇_a, which leaves the loops open by O(Δt²). The workspace that
    // closed q (its factorisation there: chord steps) and a new one (Newton from the same
    // start) must close it to the same configuration; a workspace factored beyond the chord
    // steps' reach, too.
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let (mut d, mut warm) = (Data::new(&m), LoopData::new(&m));
        let mut r = Lcg(31);
        for _ in 0..10 {
            let pose = random_pose(&m, &warm, &mut r);
            let qa: Vec<f64> = warm.actuated.iter().map(|&k| pose[k]).collect();
            let q0 = closed_at(&m, &mut d, &mut warm, &vec![0.0; m.nv], &qa);
            let na = warm.actuated.len();
            let va: Vec<f64> = (0..na).map(|_| 2.0 * (r.u() - 0.5)).collect();
            let (qd, _) = closed_motion(&m, &mut d, &mut warm, &q0, &va).unwrap();
            let dt = 1e-3;
            let start: Vec<f64> = (0..m.nv).map(|k| q0[k] + dt * qd[k]).collect();
            // Factored at q = 0 (the velocity map there), beyond the chord steps' reach.
            let mut far = LoopData::new(&m);
            let mut far_q = vec![0.0; m.nv];
            solve_closure(&m, &mut d, &mut far, &mut far_q, 1e-12, 50).unwrap();
            velocity_map(&m, &mut d, &mut far, &far_q).unwrap();
            // No steps allowed, from 10 ms away (open by more than a tolerance of 1e-15 m):
            // the warm workspace must fail as a cold one does.
            let open: Vec<f64> = (0..m.nv).map(|k| q0[k] + 10.0 * dt * qd[k]).collect();
            for ld in [&mut warm.clone(), &mut LoopData::new(&m)] {
                let mut q = open.clone();
                let out = solve_closure(&m, &mut d, ld, &mut q, 1e-15, 0);
                assert!(
                    matches!(out, Err(LoopError::NotClosed { iterations: 0, .. })),
                    "{name}: max_iter = 0 from an open start: {out:?}"
                );
            }
            let mut results = Vec::new();
            for ld in [&mut warm, &mut LoopData::new(&m), &mut far] {
                let mut q = start.clone();
                solve_closure(&m, &mut d, ld, &mut q, 1e-12, 50)
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                results.push(q);
            }
            for q in &results[1..] {
                let gap = q
                    .iter()
                    .zip(&results[0])
                    .fold(0.0_f64, |g, (a, b)| g.max((a - b).abs()));
                assert!(gap < 1e-11, "{name}: the closures differ by {gap:e}");
            }
        }
    }
}

#[test]
fn closed_motion_matches_finite_differences_along_a_closed_trajectory() {
    // q(t) = closure(q_a(t)), q_a(t) = q_a + t q̇_a + ½ t² q̈_a: compare q̇ = G q̇_a and
    // q̈ = G q̈_a + c with central differences of the solved configurations.
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
        let mut r = Lcg(21);
        for _ in 0..5 {
            let pose = random_pose(&m, &ld, &mut r);
            let start: Vec<f64> = ld.actuated.iter().map(|&k| pose[k]).collect();
            let q0 = closed_at(&m, &mut d, &mut ld, &vec![0.0; m.nv], &start);
            let na = ld.actuated.len();
            let qa: Vec<f64> = ld.actuated.iter().map(|&k| q0[k]).collect();
            let va: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let aa: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let h = 1e-4;
            let at = |d: &mut Data, ld: &mut LoopData, t: f64| {
                let qa_t: Vec<f64> = (0..na)
                    .map(|c| qa[c] + t * va[c] + 0.5 * t * t * aa[c])
                    .collect();
                closed_at(&m, d, ld, &q0, &qa_t)
            };
            let (qp, qm) = (at(&mut d, &mut ld, h), at(&mut d, &mut ld, -h));
            let (qd, c) = closed_motion(&m, &mut d, &mut ld, &q0, &va).unwrap();
            let (qd, c) = (qd.clone(), c.clone());
            let qdd = &ld.g_map * nalgebra::DVector::from_column_slice(&aa) + c;
            for k in 0..m.nv {
                let fd_v = (qp[k] - qm[k]) / (2.0 * h);
                let fd_a = (qp[k] - 2.0 * q0[k] + qm[k]) / (h * h);
                assert!(
                    (qd[k] - fd_v).abs() < 1e-6,
                    "{name} q̇[{k}]: {} vs {fd_v}",
                    qd[k]
                );
                assert!(
                    (qdd[k] - fd_a).abs() < 1e-4 * (1.0 + fd_a.abs()),
                    "{name} q̈[{k}]: {} vs {fd_a}",
                    qdd[k]
                );
            }
        }
    }
}

#[test]
fn closed_dynamics_round_trip_and_statics() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
        let mut r = Lcg(31);
        let na = ld.actuated.len();
        for _ in 0..10 {
            let mut q = random_pose(&m, &ld, &mut r);
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-13, 50).unwrap();
            let va: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let aa: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let tau = closed_inverse_dynamics(&m, &mut d, &mut ld, &q, &va, &aa)
                .unwrap()
                .clone();
            let back =
                closed_forward_dynamics(&m, &mut d, &mut ld, &q, &va, tau.as_slice()).unwrap();
            for c in 0..na {
                assert!(
                    (back[c] - aa[c]).abs() < 1e-7 * (1.0 + aa[c].abs()),
                    "{name}: FD(ID) {} vs {}",
                    back[c],
                    aa[c]
                );
            }
            let ma = closed_mass_matrix(&m, &mut d, &mut ld, &q).unwrap();
            assert!(
                ma.clone().cholesky().is_some(),
                "{name}: M_a not positive definite"
            );
            // At rest the inverse dynamics is the gravity compensation.
            let zero = vec![0.0; na];
            let ts = closed_inverse_dynamics(&m, &mut d, &mut ld, &q, &zero, &zero)
                .unwrap()
                .clone();
            let g = actuated_gravity(&m, &mut d, &mut ld, &q).unwrap();
            assert!((ts - g).amax() < 1e-10 * (1.0 + g.amax()));
        }
    }
}

/// The loop constraint forces of the inverse dynamics balance the tree efforts: with
/// λ from `K_pᵀ λ = RNEA_p`, the actuated efforts by virtual work (`Gᵀ RNEA`) equal the
/// direct balance `RNEA_a − K_aᵀ λ` — two formulas that share only the tree RNEA.
#[test]
fn constraint_forces_balance_the_tree_efforts() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
        let mut r = Lcg(57);
        let na = ld.actuated.len();
        for _ in 0..10 {
            let mut q = random_pose(&m, &ld, &mut r);
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-13, 50).unwrap();
            let va: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let aa: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let tau_a = closed_inverse_dynamics(&m, &mut d, &mut ld, &q, &va, &aa)
                .unwrap()
                .clone();
            let lambda = ld.constraint_forces.clone();
            let tree = rnea(&m, &mut d, &q, ld.qd.as_slice(), ld.qdd.as_slice())
                .unwrap()
                .clone();
            let k = ld
                .k_pos
                .clone()
                .insert_rows(ld.k_pos.nrows(), ld.k_rot.nrows(), 0.0);
            let mut k = k;
            let m1 = ld.k_pos.nrows();
            for i in 0..ld.k_rot.nrows() {
                k.row_mut(m1 + i).copy_from(&ld.k_rot.row(i));
            }
            let kt_lambda = k.transpose() * &lambda;
            let scale = 1.0 + tree.amax();
            for &p in &ld.passive {
                assert!(
                    (kt_lambda[p] - tree[p]).abs() < 1e-8 * scale,
                    "{name}: passive balance {} vs {}",
                    kt_lambda[p],
                    tree[p]
                );
            }
            for (c, &a) in ld.actuated.iter().enumerate() {
                let direct = tree[a] - kt_lambda[a];
                assert!(
                    (direct - tau_a[c]).abs() < 1e-8 * scale,
                    "{name}: actuated {direct} vs {}",
                    tau_a[c]
                );
            }
        }
    }
}

#[test]
fn undamped_closed_loop_conserves_energy() {
    // RK4 on the actuated coordinates, the passive ones from the closure at every stage.
    let m = load("mtm");
    let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
    let na = ld.actuated.len();
    let mut q = vec![0.0; m.nv];
    solve_closure(&m, &mut d, &mut ld, &mut q, 1e-14, 50).unwrap();
    let mut qa: Vec<f64> = ld.actuated.iter().map(|&k| q[k]).collect();
    let mut va: Vec<f64> = vec![0.4, -0.3, 0.5, 0.2, -0.6, 0.3, 0.8];
    let zero = vec![0.0; na];
    let energy = |d: &mut Data, ld: &mut LoopData, q: &[f64], va: &[f64]| {
        let (qd, _) = closed_motion(&m, d, ld, q, va).unwrap();
        kinetic_energy(&m, d, q, qd.as_slice()).unwrap() + potential_energy(&m, d, q).unwrap()
    };
    let e0 = energy(&mut d, &mut ld, &q, &va);
    let dt = 1e-3;
    let steps = 10_000;
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        let f = |d: &mut Data, ld: &mut LoopData, qa: &[f64], va: &[f64], q: &mut Vec<f64>| {
            *q = closed_at(&m, d, ld, q, qa);
            closed_forward_dynamics(&m, d, ld, q, va, &zero)
                .unwrap()
                .clone()
        };
        let (a1, a2, a3, a4);
        let add = |x: &[f64], y: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(y).map(|(a, b)| a + s * b).collect()
        };
        let mut qs = q.clone();
        a1 = f(&mut d, &mut ld, &qa, &va, &mut qs);
        let (qa2, va2) = (add(&qa, &va, 0.5 * dt), add(&va, a1.as_slice(), 0.5 * dt));
        a2 = f(&mut d, &mut ld, &qa2, &va2, &mut qs);
        let (qa3, va3) = (add(&qa, &va2, 0.5 * dt), add(&va, a2.as_slice(), 0.5 * dt));
        a3 = f(&mut d, &mut ld, &qa3, &va3, &mut qs);
        let (qa4, va4) = (add(&qa, &va3, dt), add(&va, a3.as_slice(), dt));
        a4 = f(&mut d, &mut ld, &qa4, &va4, &mut qs);
        for c in 0..na {
            qa[c] += dt / 6.0 * (va[c] + 2.0 * va2[c] + 2.0 * va3[c] + va4[c]);
            va[c] += dt / 6.0 * (a1[c] + 2.0 * a2[c] + 2.0 * a3[c] + a4[c]);
        }
        q = closed_at(&m, &mut d, &mut ld, &q, &qa);
        let e = energy(&mut d, &mut ld, &q, &va);
        worst = worst.max((e - e0).abs() / e0.abs().max(1e-12));
    }
    eprintln!(
        "closed MTM: worst relative energy drift over {} s: {worst:.2e}",
        steps as f64 * dt
    );
    assert!(worst < 1e-5, "energy drift {worst}");
}

#[test]
fn the_closed_regressor_times_the_parameters_is_the_closed_inverse_dynamics() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
        let mut r = Lcg(47);
        let na = ld.actuated.len();
        let pi = model_parameters(&m);
        for _ in 0..5 {
            let mut q = random_pose(&m, &ld, &mut r);
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-13, 50).unwrap();
            let va: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let aa: Vec<f64> = (0..na).map(|_| r.u() - 0.5).collect();
            let ya = closed_torque_regressor(&m, &mut d, &mut ld, &q, &va, &aa)
                .unwrap()
                .clone();
            assert_eq!((ya.nrows(), ya.ncols()), (na, LINK_PARAMETERS * m.nv));
            // The model's parameters, and random ones on a model that carries them.
            let mut other = m.clone();
            let pr: Vec<f64> = (0..pi.len()).map(|_| r.u() - 0.5).collect();
            for i in 1..=m.nv {
                let mut p = [0.0; LINK_PARAMETERS];
                p.copy_from_slice(&pr[LINK_PARAMETERS * (i - 1)..LINK_PARAMETERS * i]);
                other.inertias[i] = inertia_from_parameters(&p);
            }
            for (model, params) in [(&m, &pi), (&other, &pr)] {
                let tau = closed_inverse_dynamics(model, &mut d, &mut ld, &q, &va, &aa)
                    .unwrap()
                    .clone();
                for c in 0..na {
                    let y: f64 = (0..params.len()).map(|p| ya[(c, p)] * params[p]).sum();
                    assert!(
                        (y - tau[c]).abs() < 1e-9 * (1.0 + tau[c].abs()),
                        "{name}: actuated joint {c}: Y_a π {y} vs closed ID {}",
                        tau[c]
                    );
                }
            }
        }
    }
}

/// The consistent copies of the MTM, the PSM and the ECM (models/blender-*-consistent.yaml)
/// keep the shipped mechanisms' degrees of freedom and leave, over the workspace, what their
/// notes say: the MTM's closing hinge open by less than 1e-6 m and 1e-4 rad (the shipped file:
/// more than 1e-4 m and 4e-3 rad), the PSM's hinge closures by less than 1e-6 m and 1e-12 rad
/// (shipped: more than 3e-4 rad) and its remote-centre p2p (shipped: more than 2e-3 m apart)
/// gone, the ECM's hinge loops exact and its remote-centre p2p (shipped: more than 5e-3 m
/// apart) gone.
#[test]
fn the_consistent_copies_close_over_the_workspace() {
    for (name, dof) in [("mtm", 7), ("psm", 7), ("ecm", 4)] {
        for file in [name.to_string(), format!("{name}-consistent")] {
            let m = load(&file);
            let (mut d, mut ld) = (Data::new(&m), LoopData::new(&m));
            let mut q = m.neutral();
            solve_closure(&m, &mut d, &mut ld, &mut q, 1e-12, 50).unwrap();
            let rank = constraint_rank(&m, &mut d, &mut ld, &q).unwrap();
            assert_eq!(m.nv - rank, dof, "{file}");
        }
    }
    let worst = |file: &str| {
        let r = loop_consistency(&load(file), None).unwrap();
        assert_eq!(r.unclosed_poses, 0, "{file}");
        let gap = r.closures.iter().map(|c| c.pivot_gap).fold(0.0, f64::max);
        let angle = r
            .closures
            .iter()
            .filter_map(|c| c.axis_angle)
            .fold(0.0, f64::max);
        (gap, angle, r.closures.len())
    };
    let (gap, angle, _) = worst("mtm");
    assert!(gap > 1e-4 && angle > 4e-3, "{gap} {angle}");
    let (gap, angle, _) = worst("mtm-consistent");
    assert!(gap < 1e-6 && angle < 1e-4, "{gap} {angle}");
    let (gap, angle, n) = worst("psm");
    assert!(gap > 2e-3 && angle > 3e-4 && n == 3, "{gap} {angle}");
    let (gap, angle, n) = worst("psm-consistent");
    assert!(gap < 1e-6 && angle < 1e-12 && n == 2, "{gap} {angle}");
    let (gap, _, n) = worst("ecm");
    assert!(gap > 5e-3 && n == 3, "{gap}");
    let (gap, angle, n) = worst("ecm-consistent");
    assert!(gap < 1e-12 && angle < 1e-12 && n == 2, "{gap} {angle}");
}
