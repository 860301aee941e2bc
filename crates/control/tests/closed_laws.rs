//! The control laws on closed-loop models (the full MTM, PSM and ECM) in actuated
//! coordinates, checked independently: the tool Jacobian J_a and its bias against finite
//! differences along closed motions (the closure re-solved at q_a ± h), Λ_a against a dense
//! nalgebra inverse, and the laws in the closed-loop simulator (the exact plant): computed
//! torque tracking, PD + gravity holding its set-point, and the static compliance K⁻¹F of
//! Cartesian impedance under a constant tool force. The serial-model laws (tree law, passive
//! efforts dropped, as a real arm can only drive its actuated joints) serve as negative
//! controls where cheap. Gravity-compensation drift on the three arms is checked in
//! crates/simulation/tests/closed_loops.rs.
use ambf_algorithms::{
    closed_mass_matrix, frame_jacobian, solve_closure, Data, LoopData, ReferenceFrame,
};
use ambf_control::trajectory::{CartesianHold, JointHold, JointQuintic};
use ambf_control::*;
use ambf_model::Model;
use ambf_simulation::{ClosedLoopSimulator, Integrator};
use ambf_spatial::{Force, Mat6, Se3, Vec3, Vec6};
use nalgebra::DMatrix;
use std::sync::Arc;

fn load(name: &str) -> Arc<Model> {
    ambf_test_support::models::shipped_arc(name)
}

/// Every actuated joint at `frac` of the way from the middle of its range to its upper limit
/// (ranges capped at ±1.5).
fn pose(m: &Model, actuated: &[usize], frac: f64) -> Vec<f64> {
    let mut q = vec![0.0; m.nv];
    for &k in actuated {
        let (lo, hi) = (m.lower[k].max(-1.5), m.upper[k].min(1.5));
        q[k] = 0.5 * (lo + hi) + frac * 0.5 * (hi - lo);
    }
    q
}

/// A frame on a body, by name, with an offset in the body frame.
fn tool_on(m: &Model, body: &str, offset: Vec3) -> ToolFrame {
    let b = &m.bodies[m
        .body_index(body)
        .unwrap_or_else(|| panic!("no body {body}"))];
    ToolFrame {
        link: b.link,
        placement: b.body_placement * Se3::from_translation(offset),
    }
}

fn state<'a>(t: f64, q: &'a [f64], qd: &'a [f64]) -> RobotState<'a> {
    RobotState {
        t,
        q,
        qd,
        wrench_ext: None,
    }
}

/// The closed tree configuration with actuated coordinates `qa` (warm start `seed`).
fn closed_at(m: &Model, ld: &mut LoopData, seed: &[f64], qa: &[f64]) -> Vec<f64> {
    let mut q = seed.to_vec();
    for (c, &k) in ld.actuated.clone().iter().enumerate() {
        q[k] = qa[c];
    }
    let mut d = Data::new(m);
    solve_closure(m, &mut d, ld, &mut q, 1e-14, 50).unwrap();
    q
}

fn tool_pose(m: &Model, q: &[f64], tool: &ToolFrame) -> Se3 {
    let mut d = Data::new(m);
    ambf_algorithms::forward_kinematics(m, &mut d, q).unwrap();
    d.o_m_i[tool.link] * tool.placement
}

/// J_a, J̇_a q̇_a, Λ_a⁻¹ and the closed q from the view at (q, q̇_a).
fn view_terms(
    view: &mut ClosedView,
    q: &[f64],
    qd: &[f64],
    tool: &ToolFrame,
) -> (DMatrix<f64>, Vec6, Mat6) {
    view.set_state(q, qd).unwrap();
    let t = view.task(tool, true).unwrap();
    let j = DMatrix::from_fn(6, t.jacobian.ncols(), |r, c| t.jacobian[(r, c)]);
    (j, t.bias, t.lambda_inv)
}

/// Central differences of the tool pose along the closed motions `q_a ± h e_c`.
fn fd_jacobian(m: &Model, ld: &mut LoopData, q: &[f64], tool: &ToolFrame, h: f64) -> DMatrix<f64> {
    let act = ld.actuated.clone();
    let qa: Vec<f64> = act.iter().map(|&k| q[k]).collect();
    let mut j = DMatrix::zeros(6, act.len());
    for c in 0..act.len() {
        let mut plus = qa.clone();
        plus[c] += h;
        let mut minus = qa.clone();
        minus[c] -= h;
        let xp = tool_pose(m, &closed_at(m, ld, q, &plus), tool);
        let xm = tool_pose(m, &closed_at(m, ld, q, &minus), tool);
        let dp = (xp.trans - xm.trans) / (2.0 * h);
        let dr = log_so3(&(xp.rot * xm.rot.transpose())) / (2.0 * h);
        for r in 0..3 {
            j[(r, c)] = dp[r];
            j[(r + 3, c)] = dr[r];
        }
    }
    j
}

/// The three arms with a tool on the last link and one on a link moved by the loops.
fn arms() -> Vec<(&'static str, Arc<Model>, Vec<ToolFrame>)> {
    let mtm = load("mtm");
    let psm = load("psm");
    let ecm = load("ecm");
    let off = Vec3::new(0.01, -0.02, 0.03);
    vec![
        (
            "mtm",
            mtm.clone(),
            vec![
                tool_on(&mtm, "WristRoll", off),
                tool_on(&mtm, "ArmFront", off),
            ],
        ),
        (
            "psm",
            psm.clone(),
            vec![
                tool_on(&psm, "toolpitchlink", off),
                tool_on(&psm, "pitchtoplink", off),
            ],
        ),
        (
            "ecm",
            ecm.clone(),
            vec![
                tool_on(&ecm, "toollink", off),
                tool_on(&ecm, "pitchbottomlink", off),
            ],
        ),
    ]
}

#[test]
fn actuated_jacobian_and_bias_match_finite_differences_of_closed_motions() {
    for (name, m, tools) in arms() {
        let mut view = ClosedView::new(m.clone()).unwrap();
        let act = view.actuated().to_vec();
        let mut ld = LoopData::new(&m);
        let q = closed_at(&m, &mut ld, &m.neutral(), &{
            let p = pose(&m, &act, 0.3);
            act.iter().map(|&k| p[k]).collect::<Vec<_>>()
        });
        let qd_a: Vec<f64> = (0..act.len())
            .map(|c| 0.4 * ((c as f64) * 1.3 + 0.5).sin())
            .collect();
        let mut qd = vec![0.0; m.nv];
        for (c, &k) in act.iter().enumerate() {
            qd[k] = qd_a[c];
        }
        // The second tool is on a link that the passive joints move.
        let last_link = tools[0].link;
        for tool in tools {
            let (j, bias, _) = view_terms(&mut view, &q, &qd, &tool);
            let fd = fd_jacobian(&m, &mut ld, &q, &tool, 1e-5);
            let err = (&j - &fd).amax();
            println!(
                "{name} link {}: |J_a − FD| = {err:.2e} (|J_a| = {:.2e})",
                tool.link,
                j.amax()
            );
            assert!(err < 1e-7 * j.amax().max(1.0), "{name}: J_a error {err}");
            // The passive joints move the loop links: J_a ≠ the tree Jacobian's actuated
            // columns there (the test can tell G apart from the selection).
            let mut d = Data::new(&m);
            let jt = frame_jacobian(
                &m,
                &mut d,
                &q,
                tool.link,
                &tool.placement,
                ReferenceFrame::LocalWorldAligned,
            )
            .unwrap()
            .clone();
            let sel = DMatrix::from_fn(6, act.len(), |r, c| jt[(r, act[c])]);
            let moved_by_loops = (&j - &sel).amax();
            println!(
                "{name} link {}: |J_a − J S_a| = {moved_by_loops:.2e}",
                tool.link
            );
            if tool.link != last_link {
                assert!(
                    moved_by_loops > 1e-2,
                    "{name}: G not exercised ({moved_by_loops})"
                );
            }
            // The bias: d/dt (J_a(q_a + t q̇_a) q̇_a) at t = 0 along the closed motion.
            let h = 1e-5;
            let mut vel = [Vec6::zeros(); 2];
            for (s, sign) in [1.0, -1.0].iter().enumerate() {
                let qa: Vec<f64> = (0..act.len())
                    .map(|c| q[act[c]] + sign * h * qd_a[c])
                    .collect();
                let qs = closed_at(&m, &mut ld, &q, &qa);
                let mut v2 = ClosedView::new(m.clone()).unwrap();
                let (js, _, _) = view_terms(&mut v2, &qs, &qd, &tool);
                let v = &js * nalgebra::DVector::from_column_slice(&qd_a);
                vel[s] = Vec6::from_column_slice(v.as_slice());
            }
            let fd_bias = (vel[0] - vel[1]) / (2.0 * h);
            let err = (bias - fd_bias).amax();
            println!(
                "{name} link {}: |J̇_a q̇_a − FD| = {err:.2e} (|J̇_a q̇_a| = {:.2e})",
                tool.link,
                bias.amax()
            );
            assert!(
                err < 1e-6 * bias.amax().max(1.0),
                "{name}: bias error {err}"
            );
            assert!(bias.amax() > 1e-3, "{name}: a moving arm has a bias");
        }
    }
}

#[test]
fn actuated_task_inertia_matches_a_dense_inverse() {
    for (name, m, tools) in arms() {
        let mut view = ClosedView::new(m.clone()).unwrap();
        let act = view.actuated().to_vec();
        let mut ld = LoopData::new(&m);
        let qa: Vec<f64> = {
            let p = pose(&m, &act, -0.2);
            act.iter().map(|&k| p[k]).collect()
        };
        let q = closed_at(&m, &mut ld, &m.neutral(), &qa);
        let tool = tools[0];
        let (_, _, lambda_inv) = view_terms(&mut view, &q, &vec![0.0; m.nv], &tool);
        // Independent: J_a by finite differences, M_a = Gᵀ M G, dense inverses.
        let ja = fd_jacobian(&m, &mut ld, &q, &tool, 1e-5);
        let mut d = Data::new(&m);
        let ma = closed_mass_matrix(&m, &mut d, &mut ld, &q).unwrap().clone();
        let dense = &ja * ma.clone().try_inverse().unwrap() * ja.transpose();
        let li = DMatrix::from_fn(6, 6, |r, c| lambda_inv[(r, c)]);
        let rel = (&li - &dense).amax() / dense.amax();
        println!("{name}: |Λ_a⁻¹ − J_a M_a⁻¹ J_aᵀ| / |·| = {rel:.2e}");
        assert!(rel < 1e-6, "{name}: {rel}");
        // Λ_a itself where the task is not singular (the MTM's 7 actuated joints span 6-D;
        // the PSM's and ECM's tools have fewer or coupled directions: position block only).
        let rows = if name == "mtm" { 6 } else { 3 };
        let sub = |a: &DMatrix<f64>| a.view((0, 0), (rows, rows)).into_owned();
        let l_view = sub(&li).try_inverse().unwrap();
        let l_dense = sub(&dense).try_inverse().unwrap();
        let rel = (&l_view - &l_dense).amax() / l_dense.amax();
        println!("{name}: |Λ_a − dense| / |Λ_a| = {rel:.2e} ({rows}×{rows})");
        assert!(rel < 1e-5, "{name}: Λ_a {rel}");
    }
}

/// Runs a controller on the closed plant; `ext` adds tree efforts (external forces).
fn simulate(
    sim: &mut ClosedLoopSimulator,
    ctl: &mut dyn Controller,
    seconds: f64,
    mut ext: impl FnMut(&[f64], &mut [f64]),
    mut each: impl FnMut(f64, &[f64]),
) {
    let n = sim.q().len();
    let mut tau = vec![0.0; n];
    let steps = (seconds / 1e-3).round() as usize;
    for _ in 0..steps {
        let (q, qd, t) = (sim.q().to_vec(), sim.qd().to_vec(), sim.t());
        let st = ctl.update(&state(t, &q, &qd), &mut tau).unwrap();
        assert_eq!(st.safe, None, "{}: safe output at t = {t}", ctl.name());
        ext(&q, &mut tau);
        sim.step(&tau).unwrap();
        each(sim.t(), sim.q());
    }
}

/// A tree law applied to the real (closed) arm: its passive efforts dropped.
struct Serial<C: Controller> {
    inner: C,
    passive: Vec<usize>,
}
impl<C: Controller> Controller for Serial<C> {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        let r = self.inner.update(s, tau)?;
        for &k in &self.passive {
            tau[k] = 0.0;
        }
        Ok(r)
    }
    fn name(&self) -> &str {
        "serial"
    }
    fn safety(&self) -> &ambf_control::Safety {
        self.inner.safety()
    }
    fn safety_mut(&mut self) -> &mut ambf_control::Safety {
        self.inner.safety_mut()
    }
    fn coordinates(&self) -> &[usize] {
        self.inner.coordinates()
    }
    fn safe_output(
        &mut self,
        q: &[f64],
        tau: &mut [f64],
        reason: ambf_control::SafeReason,
    ) -> ControlStatus {
        self.inner.safe_output(q, tau, reason)
    }
}

#[test]
fn computed_torque_tracks_a_quintic_in_actuated_coordinates() {
    for name in ["mtm", "psm"] {
        let m = load(name);
        let mut sim =
            ClosedLoopSimulator::new((*m).clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let act = sim.actuated().to_vec();
        let q_start = pose(&m, &act, 0.1);
        let q_end = pose(&m, &act, 0.5);
        // Start 0.02 rad (m) off the reference on every actuated joint.
        let mut q0 = q_start.clone();
        for &k in &act {
            q0[k] += 0.02;
        }
        sim.reset(&q0, &vec![0.0; act.len()]).unwrap();
        let traj = JointQuintic {
            q0: q_start.clone(),
            q1: q_end.clone(),
            t0: 0.3,
            duration: 1.2,
        };
        let w: f64 = 50.0;
        let mut ctl = ComputedTorque::closed(
            m.clone(),
            Box::new(traj.clone()),
            vec![w * w; m.nv],
            vec![2.0 * w; m.nv],
        )
        .unwrap();
        let (mut qd_, mut qdd_, mut qdes) = (vec![0.0; m.nv], vec![0.0; m.nv], vec![0.0; m.nv]);
        let (mut moving_max, mut final_max) = (0.0_f64, 0.0_f64);
        let mut err_at_start = 0.0_f64;
        simulate(
            &mut sim,
            &mut ctl,
            2.0,
            |_, _| {},
            |t, q| {
                use ambf_control::trajectory::JointTrajectory;
                traj.sample(t, &mut qdes, &mut qd_, &mut qdd_);
                let e = act
                    .iter()
                    .map(|&k| (q[k] - qdes[k]).abs())
                    .fold(0.0, f64::max);
                if t < 0.002 {
                    err_at_start = e;
                }
                if (0.3..1.5).contains(&t) {
                    moving_max = moving_max.max(e);
                }
                if t > 1.8 {
                    final_max = final_max.max(e);
                }
            },
        );
        let travel = act
            .iter()
            .map(|&k| (q_end[k] - q_start[k]).abs())
            .fold(0.0, f64::max);
        println!(
            "{name}: computed torque error {err_at_start:.1e} at start, ≤ {moving_max:.2e} while moving ({travel:.2} travel), ≤ {final_max:.2e} from 0.3 s after the motion"
        );
        assert!(err_at_start > 0.01);
        assert!(travel > 0.3);
        assert!(moving_max < 1e-4, "{name}: {moving_max}");
        assert!(final_max < 1e-6, "{name}: {final_max}");
    }
}

/// PD gains per actuated joint from the diagonal of M_a: natural frequency ω, ζ = 1.
fn pd_gains(m: &Model, act: &[usize], q: &[f64], w: f64) -> (Vec<f64>, Vec<f64>) {
    let mut ld = LoopData::new(m);
    let mut d = Data::new(m);
    let ma = closed_mass_matrix(m, &mut d, &mut ld, q).unwrap().clone();
    let (mut kp, mut kd) = (vec![0.0; m.nv], vec![0.0; m.nv]);
    for (c, &k) in act.iter().enumerate() {
        kp[k] = w * w * ma[(c, c)];
        kd[k] = 2.0 * w * ma[(c, c)];
    }
    (kp, kd)
}

#[test]
fn joint_pd_with_gravity_settles_at_its_set_point() {
    for name in ["mtm", "psm", "ecm"] {
        let m = load(name);
        let mut sim =
            ClosedLoopSimulator::new((*m).clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        let act = sim.actuated().to_vec();
        let passive = m.nv_passive(&act);
        let target = pose(&m, &act, 0.3);
        sim.reset(&pose(&m, &act, 0.1), &vec![0.0; act.len()])
            .unwrap();
        let q_start = sim.q().to_vec();
        let (kp, kd) = pd_gains(&m, &act, &q_start, 20.0);
        let error = |q: &[f64]| {
            act.iter()
                .map(|&k| (q[k] - target[k]).abs())
                .fold(0.0, f64::max)
        };
        let e0 = error(&q_start);
        let hold = || Box::new(JointHold { q: target.clone() });
        let mut ctl = JointPd::closed(m.clone(), hold(), kp.clone(), kd.clone()).unwrap();
        simulate(&mut sim, &mut ctl, 4.0, |_, _| {}, |_, _| {});
        let e = error(sim.q());
        // Negative control: the serial model's PD + g on the same plant settles elsewhere.
        let mut serial_sim =
            ClosedLoopSimulator::new((*m).clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        serial_sim.reset(&q_start, &vec![0.0; act.len()]).unwrap();
        let mut serial = Serial {
            inner: JointPd::new(m.clone(), hold(), kp, kd).unwrap(),
            passive,
        };
        simulate(&mut serial_sim, &mut serial, 4.0, |_, _| {}, |_, _| {});
        let es = error(serial_sim.q());
        println!("{name}: PD + g error {e0:.2e} → {e:.2e} after 4 s (serial model: {es:.2e})");
        assert!(e0 > 0.05);
        assert!(e < 1e-6, "{name}: {e}");
        assert!(
            es > 1e3 * e.max(1e-9),
            "{name}: the serial PD should miss ({es})"
        );
    }
}

trait Passive {
    fn nv_passive(&self, act: &[usize]) -> Vec<usize>;
}
impl Passive for Model {
    fn nv_passive(&self, act: &[usize]) -> Vec<usize> {
        (0..self.nv).filter(|k| !act.contains(k)).collect()
    }
}

const SECS: f64 = 4.0;

#[test]
fn closed_cartesian_impedance_yields_k_inverse_f_under_a_constant_tool_force() {
    let m = load("mtm");
    let mut sim =
        ClosedLoopSimulator::new((*m).clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
    let act = sim.actuated().to_vec();
    sim.reset(&pose(&m, &act, 0.2), &vec![0.0; act.len()])
        .unwrap();
    let q0 = sim.q().to_vec();
    let tool = tool_on(&m, "WristRoll", Vec3::zeros());
    let x0 = tool_pose(&m, &q0, &tool);
    let k = Vec6::new(500.0, 500.0, 20.0, 0.0, 0.0, 0.0);
    let f = Vec3::new(0.5, 0.0, -0.5);
    let mut gains = CartesianImpedanceGains::new(&m, k);
    gains.posture = Some(q0.clone());
    // Exact Λ_a (no damped least squares), so that the posture torque is exactly in the
    // null space and the equilibrium is exactly K⁻¹F.
    gains.singularity_damping = 0.0;
    let (ps, pd) = pd_gains(&m, &act, &q0, 10.0);
    gains.posture_stiffness = ps;
    gains.posture_damping = pd;
    let build = |closed: bool| -> Box<dyn Controller> {
        let traj = Box::new(CartesianHold { pose: x0 });
        if closed {
            Box::new(
                CartesianImpedance::closed(
                    m.clone(),
                    tool,
                    TaskMode::Position,
                    traj,
                    gains.clone(),
                )
                .unwrap(),
            )
        } else {
            Box::new(Serial {
                inner: CartesianImpedance::new(
                    m.clone(),
                    tool,
                    TaskMode::Position,
                    traj,
                    gains.clone(),
                )
                .unwrap(),
                passive: m.nv_passive(&act),
            })
        }
    };
    // The external force as tree efforts Jᵀ F at the tool (the plant maps them by Gᵀ).
    let push = |q: &[f64], tau: &mut [f64]| {
        let mut d = Data::new(&m);
        let j = frame_jacobian(
            &m,
            &mut d,
            q,
            tool.link,
            &tool.placement,
            ReferenceFrame::LocalWorldAligned,
        )
        .unwrap();
        let w = Force::new(f, Vec3::zeros()).to_vec6();
        for (kk, t) in tau.iter_mut().enumerate() {
            *t += j.column(kk).dot(&w);
        }
    };
    let expected = Vec3::new(f.x / k[0], f.y / k[1], f.z / k[2]);
    let mut results = Vec::new();
    for closed in [true, false] {
        let mut sim =
            ClosedLoopSimulator::new((*m).clone(), 1e-3, Integrator::SemiImplicitEuler).unwrap();
        sim.reset(&q0, &vec![0.0; act.len()]).unwrap();
        let mut ctl = build(closed);
        simulate(&mut sim, ctl.as_mut(), SECS, push, |_, _| {});
        let disp = tool_pose(&m, sim.q(), &tool).trans - x0.trans;
        let err = (disp - expected).amax();
        println!(
            "{}: displacement {:?} m, K⁻¹F {:?} m, error {err:.2e} m",
            if closed { "closed" } else { "serial" },
            disp.as_slice(),
            expected.as_slice()
        );
        results.push(err);
    }
    assert!(results[0] < 1e-7, "closed: {}", results[0]);
    assert!(
        results[1] > 1e-4,
        "serial law should miss K⁻¹F: {}",
        results[1]
    );
}

#[test]
fn closed_safe_output_is_closed_gravity_compensation() {
    let m = load("psm");
    let mut pd = JointPd::closed(
        m.clone(),
        Box::new(JointHold { q: m.neutral() }),
        vec![1.0; m.nv],
        vec![0.1; m.nv],
    )
    .unwrap();
    let mut gc = GravityCompensation::closed(m.clone()).unwrap();
    let act = gc.coordinates().to_vec();
    let q = pose(&m, &act, 0.2);
    let (mut tau, mut tau_g) = (vec![0.0; m.nv], vec![0.0; m.nv]);
    gc.update(&state(0.0, &q, &vec![0.0; m.nv]), &mut tau_g)
        .unwrap();
    let mut qd = vec![0.0; m.nv];
    qd[act[0]] = f64::NAN;
    let st = pd.update(&state(0.0, &q, &qd), &mut tau).unwrap();
    assert_eq!(st.safe, Some(SafeReason::NonFiniteState));
    assert_eq!(tau, tau_g);
    assert!(tau_g.iter().any(|x| x.abs() > 0.1));
    for k in m.nv_passive(&act) {
        assert_eq!(tau[k], 0.0);
    }
    // A NaN in an unmeasured passive entry is not an error: the closure ignores it.
    let mut q2 = q.clone();
    q2[m.nv_passive(&act)[0]] = f64::NAN;
    let st = gc
        .update(&state(0.0, &q2, &vec![0.0; m.nv]), &mut tau)
        .unwrap();
    assert_eq!(st.safe, None);
    assert!(tau.iter().zip(&tau_g).all(|(a, b)| (a - b).abs() < 1e-9));
    // Outside an actuated joint's limits: the safe output.
    let mut q3 = q.clone();
    q3[act[1]] = m.upper[act[1]] + 1.0;
    let st = pd
        .update(&state(0.0, &q3, &vec![0.0; m.nv]), &mut tau)
        .unwrap();
    assert_eq!(
        st.safe,
        Some(SafeReason::OutsideJointLimits { joint: act[1] })
    );
    // Wrong sizes are errors, not panics.
    assert!(pd.update(&state(0.0, &q[..3], &qd), &mut tau).is_err());
}
