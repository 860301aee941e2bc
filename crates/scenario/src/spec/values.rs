//! Readers of values that refer to the model: joint values and gains by joint name, per-axis
//! task values, poses, bodies and points on them. Errors name the file, line, column and the
//! key, and suggest the nearest valid name.
use crate::error::ScenarioError;
use crate::tree::{self, nearest, Ctx, Node, Origin};
use ambf_control::ToolFrame;
use ambf_model::Model;
use ambf_spatial::{rpy_to_matrix, Se3, Vec3, Vec6};

/// The task axes of per-axis values, in order.
pub(crate) const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The tool: a frame on a body (the body frame plus an offset in it).
#[derive(Clone, Debug)]
pub(crate) struct Tool {
    pub frame: ToolFrame,
    pub body: String,
    pub offset: Vec3,
}

fn body_names(model: &Model) -> impl Iterator<Item = &str> {
    model.bodies.iter().map(|b| b.name.as_str())
}

/// A body of the model by name; errors suggest the nearest name.
pub(crate) fn find_body(
    c: &Ctx,
    model: &Model,
    n: &Node,
    what: &str,
) -> Result<usize, ScenarioError> {
    let name = c.str(n, what)?;
    let Some(i) = model.body_index(name) else {
        let hint = nearest(name, body_names(model))
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        return Err(c.err(
            n,
            format!(
                "unknown body `{name}`{hint}; the model's bodies are: {}",
                body_names(model).collect::<Vec<_>>().join(", ")
            ),
        ));
    };
    if model.bodies[i].link == 0 {
        return Err(c.err(
            n,
            format!("body `{name}` is fixed to the world (it does not move with any joint)"),
        ));
    }
    Ok(i)
}

/// `tool: {body, offset}`; without it, the body of the last link at its origin.
pub(crate) fn read_tool(
    model: &Model,
    node: Option<&Node>,
    path: &std::path::Path,
) -> Result<Tool, ScenarioError> {
    let c = Ctx {
        file: path,
        object: "tool",
    };
    let (body, offset) = match node {
        None => (model.default_tool_body(), Vec3::zeros()),
        Some(t) => {
            c.map(t, "tool", &["body", "offset"])?;
            let b = find_body(&c, model, c.require(t, "body", "tool")?, "tool.body")?;
            let off = t
                .get("offset")
                .map(|o| c.vec3(o, "tool.offset"))
                .transpose()?;
            (b, off.unwrap_or_default())
        }
    };
    let b = &model.bodies[body];
    Ok(Tool {
        frame: ToolFrame {
            link: b.link,
            placement: b.body_placement * Se3::from_translation(offset),
        },
        body: b.name.clone(),
        offset,
    })
}

/// `body` + `point` (body frame) of a disturbance or probe; both default to the tool point.
/// Returns (link, point in link coordinates, at the tool point).
pub(crate) fn body_point(
    c: &Ctx,
    model: &Model,
    n: &Node,
    tool: &Tool,
) -> Result<(usize, Vec3, bool), ScenarioError> {
    let point = n.get("point").map(|p| c.vec3(p, "point")).transpose()?;
    match n.get("body") {
        None => match point {
            None => Ok((tool.frame.link, tool.frame.placement.trans, true)),
            Some(p) => {
                let b = &model.bodies[model.body_index(&tool.body).unwrap_or(0)];
                Ok((b.link, b.body_placement.act_point(&p), p == tool.offset))
            }
        },
        Some(bn) => {
            let bi = find_body(c, model, bn, "body")?;
            let b = &model.bodies[bi];
            let p = point.unwrap_or_default();
            let at_tool = b.name == tool.body && p == tool.offset;
            Ok((b.link, b.body_placement.act_point(&p), at_tool))
        }
    }
}

/// A mapping from joint name to value (absent joints keep `out`'s value) or a list of nv.
pub(crate) fn joint_values(
    c: &Ctx,
    n: &Node,
    what: &str,
    model: &Model,
    out: &mut [f64],
) -> Result<(), ScenarioError> {
    if let Some(entries) = n.entries() {
        for (name, origin, v) in entries {
            let k = joint_index(c, model, name, origin)?;
            out[k] = c.f64(v, &format!("{what}.{name}"))?;
        }
        return Ok(());
    }
    if let tree::Value::Seq(items) = &n.value {
        if items.len() != model.nv {
            return Err(c.err(
                n,
                format!(
                    "`{what}` has {} values, the model has {} joints ({})",
                    items.len(),
                    model.nv,
                    model.joint_names().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        for (k, v) in items.iter().enumerate() {
            out[k] = c.f64(v, &format!("{what}[{k}]"))?;
        }
        return Ok(());
    }
    Err(c.err(
        n,
        format!(
            "`{what}` must be a mapping from joint name to value or a list, got {}",
            n.describe()
        ),
    ))
}

/// The coordinate index of a joint by any of its spellings; errors list the joints.
pub(crate) fn joint_index(
    c: &Ctx,
    model: &Model,
    name: &str,
    origin: &Origin,
) -> Result<usize, ScenarioError> {
    model.joint_index(name).ok_or_else(|| {
        let hint = nearest(name, model.joint_names())
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        c.err_at(
            origin,
            format!(
                "unknown joint `{name}`{hint}; the model's joints are: {}",
                model.joint_names().collect::<Vec<_>>().join(", ")
            ),
        )
    })
}

/// Per-joint non-negative gains: a scalar for all, a list of nv, or a mapping name → value
/// (with an optional `default` for the joints not named; without it every joint is needed
/// unless `missing` gives their value).
pub(crate) fn joint_gains(
    c: &Ctx,
    n: &Node,
    what: &str,
    model: &Model,
    missing: Option<f64>,
) -> Result<Vec<f64>, ScenarioError> {
    let nv = model.nv;
    let check = |v: f64, node: &Node, name: &str| -> Result<f64, ScenarioError> {
        if v < 0.0 {
            Err(c.err(
                node,
                format!("`{what}` of `{name}` must not be negative, got {v}"),
            ))
        } else {
            Ok(v)
        }
    };
    if n.as_number().is_some() {
        let v = c.f64(n, what)?;
        return Ok(vec![check(v, n, "every joint")?; nv]);
    }
    if let tree::Value::Str(s) = &n.value {
        if s == "inf" || s == ".inf" {
            return Ok(vec![f64::INFINITY; nv]);
        }
    }
    if let tree::Value::Seq(items) = &n.value {
        if items.len() != nv {
            return Err(c.err(
                n,
                format!(
                    "`{what}` has {} gains, the model has {nv} joints ({}); give one per joint, \
                     a mapping by joint name or a single number",
                    items.len(),
                    model.joint_names().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        return items
            .iter()
            .enumerate()
            .map(|(k, v)| check(c.f64(v, what)?, v, &model.joints[k + 1].name))
            .collect();
    }
    let Some(entries) = n.entries() else {
        return Err(c.err(
            n,
            format!(
                "`{what}` must be a number, a list of {nv} or a mapping by joint name, got {}",
                n.describe()
            ),
        ));
    };
    let mut out = vec![f64::NAN; nv];
    let mut default = missing;
    for (name, origin, v) in entries {
        if name == "default" {
            default = Some(check(c.f64(v, what)?, v, "default")?);
            continue;
        }
        let k = joint_index(c, model, name, origin)?;
        out[k] = check(c.f64(v, &format!("{what}.{name}"))?, v, name)?;
    }
    for k in 0..nv {
        if out[k].is_nan() {
            match default {
                Some(d) => out[k] = d,
                None => {
                    return Err(c.err(
                        n,
                        format!(
                            "`{what}` gives no value for joint `{}` (name every joint or add \
                             `default: VALUE`)",
                            model.joints[k + 1].name
                        ),
                    ))
                }
            }
        }
    }
    Ok(out)
}

/// Six per-axis non-negative values: a number for all six, a list of six, or a mapping with
/// keys x, y, z, rx, ry, rz, translational, rotational; axes not given keep `default`.
pub(crate) fn axis6(c: &Ctx, n: &Node, what: &str, default: Vec6) -> Result<Vec6, ScenarioError> {
    let mut out = default;
    if n.as_number().is_some() {
        let v = c.nonneg(n, what)?;
        return Ok(Vec6::repeat(v));
    }
    if let tree::Value::Seq(_) = &n.value {
        let v = c.numbers(n, what, 6)?;
        for (k, x) in v.iter().enumerate() {
            if *x < 0.0 {
                return Err(c.err(
                    n,
                    format!("`{what}.{}` must not be negative, got {x}", AXES[k]),
                ));
            }
            out[k] = *x;
        }
        return Ok(out);
    }
    let mut keys: Vec<&str> = AXES.to_vec();
    keys.extend(["translational", "rotational"]);
    if n.entries().is_none() {
        return Err(c.err(
            n,
            format!(
                "`{what}` must be a number, a list of 6 numbers or a mapping of {}, got {}",
                keys.join("/"),
                n.describe()
            ),
        ));
    }
    let entries = c.map(n, what, &keys)?;
    for (k, _, v) in entries {
        let x = c.nonneg(v, &format!("{what}.{k}"))?;
        match k.as_str() {
            "translational" => out.fixed_rows_mut::<3>(0).fill(x),
            "rotational" => out.fixed_rows_mut::<3>(3).fill(x),
            _ => {}
        }
    }
    for (k, _, v) in entries {
        if let Some(i) = AXES.iter().position(|a| a == k) {
            out[i] = c.nonneg(v, &format!("{what}.{k}"))?;
        }
    }
    Ok(out)
}

/// `{position: [x,y,z], orientation: [r,p,y]}` (or just `[x,y,z]`); returns whether an
/// orientation was given.
pub(crate) fn read_pose(c: &Ctx, n: &Node, what: &str) -> Result<(Se3, bool), ScenarioError> {
    if let tree::Value::Seq(_) = &n.value {
        return Ok((Se3::from_translation(c.vec3(n, what)?), false));
    }
    c.map(n, what, &["position", "orientation"])?;
    let p = c.vec3(c.require(n, "position", what)?, &format!("{what}.position"))?;
    let o = n
        .get("orientation")
        .map(|o| c.vec3(o, &format!("{what}.orientation")))
        .transpose()?;
    let rot = o.map_or(ambf_spatial::Mat3::identity(), |r| {
        rpy_to_matrix(r.x, r.y, r.z)
    });
    Ok((Se3::new(rot, p), o.is_some()))
}
