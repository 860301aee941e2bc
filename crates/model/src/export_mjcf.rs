//! MuJoCo (MJCF) export of the model, for cross-checks with MuJoCo and for simulating the
//! robots there: the spanning tree as nested bodies, loop closures as equality constraints.
use crate::{ClosureKind, Model};
use ambf_spatial::{Se3, Vec3};
use nalgebra::DMatrix;
use std::fmt::Write;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `pos="…" xyaxes="…"` of a placement: the rotation's first two columns, exactly (MuJoCo
/// rebuilds z = x × y), numbers in Rust's shortest round-trip form.
fn pose_attrs(x: &Se3) -> String {
    let r = &x.rot;
    format!(
        "pos=\"{} {} {}\" xyaxes=\"{} {} {} {} {} {}\"",
        x.trans.x,
        x.trans.y,
        x.trans.z,
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)]
    )
}

/// The model as MJCF: one `<body>` per link, nested as in the tree, at the link frame's
/// placement (q = 0) in its parent; one hinge (revolute) or slide (prismatic) joint along the
/// link's z axis at its origin, named as the AMBF joint, with its range when limited;
/// `<inertial>` with the merged link mass, COM and full inertia (`fullinertia`, link axes);
/// one site `<body>__body` at each ADF body's mesh frame. No geometry and no contacts
/// (contype/conaffinity 0), uniform gravity, a 1 ms step, no joint damping or armature.
/// Equalities default to solref `0.002 1` (time constant 2 steps) and solimp `0.9999 0.9999`:
/// MuJoCo's default impedance 0.9 lets 10% of the unconstrained acceleration through the
/// loop constraints, which makes a held arm creep.
///
/// Loop closures become equality constraints between two sites (`<loop>__a` on the parent
/// link at frame A, `<loop>__b` on the child link at frame B; fixed-merged bodies are on the
/// link they were merged into, and the frames are already in link frames). MuJoCo's
/// site-based `connect`/`weld` compare the two sites at every step (no anchor is computed
/// from qpos0). `connect` for point (p2p) and revolute closures (the pivots coincide; a
/// revolute closure's two rotational rows are left out: they are redundant in the planar
/// parallelograms of the da Vinci arms, and the real files' axes disagree by up to ~6 mrad,
/// so exporting them would over-constrain and lock or fight the loop — a non-planar hinge
/// closure is therefore exported as a ball), `weld` for fixed ones; prismatic closures are
/// written as a TODO comment (MuJoCo has no slider equality). The constraints are written
/// active. With the file's frames the redundant rows are not exactly consistent (see
/// [`to_mjcf_closed`] for an export that MuJoCo can hold still).
pub fn to_mjcf(model: &Model, name: &str) -> String {
    write_mjcf(model, name, None)
}

/// Link placements at `q` (plain composition: rotation about / translation along each link's
/// z axis).
fn placements(model: &Model, q: &[f64]) -> Vec<Se3> {
    let mut o = vec![Se3::identity(); model.nv + 1];
    for i in 1..=model.nv {
        let x = o[model.parents[i]] * model.joint_placements[i];
        o[i] = model.kinds[i].joint_placement(&x, q[model.idx_q[i]]);
    }
    o
}

/// Largest pivot gap (m) of a loop at a configuration that [`to_mjcf_closed`] accepts: the
/// shipped files' own inconsistency is up to ~2.4 mm (the ECM's remote-centre p2p).
pub const MJCF_MAX_CLOSURE_GAP: f64 = 1e-2;

/// [`to_mjcf`] for a closed configuration `q` (model order; solve the closure first, e.g.
/// `ambf_algorithms::solve_closure`): each closure's B site is put where frame A is at `q`
/// (in the child link frame), so the equality constraints hold exactly at `q`, and a keyframe
/// `closed` holds `q` (MuJoCo's qpos order). Why: the files' redundant closure rows are
/// slightly inconsistent (a hinge's pivot offset along its axis: 12 µm MTM, 66 µm PSM; the
/// PSM's and ECM's remote-centre p2p: 0.9 and 2.4 mm), and MuJoCo pulls on an inconsistent
/// redundant row with forces the closed-loop gravity torques do not balance (the arm moves
/// by radians in 2 s). Moving the anchor by that amount is what MuJoCo's own body/anchor
/// `connect` does at qpos0; the rows our closure solves exactly are unchanged (the anchors
/// move only along the redundant directions). Each moved anchor is written as a comment with
/// the distance. Errors: `q` of the wrong length or not finite, or a loop open by more than
/// [`MJCF_MAX_CLOSURE_GAP`] at `q`.
pub fn to_mjcf_closed(model: &Model, name: &str, q: &[f64]) -> Result<String, String> {
    let file = model.source.display();
    if q.len() != model.nq {
        return Err(format!(
            "{file}: the closed configuration has {} values, the model has {} joints",
            q.len(),
            model.nq
        ));
    }
    if let Some(k) = q.iter().position(|x| !x.is_finite()) {
        return Err(format!(
            "{file}: the closed configuration of joint '{}' is not finite ({})",
            model.joints[k + 1].name,
            q[k]
        ));
    }
    let o = placements(model, q);
    for l in &model.loops {
        let gap =
            ((o[l.parent_link] * l.frame_a).trans - (o[l.child_link] * l.frame_b).trans).norm();
        if gap > MJCF_MAX_CLOSURE_GAP {
            return Err(format!(
                "{file}: loop closure '{}' ({}) is open by {gap:.4} m at the given configuration (more than {MJCF_MAX_CLOSURE_GAP} m): solve the closure first",
                l.name, l.id
            ));
        }
    }
    Ok(write_mjcf(model, name, Some((q, &o))))
}

/// Rows of a p2p closure whose singular values add less than this (relative to the largest
/// of all closure rows) count as implied by the other closures.
const REDUNDANT_P2P_TOL: f64 = 1e-3;

/// The world-frame Jacobian (3 × nv) of the motion of a point fixed on `link`, at `p`.
fn point_jacobian(model: &Model, o: &[Se3], link: usize, p: &Vec3) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(3, model.nv);
    let mut i = link;
    while i != 0 {
        let c = model.kinds[i].world_axis_at(&o[i], p).lin;
        j.fixed_view_mut::<3, 1>(0, model.idx_v[i]).copy_from(&c);
        i = model.parents[i];
    }
    j
}

/// The p2p closures that the other closures imply at the placements `o` (the PSM's and ECM's
/// remote-centre point, implied by their parallelograms): their rows add no singular value
/// above [`REDUNDANT_P2P_TOL`] to the stacked closure Jacobian as MuJoCo builds it (the
/// pivot rows of every connect). Our closure solver treats p2p rows as secondary (least
/// squares after the hinges); in MuJoCo all rows weigh the same, and the files' ~1e-4
/// inconsistency between the p2p and the parallelograms tilts the constrained directions
/// enough that the closed-loop gravity torques no longer balance (0.04 N·m on the ECM).
fn redundant_p2p(model: &Model, o: &[Se3]) -> Vec<bool> {
    let rows = |l: &crate::LoopClosure| {
        let a = (o[l.parent_link] * l.frame_a).trans;
        point_jacobian(model, o, l.child_link, &a) - point_jacobian(model, o, l.parent_link, &a)
    };
    let stack = |ms: &[DMatrix<f64>]| {
        let n: usize = ms.iter().map(|m| m.nrows()).sum();
        let mut out = DMatrix::zeros(n, model.nv);
        let mut r = 0;
        for m in ms {
            out.view_mut((r, 0), (m.nrows(), model.nv)).copy_from(m);
            r += m.nrows();
        }
        out
    };
    let svals = |m: &DMatrix<f64>| -> Vec<f64> {
        if m.nrows() == 0 || m.ncols() == 0 {
            return Vec::new();
        }
        m.clone()
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect()
    };
    let base: Vec<DMatrix<f64>> = model
        .loops
        .iter()
        .filter(|l| matches!(l.kind, ClosureKind::Revolute | ClosureKind::Fixed))
        .map(rows)
        .collect();
    let all: Vec<DMatrix<f64>> = model.loops.iter().map(rows).collect();
    let scale = svals(&stack(&all)).into_iter().fold(0.0, f64::max);
    let rank = |m: &DMatrix<f64>| {
        svals(m)
            .iter()
            .filter(|v| **v > REDUNDANT_P2P_TOL * scale)
            .count()
    };
    let base_rank = rank(&stack(&base));
    model
        .loops
        .iter()
        .map(|l| {
            l.kind == ClosureKind::Point && {
                let mut with = base.clone();
                with.push(rows(l));
                rank(&stack(&with)) == base_rank
            }
        })
        .collect()
}

fn write_mjcf(model: &Model, name: &str, closed: Option<(&[f64], &[Se3])>) -> String {
    let mut s = String::new();
    let g = model.gravity;
    let _ = writeln!(s, "<mujoco model=\"{}\">", esc(name));
    let _ = writeln!(
        s,
        "  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>"
    );
    let _ = writeln!(
        s,
        "  <option timestep=\"0.001\" gravity=\"{} {} {}\">\n    <flag contact=\"disable\"/>\n  </option>",
        g.x, g.y, g.z
    );
    let _ = writeln!(
        s,
        "  <default>\n    <geom contype=\"0\" conaffinity=\"0\"/>\n    <joint damping=\"0\" armature=\"0\" frictionloss=\"0\"/>\n    <equality solref=\"0.002 1\" solimp=\"0.9999 0.9999 0.001 0.5 2\"/>\n  </default>"
    );
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); model.nv + 1];
    for i in 1..=model.nv {
        children[model.parents[i]].push(i);
    }
    let mut sites: Vec<Vec<(String, Se3)>> = vec![Vec::new(); model.nv + 1];
    for b in &model.bodies {
        sites[b.link].push((format!("{}__body", b.name), b.body_placement));
    }
    // Anchors moved to close the redundant rows at the closed configuration: (loop, m).
    let mut moved: Vec<(usize, f64)> = Vec::new();
    for (k, l) in model.loops.iter().enumerate() {
        sites[l.parent_link].push((format!("{}__a", l.name), l.frame_a));
        let frame_b = match closed {
            Some((_, o)) => {
                let b = o[l.child_link].inv_mul(&(o[l.parent_link] * l.frame_a));
                moved.push((k, (b.trans - l.frame_b.trans).norm()));
                b
            }
            None => l.frame_b,
        };
        sites[l.child_link].push((format!("{}__b", l.name), frame_b));
    }
    let _ = writeln!(s, "  <worldbody>");
    for (n, x) in &sites[0] {
        let _ = writeln!(s, "    <site name=\"{}\" {}/>", esc(n), pose_attrs(x));
    }
    // Depth-first, children in model order.
    fn body(
        model: &Model,
        children: &[Vec<usize>],
        sites: &[Vec<(String, Se3)>],
        i: usize,
        depth: usize,
        s: &mut String,
        order: &mut Vec<usize>,
    ) {
        order.push(i);
        let ind = "  ".repeat(depth);
        let _ = writeln!(
            s,
            "{ind}<body name=\"{}\" {}>",
            esc(&model.link_names[i]),
            pose_attrs(&model.joint_placements[i])
        );
        let (lo, hi) = (model.lower[model.idx_q[i]], model.upper[model.idx_q[i]]);
        let ty = model.kinds[i].mjcf_type();
        let range = if lo.is_finite() && hi.is_finite() {
            format!(" range=\"{lo} {hi}\"")
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{ind}  <joint name=\"{}\" type=\"{ty}\" pos=\"0 0 0\" axis=\"0 0 1\"{range}/>",
            esc(&model.joints[i].name)
        );
        let inertia = &model.inertias[i];
        let c = inertia.com();
        let ic = inertia.inertia_at_com();
        let _ = writeln!(
            s,
            "{ind}  <inertial pos=\"{} {} {}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            c.x,
            c.y,
            c.z,
            inertia.mass,
            ic[(0, 0)],
            ic[(1, 1)],
            ic[(2, 2)],
            ic[(0, 1)],
            ic[(0, 2)],
            ic[(1, 2)]
        );
        for (n, x) in &sites[i] {
            let _ = writeln!(s, "{ind}  <site name=\"{}\" {}/>", esc(n), pose_attrs(x));
        }
        for &c in &children[i] {
            body(model, children, sites, c, depth + 1, s, order);
        }
        let _ = writeln!(s, "{ind}</body>");
    }
    // MuJoCo's qpos order: the joints in the order written (depth first).
    let mut order = Vec::with_capacity(model.nv);
    for &c in &children[0] {
        body(model, &children, &sites, c, 2, &mut s, &mut order);
    }
    let _ = writeln!(s, "  </worldbody>");
    if let Some((q, _)) = closed {
        let qpos: Vec<String> = order
            .iter()
            .map(|&i| q[model.idx_q[i]].to_string())
            .collect();
        let _ = writeln!(
            s,
            "  <keyframe>\n    <key name=\"closed\" qpos=\"{}\"/>\n  </keyframe>",
            qpos.join(" ")
        );
    }
    if !model.loops.is_empty() {
        let _ = writeln!(s, "  <equality>");
        for &(k, d) in &moved {
            let _ = writeln!(
                s,
                "    <!-- {}: B anchor placed on A at the closed configuration (moved {d:.3e} m from the file's frame B) -->",
                esc(&model.loops[k].name).replace("--", "- -")
            );
        }
        let redundant = match closed {
            Some((_, o)) => redundant_p2p(model, o),
            None => vec![false; model.loops.len()],
        };
        for (k, l) in model.loops.iter().enumerate() {
            let (a, b) = (
                esc(&format!("{}__a", l.name)),
                esc(&format!("{}__b", l.name)),
            );
            match l.kind {
                ClosureKind::Point if redundant[k] => {
                    let _ = writeln!(
                        s,
                        "    <!-- {}: implied by the other closures at the closed configuration (redundant p2p, slightly inconsistent with them in the file): written inactive -->\n    <connect name=\"{}\" site1=\"{a}\" site2=\"{b}\" active=\"false\"/>",
                        esc(&l.name).replace("--", "- -"),
                        esc(&l.name)
                    );
                }
                ClosureKind::Point | ClosureKind::Revolute => {
                    let _ = writeln!(
                        s,
                        "    <connect name=\"{}\" site1=\"{a}\" site2=\"{b}\"/>",
                        esc(&l.name)
                    );
                }
                ClosureKind::Fixed => {
                    let _ = writeln!(
                        s,
                        "    <weld name=\"{}\" site1=\"{a}\" site2=\"{b}\"/>",
                        esc(&l.name)
                    );
                }
                ClosureKind::Prismatic => {
                    let _ = writeln!(
                        s,
                        "    <!-- TODO prismatic loop closure {} ({a} slides along z of {b}): MuJoCo has no slider equality -->",
                        esc(&l.name).replace("--", "- -")
                    );
                }
            }
        }
        let _ = writeln!(s, "  </equality>");
    }
    s.push_str("</mujoco>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{JointKind, LinkSpec};
    use ambf_spatial::{Inertia, Mat3, Vec3};

    fn link(name: &str, parent: usize, kind: JointKind, limits: (f64, f64)) -> LinkSpec {
        LinkSpec {
            name: name.into(),
            parent,
            kind,
            joint_placement: Se3::from_translation(Vec3::new(0.0, 0.0, 0.5)),
            inertia: Inertia::from_com(
                2.0,
                Vec3::new(0.1, 0.0, 0.0),
                Mat3::new(0.3, 0.01, 0.02, 0.01, 0.4, 0.03, 0.02, 0.03, 0.5),
            ),
            limits,
        }
    }

    #[test]
    fn tree_joints_inertia_and_options() {
        let inf = f64::INFINITY;
        let m = Model::from_links(
            &[
                link("a", 0, JointKind::Revolute, (-1.0, 1.0)),
                link("b", 1, JointKind::Prismatic, (-inf, inf)),
                link("c", 1, JointKind::Revolute, (-inf, inf)),
            ],
            Vec3::new(0.0, 0.0, -9.81),
        )
        .unwrap();
        let x = to_mjcf(&m, "t<1>");
        assert!(x.starts_with("<mujoco model=\"t&lt;1&gt;\">"));
        assert!(x.contains("timestep=\"0.001\" gravity=\"0 0 -9.81\""));
        assert!(x.contains("contype=\"0\" conaffinity=\"0\""));
        assert_eq!(x.matches("<body ").count(), 3);
        assert!(x.contains(
            "<joint name=\"joint_a\" type=\"hinge\" pos=\"0 0 0\" axis=\"0 0 1\" range=\"-1 1\"/>"
        ));
        assert!(x.contains("<joint name=\"joint_b\" type=\"slide\" pos=\"0 0 0\" axis=\"0 0 1\"/>"));
        // fullinertia is ixx iyy izz ixy ixz iyz, about the COM.
        assert!(x.contains("mass=\"2\" fullinertia=\"0.3 0.4 0.5 0.01 0.02 0.03\""));
        // b and c are nested in a: a closes after both.
        let (a, b, c) = (
            x.find("name=\"a\"").unwrap(),
            x.find("name=\"b\"").unwrap(),
            x.find("name=\"c\"").unwrap(),
        );
        assert!(a < b && b < c);
        assert_eq!(x.matches("</body>").count(), 3);
        assert!(!x.contains("<equality>"));
        assert!(x.trim_end().ends_with("</mujoco>"));
    }
}
