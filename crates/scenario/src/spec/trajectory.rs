//! `trajectory`: the reference motion, read first as written and resolved once the initial
//! configuration is known (a `line` starts at the initial tool point; a joint controller's
//! Cartesian targets are solved by IK).
use super::initial::ik;
use super::values::{joint_index, read_pose};
use crate::error::ScenarioError;
use crate::tree::{Ctx, Node};
use ambf_algorithms::Data;
use ambf_control::trajectory::{
    CartesianHold, CartesianLine, JointFourier, JointHold, JointQuintic, JointTrajectory,
    MinimumJerk, Reference,
};
use ambf_control::{ControllerSpec, IkMode, ToolFrame};
use ambf_model::Model;
use ambf_spatial::{Se3, Vec3};
use std::path::Path;

/// The trajectory entry as written.
pub(crate) enum RawTrajectory {
    Hold {
        offset: Option<Vec3>,
    },
    JointQuintic {
        to: Vec<(usize, f64)>,
        duration: f64,
        start: f64,
    },
    Line {
        from: Vec3,
        to: Vec3,
        speed: f64,
        start: f64,
    },
    MinimumJerk {
        to: Se3,
        duration: f64,
        start: f64,
    },
    Fourier {
        base_hz: f64,
        periods: f64,
        start: f64,
        /// Per joint given: (model index, a, b).
        joints: Vec<(usize, Vec<f64>, Vec<f64>)>,
    },
}

impl RawTrajectory {
    /// The offset of a line's start from the reference point (zero for other trajectories).
    pub fn line_from(&self) -> Option<Vec3> {
        match self {
            RawTrajectory::Line { from, .. } => Some(*from),
            _ => None,
        }
    }
}

/// Reads `trajectory` (absent: hold).
pub(crate) fn read_trajectory(
    model: &Model,
    node: Option<&Node>,
    path: &Path,
) -> Result<RawTrajectory, ScenarioError> {
    let Some(n) = node else {
        return Ok(RawTrajectory::Hold { offset: None });
    };
    let c = Ctx {
        file: path,
        object: "trajectory",
    };
    if n.entries().is_none() {
        return Err(c.err(
            n,
            format!("`trajectory` must be a mapping, got {}", n.describe()),
        ));
    }
    let ty = c.choice(
        c.require(n, "type", "trajectory")?,
        "trajectory.type",
        &["hold", "joint_quintic", "line", "min_jerk", "fourier"],
    )?;
    Ok(match ty {
        "hold" => {
            c.map(n, "trajectory", &["type", "offset"])?;
            RawTrajectory::Hold {
                offset: n.get("offset").map(|o| c.vec3(o, "offset")).transpose()?,
            }
        }
        "joint_quintic" => {
            c.map(n, "trajectory", &["type", "to", "duration", "start"])?;
            let to_node = c.require(n, "to", "trajectory")?;
            let entries = to_node.entries().ok_or_else(|| {
                c.err(
                    to_node,
                    "`to` must be a mapping from joint name to position",
                )
            })?;
            let mut to = Vec::new();
            for (name, origin, v) in entries {
                to.push((
                    joint_index(&c, model, name, origin)?,
                    c.f64(v, &format!("to.{name}"))?,
                ));
            }
            RawTrajectory::JointQuintic {
                to,
                duration: c.positive(c.require(n, "duration", "trajectory")?, "duration")?,
                start: c.f64_or(n, "start", 0.0)?,
            }
        }
        "line" => {
            c.map(n, "trajectory", &["type", "from", "to", "speed", "start"])?;
            RawTrajectory::Line {
                from: n
                    .get("from")
                    .map(|f| c.vec3(f, "from"))
                    .transpose()?
                    .unwrap_or_default(),
                to: c.vec3(c.require(n, "to", "trajectory")?, "to")?,
                speed: c.positive(c.require(n, "speed", "trajectory")?, "speed")?,
                start: c.f64_or(n, "start", 0.0)?,
            }
        }
        "fourier" => {
            c.map(
                n,
                "trajectory",
                &["type", "base_hz", "periods", "start", "joints"],
            )?;
            let joints_node = c.require(n, "joints", "trajectory")?;
            let entries = joints_node.entries().ok_or_else(|| {
                c.err(
                    joints_node,
                    "`joints` must be a mapping from joint name to {a: [...], b: [...]}",
                )
            })?;
            let mut joints = Vec::new();
            for (name, origin, v) in entries {
                let k = joint_index(&c, model, name, origin)?;
                c.map(v, &format!("joints.{name}"), &["a", "b"])?;
                let list = |key: &str| -> Result<Vec<f64>, ScenarioError> {
                    let what = format!("joints.{name}.{key}");
                    c.seq(c.require(v, key, &format!("joints.{name}"))?, &what)?
                        .iter()
                        .map(|x| c.f64(x, &what))
                        .collect()
                };
                let (a, b) = (list("a")?, list("b")?);
                if a.len() != b.len() || a.is_empty() {
                    return Err(c.err(
                        v,
                        format!(
                            "joint `{name}`: `a` and `b` must be two lists of the same length (one coefficient per harmonic), got {} and {}",
                            a.len(),
                            b.len()
                        ),
                    ));
                }
                joints.push((k, a, b));
            }
            RawTrajectory::Fourier {
                base_hz: c.positive(c.require(n, "base_hz", "trajectory")?, "base_hz")?,
                periods: c.positive(c.require(n, "periods", "trajectory")?, "periods")?,
                start: c.f64_or(n, "start", 0.0)?,
                joints,
            }
        }
        _ => {
            c.map(n, "trajectory", &["type", "to", "duration", "start"])?;
            let (to, _) = read_pose(&c, c.require(n, "to", "trajectory")?, "to")?;
            RawTrajectory::MinimumJerk {
                to,
                duration: c.positive(c.require(n, "duration", "trajectory")?, "duration")?,
                start: c.f64_or(n, "start", 0.0)?,
            }
        }
    })
}

/// Where the resolved reference starts: the initial configuration and tool pose, and the
/// point a `line` is centred on.
pub(crate) struct Start<'a> {
    pub q0: &'a [f64],
    pub x0: Se3,
    pub center: Se3,
}

/// The reference the controller tracks: Cartesian for Cartesian impedance, else joint space
/// (Cartesian targets of joint controllers solved by IK, on the closed mechanism when
/// `closed`).
#[allow(clippy::too_many_arguments)]
pub(crate) fn resolve_trajectory(
    closed: bool,
    model: &Model,
    data: &mut Data,
    raw: RawTrajectory,
    node: &Node,
    path: &Path,
    controller: &ControllerSpec,
    tool: ToolFrame,
    at: &Start,
) -> Result<Reference, ScenarioError> {
    let c = Ctx {
        file: path,
        object: "trajectory",
    };
    let (q0, x0) = (at.q0, &at.x0);
    let cartesian = controller.is_cartesian();
    let to_joint = |data: &mut Data, target: &Se3| -> Result<Vec<f64>, ScenarioError> {
        let r =
            ik(model, data, closed, tool, target, IkMode::Pose, q0).map_err(|e| c.err(node, e))?;
        if !r.converged {
            return Err(c.err(
                node,
                format!(
                    "the target tool pose is not reachable (IK stopped {:.3e} m / {:.3e} rad away)",
                    r.position_error, r.orientation_error
                ),
            ));
        }
        Ok(r.q)
    };
    Ok(match raw {
        RawTrajectory::Hold { offset } => {
            let mut pose = *x0;
            pose.trans += offset.unwrap_or_default();
            if cartesian {
                Reference::CartesianHold(CartesianHold { pose })
            } else if offset.is_some() {
                Reference::JointHold(JointHold {
                    q: to_joint(data, &pose)?,
                })
            } else {
                Reference::JointHold(JointHold { q: q0.to_vec() })
            }
        }
        RawTrajectory::JointQuintic {
            to,
            duration,
            start,
        } => {
            if cartesian {
                return Err(c.err(
                    node,
                    "`joint_quintic` is a joint-space trajectory; the Cartesian impedance \
                     controller needs `hold`, `line` or `min_jerk`",
                ));
            }
            let mut q1 = q0.to_vec();
            for (k, v) in to {
                if v < model.lower[k] || v > model.upper[k] {
                    return Err(c.err(
                        node,
                        format!(
                            "the target of joint `{}` = {v} is outside its limits [{}, {}]",
                            model.joints[k + 1].name,
                            model.lower[k],
                            model.upper[k]
                        ),
                    ));
                }
                q1[k] = v;
            }
            Reference::JointQuintic(JointQuintic {
                q0: q0.to_vec(),
                q1,
                t0: start,
                duration,
            })
        }
        RawTrajectory::Line {
            to, speed, start, ..
        } => {
            if !cartesian {
                return Err(c.err(
                    node,
                    "a `line` is a Cartesian trajectory: use the `cartesian_impedance` controller",
                ));
            }
            Reference::Line(CartesianLine {
                start: *x0,
                end: at.center.trans + to,
                speed,
                t0: start,
            })
        }
        RawTrajectory::Fourier {
            base_hz,
            periods,
            start,
            joints,
        } => {
            if cartesian {
                return Err(c.err(
                    node,
                    "`fourier` is a joint-space trajectory; the Cartesian impedance controller \
                     needs `hold`, `line` or `min_jerk`",
                ));
            }
            let n = model.nv;
            let (mut a, mut b) = (vec![Vec::new(); n], vec![Vec::new(); n]);
            for (k, ak, bk) in joints {
                a[k] = ak;
                b[k] = bk;
            }
            let f = JointFourier {
                q0: q0.to_vec(),
                base_hz,
                a,
                b,
                t0: start,
                periods,
            };
            let (v0, a0) = f.rest_start();
            if v0 > 1e-9 || a0 > 1e-9 {
                return Err(c.err(
                    node,
                    format!(
                        "the series does not start at rest (|q̇(0)| up to {v0:.3e}, |q̈(0)| up to {a0:.3e}): give Σ a = 0 and Σ l·b = 0 per joint"
                    ),
                ));
            }
            // Inside the limits all along (sampled at 2000 points per period).
            let steps = (2000.0 * periods).ceil() as usize;
            let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for i in 0..=steps {
                let t = start + f.duration() * i as f64 / steps as f64;
                f.sample(t, &mut q, &mut qd, &mut qdd);
                if let Some(k) = model.limit_violation(&q) {
                    return Err(c.err(
                        node,
                        format!(
                            "the series leaves the limits of joint `{}` [{}, {}] at t = {:.4} s (q = {:.6})",
                            model.joints[k + 1].name,
                            model.lower[k],
                            model.upper[k],
                            t,
                            q[k]
                        ),
                    ));
                }
            }
            Reference::JointFourier(f)
        }
        RawTrajectory::MinimumJerk {
            to,
            duration,
            start,
        } => {
            let end = Se3::new(x0.rot * to.rot, x0.trans + to.trans);
            if cartesian {
                Reference::MinimumJerk(MinimumJerk {
                    start: *x0,
                    end,
                    t0: start,
                    duration,
                })
            } else {
                Reference::JointQuintic(JointQuintic {
                    q0: q0.to_vec(),
                    q1: to_joint(data, &end)?,
                    t0: start,
                    duration,
                })
            }
        }
    })
}
