//! Field semantics and defaults from docs/adf.md §3–4.
mod common;
use ambf_description::{load_adf_str, ComSource, InertiaSource, JointType, LoadOptions};
use ambf_spatial::Vec3;

const BASE: &str = "\
bodies: [BODY a, BODY b]
joints: [JOINT a-b]
BODY a:
  name: Top Panel
  mass: 0
  inertial offset: {position: {x: 0.1, y: 0, z: 0}}
BODY b:
  name: b
  mass: 1.5
  inertia: {ix: 1, iy: 2, iz: 3}
  inertial offset: {position: {x: 0, y: 0, z: 0.5}}
JOINT a-b:
  name: a b
  parent: BODY a
  child: BODY b
  parent pivot: {x: 0, y: 0, z: 1}
  child pivot: {x: 0, y: 0, z: 0}
  parent axis: {x: 0, y: 0, z: 2}
  child axis: {x: 0, y: 0, z: 1}
  type: revolute
";

fn load_with(src: &str, opts: &LoadOptions) -> ambf_description::AdfModel {
    load_adf_str(src, &common::models_dir().join("synthetic.yaml"), opts).unwrap()
}
fn load(src: &str) -> ambf_description::AdfModel {
    load_with(src, &LoadOptions::default())
}

#[test]
fn defaults() {
    let m = load(BASE);
    let (a, b) = (&m.bodies[0], &m.bodies[1]);
    assert_eq!(a.name, "TopPanel");
    assert!(a.is_static());
    assert_eq!(a.inertia_source, InertiaSource::Static);
    assert_eq!(b.inertia_source, InertiaSource::Given);
    assert_eq!(b.inertia.diagonal(), Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(b.com_source, ComSource::Given);
    assert_eq!((b.damping_linear, b.damping_angular), (0.04, 0.1));
    assert_eq!(b.collision_margin, 0.001);
    assert_eq!(b.scale, 1.0);
    assert_eq!(b.gravity, Vec3::new(0.0, 0.0, -9.81));
    assert!(!b.passive);
    let j = &m.joints[0];
    assert_eq!(j.name, "ab");
    assert_eq!(j.joint_type, JointType::Revolute);
    assert_eq!(
        (j.max_motor_impulse, j.erp, j.cfm, j.damping),
        (0.1, 0.1, 0.1, 0.0)
    );
    assert_eq!(j.limits, None);
    assert_eq!(j.controller, None);
    // Pivots and axes in the COM frames; the axis is normalised.
    assert_eq!(j.parent_pivot, Vec3::new(-0.1, 0.0, 1.0));
    assert_eq!(j.child_pivot, Vec3::new(0.0, 0.0, -0.5));
    assert_eq!(j.parent_axis, Vec3::z());
    assert!(m.warnings.is_empty());
}

#[test]
fn gravity_precedence() {
    let g = |src: &str, opts: &LoadOptions| load_with(src, opts).bodies[1].gravity;
    let model = format!("gravity: {{x: 0, y: 0, z: -1}}\n{BASE}");
    assert_eq!(
        g(&model, &LoadOptions::default()),
        Vec3::new(0.0, 0.0, -1.0)
    );
    let body = model.replace(
        "  mass: 1.5\n",
        "  mass: 1.5\n  gravity: {x: 1, y: 0, z: 0}\n",
    );
    assert_eq!(g(&body, &LoadOptions::default()), Vec3::x());
    assert_eq!(load(&body).bodies[0].gravity, Vec3::new(0.0, 0.0, -1.0));
    let user = LoadOptions {
        gravity: Some(Vec3::new(0.0, 2.0, 0.0)),
        ..Default::default()
    };
    assert_eq!(g(&body, &user), Vec3::new(0.0, 2.0, 0.0));
}

#[test]
fn offsets_limits_and_joint_fields() {
    let extra = "  offset: 0.5\n  child offset: 0.2\n  joint offset: 0.3\n  joint limits: {low: -1}\n  \
                 max motor impulse: 2\n  joint erp: 0.3\n  controller: {P: 5, D: 2}\n  passive: true\n";
    let m = load(&format!("{BASE}{extra}"));
    let j = &m.joints[0];
    assert_eq!(j.child_offset, 0.5, "`offset` wins over `child offset`");
    assert_eq!(j.joint_offset, 0.3);
    assert_eq!(j.limits, None, "limits need both low and high");
    assert_eq!(j.max_motor_impulse, 2.0);
    assert_eq!(j.erp, 0.3);
    assert_eq!(j.controller.map(|c| (c.p, c.i, c.d)), Some((5.0, 0.0, 2.0)));
    assert!(j.passive);
    let m = load(&format!(
        "{BASE}  child offset: 0.2\n  joint limits: {{low: -1, high: 2}}\n"
    ));
    assert_eq!(m.joints[0].child_offset, 0.2);
    assert_eq!(m.joints[0].limits, Some((-1.0, 2.0)));
}

#[test]
fn prismatic_default_axis_is_x_and_scale_scales_pivots() {
    let src = BASE
        .replace("  type: revolute", "  type: slider")
        .replace("  mass: 0\n", "  mass: 0\n  scale: 2\n");
    let m = load(&src);
    let j = &m.joints[0];
    assert_eq!(j.joint_type, JointType::Prismatic);
    // Frame A's x axis is the parent axis (+z here).
    assert!((j.frame_a.rot.column(0) - Vec3::z()).norm() < 1e-12);
    // The pivot is scaled, the inertial offset is not.
    assert_eq!(j.parent_pivot, Vec3::new(-0.1, 0.0, 2.0));
    assert_eq!(m.bodies[0].inertial_offset.trans, Vec3::new(0.1, 0.0, 0.0));
}

#[test]
fn damping_is_clamped() {
    let m = load(&BASE.replace(
        "  mass: 1.5\n",
        "  mass: 1.5\n  damping: {linear: 2, angular: -1}\n",
    ));
    assert_eq!(
        (m.bodies[1].damping_linear, m.bodies[1].damping_angular),
        (1.0, 0.0)
    );
    assert_eq!(m.warnings.len(), 1);
}

#[test]
fn warnings_for_missing_mass_and_enable_motor() {
    // Missing mass: 1 kg, and inertia and offset are estimated from the mesh (here a shipped one).
    let src = BASE
        .replace("  mass: 1.5\n", "  mesh: meshes/mtm/low_res/WristYaw.STL\n")
        .replace("JOINT a-b:\n", "JOINT a-b:\n  enable motor: true\n");
    let m = load(&src);
    let b = &m.bodies[1];
    assert_eq!(b.mass, 1.0);
    assert_eq!(b.inertia_source, InertiaSource::AmbfEstimate);
    assert_eq!(b.com_source, ComSource::VertexMean);
    assert_eq!(m.warnings.len(), 2, "{:?}", m.warnings);
    assert_eq!(m.warnings[0].object, "BODY b");
    assert!(m.warnings[0].message.contains("no `mass`"));
    assert_eq!(m.warnings[0].loc.line, 7);
    assert_eq!(m.warnings[1].object, "JOINT a-b");
    assert!(m.warnings[1].message.contains("enable motor"));
    assert_eq!(m.warnings[1].loc.line, 13);
}

#[test]
fn vertex_mean_offset_matches_a_direct_mean() {
    // MTM's WristYaw with its `inertial offset` removed: AMBF puts the COM at the vertex mean.
    let path = common::model_path("blender-mtm.yaml");
    let src = std::fs::read_to_string(&path).unwrap();
    let full = load_adf_str(&src, &path, &LoadOptions::default()).unwrap();
    let i = full
        .bodies
        .iter()
        .position(|b| b.id == "BODY WristYaw")
        .unwrap();
    let mesh_path = full.bodies[i].collision_mesh.clone().unwrap();
    let mesh = ambf_description::mesh::load_mesh(&mesh_path).unwrap();
    let mean: Vec3 = mesh.vertices.iter().sum::<Vec3>() / mesh.vertices.len() as f64;
    let start = src.find("BODY WristYaw:\n").unwrap();
    let off = start + src[start..].find("  inertial offset:").unwrap();
    let end = off + src[off..].find("  passive").unwrap();
    let cut = format!("{}{}", &src[..off], &src[end..]);
    let m = load_adf_str(&cut, &path, &LoadOptions::default()).unwrap();
    let b = &m.bodies[i];
    assert_eq!(b.com_source, ComSource::VertexMean);
    assert!((b.inertial_offset.trans - mean).norm() < 1e-12);
    assert_eq!(b.inertial_offset.rot, ambf_spatial::Mat3::identity());
}

/// `joint limits` as AMBF reads it (docs/adf.md §4.6): both keys or none, `low > high` unlimited
/// (Bullet tests a hinge or slider limit only for high − low ≥ 0), a non-mapping refused.
#[test]
fn joint_limits_as_ambf_reads_them() {
    let with = |limits: &str| {
        BASE.replace(
            "  type: revolute\n",
            &format!("  type: revolute\n  joint limits: {limits}\n"),
        )
    };
    let m = load(&with("{low: -1, high: 2}"));
    assert_eq!(m.joints[0].limits, Some((-1.0, 2.0)));
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);

    for (limits, says) in [
        ("{low: 2, high: -1}", "low 2 > high -1"),
        ("{high: 1}", "gives `high` but not `low`"),
        ("{low: 1}", "gives `low` but not `high`"),
        ("{}", "neither `low` nor `high`"),
    ] {
        let m = load(&with(limits));
        assert_eq!(m.joints[0].limits, None, "{limits}");
        assert_eq!(m.warnings.len(), 1, "{limits}: {:?}", m.warnings);
        let w = &m.warnings[0];
        assert_eq!(w.object, "JOINT a-b");
        assert!(w.message.contains(says), "{limits}: {}", w.message);
        // The warning points at the limits line (line 21 of the synthetic file).
        assert_eq!(w.loc.line, 21, "{limits}: {w}");
    }

    let err = load_adf_str(
        &with("3"),
        &common::models_dir().join("synthetic.yaml"),
        &LoadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("`joint limits` must be a mapping") && err.contains("JOINT a-b"),
        "{err}"
    );
    assert!(err.contains("synthetic.yaml:21:"), "{err}");
}

/// Inertias no rigid body has: negative principal moments are refused at the `inertia` line,
/// moments that break the triangle inequality are warned about (AMBF simulates them).
#[test]
fn impossible_inertias() {
    let err = load_adf_str(
        &BASE.replace("{ix: 1, iy: 2, iz: 3}", "{ix: -1, iy: 2, iz: 3}"),
        &common::models_dir().join("synthetic.yaml"),
        &LoadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("synthetic.yaml:10:") && err.contains("BODY b"),
        "{err}"
    );
    assert!(err.contains("must not be negative"), "{err}");

    let m = load(&BASE.replace("{ix: 1, iy: 2, iz: 3}", "{ix: 1, iy: 1, iz: 5}"));
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    assert_eq!(
        (m.warnings[0].object.as_str(), m.warnings[0].loc.line),
        ("BODY b", 10)
    );
    assert!(
        m.warnings[0].message.contains("triangle")
            || m.warnings[0].message.contains("sum of the other two")
    );
    // A thin rod (I_x = 0, I_y = I_z) is the limit, not a violation.
    let m = load(&BASE.replace("{ix: 1, iy: 2, iz: 3}", "{ix: 0, iy: 2, iz: 2}"));
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
}

/// Two bodies or two joints with the same AMBF name (spaces removed) are refused at the second.
#[test]
fn duplicate_names_are_refused() {
    let src = BASE.replace("  name: b\n", "  name: Top Panel\n");
    let err = load_adf_str(
        &src,
        &common::models_dir().join("synthetic.yaml"),
        &LoadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("synthetic.yaml:7:") && err.contains("BODY b"),
        "{err}"
    );
    assert!(
        err.contains("body name 'TopPanel' is also the name of BODY a (line 3)"),
        "{err}"
    );

    let two_joints = BASE.replace("joints: [JOINT a-b]", "joints: [JOINT a-b, JOINT a-b2]")
        + &BASE[BASE.find("JOINT a-b:").unwrap()..].replace("JOINT a-b:", "JOINT a-b2:");
    let err = load_adf_str(
        &two_joints,
        &common::models_dir().join("synthetic.yaml"),
        &LoadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("JOINT a-b2")
            && err.contains("joint name 'ab' is also the name of JOINT a-b (line 12)"),
        "{err}"
    );
}

/// A joint naming a body that the file defines but does not list says so.
#[test]
fn a_defined_but_unlisted_body_is_named_as_such() {
    let src = BASE.replace("bodies: [BODY a, BODY b]", "bodies: [BODY b]");
    let err = load_adf_str(
        &src,
        &common::models_dir().join("synthetic.yaml"),
        &LoadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("parent body 'BODY a' is defined in the file but not listed in `bodies`"),
        "{err}"
    );
}
