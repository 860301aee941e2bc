//! What the robot meets and what is measured: `disturbances` (wrenches at body points over
//! time windows), `obstacles` (compliant planes and boxes with probe points), `force_sensor`
//! and `plots`.
use super::values::{body_point, Tool};
use crate::error::ScenarioError;
use crate::tree::{self, Ctx, Node};
use ambf_model::Model;
use ambf_simulation::{Disturbance, Obstacle};
use ambf_spatial::{rpy_to_matrix, Force, Se3};

/// Plot kinds.
pub const PLOTS: &[&str] = &["position", "velocity", "efforts", "force", "joints"];

/// The disturbances, and per disturbance whether it is a pure force at the tool point (whose
/// steady displacement the summary compares with F/K).
pub(crate) fn read_disturbances(
    top: &Ctx,
    root: &Node,
    model: &Model,
    tool: &Tool,
) -> Result<(Vec<Disturbance>, Vec<bool>), ScenarioError> {
    let mut disturbances = Vec::new();
    let mut at_tool = Vec::new();
    let Some(ds) = root.get("disturbances") else {
        return Ok((disturbances, at_tool));
    };
    for (k, d) in top.seq(ds, "disturbances")?.iter().enumerate() {
        let obj = format!("disturbances[{k}]");
        let c = top.with(&obj);
        c.map(
            d,
            &obj,
            &["body", "point", "force", "torque", "start", "end"],
        )?;
        let (link, point, at) = body_point(&c, model, d, tool)?;
        let force = d.get("force").map(|f| c.vec3(f, "force")).transpose()?;
        let torque = d.get("torque").map(|f| c.vec3(f, "torque")).transpose()?;
        if force.is_none() && torque.is_none() {
            return Err(c.err(d, "a disturbance needs a `force` and/or a `torque`"));
        }
        let start = c.f64_or(d, "start", 0.0)?;
        let end = c.f64_or(d, "end", f64::INFINITY)?;
        Disturbance::check_window(start, end).map_err(|e| c.err(d, e))?;
        disturbances.push(Disturbance {
            link,
            point,
            wrench: Force::new(force.unwrap_or_default(), torque.unwrap_or_default()),
            t_start: start,
            t_end: end,
        });
        at_tool.push(at && torque.is_none());
    }
    Ok((disturbances, at_tool))
}

/// The obstacles.
pub(crate) fn read_obstacles(
    top: &Ctx,
    root: &Node,
    model: &Model,
    tool: &Tool,
) -> Result<Vec<Obstacle>, ScenarioError> {
    let mut obstacles = Vec::new();
    if let Some(os) = root.get("obstacles") {
        for (k, o) in top.seq(os, "obstacles")?.iter().enumerate() {
            let obj = format!("obstacles[{k}]");
            obstacles.push(read_obstacle(&top.with(&obj), &obj, model, o, tool)?);
        }
    }
    Ok(obstacles)
}

fn read_obstacle(
    c: &Ctx,
    obj: &str,
    model: &Model,
    o: &Node,
    tool: &Tool,
) -> Result<Obstacle, ScenarioError> {
    if o.entries().is_none() {
        return Err(c.err(
            o,
            format!("`{obj}` must be a mapping, got {}", o.describe()),
        ));
    }
    let ty = c.choice(c.require(o, "type", obj)?, "type", &["plane", "box"])?;
    let common = ["type", "stiffness", "damping", "friction", "probes"];
    let mut keys: Vec<&str> = common.to_vec();
    if ty == "plane" {
        keys.extend(["point", "normal"]);
    } else {
        keys.extend(["position", "orientation", "half_extents"]);
    }
    c.map(o, obj, &keys)?;
    let stiffness = c.nonneg(c.require(o, "stiffness", obj)?, "stiffness")?;
    let damping = o
        .get("damping")
        .map_or(Ok(0.0), |d| c.nonneg(d, "damping"))?;
    let friction = o
        .get("friction")
        .map_or(Ok(0.0), |d| c.nonneg(d, "friction"))?;
    let mut obstacle = if ty == "plane" {
        let normal = c.vec3(c.require(o, "normal", obj)?, "normal")?;
        if normal.norm() == 0.0 {
            return Err(c.err(o, "the plane `normal` must not be zero"));
        }
        Obstacle::plane(
            c.vec3(c.require(o, "point", obj)?, "point")?,
            normal,
            stiffness,
            damping,
        )
    } else {
        let h = c.vec3(c.require(o, "half_extents", obj)?, "half_extents")?;
        if h.iter().any(|x| *x <= 0.0) {
            return Err(c.err(o, "`half_extents` must be positive"));
        }
        let p = c.vec3(c.require(o, "position", obj)?, "position")?;
        let r = o
            .get("orientation")
            .map(|r| c.vec3(r, "orientation"))
            .transpose()?;
        let rot = r.map_or(ambf_spatial::Mat3::identity(), |r| {
            rpy_to_matrix(r.x, r.y, r.z)
        });
        Obstacle::cuboid(Se3::new(rot, p), h, stiffness, damping)
    }
    .with_friction(friction);
    match o.get("probes") {
        None => obstacle = obstacle.with_probe(tool.frame.link, tool.frame.placement.trans),
        Some(ps) => {
            for p in c.seq(ps, "probes")? {
                c.map(p, "probes[]", &["body", "point"])?;
                let (link, point, _) = body_point(c, model, p, tool)?;
                obstacle = obstacle.with_probe(link, point);
            }
        }
    }
    Ok(obstacle)
}

/// `plots`: `all` (default), `none`, or a list of [`PLOTS`].
pub(crate) fn read_plots(top: &Ctx, root: &Node) -> Result<Vec<String>, ScenarioError> {
    Ok(match root.get("plots") {
        None => PLOTS.iter().map(|s| s.to_string()).collect(),
        Some(p) => match &p.value {
            tree::Value::Str(s) if s == "all" => PLOTS.iter().map(|s| s.to_string()).collect(),
            tree::Value::Str(s) if s == "none" => Vec::new(),
            _ => top
                .seq(p, "plots")?
                .iter()
                .map(|i| top.choice(i, "plots", PLOTS).map(str::to_string))
                .collect::<Result<_, _>>()?,
        },
    })
}
