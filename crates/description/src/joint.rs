//! One `JOINT` mapping → [`Joint`], as `loadJointAttribs` + `afJoint::createFromAttribs`
//! build it (docs/adf.md §4).
use crate::frames::{joint_frames, to_com_frame, JointGeometry};
use crate::yaml::{Ctx, Node};
use crate::{AdfError, Body, Joint, JointType, Pid, Warning};
use ambf_spatial::Vec3;

const VALID_TYPES: &str = "revolute, hinge, continuous, prismatic, slider, fixed, p2p";

fn joint_type(ctx: &Ctx, n: &Node) -> Result<JointType, AdfError> {
    let s = ctx.str_of(n, "type")?;
    match s.as_str() {
        "revolute" | "hinge" | "continuous" => Ok(JointType::Revolute),
        "prismatic" | "slider" => Ok(JointType::Prismatic),
        "fixed" => Ok(JointType::Fixed),
        "p2p" => Ok(JointType::P2p),
        "spring" | "linear spring" | "torsion spring" | "torsional spring" | "angular spring"
        | "cone twist" | "six dof" | "six dof spring" => {
            Err(ctx.err(
            n,
            format!("joint type '{s}' is not supported yet, neither in the tree nor as a loop closure (supported: {VALID_TYPES})"),
        ))
        }
        _ => Err(ctx.err(
            n,
            format!("unknown joint type '{s}' (valid types: {VALID_TYPES})"),
        )),
    }
}

/// Levenshtein distance (for "did you mean" suggestions).
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = Vec::with_capacity(b.len() + 1);
        cur.push(i + 1);
        for (j, cb) in b.iter().enumerate() {
            let sub = prev.get(j).copied().unwrap_or(0) + usize::from(ca != *cb);
            let del = prev.get(j + 1).copied().unwrap_or(0) + 1;
            let ins = cur.get(j).copied().unwrap_or(0) + 1;
            cur.push(sub.min(del).min(ins));
        }
        prev = cur;
    }
    prev.last().copied().unwrap_or(0)
}

/// The listed bodies by identifier, and the identifiers the file defines but does not list.
pub(crate) struct BodyLookup<'b> {
    /// The listed bodies, in file order.
    pub bodies: &'b [Body],
    /// Identifier → index into the bodies.
    pub ids: std::collections::HashMap<String, usize>,
    /// `BODY …` keys of the file that are not in `bodies`.
    pub unlisted: std::collections::HashSet<String>,
}

/// `afJoint::findConnectingBody`: an exact identifier (bare or namespaced), else a *unique*
/// substring of the namespaced identifier; otherwise an error with the nearest identifier.
fn find_body(
    ctx: &Ctx,
    lookup: &BodyLookup,
    namespace: &str,
    which: &str,
    n: &Node,
) -> Result<usize, AdfError> {
    let want = ctx.str_of(n, which)?;
    let bodies = lookup.bodies;
    if let Some(&i) = lookup.ids.get(want.as_str()) {
        return Ok(i);
    }
    if let Some(&i) = want
        .strip_prefix(namespace)
        .and_then(|bare| lookup.ids.get(bare))
    {
        return Ok(i);
    }
    let full = |b: &Body| format!("{namespace}{}", b.id);
    let hits: Vec<usize> = (0..bodies.len())
        .filter(|&i| {
            bodies
                .get(i)
                .is_some_and(|b| full(b).contains(want.as_str()))
        })
        .collect();
    if let [i] = hits.as_slice() {
        return Ok(*i);
    }
    if hits.len() > 1 {
        let names: Vec<&str> = hits
            .iter()
            .filter_map(|&i| bodies.get(i).map(|b| b.id.as_str()))
            .collect();
        return Err(ctx.err(
            n,
            format!(
                "{which} body '{want}' is ambiguous: it matches {}",
                names.join(", ")
            ),
        ));
    }
    if lookup.unlisted.contains(&want) {
        return Err(ctx.err(
            n,
            format!(
                "{which} body '{want}' is defined in the file but not listed in `bodies`; \
                 AMBF loads only the listed bodies: add it to the list"
            ),
        ));
    }
    let nearest = bodies
        .iter()
        .min_by_key(|b| edit_distance(&want, &b.id))
        .map(|b| format!(" (did you mean '{}'?)", b.id))
        .unwrap_or_default();
    Err(ctx.err(n, format!("{which} body '{want}' not found{nearest}")))
}

fn unit_axis(ctx: &Ctx, n: &Node, what: &str) -> Result<Vec3, AdfError> {
    let v = ctx.vec3_of(n, what)?;
    let norm = v.norm();
    if norm.is_nan() || norm <= 1e-12 || !norm.is_finite() {
        return Err(ctx.err(n, format!("`{what}` must be a non-zero vector")));
    }
    Ok(v / norm)
}

/// `joint limits: {low, high}` as AMBF reads it: both keys or none (one alone leaves the joint
/// unlimited, with a warning), and `low > high` leaves it unlimited as Bullet's hinge and slider
/// do (their limit is tested only for `high - low >= 0`), with a warning. Not a mapping: error.
fn joint_limits(
    ctx: &Ctx,
    l: &Node,
    warnings: &mut Vec<Warning>,
) -> Result<Option<(f64, f64)>, AdfError> {
    let l = ctx.mapping_of(l, "joint limits")?;
    let low = ctx.opt_f64(l, "low")?;
    let high = ctx.opt_f64(l, "high")?;
    Ok(match (low, high) {
        (Some(lo), Some(hi)) if lo <= hi => Some((lo, hi)),
        (Some(lo), Some(hi)) => {
            warnings.push(ctx.warn(
                l,
                format!(
                    "joint limits low {lo} > high {hi}: Bullet (and so AMBF) leaves such a joint \
                     unlimited, and so does ambf-force"
                ),
            ));
            None
        }
        (None, None) => {
            warnings.push(ctx.warn(
                l,
                "`joint limits` has neither `low` nor `high`: the joint is unlimited",
            ));
            None
        }
        (lo, _) => {
            let (given, missing) = if lo.is_some() {
                ("low", "high")
            } else {
                ("high", "low")
            };
            warnings.push(ctx.warn(
                l,
                format!(
                    "`joint limits` gives `{given}` but not `{missing}`: AMBF enables limits only \
                     when both are given, so the joint is unlimited"
                ),
            ));
            None
        }
    })
}

pub(crate) fn parse_joint(
    file: &std::path::Path,
    namespace: &str,
    lookup: &BodyLookup,
    id: &str,
    key: &Node,
    node: &Node,
    warnings: &mut Vec<Warning>,
) -> Result<Joint, AdfError> {
    let ctx = Ctx { file, object: id };
    let at = ctx.loc(key);
    let name = match ctx.opt_str(node, "name")? {
        Some(n) => n.replace(' ', ""),
        None => {
            warnings.push(ctx.warn(key, "joint has no `name`; using its identifier"));
            id.trim_start_matches("JOINT ").replace(' ', "")
        }
    };
    let parent = find_body(
        &ctx,
        lookup,
        namespace,
        "parent",
        ctx.require(node, "parent", &at)?,
    )?;
    let child = find_body(
        &ctx,
        lookup,
        namespace,
        "child",
        ctx.require(node, "child", &at)?,
    )?;
    let joint_type = joint_type(&ctx, ctx.require(node, "type", &at)?)?;
    let parent_pivot = ctx.vec3_of(ctx.require(node, "parent pivot", &at)?, "parent pivot")?;
    let child_pivot = ctx.vec3_of(ctx.require(node, "child pivot", &at)?, "child pivot")?;
    let parent_axis = unit_axis(&ctx, ctx.require(node, "parent axis", &at)?, "parent axis")?;
    let child_axis = unit_axis(&ctx, ctx.require(node, "child axis", &at)?, "child axis")?;

    let joint_offset = ctx.f64_or(node, "joint offset", 0.0)?;
    let child_offset = match ctx.get(node, "offset") {
        Some(n) => ctx.f64_of(n, "offset")?,
        None => ctx.f64_or(node, "child offset", 0.0)?,
    };
    let limits = match ctx.get(node, "joint limits") {
        Some(l) if matches!(joint_type, JointType::Revolute | JointType::Prismatic) => {
            joint_limits(&ctx, l, warnings)?
        }
        // Ignored by AMBF for fixed and p2p joints: kept as written, for `inspect`.
        Some(l) => match (ctx.opt_f64(l, "low")?, ctx.opt_f64(l, "high")?) {
            (Some(lo), Some(hi)) => Some((lo, hi)),
            _ => None,
        },
        None => None,
    };
    let passive = ctx.bool_or(node, "passive", false)?;
    let damping = ctx.f64_or(node, "damping", 0.0)?;
    let max_motor_impulse = ctx.f64_or(node, "max motor impulse", 0.1)?;
    let erp = ctx.f64_or(node, "joint erp", 0.1)?;
    let cfm = ctx.f64_or(node, "joint cfm", 0.1)?;
    let controller = match ctx.get(node, "controller") {
        Some(c) => Some(Pid {
            p: ctx.f64_or(c, "P", 10.0)?,
            i: ctx.f64_or(c, "I", 0.0)?,
            d: ctx.f64_or(c, "D", 1.0)?,
        }),
        None => None,
    };
    if let Some((k, _)) = ctx.entry(node, "enable motor") {
        if ctx.get(node, "enable feedback").is_none() {
            warnings.push(ctx.warn(
                k,
                "AMBF 2.0 reads `enable motor` from `enable feedback` (loader bug), so this file \
                 fails to load in AMBF unless `enable feedback` is also given",
            ));
        } else {
            warnings.push(ctx.warn(
                k,
                "AMBF 2.0 ignores the value of `enable motor` and uses `enable feedback` instead",
            ));
        }
    }

    let (pb, cb) = match (lookup.bodies.get(parent), lookup.bodies.get(child)) {
        (Some(p), Some(c)) => (p, c),
        _ => return Err(ctx.err_at(at, "internal error: body index out of range")),
    };
    let (p_a, a_a) = to_com_frame(
        &pb.inertial_offset,
        &(parent_pivot * pb.scale),
        &parent_axis,
    );
    let (p_b, a_b) = to_com_frame(&cb.inertial_offset, &(child_pivot * cb.scale), &child_axis);
    let default_axis = if joint_type == JointType::Prismatic {
        Vec3::x()
    } else {
        Vec3::z()
    };
    let (frame_a, frame_b) = joint_frames(&JointGeometry {
        p_a,
        a_a,
        p_b,
        a_b,
        default_axis,
        joint_offset,
        child_offset,
    });
    Ok(Joint {
        id: id.to_string(),
        name,
        loc: at,
        parent,
        child,
        joint_type,
        frame_a,
        frame_b,
        parent_pivot: p_a,
        parent_axis: a_a,
        child_pivot: p_b,
        child_axis: a_b,
        child_offset,
        joint_offset,
        limits,
        passive,
        damping,
        max_motor_impulse,
        controller,
        erp,
        cfm,
    })
}

#[cfg(test)]
mod tests {
    use super::edit_distance;

    #[test]
    fn levenshtein() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("BODY link1", "BODY link1"), 0);
    }
}
