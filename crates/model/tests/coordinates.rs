//! Every constructor sets the coordinate offsets (`idx_q`, `idx_v`, `nq`, `nv`) by the
//! convention the `Model` documents: with 1-DOF joints, joint i's coordinate is entry i − 1 of
//! q and of v, and there are as many coordinates as tree joints (the counts of the README's
//! table of the shipped models).
use ambf_description::LoadOptions;
use ambf_model::{to_urdf, JointKind, LinkSpec, Model, UrdfOptions};
use ambf_spatial::{Inertia, Mat3, Se3, Vec3};
use std::path::{Path, PathBuf};

fn check(m: &Model, tree_joints: usize, what: &str) {
    assert_eq!((m.nq, m.nv), (tree_joints, tree_joints), "{what}");
    assert_eq!(m.idx_q.len(), tree_joints + 1, "{what}");
    assert_eq!(m.idx_v.len(), tree_joints + 1, "{what}");
    for i in 1..=tree_joints {
        assert_eq!(
            (m.idx_q[i], m.idx_v[i]),
            (i - 1, i - 1),
            "{what}: joint {i}"
        );
    }
    assert_eq!(
        m.lower.len(),
        m.nq,
        "{what}: limits per position coordinate"
    );
}

#[test]
fn adf_and_urdf_builds_set_the_offsets() {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models");
    for (name, tree_joints) in [
        ("kuka", 7),
        ("kuka-lbr-med", 7),
        ("mtm", 9),
        ("psm", 11),
        ("ecm", 8),
    ] {
        let path = models.join(format!("blender-{name}.yaml"));
        let adf = Model::from_adf(&path, &LoadOptions::default()).unwrap();
        check(&adf, tree_joints, name);
        let urdf = Model::from_urdf_str(
            &to_urdf(&adf, name),
            Path::new("round-trip.urdf"),
            &UrdfOptions::default(),
        )
        .unwrap();
        check(&urdf, tree_joints, &format!("{name} (URDF)"));
    }
}

#[test]
fn explicit_links_set_the_offsets() {
    let link = |k: usize, parent: usize, kind: JointKind| LinkSpec {
        name: format!("l{k}"),
        parent,
        kind,
        joint_placement: Se3::from_translation(Vec3::new(0.0, 0.0, 0.1)),
        inertia: Inertia::from_com(1.0, Vec3::zeros(), Mat3::identity() * 0.01),
        limits: (-1.0, 1.0),
    };
    let links = [
        link(1, 0, JointKind::Revolute),
        link(2, 1, JointKind::Prismatic),
        link(3, 1, JointKind::Revolute),
        link(4, 3, JointKind::Prismatic),
    ];
    let m = Model::from_links(&links, Vec3::new(0.0, 0.0, -9.81)).unwrap();
    check(&m, 4, "links");
    assert_eq!(m.neutral().len(), m.nq);
}
