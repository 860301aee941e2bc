//! `controller` and `effort_limits`: the law and its gains (a [`ControllerSpec`] of
//! `ambf-control`, which builds it), the safety layer's limits, and the warning for a
//! Cartesian stiffness too fast for the step.
use super::values::{axis6, joint_gains, Tool, AXES};
use crate::error::ScenarioError;
use crate::tree::{Ctx, Node, Origin};
use ambf_algorithms::bullet::MAX_SOLVER_ITERATIONS;
use ambf_algorithms::Data;
use ambf_control::{
    CartesianImpedanceGains, ControllerSpec, Friction, JointLawKind, Safety, TaskMode,
};
use ambf_model::Model;
use ambf_spatial::Vec6;
use std::path::Path;

/// Default reference stiffness of `stiffness_scale` (N/m for x, y, z; N·m/rad for rx, ry, rz).
pub const STIFFNESS_REFERENCE: [f64; 6] = [1000.0, 1000.0, 1000.0, 50.0, 50.0, 50.0];

/// The controller entry and where it was given (for errors found when it is built). The
/// Cartesian law's null-space posture, when asked for, is left empty: it is the initial
/// configuration, set once that is known.
pub(crate) fn read_controller(
    model: &Model,
    root: &Node,
    path: &Path,
    tool: &Tool,
) -> Result<(ControllerSpec, Origin), ScenarioError> {
    let c = Ctx {
        file: path,
        object: "controller",
    };
    let top = c.with("scenario");
    let node = top.require(root, "controller", "scenario")?;
    if node.entries().is_none() {
        return Err(c.err(
            node,
            format!("`controller` must be a mapping, got {}", node.describe()),
        ));
    }
    let ty = c.choice(
        c.require(node, "type", "controller")?,
        "controller.type",
        &ControllerSpec::TYPES,
    )?;
    let obj = format!("controller ({ty})");
    let c = c.with(&obj);
    let scale = || -> Result<f64, ScenarioError> {
        node.get("stiffness_scale")
            .map_or(Ok(1.0), |s| c.nonneg(s, "stiffness_scale"))
    };
    let spec = match ty {
        "gravity_compensation" => {
            c.map(
                node,
                "controller",
                &["type", "friction", "ambf_solver_iterations"],
            )?;
            let friction = match node.get("friction") {
                None => None,
                Some(f) => {
                    c.map(f, "controller.friction", &["viscous", "coulomb", "epsilon"])?;
                    let zero = |k: &str| -> Result<Vec<f64>, ScenarioError> {
                        f.get(k).map_or(Ok(vec![0.0; model.nv]), |v| {
                            joint_gains(&c, v, &format!("friction.{k}"), model, None)
                        })
                    };
                    let epsilon = f
                        .get("epsilon")
                        .map_or(Ok(0.01), |e| c.positive(e, "friction.epsilon"))?;
                    Some(Friction {
                        viscous: zero("viscous")?,
                        coulomb: zero("coulomb")?,
                        epsilon,
                    })
                }
            };
            let ambf_solver_iterations = node
                .get("ambf_solver_iterations")
                .map(|n| {
                    let k = c.usize(n, "ambf_solver_iterations")?;
                    if (1..=MAX_SOLVER_ITERATIONS).contains(&k) {
                        Ok(k)
                    } else {
                        Err(c.err(
                            n,
                            format!(
                                "`ambf_solver_iterations` must be 1 to {MAX_SOLVER_ITERATIONS}, \
                                 got {k}"
                            ),
                        ))
                    }
                })
                .transpose()?;
            ControllerSpec::GravityCompensation {
                friction,
                ambf_solver_iterations,
            }
        }
        "joint_pd" | "computed_torque" => {
            c.map(node, "controller", &["type", "kp", "kd", "stiffness_scale"])?;
            let s = scale()?;
            let kp = joint_gains(&c, c.require(node, "kp", "controller")?, "kp", model, None)?;
            let kd = joint_gains(&c, c.require(node, "kd", "controller")?, "kd", model, None)?;
            let kp = kp.iter().map(|k| k * s).collect();
            let law = if ty == "joint_pd" {
                JointLawKind::Pd
            } else {
                JointLawKind::ComputedTorque
            };
            ControllerSpec::Joint { law, kp, kd }
        }
        "joint_impedance" => {
            c.map(
                node,
                "controller",
                &["type", "stiffness", "damping", "stiffness_scale"],
            )?;
            let s = scale()?;
            let k = joint_gains(
                &c,
                c.require(node, "stiffness", "controller")?,
                "stiffness",
                model,
                None,
            )?;
            let d = joint_gains(
                &c,
                c.require(node, "damping", "controller")?,
                "damping",
                model,
                None,
            )?;
            ControllerSpec::Joint {
                law: JointLawKind::Impedance,
                kp: k.iter().map(|x| x * s).collect(),
                kd: d,
            }
        }
        _ => {
            let (mode, gains) = read_cartesian(&c, node, model)?;
            ControllerSpec::CartesianImpedance {
                tool: tool.frame,
                mode,
                gains: Box::new(gains),
            }
        }
    };
    Ok((spec, node.origin.clone()))
}

/// The keys of `controller: {type: cartesian_impedance, ...}`.
fn read_cartesian(
    c: &Ctx,
    node: &Node,
    model: &Model,
) -> Result<(TaskMode, CartesianImpedanceGains), ScenarioError> {
    c.map(
        node,
        "controller",
        &[
            "type",
            "mode",
            "stiffness",
            "stiffness_reference",
            "stiffness_scale",
            "damping",
            "damping_ratio",
            "inertia",
            "compensate_coriolis",
            "singularity_damping",
            "posture_stiffness",
            "posture_damping",
        ],
    )?;
    let mode = match node.get("mode") {
        None => TaskMode::Pose,
        Some(m) => c
            .choice(m, "controller.mode", &TaskMode::NAMES)?
            .parse()
            .map_err(|e: String| c.err(m, e))?,
    };
    let reference = Vec6::from_row_slice(&STIFFNESS_REFERENCE);
    let base = match (node.get("stiffness"), node.get("stiffness_reference")) {
        (Some(_), Some(r)) => {
            return Err(c.err(
                r,
                "give either `stiffness` or `stiffness_reference` (scaled by \
                 `stiffness_scale`), not both",
            ))
        }
        (Some(k), None) => axis6(c, k, "stiffness", reference)?,
        (None, Some(r)) => axis6(c, r, "stiffness_reference", reference)?,
        (None, None) => reference,
    };
    let s = match node.get("stiffness_scale") {
        None => Vec6::repeat(1.0),
        Some(s) => axis6(c, s, "stiffness_scale", Vec6::repeat(1.0))?,
    };
    let mut gains = CartesianImpedanceGains::new(model, base.component_mul(&s));
    if let Some(d) = node.get("damping") {
        gains.damping = Some(axis6(c, d, "damping", Vec6::zeros())?);
    }
    if let Some(z) = node.get("damping_ratio") {
        gains.damping_ratio = c.nonneg(z, "damping_ratio")?;
    }
    if let Some(m) = node.get("inertia") {
        let m6 = axis6(c, m, "inertia", Vec6::repeat(f64::NAN))?;
        if let Some(k) = m6.iter().position(|x| !x.is_finite() || *x <= 0.0) {
            return Err(c.err(
                m,
                format!(
                    "`inertia.{}` must be given and positive (kg or kg·m²)",
                    AXES[k]
                ),
            ));
        }
        gains.inertia = Some(m6);
    }
    gains.compensate_coriolis = c.bool_or(node, "compensate_coriolis", true)?;
    if let Some(mu) = node.get("singularity_damping") {
        gains.singularity_damping = c.nonneg(mu, "singularity_damping")?;
    }
    if let Some(k) = node.get("posture_stiffness") {
        gains.posture_stiffness = joint_gains(c, k, "posture_stiffness", model, None)?;
        gains.posture = Some(Vec::new()); // the initial configuration, set once known
    }
    if let Some(d) = node.get("posture_damping") {
        gains.posture_damping = joint_gains(c, d, "posture_damping", model, None)?;
        gains.posture.get_or_insert_with(Vec::new);
    }
    Ok((mode, gains))
}

/// `effort_limits` into the safety layer (per joint, by name, or one number; `inf`: none).
pub(crate) fn read_safety(top: &Ctx, root: &Node, model: &Model) -> Result<Safety, ScenarioError> {
    let mut safety = Safety::new(model);
    if let Some(e) = root.get("effort_limits") {
        let limits = joint_gains(
            &top.with("effort_limits"),
            e,
            "effort_limits",
            model,
            Some(f64::INFINITY),
        )?;
        if let Some(k) = limits.iter().position(|x| *x == 0.0) {
            return Err(top.err(
                e,
                format!("the effort limit of `{}` is zero", model.joints[k + 1].name),
            ));
        }
        safety
            .set_effort_limits(&limits)
            .map_err(|err| top.err(e, err.to_string()))?;
    }
    Ok(safety)
}

/// A Cartesian impedance whose target dynamics are too fast for the step: the fastest mode
/// of `M_d ë + K e = 0` at q0, `ω_max² = λ_max(K^½ M_d⁻¹ K^½)` with M_d = Λ (the tree's, at
/// q0) unless `inertia` is given; an explicit 1-step-latency loop loses stability near
/// `ω·dt ≈ 1`, so `ω_max·dt > 0.5` is reported.
pub(crate) fn stiffness_warnings(
    model: &Model,
    data: &mut Data,
    controller: &ControllerSpec,
    q0: &[f64],
    dt: f64,
) -> Vec<String> {
    let ControllerSpec::CartesianImpedance { tool, gains, mode } = controller else {
        return Vec::new();
    };
    if ambf_algorithms::task_space_inertia(
        model,
        data,
        q0,
        tool.link,
        &tool.placement,
        ambf_algorithms::ReferenceFrame::LocalWorldAligned,
        gains.singularity_damping,
    )
    .is_err()
    {
        return Vec::new();
    }
    let axes = if *mode == TaskMode::Position { 3 } else { 6 };
    let m_inv = match gains.inertia {
        Some(md) => {
            ambf_spatial::Mat6::from_diagonal(&md.map(|m| if m > 0.0 { 1.0 / m } else { 0.0 }))
        }
        None => data.lambda_inv,
    };
    let k = gains.stiffness.map(|x| x.max(0.0).sqrt());
    let s = nalgebra::DMatrix::from_fn(axes, axes, |i, j| k[i] * m_inv[(i, j)] * k[j]);
    let Some(top) = s
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .reduce(f64::max)
    else {
        return Vec::new();
    };
    let w = top.max(0.0).sqrt();
    if w * dt > 0.5 {
        vec![format!(
            "cartesian_impedance: the stiffest mode of the target dynamics at the initial pose has \
             ω_n·dt = {:.2} (ω_n = {w:.0} rad/s, dt = {dt} s); a sampled loop is unstable near 1 \
             (lower the stiffness, set `inertia`, or use `mode: position`)",
            w * dt
        )]
    } else {
        Vec::new()
    }
}
