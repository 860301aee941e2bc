//! The loader against the independent Python oracle (`tests/fixtures/oracle.json`, made by
//! `scripts/make_oracle_fixtures.sh`): frames A and B of every joint, the COM world pose and the
//! inertia (given or AMBF-estimated) of every body, for all five shipped models.
mod common;
use ambf_description::{load_adf, InertiaSource, LoadOptions};
use ambf_spatial::Se3;
use nalgebra::Matrix4;
use serde_json::Value;

const TOL: f64 = 1e-12;

fn oracle() -> Value {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/oracle.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn mat4(v: &Value) -> Matrix4<f64> {
    let rows: Vec<Vec<f64>> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    Matrix4::from_fn(|i, j| rows[i][j])
}

fn assert_pose(what: &str, got: &Se3, want: &Value) {
    let d = (got.to_homogeneous() - mat4(want)).abs().max();
    assert!(
        d <= TOL,
        "{what}: differs from the oracle by {d:e}\n got {}\nwant {}",
        got.to_homogeneous(),
        mat4(want)
    );
}

#[test]
fn joints_and_bodies_match_the_oracle() {
    let oracle = oracle();
    let mut n_joints = 0;
    let mut n_bodies = 0;
    for file in common::MODELS {
        let model = load_adf(&common::model_path(file), &LoadOptions::default()).unwrap();
        let o = &oracle[file];
        let oj = o["joints"].as_object().unwrap();
        let ob = o["bodies"].as_object().unwrap();
        assert_eq!(model.joints.len(), oj.len(), "{file}: joint count");
        assert_eq!(model.bodies.len(), ob.len(), "{file}: body count");
        for j in &model.joints {
            let w = &oj[&j.id];
            assert_eq!(model.bodies[j.parent].id, w["parent"].as_str().unwrap());
            assert_eq!(model.bodies[j.child].id, w["child"].as_str().unwrap());
            assert_pose(
                &format!("{file} {} frame A", j.id),
                &j.frame_a,
                &w["frame_a"],
            );
            assert_pose(
                &format!("{file} {} frame B", j.id),
                &j.frame_b,
                &w["frame_b"],
            );
            n_joints += 1;
        }
        for b in &model.bodies {
            let w = &ob[&b.id];
            assert_eq!(b.mass, w["mass"].as_f64().unwrap(), "{file} {} mass", b.id);
            assert_pose(
                &format!("{file} {} COM world pose", b.id),
                &b.com_pose(),
                &w["com_world"],
            );
            let src = w.get("inertia_source").and_then(Value::as_str);
            match (b.inertia_source, src) {
                (InertiaSource::Given, Some("given")) => {}
                (InertiaSource::AmbfEstimate, Some("estimated")) => {}
                // The oracle lists a static body's inertia as "given" if the file has one.
                (InertiaSource::Static, None | Some("given")) => assert!(b.is_static()),
                other => panic!("{file} {}: inertia source {other:?}", b.id),
            }
            if let Some(i) = w.get("inertia") {
                let want: Vec<f64> = i
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect();
                // The oracle's estimate has no GImpact quantisation: each face of the mesh box
                // may differ by up to one grid step (extent + 2 m)/65535 (the exact values are
                // AMBF's own: tests/ambf_inertia.rs). The box's edges from the moments:
                // l_x² = 6 (I_y + I_z − I_x)/m, and so on.
                let estimated = b.inertia_source == InertiaSource::AmbfEstimate;
                let edge = |k: usize| {
                    let (a, c) = (want[(k + 1) % 3], want[(k + 2) % 3]);
                    (6.0 * (a + c - want[k]) / b.mass).max(0.0).sqrt()
                };
                let step = (0..3).map(edge).fold(0.0, f64::max) + 2.0;
                let dl = 2.0 * step / 65535.0;
                for (k, wk) in want.iter().enumerate() {
                    let gk = b.inertia[(k, k)];
                    let tol = if estimated {
                        b.mass / 6.0 * (edge((k + 1) % 3) + edge((k + 2) % 3) + dl) * dl
                    } else {
                        TOL
                    };
                    assert!(
                        (gk - wk).abs() <= tol.max(TOL),
                        "{file} {} inertia[{k}]: {gk} vs {wk}",
                        b.id
                    );
                }
                let off = b.inertia - nalgebra::Matrix3::from_diagonal(&b.inertia.diagonal());
                assert_eq!(off.abs().max(), 0.0, "diagonal inertia expected");
            }
            n_bodies += 1;
        }
    }
    assert_eq!((n_joints, n_bodies), (49, 53));
}

#[test]
fn shipped_models_load_without_surprises() {
    for file in common::MODELS {
        let model = load_adf(&common::model_path(file), &LoadOptions::default()).unwrap();
        assert!(model.warnings.is_empty(), "{file}: {:?}", model.warnings);
        for b in &model.bodies {
            assert_eq!(
                b.gravity,
                ambf_spatial::Vec3::zeros(),
                "{file}: model gravity override"
            );
            assert!(!b.name.contains(' '));
            assert!(
                b.collision_mesh.as_ref().is_some_and(|p| p.is_file()),
                "{file} {}",
                b.id
            );
        }
    }
    let mtm = load_adf(
        &common::model_path("blender-mtm.yaml"),
        &LoadOptions::default(),
    )
    .unwrap();
    let b = mtm
        .bodies
        .iter()
        .find(|b| b.id == "BODY OutPitch Shoulder")
        .unwrap();
    assert_eq!(b.name, "OutPitchShoulder");
    assert_eq!(mtm.namespace, "/ambf/env/mtm/");
}
