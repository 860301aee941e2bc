//! Inverse kinematics of a frame by damped least squares (Levenberg–Marquardt), within the
//! joint limits, with an optional null-space posture for redundant arms.
use crate::pose_error::pose_error;
use crate::ToolFrame;
use ambf_algorithms::{forward_kinematics, frame_jacobian_from_kinematics, Data, ReferenceFrame};
use ambf_model::Model;
use ambf_spatial::{Mat6, Se3, Vec6};
use nalgebra::{DMatrix, DVector};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IkMode {
    /// Reach the target position; orientation free.
    Position,
    /// Reach the full target pose.
    Pose,
}

#[derive(Clone, Debug)]
pub struct IkOptions {
    pub max_iterations: usize,
    /// Convergence: position error (m) and orientation error (rad) below this.
    pub tolerance: f64,
    /// Initial damping λ of `Δq = Jᵀ (J Jᵀ + λ² 1)⁻¹ e` (adapted: halved after a step that
    /// reduces the error, doubled and the step retried otherwise).
    pub damping: f64,
    /// Largest joint step per iteration (rad or m).
    pub max_step: f64,
    /// Null-space posture to stay near (redundant arms), with its gain per iteration.
    pub posture: Option<Vec<f64>>,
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

#[derive(Clone, Debug)]
pub struct IkResult {
    pub q: Vec<f64>,
    pub converged: bool,
    pub iterations: usize,
    pub position_error: f64,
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
    let clamp = |q: &mut [f64]| {
        for k in 0..n {
            q[k] = q[k].clamp(model.lower[k], model.upper[k]);
        }
    };
    let mut q = q0.to_vec();
    clamp(&mut q);
    let mut lambda = opts.damping;
    let mut e = masked_error(model, data, &tool, target, &q, mode);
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
        if mode == IkMode::Position {
            j.rows_mut(3, 3).fill(0.0);
        }
        let jjt: Mat6 = (&j * j.transpose()).fixed_view::<6, 6>(0, 0).into_owned()
            + Mat6::identity() * (lambda * lambda);
        let Some(chol) = jjt.cholesky() else { break };
        let y = chol.solve(&e);
        let mut dq: DVector<f64> = j.transpose() * DVector::from_column_slice(y.as_slice());
        if let Some(p) = &opts.posture {
            // (1 − J⁺J)(k (q_p − q)), J⁺ = Jᵀ (J Jᵀ + λ²)⁻¹
            let z = DVector::from_iterator(n, (0..n).map(|k| opts.posture_gain * (p[k] - q[k])));
            let jz = Vec6::from_column_slice((&j * &z).as_slice());
            let w = chol.solve(&jz);
            dq += z - j.transpose() * DVector::from_column_slice(w.as_slice());
        }
        let big = dq.amax();
        if big > opts.max_step {
            dq *= opts.max_step / big;
        }
        let mut trial: Vec<f64> = q.iter().zip(dq.iter()).map(|(a, b)| a + b).collect();
        clamp(&mut trial);
        let e_trial = masked_error(model, data, &tool, target, &trial, mode);
        if e_trial.norm() < e.norm()
            || opts.posture.is_some() && e_trial.norm() <= e.norm() * (1.0 + 1e-12)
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
