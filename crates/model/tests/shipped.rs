//! The five shipped AMBF robots: tree and loop closures, what is left out, AMBF's joint order,
//! and where the model puts every body compared with the file's own `location`.
use ambf_description::LoadOptions;
use ambf_model::{ClosureKind, Model};
use ambf_spatial::Se3;
use serde_json::Value;
use std::path::PathBuf;

fn model_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(format!("blender-{name}.yaml"))
}

fn load(name: &str) -> Model {
    Model::from_adf(&model_path(name), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The oracle (an independent Python re-implementation of AMBF's frame math, not shipped; see
/// crates/description/tests/fixtures/README.md), committed as a fixture of the description crate.
fn oracle() -> Value {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../description/tests/fixtures/oracle.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn sorted(v: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut v: Vec<String> = v.into_iter().collect();
    v.sort();
    v
}

fn strip(s: &[&str]) -> Vec<String> {
    sorted(s.iter().map(|x| x.replace(' ', "")))
}

#[test]
fn trees_and_loop_closures_are_the_ones_ambf_leaves_out() {
    // Expected sets from docs/adf.md §5 (AMBF's own child bookkeeping, but for the ECM's p2p).
    let cases: [(&str, usize, &[&str]); 5] = [
        ("kuka", 7, &[]),
        ("kuka-lbr-med", 7, &[]),
        ("mtm", 9, &["ArmFront-BottomArm"]),
        (
            "psm",
            11,
            &[
                "pitch front link-pitch bottom link",
                "pitch top link-pitch end link",
                "yaw link-pitch end link",
            ],
        ),
        (
            "ecm",
            8,
            &[
                "pitch front link-pitch bottom link",
                "pitch top link-pitch end link",
                "base link-pitch end link",
            ],
        ),
    ];
    for (name, tree_joints, closures) in cases {
        let m = load(name);
        assert_eq!(m.nv, tree_joints, "{name}: tree joints");
        assert_eq!(
            sorted(m.loops.iter().map(|l| l.name.clone())),
            strip(closures),
            "{name}: closures"
        );
        let p2p = m
            .loops
            .iter()
            .filter(|l| l.kind == ClosureKind::Point)
            .count();
        assert_eq!(
            p2p,
            usize::from(name == "psm" || name == "ecm"),
            "{name}: p2p closures"
        );
        // Topological order: every parent comes before its child.
        assert!((1..=m.nv).all(|i| m.parents[i] < i));
        let expected_left_out: &[&str] = if name.starts_with("kuka") {
            &[]
        } else {
            &["target_fk", "target_ik"]
        };
        assert_eq!(
            sorted(m.unreached_bodies.clone()),
            strip(expected_left_out),
            "{name}: left out"
        );
    }
}

#[test]
fn ambf_active_joint_order() {
    // docs/adf.md §6: the order the root body publishes and accepts joint commands in.
    let cases: [(&str, &[&str]); 5] = [
        (
            "kuka",
            &[
                "base-link1",
                "link1-link2",
                "link2-link3",
                "link3-link4",
                "link4-link5",
                "link5-link6",
                "link6-link7",
            ],
        ),
        (
            "kuka-lbr-med",
            &[
                "base-Link1",
                "Link1-Link2",
                "Link2-Link3",
                "Link3-Link4",
                "Link4-Link5",
                "Link5-Link6",
                "Link6-Link7",
            ],
        ),
        (
            "mtm",
            &[
                "ArmParallel-BottomArm",
                "BottomArm-WristPlatform",
                "OutPitchShoulder-ArmParallel",
                "TopPanel-OutPitchShoulder",
                "WristPitch-WristYaw",
                "WristPlatform-WristPitch",
                "WristYaw-WristRoll",
            ],
        ),
        (
            "psm",
            &[
                "baselink-yawlink",
                "maininsertionlink-toolrolllink",
                "pitchendlink-maininsertionlink",
                "toolpitchlink-toolgripper1link",
                "toolpitchlink-toolgripper2link",
                "toolrolllink-toolpitchlink",
                "yawlink-pitchbacklink",
            ],
        ),
        (
            "ecm",
            &[
                "baselink-yawlink",
                "maininsertionlink-toollink",
                "pitchendlink-maininsertionlink",
                "yawlink-pitchbacklink",
            ],
        ),
    ];
    for (name, expected) in cases {
        assert_eq!(
            load(name).ambf_active_joints,
            expected.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
            "{name}"
        );
    }
}

/// World COM poses of every moving body at joint coordinates `q`, against the file.
fn com_errors(name: &str, q_of: impl Fn(&str) -> f64) -> Vec<(String, f64, f64)> {
    let m = load(name);
    let o = oracle();
    let bodies = &o[format!("blender-{name}.yaml")]["bodies"];
    let mut placements = vec![Se3::identity(); m.nv + 1];
    for i in 1..=m.nv {
        let q = q_of(&m.joints[i].id);
        let motion = match m.kinds[i] {
            ambf_model::JointKind::Revolute => {
                Se3::from_rotation(ambf_spatial::axis_angle(&ambf_spatial::Vec3::z(), q))
            }
            ambf_model::JointKind::Prismatic => {
                Se3::from_translation(ambf_spatial::Vec3::new(0.0, 0.0, q))
            }
        };
        let x = m.joint_placements[i] * motion;
        placements[i] = placements[m.parents[i]] * x;
    }
    m.bodies
        .iter()
        .filter(|b| b.link > 0)
        .map(|b| {
            let x = placements[b.link] * b.com_placement;
            let rows = bodies[&b.id]["com_world"].as_array().unwrap();
            let at = |r: usize, c: usize| rows[r][c].as_f64().unwrap();
            let dp = ((x.trans.x - at(0, 3)).powi(2)
                + (x.trans.y - at(1, 3)).powi(2)
                + (x.trans.z - at(2, 3)).powi(2))
            .sqrt();
            let dr = (0..3)
                .flat_map(|r| (0..3).map(move |c| (r, c)))
                .map(|(r, c)| (x.rot[(r, c)] - at(r, c)).powi(2))
                .sum::<f64>()
                .sqrt();
            (b.name.clone(), dp, dr)
        })
        .collect()
}

#[test]
fn zero_configuration_puts_every_com_at_the_files_location() {
    // At q = 0 the files' locations agree to their rounding (≤ 1 mm), except the two
    // contradictions the model reports: the LBR Med (Link1..7 sit 1 m above their joints) and
    // the ECM tail, which the file places 7.5 mrad off about `pitch bottom link-pitch end link`.
    for name in ["kuka", "mtm", "psm", "ecm", "kuka-lbr-med"] {
        for (body, dp, dr) in com_errors(name, |_| 0.0) {
            let known = (name == "kuka-lbr-med")
                || (name == "ecm"
                    && ["maininsertionlink", "pitchendlink", "toollink"].contains(&body.as_str()));
            if known {
                continue;
            }
            assert!(
                dp <= 1e-3 && dr <= 1e-2,
                "{name}/{body}: COM {dp} m, rotation {dr} off at q = 0"
            );
        }
    }
    let med = com_errors("kuka-lbr-med", |_| 0.0);
    assert!(
        med.iter().all(|(_, dp, _)| (dp - 1.0).abs() < 1e-3),
        "LBR Med: every link 1 m off: {med:?}"
    );
    let m = load("kuka-lbr-med");
    assert!(
        m.warnings
            .iter()
            .any(|w| w.object == "BODY Link1" && w.message.contains("1.0000 m")),
        "LBR Med warning missing"
    );
}

#[test]
fn at_ambfs_own_joint_reading_every_com_is_at_the_files_location() {
    // With q = q0, the hinge angle Bullet reads at the file's poses (from the oracle), the tree
    // reproduces every location to the files' rounding of ~1e-4 m (ECM: its loop joints).
    let o = oracle();
    for name in ["kuka", "mtm", "psm", "ecm"] {
        let joints = o[format!("blender-{name}.yaml")]["joints"].clone();
        let q0 = |id: &str| joints[id]["q0"].as_f64().unwrap_or(0.0);
        for (body, dp, dr) in com_errors(name, q0) {
            assert!(
                dp <= 1.2e-3 && dr <= 1e-3,
                "{name}/{body}: COM {dp} m, rotation {dr} off at q = q0"
            );
        }
    }
}
