//! MuJoCo (MJCF) export of the model, for cross-checks with MuJoCo and for simulating the
//! robots there: the spanning tree as nested bodies, loop closures as equality constraints.
use crate::{ClosureKind, JointKind, Model};
use ambf_spatial::Se3;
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
///
/// Loop closures become equality constraints between two sites (`<loop>__a` on the parent
/// link at frame A, `<loop>__b` on the child link at frame B): `connect` for point (p2p) and
/// revolute closures (the pivots coincide; a revolute closure's two rotational rows are left
/// out — they are redundant in the planar parallelograms of the da Vinci arms), `weld` for
/// fixed ones; prismatic closures are written as a TODO comment (MuJoCo has no slider
/// equality). The constraints are written active.
pub fn to_mjcf(model: &Model, name: &str) -> String {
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
        "  <default>\n    <geom contype=\"0\" conaffinity=\"0\"/>\n    <joint damping=\"0\" armature=\"0\" frictionloss=\"0\"/>\n  </default>"
    );
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); model.nv + 1];
    for i in 1..=model.nv {
        children[model.parents[i]].push(i);
    }
    let mut sites: Vec<Vec<(String, Se3)>> = vec![Vec::new(); model.nv + 1];
    for b in &model.bodies {
        sites[b.link].push((format!("{}__body", b.name), b.body_placement));
    }
    for l in &model.loops {
        sites[l.parent_link].push((format!("{}__a", l.name), l.frame_a));
        sites[l.child_link].push((format!("{}__b", l.name), l.frame_b));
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
    ) {
        let ind = "  ".repeat(depth);
        let _ = writeln!(
            s,
            "{ind}<body name=\"{}\" {}>",
            esc(&model.link_names[i]),
            pose_attrs(&model.joint_placements[i])
        );
        let (lo, hi) = (model.lower[i - 1], model.upper[i - 1]);
        let ty = match model.kinds[i] {
            JointKind::Revolute => "hinge",
            JointKind::Prismatic => "slide",
        };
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
            body(model, children, sites, c, depth + 1, s);
        }
        let _ = writeln!(s, "{ind}</body>");
    }
    for &c in &children[0] {
        body(model, &children, &sites, c, 2, &mut s);
    }
    let _ = writeln!(s, "  </worldbody>");
    if !model.loops.is_empty() {
        let _ = writeln!(s, "  <equality>");
        for l in &model.loops {
            let (a, b) = (
                esc(&format!("{}__a", l.name)),
                esc(&format!("{}__b", l.name)),
            );
            match l.kind {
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
    use crate::LinkSpec;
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
