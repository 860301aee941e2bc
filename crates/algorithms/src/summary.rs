//! A human-readable summary of a model: what `ambf-force inspect` and the Python
//! `Model.inspect()` print — bodies with their inertia source, joints (tree or loop
//! closure, actuated or passive), the closed mechanism's DOF, how far the closures are from
//! consistent over the workspace, AMBF's joint order, warnings.
use crate::{constraint_rank, loop_consistency, solve_closure, Data, LoopData};
use ambf_description::InertiaSource;
use ambf_model::{ClosureKind, Model};
use ambf_spatial::{Mat3, Se3};
use std::fmt::Write;

fn source_name(s: InertiaSource) -> &'static str {
    match s {
        InertiaSource::Given => "given",
        InertiaSource::AmbfEstimate => "AMBF estimate (AABB box)",
        InertiaSource::MeshVolume => "mesh volume",
        InertiaSource::Static => "static",
    }
}

fn inertia_text(i: &Mat3) -> String {
    let off = i[(0, 1)].abs() + i[(0, 2)].abs() + i[(1, 2)].abs();
    if off <= 1e-12 * i.diagonal().amax().max(1e-300) {
        format!(
            "diag({:.4e}, {:.4e}, {:.4e})",
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)]
        )
    } else {
        format!(
            "[{:.3e} {:.3e} {:.3e}; {:.3e} {:.3e}; {:.3e}]",
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)]
        )
    }
}

fn zero_placements(model: &Model) -> Vec<Se3> {
    let mut o = vec![Se3::identity(); model.nv + 1];
    for i in 1..=model.nv {
        o[i] = o[model.parents[i]] * model.joint_placements[i];
    }
    o
}

fn v3(v: &ambf_spatial::Vec3) -> String {
    format!("({:+.4}, {:+.4}, {:+.4})", v.x, v.y, v.z)
}

/// The summary text (ends with a newline).
#[allow(clippy::needless_range_loop)] // link i indexes several per-link arrays
pub fn model_summary(model: &Model) -> String {
    let mut s = String::new();
    let o = zero_placements(model);
    let _ = writeln!(s, "model      {}", model.source.display());
    let _ = writeln!(s, "format     {}", model.source_format.name());
    let _ = writeln!(s, "namespace  {}", model.namespace);
    let _ = writeln!(s, "gravity    {} m/s²", v3(&model.gravity));
    let _ = writeln!(
        s,
        "tree       {} joints, {} loop closures, moving mass {:.4} kg",
        model.nv,
        model.loops.len(),
        model.total_mass()
    );
    let _ = writeln!(s);
    let _ = writeln!(s, "BODIES (COM at q = 0, world frame)");
    let _ = writeln!(
        s,
        "  {:<20} {:>4} {:>8}  {:<40} {:<26} COM",
        "name", "link", "mass", "inertia about COM (COM axes)", "inertia source"
    );
    for b in &model.bodies {
        let com = (o[b.link] * b.com_placement).trans;
        let _ = writeln!(
            s,
            "  {:<20} {:>4} {:>8.4}  {:<40} {:<26} {}",
            b.name,
            b.link,
            b.mass,
            if b.mass == 0.0 {
                "-".into()
            } else {
                inertia_text(&b.inertia)
            },
            source_name(b.inertia_source),
            v3(&com)
        );
    }
    if !model.unreached_bodies.is_empty() {
        let _ = writeln!(
            s,
            "  left out (no joint reaches them): {}",
            model.unreached_bodies.join(", ")
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "JOINTS (axis in world at q = 0)");
    let _ = writeln!(
        s,
        "  {:<38} {:<9} {:<44} {:<26} {:<17} {:<8} role",
        "name", "type", "parent -> child", "axis", "limits", "ADF"
    );
    let active_index: std::collections::HashMap<&str, usize> = model
        .ambf_active_joints
        .iter()
        .enumerate()
        .map(|(k, n)| (n.as_str(), k))
        .rev() // the first of repeated names wins, as `position` would
        .collect();
    let active = |name: &str| active_index.get(name).copied();
    for i in 1..=model.nv {
        let j = &model.joints[i];
        let axis = o[i].rot.column(2).into_owned();
        let ty = model.kinds[i].name();
        let k = model.idx_q[i];
        let lim = if model.lower[k].is_finite() {
            format!("[{:.4}, {:.4}]", model.lower[k], model.upper[k])
        } else {
            "none".into()
        };
        let role = match active(&j.name) {
            Some(k) => format!("tree, actuated (AMBF #{k})"),
            None => "tree, passive".into(),
        };
        let _ = writeln!(
            s,
            "  {:<38} {:<9} {:<44} {:<26} {:<17} {:<8} {}",
            j.name,
            ty,
            format!("{} -> {}", j.parent_body, j.child_body),
            v3(&axis),
            lim,
            if j.passive { "passive" } else { "active" },
            role
        );
    }
    for l in &model.loops {
        let fa = o[l.parent_link] * l.frame_a;
        let fb = o[l.child_link] * l.frame_b;
        let ty = match l.kind {
            ClosureKind::Revolute => "revolute",
            ClosureKind::Prismatic => "prismatic",
            ClosureKind::Fixed => "fixed",
            ClosureKind::Point => "p2p",
        };
        let lim = l
            .limits
            .map(|(lo, hi)| format!("[{lo:.4}, {hi:.4}]"))
            .unwrap_or_else(|| "none".into());
        let _ =
            writeln!(s,
            "  {:<38} {:<9} {:<44} {:<26} {:<17} {:<8} loop closure (open by {:.2e} m at q = 0)",
            l.name,
            ty,
            format!(
                "{} -> {}",
                model.link_names[l.parent_link], model.link_names[l.child_link]
            ),
            v3(&fa.rot.column(2).into_owned()),
            lim,
            if l.passive { "passive" } else { "active" },
            (fa.trans - fb.trans).norm()
        );
    }
    if !model.loops.is_empty() {
        let _ = writeln!(s);
        let _ = writeln!(s, "{}", mechanism_summary(model));
        let _ = writeln!(s);
        let _ = write!(s, "{}", consistency_summary(model));
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "AMBF active joints of the root, in publish/command order:"
    );
    for (k, n) in model.ambf_active_joints.iter().enumerate() {
        let _ = writeln!(s, "  {k}: {n}");
    }
    if !model.warnings.is_empty() {
        let _ = writeln!(s);
        let _ = writeln!(s, "WARNINGS");
        for w in &model.warnings {
            let _ = writeln!(s, "  {w}");
        }
    }
    s
}

/// The name of the joint of coordinate `k` (joint 0 is the root).
fn coordinate_name(model: &Model, k: usize) -> &str {
    model.joints.get(k + 1).map_or("?", |j| j.name.as_str())
}

/// The names of the joints of coordinates `idx`, comma-separated.
fn coordinate_names(model: &Model, idx: &[usize]) -> String {
    idx.iter()
        .map(|&k| coordinate_name(model, k))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The closures' strain over the workspace ([`loop_consistency`]): what AMBF, which enforces
/// every row of a closing joint, will push on.
fn consistency_summary(model: &Model) -> String {
    let mut s = String::new();
    let r = match loop_consistency(model, None) {
        Ok(r) => r,
        Err(e) => return format!("LOOP CONSISTENCY\n  not measured: {e}\n"),
    };
    let names: Vec<String> = r
        .sampled
        .iter()
        .zip(&r.ranges)
        .map(|(&k, (lo, hi))| format!("{} in [{lo:+.4}, {hi:+.4}]", coordinate_name(model, k)))
        .collect();
    let _ = writeln!(
        s,
        "LOOP CONSISTENCY over the workspace (AMBF enforces every row of a closing joint; the exact closure only those the geometry allows)"
    );
    let _ = writeln!(
        s,
        "  {} closed poses ({} points per coordinate: {}){}{}",
        r.closed_poses,
        r.points_per_axis,
        if names.is_empty() {
            "none moves a closure".to_string()
        } else {
            names.join(", ")
        },
        if r.unclosed_poses > 0 {
            format!("; {} did not close", r.unclosed_poses)
        } else {
            String::new()
        },
        if r.not_sampled.is_empty() {
            String::new()
        } else {
            format!(
                "; held at the neutral pose: {}",
                coordinate_names(model, &r.not_sampled)
            )
        }
    );
    if r.closed_poses == 0 {
        let _ = writeln!(s, "  no pose closed: nothing measured");
        return s;
    }
    let at = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:+.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for c in &r.closures {
        let angle = match c.axis_angle {
            Some(a) => format!(
                "frames apart up to {a:.2e} rad at [{}]",
                at(&c.axis_angle_at)
            ),
            None => "no rotation forbidden".to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<38} pivots apart up to {:.2e} m at [{}], {}",
            c.name,
            c.pivot_gap,
            at(&c.pivot_gap_at),
            angle
        );
        if let Some(f) = &c.fitted {
            let p = |v: &ambf_spatial::Vec3| format!("({:+.6}, {:+.6}, {:+.6})", v.x, v.y, v.z);
            let axis = match f.angle {
                Some(angle) => format!(", and the best-fitting child axis {angle:.2e} rad"),
                None => String::new(),
            };
            let _ = writeln!(
                s,
                "  {:<38} pivots fitted to these poses leave {:.2e} m{axis}: parent pivot {} -> {}, child pivot {} -> {} (m, the bodies' frames)",
                "",
                f.gap,
                p(&f.parent_pivot_file),
                p(&f.parent_pivot),
                p(&f.child_pivot_file),
                p(&f.child_pivot)
            );
        }
    }
    s
}

/// Closes the loops from q = 0 and counts the independent constraints and the DOF.
fn mechanism_summary(model: &Model) -> String {
    let mut data = Data::new(model);
    let mut ld = LoopData::new(model);
    let mut q = model.neutral();
    let closed = match solve_closure(model, &mut data, &mut ld, &mut q, 1e-12, 50) {
        Ok(r) => format!(
            "closed from q = 0 in {} Newton steps (primary residual {:.1e} m; what the file's geometry leaves open: {:.1e})",
            r.iterations, r.pivot_residual, r.secondary_residual
        ),
        Err(e) => format!("could not close from q = 0: {e}"),
    };
    let rank = constraint_rank(model, &mut data, &mut ld, &q).unwrap_or(0);
    format!(
        "MECHANISM\n  {} tree joints, {} loop closures with {} independent constraints: {} degrees of freedom\n  {}\n  actuated (ADF non-passive tree joints, {}): {}\n  passive (solved by the closure, {}): {}",
        model.nv,
        model.loops.len(),
        rank,
        model.nv - rank,
        closed,
        ld.actuated.len(),
        coordinate_names(model, &ld.actuated),
        ld.passive.len(),
        coordinate_names(model, &ld.passive)
    )
}
