//! `initial`: the start configuration — joint values, and a tool pose solved by IK (on the
//! closed mechanism when the plant closes the loops) — checked against the joint limits.
use super::trajectory::RawTrajectory;
use super::values::{joint_values, read_pose, Tool};
use crate::error::ScenarioError;
use crate::tree::{Ctx, Node};
use ambf_algorithms::{forward_kinematics, solve_closure, Data, LoopData};
use ambf_control::{solve_ik, solve_ik_closed, IkMode, IkOptions, IkResult, ToolFrame};
use ambf_model::Model;
use ambf_simulation::SimOptions;
use ambf_spatial::Se3;

/// The resolved initial state.
pub(crate) struct Initial {
    pub q0: Vec<f64>,
    pub qd0: Vec<f64>,
    /// Residual of the IK that placed the tool (position m, orientation rad).
    pub ik_residual: Option<(f64, f64)>,
    /// The tool pose asked for by `initial.tool_pose` (the centre of a `line`), if any.
    pub reference_point: Option<Se3>,
}

/// IK from `seed` with the seed as null-space posture, then without it if that fails; with
/// `closed`, on the closed mechanism (actuated coordinates, loops closed at every trial).
pub(crate) fn ik(
    model: &Model,
    data: &mut Data,
    closed: bool,
    tool: ToolFrame,
    target: &Se3,
    mode: IkMode,
    seed: &[f64],
) -> Result<IkResult, String> {
    let mut loops = closed.then(|| LoopData::new(model));
    let mut solve = |data: &mut Data, q0: &[f64], opts: &IkOptions| match &mut loops {
        Some(ld) => solve_ik_closed(model, data, ld, tool, target, mode, q0, opts),
        None => solve_ik(model, data, tool, target, mode, q0, opts),
    };
    let opts = IkOptions {
        posture: Some(seed.to_vec()),
        max_iterations: 2000,
        ..IkOptions::default()
    };
    let r = solve(data, seed, &opts)?;
    if r.converged {
        return Ok(r);
    }
    // Without the posture term the solver is free to use the whole null space.
    let opts = IkOptions {
        max_iterations: 2000,
        ..IkOptions::default()
    };
    solve(data, &r.q, &opts)
}

/// `initial: {q, qd, tool_pose}` from the neutral configuration; when the plant closes the
/// loops the passive joints follow from the closure, and when it has joint limits every joint
/// must start within them (the simulator's own check).
pub(crate) fn read_initial(
    top: &Ctx,
    root: &Node,
    model: &Model,
    data: &mut Data,
    sim: &SimOptions,
    tool: &Tool,
    traj: &RawTrajectory,
) -> Result<Initial, ScenarioError> {
    let (closed, limits) = (sim.loops.is_closed(), sim.joint_limits);
    let ictx = top.with("initial");
    let mut out = Initial {
        q0: model.neutral(),
        qd0: vec![0.0; model.nv],
        ik_residual: None,
        reference_point: None,
    };
    if let Some(init) = root.get("initial") {
        ictx.map(init, "initial", &["q", "qd", "tool_pose"])?;
        if let Some(q) = init.get("q") {
            joint_values(&ictx, q, "initial.q", model, &mut out.q0)?;
        }
        if let Some(qd) = init.get("qd") {
            joint_values(&ictx, qd, "initial.qd", model, &mut out.qd0)?;
        }
        if let Some(tp) = init.get("tool_pose") {
            let (pose, has_orientation) = read_pose(&ictx, tp, "initial.tool_pose")?;
            // Orientation not given: the one at the seed q.
            let mut target = pose;
            if !has_orientation {
                forward_kinematics(model, data, &out.q0)
                    .map_err(|e| ictx.err(tp, e.to_string()).with_source(e))?;
                target.rot = (data.o_m_i[tool.frame.link] * tool.frame.placement).rot;
            }
            out.reference_point = Some(target);
            let mut start = target;
            if let Some(from) = traj.line_from() {
                start.trans += from;
            }
            let mode = if has_orientation {
                IkMode::Pose
            } else {
                IkMode::Position
            };
            let r = ik(model, data, closed, tool.frame, &start, mode, &out.q0)
                .map_err(|e| ictx.err(tp, e))?;
            if !r.converged {
                return Err(ictx.err(
                    tp,
                    format!(
                        "the tool pose is not reachable from the seed `initial.q`: IK stopped \
                         {:.3e} m / {:.3e} rad away (tool origin target {:?})",
                        r.position_error,
                        r.orientation_error,
                        start.trans.as_slice()
                    ),
                ));
            }
            out.ik_residual = Some((r.position_error, r.orientation_error));
            out.q0 = r.q;
        }
    }
    let at = root.get("initial").unwrap_or(root);
    if closed {
        // The passive coordinates follow from the actuated ones.
        let mut ld = LoopData::new(model);
        solve_closure(model, data, &mut ld, &mut out.q0, 1e-12, 50).map_err(|e| {
            ictx.err(
                at,
                format!("the loops do not close at the initial configuration: {e}"),
            )
            .with_source(e)
        })?;
    }
    if limits {
        ambf_simulation::check_start(model, &out.q0)
            .map_err(|e| ictx.err(at, e.to_string()).with_source(e))?;
    }
    Ok(out)
}
