//! Each control law checked against the closed-loop dynamics it promises, with the model's own
//! forward dynamics (ABA) as the plant: the closed-loop accelerations must satisfy the target
//! equations exactly, at random states of the shipped KUKA LWR.
use ambf_algorithms::*;
use ambf_control::trajectory::*;
use ambf_control::*;
use ambf_description::LoadOptions;
use ambf_model::Model;
use ambf_spatial::{axis_angle, Force, Se3, Vec3, Vec6};
use ambf_test_support::rng::Lcg;
use nalgebra::DVector;
use std::path::PathBuf;
use std::sync::Arc;

fn kuka() -> Arc<Model> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/blender-kuka.yaml");
    Arc::new(
        Model::from_adf(
            &p,
            &LoadOptions {
                gravity: Some(Vec3::new(0.0, 0.0, -9.81)),
                ..Default::default()
            },
        )
        .unwrap(),
    )
}

/// `n` values uniform in [−s, s).
fn v(r: &mut Lcg, n: usize, s: f64) -> Vec<f64> {
    (0..n).map(|_| r.range(-s, s)).collect()
}

fn tool(model: &Model) -> ToolFrame {
    ToolFrame {
        link: model.nv,
        placement: Se3::from_translation(Vec3::new(0.0, 0.0, 0.05)),
    }
}

#[test]
fn gravity_compensation_holds_any_pose() {
    let m = kuka();
    let mut c = GravityCompensation::new(m.clone());
    let mut d = Data::new(&m);
    let mut r = Lcg(1);
    let mut tau = vec![0.0; m.nv];
    for _ in 0..20 {
        let q = v(&mut r, m.nv, 1.5);
        let qd = v(&mut r, m.nv, 1.0);
        let st = c
            .update(
                &RobotState {
                    t: 0.0,
                    q: &q,
                    qd: &qd,
                    wrench_ext: None,
                },
                &mut tau,
            )
            .unwrap();
        assert_eq!(st.safe, None);
        // τ = g(q) even when moving (no Coriolis cancellation), so at rest the arm stays.
        let qdd = aba(&m, &mut d, &q, &vec![0.0; m.nv], &tau).unwrap();
        assert!(qdd.amax() < 1e-9, "held arm accelerates: {}", qdd.amax());
    }
}

#[test]
fn computed_torque_gives_linear_error_dynamics() {
    let m = kuka();
    let mut r = Lcg(2);
    let q0 = v(&mut r, m.nv, 1.0);
    let q1 = v(&mut r, m.nv, 1.0);
    let traj = JointQuintic {
        q0: q0.clone(),
        q1,
        t0: 0.0,
        duration: 2.0,
    };
    let (kp, kd) = (vec![100.0; m.nv], vec![20.0; m.nv]);
    let mut c =
        ComputedTorque::new(m.clone(), Box::new(traj.clone()), kp.clone(), kd.clone()).unwrap();
    let mut d = Data::new(&m);
    let mut tau = vec![0.0; m.nv];
    let (mut qd_d, mut q_d, mut qdd_d) = (vec![0.0; m.nv], vec![0.0; m.nv], vec![0.0; m.nv]);
    for t in [0.3, 0.9, 1.4] {
        let q = v(&mut r, m.nv, 1.0);
        let qd = v(&mut r, m.nv, 1.0);
        c.update(
            &RobotState {
                t,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            },
            &mut tau,
        )
        .unwrap();
        let qdd = aba(&m, &mut d, &q, &qd, &tau).unwrap().clone();
        traj.sample(t, &mut q_d, &mut qd_d, &mut qdd_d);
        for k in 0..m.nv {
            let expected = qdd_d[k] + kd[k] * (qd_d[k] - qd[k]) + kp[k] * (q_d[k] - q[k]);
            assert!(
                (qdd[k] - expected).abs() < 1e-8 * (1.0 + expected.abs()),
                "joint {k}: {} vs {expected}",
                qdd[k]
            );
        }
    }
}

/// Closed-loop task acceleration ẍ = J q̈ + J̇ q̇ under τ + Jᵀ F_ext.
fn task_acceleration(
    m: &Model,
    d: &mut Data,
    tool: ToolFrame,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_ext: &Vec6,
) -> (Vec6, Vec6, Se3) {
    frame_jacobian(
        m,
        d,
        q,
        tool.link,
        &tool.placement,
        ReferenceFrame::LocalWorldAligned,
    )
    .unwrap();
    let j = d.j.clone();
    let x = d.o_m_i[tool.link] * tool.placement;
    let total = DVector::from_column_slice(tau) + j.transpose() * f_ext;
    let qdd = aba(m, d, q, qd, total.as_slice()).unwrap().clone();
    let bias = frame_acceleration_bias(
        m,
        d,
        q,
        qd,
        tool.link,
        &tool.placement,
        ReferenceFrame::LocalWorldAligned,
    )
    .unwrap()
    .to_vec6();
    let xd = Vec6::from_column_slice((&j * DVector::from_column_slice(qd)).as_slice());
    let xdd = Vec6::from_column_slice((&j * qdd).as_slice()) + bias;
    (xd, xdd, x)
}

#[test]
fn cartesian_impedance_realises_the_target_dynamics() {
    let m = kuka();
    let tool = tool(&m);
    let mut r = Lcg(3);
    let mut d = Data::new(&m);
    for with_posture in [false, true] {
        for with_inertia in [false, true] {
            let q = v(&mut r, m.nv, 1.0);
            let qd = v(&mut r, m.nv, 0.5);
            // A moving target near the current pose.
            forward_kinematics(&m, &mut d, &q).unwrap();
            let x0 = d.o_m_i[tool.link] * tool.placement;
            let start = Se3::new(
                axis_angle(&Vec3::new(0.3, 0.1, 1.0), 0.2) * x0.rot,
                x0.trans + Vec3::new(0.02, -0.03, 0.01),
            );
            let end = Se3::new(x0.rot, x0.trans + Vec3::new(-0.1, 0.05, 0.08));
            let traj = MinimumJerk {
                start,
                end,
                t0: 0.0,
                duration: 1.0,
            };
            let mut gains =
                CartesianImpedanceGains::new(&m, Vec6::new(300.0, 200.0, 50.0, 20.0, 15.0, 10.0));
            gains.singularity_damping = 0.0;
            if with_inertia {
                gains.inertia = Some(Vec6::new(2.0, 2.0, 3.0, 0.1, 0.1, 0.2));
            }
            if with_posture {
                gains.posture = Some(vec![0.0; m.nv]);
                gains.posture_stiffness = vec![5.0; m.nv];
                gains.posture_damping = vec![1.0; m.nv];
            }
            let mut c = CartesianImpedance::new(
                m.clone(),
                tool,
                TaskMode::Pose,
                Box::new(traj),
                gains.clone(),
            )
            .unwrap();
            let f_ext = Vec6::new(3.0, -2.0, 5.0, 0.2, -0.1, 0.3);
            let mut tau = vec![0.0; m.nv];
            let t = 0.4;
            let st = c
                .update(
                    &RobotState {
                        t,
                        q: &q,
                        qd: &qd,
                        wrench_ext: Some(Force::from_vec6(&f_ext)),
                    },
                    &mut tau,
                )
                .unwrap();
            assert_eq!(st.safe, None);
            let (xd, xdd, x) = task_acceleration(&m, &mut d, tool, &q, &qd, &tau, &f_ext);
            let target = traj.sample(t);
            let e = pose_error(&x, &target.pose);
            let ed = xd - target.vel.to_vec6();
            let edd = xdd - target.acc.to_vec6();
            // M_d: the given inertia, or Λ.
            let lambda = *task_space_inertia(
                &m,
                &mut d,
                &q,
                tool.link,
                &tool.placement,
                ReferenceFrame::LocalWorldAligned,
                0.0,
            )
            .unwrap();
            let md = match gains.inertia {
                Some(v) => nalgebra::Matrix6::from_diagonal(&v),
                None => lambda,
            };
            let mdiag = md.diagonal();
            let damping = Vec6::from_fn(|i, _| 2.0 * (gains.stiffness[i] * mdiag[i]).sqrt());
            let lhs = md * edd + damping.component_mul(&ed) + gains.stiffness.component_mul(&e);
            // With M_d = Λ there is no F_ext feed-through: the arm's own inertia meets F_ext.
            let err = (lhs - f_ext).amax();
            assert!(
                err < 1e-7 * (1.0 + f_ext.amax()),
                "posture={with_posture} inertia={with_inertia}: residual {err}"
            );
        }
    }
}

#[test]
fn static_compliance_is_force_over_stiffness() {
    // At rest on the target (ė = 0), with an external force the equilibrium needs
    // Jᵀ (F_ext − K e) = 0: the steady displacement is e = F/K per axis.
    let m = kuka();
    let tool = tool(&m);
    let mut d = Data::new(&m);
    let q = vec![0.2, 0.5, -0.3, -1.1, 0.4, 0.6, 0.1];
    forward_kinematics(&m, &mut d, &q).unwrap();
    let x = d.o_m_i[tool.link] * tool.placement;
    let k = Vec6::new(500.0, 800.0, 200.0, 30.0, 30.0, 30.0);
    let f = Vec6::new(5.0, -4.0, 2.0, 0.0, 0.0, 0.0);
    // Put the target where the spring is stretched by F/K.
    let target = Se3::new(
        x.rot,
        x.trans - Vec3::new(f[0] / k[0], f[1] / k[1], f[2] / k[2]),
    );
    let mut c = CartesianImpedance::new(
        m.clone(),
        tool,
        TaskMode::Pose,
        Box::new(CartesianHold { pose: target }),
        CartesianImpedanceGains::new(&m, k),
    )
    .unwrap();
    let mut tau = vec![0.0; m.nv];
    let zero = vec![0.0; m.nv];
    c.update(
        &RobotState {
            t: 0.0,
            q: &q,
            qd: &zero,
            wrench_ext: None,
        },
        &mut tau,
    )
    .unwrap();
    let (_, xdd, _) = task_acceleration(&m, &mut d, tool, &q, &zero, &tau, &f);
    assert!(xdd.amax() < 1e-9, "not in equilibrium: {xdd:?}");
}

#[test]
fn safe_output_on_nan_and_outside_limits() {
    let m = kuka();
    let traj = JointHold { q: vec![0.0; m.nv] };
    let mut c = JointPd::new(
        m.clone(),
        Box::new(traj),
        vec![100.0; m.nv],
        vec![1.0; m.nv],
    )
    .unwrap();
    let mut d = Data::new(&m);
    let mut tau = vec![0.0; m.nv];
    let mut q = vec![0.1; m.nv];
    let qd = vec![0.0; m.nv];
    q[3] = f64::NAN;
    let st = c
        .update(
            &RobotState {
                t: 0.0,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            },
            &mut tau,
        )
        .unwrap();
    assert_eq!(st.safe, Some(SafeReason::NonFiniteState));
    assert!(tau.iter().all(|x| *x == 0.0), "no finite q: zero effort");
    q[3] = 3.0; // limit is ±2.094
    let st = c
        .update(
            &RobotState {
                t: 0.0,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            },
            &mut tau,
        )
        .unwrap();
    assert_eq!(st.safe, Some(SafeReason::OutsideJointLimits { joint: 3 }));
    let g = gravity(&m, &mut d, &q).unwrap();
    assert!(
        tau.iter().zip(g.iter()).all(|(a, b)| (a - b).abs() < 1e-12),
        "safe output is g(q)"
    );
    // Effort limits clamp and flag.
    c.safety.effort_limit = vec![0.5; m.nv];
    let q = vec![0.3; m.nv];
    let st = c
        .update(
            &RobotState {
                t: 0.0,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            },
            &mut tau,
        )
        .unwrap();
    assert!(st.saturated && tau.iter().all(|x| x.abs() <= 0.5));
    // Wrong sizes are errors.
    assert!(c
        .update(
            &RobotState {
                t: 0.0,
                q: &q[..3],
                qd: &qd,
                wrench_ext: None
            },
            &mut tau
        )
        .is_err());
}

#[test]
fn bad_gains_are_rejected() {
    let m = kuka();
    let traj = || Box::new(JointHold { q: vec![0.0; m.nv] });
    assert!(JointPd::new(m.clone(), traj(), vec![-1.0; m.nv], vec![1.0; m.nv]).is_err());
    assert!(JointPd::new(m.clone(), traj(), vec![1.0; 3], vec![1.0; m.nv]).is_err());
    let mut g = CartesianImpedanceGains::new(&m, Vec6::repeat(100.0));
    g.stiffness[2] = -5.0;
    assert!(CartesianImpedance::new(
        m.clone(),
        tool(&m),
        TaskMode::Pose,
        Box::new(CartesianHold {
            pose: Se3::identity()
        }),
        g
    )
    .is_err());
}

#[test]
fn ik_reaches_reachable_poses_and_reports_unreachable_ones() {
    let m = kuka();
    let tool = tool(&m);
    let mut d = Data::new(&m);
    let mut r = Lcg(9);
    for _ in 0..10 {
        let q_true = v(&mut r, m.nv, 1.2);
        forward_kinematics(&m, &mut d, &q_true).unwrap();
        let target = d.o_m_i[tool.link] * tool.placement;
        let q0: Vec<f64> = q_true.iter().map(|x| x + 0.3).collect();
        let res = solve_ik(
            &m,
            &mut d,
            tool,
            &target,
            IkMode::Pose,
            &q0,
            &IkOptions::default(),
        )
        .unwrap();
        assert!(res.converged, "{res:?}");
        forward_kinematics(&m, &mut d, &res.q).unwrap();
        let e = pose_error(&(d.o_m_i[tool.link] * tool.placement), &target);
        assert!(e.amax() < 1e-8);
        assert!((0..m.nv).all(|k| res.q[k] >= m.lower[k] && res.q[k] <= m.upper[k]));
    }
    let far = Se3::from_translation(Vec3::new(5.0, 0.0, 0.0));
    let res = solve_ik(
        &m,
        &mut d,
        tool,
        &far,
        IkMode::Position,
        &vec![0.0; m.nv],
        &IkOptions::default(),
    )
    .unwrap();
    assert!(!res.converged && res.position_error.is_finite() && res.position_error > 3.0);
}
