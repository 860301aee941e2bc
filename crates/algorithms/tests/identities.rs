//! Algebraic identities that any correct implementation satisfies, checked on random trees
//! (branching, revolute and prismatic) and states: each is an independent second route to
//! the same quantity.
mod common;
use ambf_algorithms::*;
use ambf_spatial::{Se3, Vec3};
use common::{assert_close, random_chain, random_tree, Rng};
use nalgebra::{DMatrix, DVector};

const SEEDS: [u64; 6] = [1, 2, 3, 4, 5, 6];

fn models() -> Vec<ambf_model::Model> {
    let mut v: Vec<_> = SEEDS.iter().map(|&s| random_tree(7, s, true)).collect();
    v.extend(SEEDS.iter().map(|&s| random_chain(7, s + 50, s % 2 == 0)));
    v.push(random_tree(1, 11, false));
    v.push(random_tree(30, 12, true));
    v
}

#[test]
fn aba_inverts_rnea() {
    let mut rng = Rng::new(100);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let (q, qd, qdd) = (
                rng.vec(model.nv, 2.0),
                rng.vec(model.nv, 2.0),
                rng.vec(model.nv, 2.0),
            );
            let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
            let back = aba(&model, &mut data, &q, &qd, tau.as_slice())
                .unwrap()
                .clone();
            let back_world = aba_world(&model, &mut data, &q, &qd, tau.as_slice()).unwrap();
            for k in 0..model.nv {
                assert_close(back[k], qdd[k], 1e-9, "ABA(RNEA(qdd))");
                assert_close(back_world[k], qdd[k], 1e-9, "ABA_world(RNEA(qdd))");
            }
        }
    }
}

#[test]
fn rnea_equals_mass_matrix_plus_bias() {
    let mut rng = Rng::new(101);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let (q, qd, qdd) = (
                rng.vec(model.nv, 2.0),
                rng.vec(model.nv, 2.0),
                rng.vec(model.nv, 2.0),
            );
            let m = crba(&model, &mut data, &q).unwrap().clone();
            let h = nonlinear_effects(&model, &mut data, &q, &qd)
                .unwrap()
                .clone();
            let g = gravity(&model, &mut data, &q).unwrap().clone();
            let g_rnea = rnea(
                &model,
                &mut data,
                &q,
                &vec![0.0; model.nv],
                &vec![0.0; model.nv],
            )
            .unwrap()
            .clone();
            let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
            let expected = &m * DVector::from_column_slice(&qdd) + &h;
            for k in 0..model.nv {
                assert_close(tau[k], expected[k], 1e-10, "RNEA = M qdd + h");
                assert_close(g[k], g_rnea[k], 1e-12, "g = RNEA(q, 0, 0)");
            }
            // M symmetric positive definite.
            assert!((&m - m.transpose()).amax() < 1e-14 * (1.0 + m.amax()));
            assert!(
                m.clone().cholesky().is_some(),
                "M must be positive definite"
            );
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    let mut rng = Rng::new(102);
    for model in models() {
        let mut data = Data::new(&model);
        let q = rng.vec(model.nv, 2.0);
        let g = gravity(&model, &mut data, &q).unwrap().clone();
        let h = 1e-6;
        for k in 0..model.nv {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[k] += h;
            qm[k] -= h;
            let dv = (potential_energy(&model, &mut data, &qp).unwrap()
                - potential_energy(&model, &mut data, &qm).unwrap())
                / (2.0 * h);
            assert_close(g[k], dv, 1e-7, "g = dV/dq");
        }
    }
}

/// Ṁ by central differences along q̇.
fn mass_matrix_derivative(
    model: &ambf_model::Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
) -> DMatrix<f64> {
    let h = 1e-6;
    let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
    let mp = crba(model, data, &qp).unwrap().clone();
    let mm = crba(model, data, &qm).unwrap().clone();
    (mp - mm) / (2.0 * h)
}

#[test]
fn coriolis_matrix_is_consistent() {
    let mut rng = Rng::new(103);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..5 {
            let (q, qd) = (rng.vec(model.nv, 2.0), rng.vec(model.nv, 2.0));
            let c = coriolis_matrix(&model, &mut data, &q, &qd).unwrap().clone();
            let h = nonlinear_effects(&model, &mut data, &q, &qd)
                .unwrap()
                .clone();
            let g = gravity(&model, &mut data, &q).unwrap().clone();
            let cqd = &c * DVector::from_column_slice(&qd);
            for k in 0..model.nv {
                assert_close(cqd[k], h[k] - g[k], 1e-10, "C qd = h - g");
            }
            let mdot = mass_matrix_derivative(&model, &mut data, &q, &qd);
            let n = &mdot - &c * 2.0;
            let skew = (&n + n.transpose()).amax();
            assert!(
                skew < 1e-6 * (1.0 + mdot.amax()),
                "Mdot - 2C not skew: {skew}"
            );
        }
    }
}

#[test]
fn power_balance_of_the_free_system() {
    // dE/dt = q̇ᵀ τ along q̈ = ABA(q, q̇, τ), from central differences of E = T + V.
    let mut rng = Rng::new(104);
    for model in models() {
        let mut data = Data::new(&model);
        let (q, qd, tau) = (
            rng.vec(model.nv, 2.0),
            rng.vec(model.nv, 1.0),
            rng.vec(model.nv, 1.0),
        );
        let qdd = aba(&model, &mut data, &q, &qd, &tau).unwrap().clone();
        let energy = |data: &mut Data, q: &[f64], qd: &[f64]| {
            kinetic_energy(&model, data, q, qd).unwrap()
                + potential_energy(&model, data, q).unwrap()
        };
        let h = 1e-6;
        let shift = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(d).map(|(a, b)| a + s * b).collect()
        };
        let de_dq = (energy(&mut data, &shift(&q, &qd, h), &qd)
            - energy(&mut data, &shift(&q, &qd, -h), &qd))
            / (2.0 * h);
        let de_dqd = (energy(&mut data, &q, &shift(&qd, qdd.as_slice(), h))
            - energy(&mut data, &q, &shift(&qd, qdd.as_slice(), -h)))
            / (2.0 * h);
        let power: f64 = qd.iter().zip(&tau).map(|(a, b)| a * b).sum();
        assert_close(de_dq + de_dqd, power, 1e-6, "dE/dt = qd . tau");
    }
}

#[test]
fn jacobians_match_finite_differences_of_placements() {
    let mut rng = Rng::new(105);
    for model in models() {
        let mut data = Data::new(&model);
        let (q, qd) = (rng.vec(model.nv, 2.0), rng.vec(model.nv, 1.0));
        let link = model.nv;
        let placement = Se3::new(rng.rotation(), rng.vec3(0.3));
        let h = 1e-6;
        let place_at = |data: &mut Data, s: f64| {
            let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
            forward_kinematics(&model, data, &qs).unwrap();
            frame_placement(data, link, &placement).unwrap()
        };
        let (xp, xm, x0) = (
            place_at(&mut data, h),
            place_at(&mut data, -h),
            place_at(&mut data, 0.0),
        );
        let v_lin = (xp.trans - xm.trans) / (2.0 * h);
        let rdot = (xp.rot - xm.rot) / (2.0 * h);
        let w = rdot * x0.rot.transpose(); // [ω]× in world axes
        let omega = Vec3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        let jq = |data: &mut Data, rf| {
            frame_jacobian(&model, data, &q, link, &placement, rf).unwrap()
                * DVector::from_column_slice(&qd)
        };
        let lwa = jq(&mut data, ReferenceFrame::LocalWorldAligned);
        let local = jq(&mut data, ReferenceFrame::Local);
        let world = jq(&mut data, ReferenceFrame::World);
        for k in 0..3 {
            assert_close(lwa[k], v_lin[k], 1e-7, "LWA linear");
            assert_close(lwa[k + 3], omega[k], 1e-7, "LWA angular");
        }
        let local_lin = x0.rot.transpose() * v_lin;
        let local_ang = x0.rot.transpose() * omega;
        let world_lin = v_lin - omega.cross(&x0.trans); // velocity of the point at the world origin
        for k in 0..3 {
            assert_close(local[k], local_lin[k], 1e-7, "LOCAL linear");
            assert_close(local[k + 3], local_ang[k], 1e-7, "LOCAL angular");
            assert_close(world[k], world_lin[k], 1e-7, "WORLD linear");
            assert_close(world[k + 3], omega[k], 1e-7, "WORLD angular");
        }
    }
}

#[test]
fn jacobian_derivative_bias_matches_finite_differences() {
    let mut rng = Rng::new(106);
    for model in models() {
        let mut data = Data::new(&model);
        let (q, qd) = (rng.vec(model.nv, 2.0), rng.vec(model.nv, 1.0));
        let link = model.nv;
        let placement = Se3::new(rng.rotation(), rng.vec3(0.3));
        let h = 1e-6;
        for rf in [
            ReferenceFrame::Local,
            ReferenceFrame::World,
            ReferenceFrame::LocalWorldAligned,
        ] {
            let jqd = |data: &mut Data, s: f64| {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                frame_jacobian(&model, data, &qs, link, &placement, rf).unwrap()
                    * DVector::from_column_slice(&qd)
            };
            let fd = (jqd(&mut data, h) - jqd(&mut data, -h)) / (2.0 * h);
            // Whatever ran before (RNEA leaves the gravity trick in the workspace) must not matter.
            rnea(&model, &mut data, &q, &qd, &qd).unwrap();
            let bias = frame_acceleration_bias(&model, &mut data, &q, &qd, link, &placement, rf)
                .unwrap()
                .to_vec6();
            for k in 0..6 {
                assert_close(bias[k], fd[k], 1e-6, &format!("Jdot qd {rf:?} row {k}"));
            }
        }
    }
}

#[test]
fn task_space_inertia_is_the_inverse_of_j_minv_jt() {
    let mut rng = Rng::new(107);
    let mut checked = 0;
    for model in models().into_iter().filter(|m| m.nv >= 6) {
        let mut data = Data::new(&model);
        let q = rng.vec(model.nv, 2.0);
        let link = model.nv;
        let placement = Se3::from_translation(rng.vec3(0.2));
        let lambda = *task_space_inertia(
            &model,
            &mut data,
            &q,
            link,
            &placement,
            ReferenceFrame::LocalWorldAligned,
            0.0,
        )
        .unwrap();
        let m = data.m.clone();
        let j = data.j.clone();
        let a = &j * m.try_inverse().unwrap() * j.transpose();
        // Only meaningful where the frame depends on ≥ 6 independent joints.
        if a.cholesky().is_some() && a.svd(false, false).singular_values.min() > 1e-6 {
            let expected = a.try_inverse().unwrap();
            let err = (lambda - expected.fixed_view::<6, 6>(0, 0)).amax();
            assert!(
                err < 1e-8 * (1.0 + expected.amax()),
                "Lambda mismatch {err}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 2, "too few full-rank cases checked: {checked}");
}

#[test]
fn wrong_sizes_are_errors_not_panics() {
    let model = random_tree(3, 1, false);
    let mut data = Data::new(&model);
    assert!(matches!(
        rnea(&model, &mut data, &[0.0; 2], &[0.0; 3], &[0.0; 3]),
        Err(DynamicsError::Dimension { .. })
    ));
    assert!(matches!(
        aba(&model, &mut data, &[0.0; 3], &[0.0; 3], &[0.0; 4]),
        Err(DynamicsError::Dimension { .. })
    ));
    assert!(matches!(
        frame_jacobian(
            &model,
            &mut data,
            &[0.0; 3],
            9,
            &Se3::identity(),
            ReferenceFrame::Local
        ),
        Err(DynamicsError::UnknownLink(9))
    ));
}

#[test]
fn frame_velocity_is_the_derivative_of_the_frame_placement() {
    let mut rng = Rng::new(300);
    for model in models() {
        let mut data = Data::new(&model);
        for _ in 0..5 {
            let (q, qd) = (rng.vec(model.nv, 2.0), rng.vec(model.nv, 2.0));
            let link = model.nv;
            let placement = Se3::from_translation(Vec3::new(0.1, -0.2, 0.3));
            forward_kinematics_velocity(&model, &mut data, &q, &qd).unwrap();
            let v = frame_velocity(&data, link, &placement).unwrap();
            // Central differences along q(t) = q + t q̇.
            let h = 1e-6;
            let at = |s: f64, data: &mut Data| {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                forward_kinematics(&model, data, &qs).unwrap();
                frame_placement(data, link, &placement).unwrap()
            };
            let (a, b) = (at(h, &mut data), at(-h, &mut data));
            let lin = (a.trans - b.trans) / (2.0 * h);
            let r = a.rot * b.rot.transpose();
            // The axial vector of the rotation over 2h (small-angle).
            let ang = Vec3::new(
                r[(2, 1)] - r[(1, 2)],
                r[(0, 2)] - r[(2, 0)],
                r[(1, 0)] - r[(0, 1)],
            ) / (2.0 * 2.0 * h);
            for i in 0..3 {
                assert_close(v.lin[i], lin[i], 1e-6, "frame linear velocity");
                assert_close(v.ang[i], ang[i], 1e-6, "frame angular velocity");
            }
        }
    }
    let data = Data::new(&models()[0]);
    assert!(frame_velocity(&data, 99, &Se3::identity()).is_err());
}

#[test]
fn the_regressor_times_the_parameters_is_rnea() {
    let mut rng = Rng::new(400);
    for model in models() {
        let mut data = Data::new(&model);
        let n = model.nv;
        for _ in 0..5 {
            let (q, qd, qdd) = (rng.vec(n, 2.0), rng.vec(n, 2.0), rng.vec(n, 2.0));
            let y = joint_torque_regressor(&model, &mut data, &q, &qd, &qdd)
                .unwrap()
                .clone();
            assert_eq!((y.nrows(), y.ncols()), (n, LINK_PARAMETERS * n));
            // The model's own parameters.
            let pi = DVector::from_vec(model_parameters(&model));
            let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
            let y_pi = &y * &pi;
            for k in 0..n {
                assert_close(y_pi[k], tau[k], 1e-10, "Y π vs RNEA");
            }
            // Any parameters (not necessarily a physical body): a model carrying them.
            let pi_r: Vec<f64> = rng.vec(LINK_PARAMETERS * n, 1.0);
            let mut other = model.clone();
            for i in 1..=n {
                let mut p = [0.0; LINK_PARAMETERS];
                p.copy_from_slice(&pi_r[LINK_PARAMETERS * (i - 1)..LINK_PARAMETERS * i]);
                other.inertias[i] = inertia_from_parameters(&p);
            }
            let tau_r = rnea(&other, &mut data, &q, &qd, &qdd).unwrap().clone();
            let y_r = &y * DVector::from_vec(pi_r);
            for k in 0..n {
                assert_close(y_r[k], tau_r[k], 1e-10, "Y π_random vs RNEA of that model");
            }
        }
        // The parameters round-trip (an inertia's symmetric part is what they carry).
        for i in &model.inertias[1..] {
            let p = inertia_parameters(i);
            assert_eq!(inertia_parameters(&inertia_from_parameters(&p)), p);
        }
    }
}
