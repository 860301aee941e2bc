//! Inverse kinematics of a frame by damped least squares (Levenberg–Marquardt), within the
//! joint limits, with an optional null-space posture for redundant arms; for closed-loop
//! mechanisms on the actuated coordinates with the loops closed at every trial.
use crate::pose_error::pose_error;
use crate::ToolFrame;
use ambf_algorithms::{
    forward_kinematics, frame_jacobian_from_kinematics, solve_closure, velocity_map, Data,
    LoopData, ReferenceFrame,
};
use ambf_model::Model;
use ambf_spatial::{Mat6, Se3, Vec6};
use nalgebra::{DMatrix, DVector};

/// What the IK reaches: the position of the frame, or its pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IkMode {
    /// Reach the target position; orientation free.
    Position,
    /// Reach the full target pose.
    Pose,
}

impl std::str::FromStr for IkMode {
    type Err = String;
    /// `pose` or `position`, as [`crate::TaskMode`].
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s.parse::<crate::TaskMode>()? {
            crate::TaskMode::Pose => Self::Pose,
            crate::TaskMode::Position => Self::Position,
        })
    }
}

/// Settings of the damped-least-squares IK ([`solve_ik`], [`solve_ik_closed`]).
#[derive(Clone, Debug)]
pub struct IkOptions {
    /// Iteration limit (an iteration makes one trial step).
    pub max_iterations: usize,
    /// Convergence: position error (m) and orientation error (rad) below this.
    pub tolerance: f64,
    /// Initial damping λ of `Δq = Jᵀ (J Jᵀ + λ² 1)⁻¹ e` (adapted: halved after a step that
    /// reduces the error, doubled and the step retried otherwise).
    pub damping: f64,
    /// Largest joint step per iteration (rad or m).
    pub max_step: f64,
    /// Null-space posture to stay near (redundant arms; per joint, model order, length nv).
    pub posture: Option<Vec<f64>>,
    /// k of the posture step `(1 − J⁺J) k (q_p − q)` per iteration (dimensionless).
    pub posture_gain: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            tolerance: 1e-9,
            damping: 1e-2,
            max_step: 0.3,
            posture: None,
            posture_gain: 0.05,
        }
    }
}

/// What the IK reached.
#[derive(Clone, Debug)]
pub struct IkResult {
    /// The final configuration (model order, within the limits; closed on a loop model).
    pub q: Vec<f64>,
    /// Both errors below [`IkOptions::tolerance`].
    pub converged: bool,
    /// Iterations run.
    pub iterations: usize,
    /// Distance (m) of the frame's origin from the target's.
    pub position_error: f64,
    /// Rotation angle (rad) between the frame and the target (0 in [`IkMode::Position`]).
    pub orientation_error: f64,
}

fn masked_error(
    model: &Model,
    data: &mut Data,
    tool: &ToolFrame,
    target: &Se3,
    q: &[f64],
    mode: IkMode,
) -> Vec6 {
    // The error always has the right length here: q is checked by the caller.
    let _ = forward_kinematics(model, data, q);
    let x = data.o_m_i[tool.link] * tool.placement;
    let mut e = -pose_error(&x, target);
    if mode == IkMode::Position {
        e.fixed_rows_mut::<3>(3).fill(0.0);
    }
    e
}

/// Solves for q such that the frame `tool` reaches `target`, starting from `q0`. Reports
/// failure to converge (with the remaining error) rather than failing silently.
pub fn solve_ik(
    model: &Model,
    data: &mut Data,
    tool: ToolFrame,
    target: &Se3,
    mode: IkMode,
    q0: &[f64],
    opts: &IkOptions,
) -> Result<IkResult, String> {
    check_inputs(model, &tool, target, q0, opts)?;
    let n = model.nv;
    let all: Vec<usize> = (0..n).collect();
    let mut q = q0.to_vec();
    clamp(model, &all, &mut q);
    levenberg_marquardt(
        model,
        data,
        &tool,
        target,
        mode,
        q,
        opts,
        &all,
        &mut |_, _| {},
        &mut |_, _| true,
    )
}

/// As [`solve_ik`] for a closed-loop mechanism: the iteration runs on the actuated
/// coordinates with the tool Jacobian `J_a = J G`, and every trial is closed (passive joints
/// solved from the actuated ones); a trial whose loops do not close is rejected like one that
/// does not reduce the error. `q0`'s passive entries are the closure's first guess.
#[allow(clippy::too_many_arguments)]
pub fn solve_ik_closed(
    model: &Model,
    data: &mut Data,
    loops: &mut LoopData,
    tool: ToolFrame,
    target: &Se3,
    mode: IkMode,
    q0: &[f64],
    opts: &IkOptions,
) -> Result<IkResult, String> {
    check_inputs(model, &tool, target, q0, opts)?;
    let actuated = loops.actuated.clone();
    let mut q = q0.to_vec();
    clamp(model, &actuated, &mut q);
    solve_closure(model, data, loops, &mut q, 1e-12, 50)
        .map_err(|e| format!("the start configuration: {e}"))?;
    let cell = std::cell::RefCell::new(loops);
    levenberg_marquardt(
        model,
        data,
        &tool,
        target,
        mode,
        q,
        opts,
        &actuated,
        &mut |(data, q): (&mut Data, &[f64]), j: &mut DMatrix<f64>| {
            // J_a = J G: the tree Jacobian in `j` (6 × n) times the velocity map.
            let mut ld = cell.borrow_mut();
            if let Ok(g) = velocity_map(model, data, &mut ld, q) {
                let ja = &*j * g;
                *j = ja;
            }
        },
        &mut |data, trial: &mut Vec<f64>| {
            let mut ld = cell.borrow_mut();
            solve_closure(model, data, &mut ld, trial, 1e-12, 50).is_ok()
        },
    )
}

/// Turns the tree Jacobian at (data, q) into the IK coordinates' Jacobian, in place.
type CoordinateJacobian<'a> = dyn FnMut((&mut Data, &[f64]), &mut DMatrix<f64>) + 'a;

fn check_inputs(
    model: &Model,
    tool: &ToolFrame,
    target: &Se3,
    q0: &[f64],
    opts: &IkOptions,
) -> Result<(), String> {
    let n = model.nv;
    if q0.len() != n {
        return Err(format!(
            "q0 has {} entries, the model has {n} joints",
            q0.len()
        ));
    }
    if tool.link == 0 || tool.link > n {
        return Err(format!("link {} is not a moving link", tool.link));
    }
    if let Some(p) = &opts.posture {
        if p.len() != n {
            return Err(format!(
                "posture has {} entries, the model has {n} joints",
                p.len()
            ));
        }
    }
    if q0.iter().any(|x| !x.is_finite())
        || !target
            .trans
            .iter()
            .chain(target.rot.iter())
            .all(|x| x.is_finite())
    {
        return Err("the start configuration or the target is not finite".into());
    }
    for (name, v) in [
        ("tolerance", opts.tolerance),
        ("damping", opts.damping),
        ("max_step", opts.max_step),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("the IK {name} must be a positive number, got {v}"));
        }
    }
    if !(opts.posture_gain.is_finite() && opts.posture_gain >= 0.0) {
        return Err(format!(
            "the IK posture_gain must be a non-negative number, got {}",
            opts.posture_gain
        ));
    }
    if opts.posture.iter().flatten().any(|x| !x.is_finite()) {
        return Err("the IK posture is not finite".into());
    }
    Ok(())
}

fn clamp(model: &Model, coords: &[usize], q: &mut [f64]) {
    for &k in coords {
        q[k] = q[k].clamp(model.lower[k], model.upper[k]);
    }
}

/// Damped least squares on the coordinates `coords`: `Δu = J_uᵀ (J_u J_uᵀ + λ² 1)⁻¹ e` with
/// λ adapted (halved after a step that reduces the error, doubled and the step retried
/// otherwise), the null-space posture `(1 − J_u⁺ J_u) k (u_p − u)`, steps capped at
/// `max_step`, limits clamped. `jacobian` turns the tree Jacobian (6 × n) into the
/// coordinates' (6 × |coords|; a no-op when they are all the tree's); `accept` completes a
/// trial (e.g. closes the loops) and may reject it.
#[allow(clippy::too_many_arguments)]
fn levenberg_marquardt(
    model: &Model,
    data: &mut Data,
    tool: &ToolFrame,
    target: &Se3,
    mode: IkMode,
    mut q: Vec<f64>,
    opts: &IkOptions,
    coords: &[usize],
    jacobian: &mut CoordinateJacobian,
    accept: &mut dyn FnMut(&mut Data, &mut Vec<f64>) -> bool,
) -> Result<IkResult, String> {
    let (n, k) = (model.nv, coords.len());
    let mut lambda = opts.damping;
    let mut e = masked_error(model, data, tool, target, &q, mode);
    let mut iterations = 0;
    let done = |e: &Vec6| {
        e.fixed_rows::<3>(0).norm() < opts.tolerance && e.fixed_rows::<3>(3).norm() < opts.tolerance
    };
    while iterations < opts.max_iterations && !done(&e) {
        iterations += 1;
        let _ = forward_kinematics(model, data, &q);
        let _ = frame_jacobian_from_kinematics(
            model,
            data,
            tool.link,
            &tool.placement,
            ReferenceFrame::LocalWorldAligned,
        );
        let mut j = DMatrix::from_column_slice(6, n, data.j.as_slice());
        jacobian((data, &q), &mut j);
        if mode == IkMode::Position {
            j.rows_mut(3, 3).fill(0.0);
        }
        let jjt: Mat6 = (&j * j.transpose()).fixed_view::<6, 6>(0, 0).into_owned()
            + Mat6::identity() * (lambda * lambda);
        let Some(chol) = jjt.cholesky() else { break };
        let y = chol.solve(&e);
        let mut du: DVector<f64> = j.transpose() * DVector::from_column_slice(y.as_slice());
        if let Some(p) = &opts.posture {
            // (1 − J⁺J)(k (u_p − u)), J⁺ = Jᵀ (J Jᵀ + λ²)⁻¹
            let z = DVector::from_iterator(
                k,
                coords.iter().map(|&c| opts.posture_gain * (p[c] - q[c])),
            );
            let jz = Vec6::from_column_slice((&j * &z).as_slice());
            let w = chol.solve(&jz);
            du += z - j.transpose() * DVector::from_column_slice(w.as_slice());
        }
        let big = du.amax();
        if big > opts.max_step {
            du *= opts.max_step / big;
        }
        let mut trial = q.clone();
        for (i, &c) in coords.iter().enumerate() {
            trial[c] += du[i];
        }
        clamp(model, coords, &mut trial);
        let ok = accept(data, &mut trial);
        let e_trial = masked_error(model, data, tool, target, &trial, mode);
        if ok
            && (e_trial.norm() < e.norm()
                || opts.posture.is_some() && e_trial.norm() <= e.norm() * (1.0 + 1e-12))
        {
            q = trial;
            e = e_trial;
            lambda = (lambda * 0.5).max(1e-9);
        } else {
            lambda *= 2.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    Ok(IkResult {
        converged: done(&e),
        iterations,
        position_error: e.fixed_rows::<3>(0).norm(),
        orientation_error: e.fixed_rows::<3>(3).norm(),
        q,
    })
}
