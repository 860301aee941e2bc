//! URDF export of the spanning tree (loops cut), for cross-checks with other libraries
//! (Pinocchio, MuJoCo) and for tools that read URDF.
use crate::Model;
use ambf_spatial::{matrix_to_rpy, Se3};
use std::fmt::Write;

fn origin(x: &Se3) -> String {
    let rpy = matrix_to_rpy(&x.rot);
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        x.trans.x, x.trans.y, x.trans.z, rpy.x, rpy.y, rpy.z
    )
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The model's tree as URDF: one link per model link (named after its body; the root is
/// `world`), one joint per tree joint (AMBF's name, axis z of the link frame), the merged link
/// inertia, and one massless link `<body>__body` fixed at every ADF body's mesh frame.
/// Numbers are printed in Rust's shortest round-trip form, so nothing is lost but the rpy
/// conversion (≈1e-16).
pub fn to_urdf(model: &Model, robot_name: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<robot name=\"{}\">",
        xml_escape(robot_name)
    );
    let _ = writeln!(s, "  <link name=\"world\"/>");
    for i in 1..=model.nv {
        let inertia = &model.inertias[i];
        let c = inertia.com();
        let ic = inertia.inertia_at_com();
        let _ = writeln!(s, "  <link name=\"{}\">", xml_escape(&model.link_names[i]));
        let _ = writeln!(
            s,
            "    <inertial><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><mass value=\"{}\"/><inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial>",
            c.x, c.y, c.z, inertia.mass, ic[(0, 0)], ic[(0, 1)], ic[(0, 2)], ic[(1, 1)], ic[(1, 2)], ic[(2, 2)]
        );
        let _ = writeln!(s, "  </link>");
        let (lo, hi) = (model.lower[model.idx_q[i]], model.upper[model.idx_q[i]]);
        let kind = model.kinds[i].urdf_type(lo.is_finite() && hi.is_finite());
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"{}\">",
            xml_escape(&model.joints[i].name),
            kind
        );
        let _ = writeln!(
            s,
            "    <parent link=\"{}\"/>",
            xml_escape(&model.link_names[model.parents[i]])
        );
        let _ = writeln!(
            s,
            "    <child link=\"{}\"/>",
            xml_escape(&model.link_names[i])
        );
        let _ = writeln!(s, "    {}", origin(&model.joint_placements[i]));
        let _ = writeln!(s, "    <axis xyz=\"0 0 1\"/>");
        if lo.is_finite() && hi.is_finite() {
            let _ = writeln!(
                s,
                "    <limit lower=\"{lo}\" upper=\"{hi}\" effort=\"1000\" velocity=\"100\"/>"
            );
        } else if kind == "prismatic" {
            let _ = writeln!(
                s,
                "    <limit lower=\"-1000\" upper=\"1000\" effort=\"1000\" velocity=\"100\"/>"
            );
        }
        let _ = writeln!(s, "  </joint>");
    }
    for b in &model.bodies {
        let name = format!("{}__body", b.name);
        let _ = writeln!(s, "  <link name=\"{}\"/>", xml_escape(&name));
        let _ = writeln!(
            s,
            "  <joint name=\"{}_fixed\" type=\"fixed\">",
            xml_escape(&name)
        );
        let _ = writeln!(
            s,
            "    <parent link=\"{}\"/>",
            xml_escape(&model.link_names[b.link])
        );
        let _ = writeln!(s, "    <child link=\"{}\"/>", xml_escape(&name));
        let _ = writeln!(s, "    {}", origin(&b.body_placement));
        let _ = writeln!(s, "  </joint>");
    }
    s.push_str("</robot>\n");
    s
}
