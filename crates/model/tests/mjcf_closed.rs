//! `to_mjcf_closed`: the MJCF anchored at a closed configuration, and its bad input.
use ambf_description::LoadOptions;
use ambf_model::{to_mjcf, to_mjcf_closed, Model};
use std::path::PathBuf;

fn load(name: &str) -> Model {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(format!("blender-{name}.yaml"));
    Model::from_adf(&p, &LoadOptions::default()).unwrap()
}

#[test]
fn keyframe_anchors_and_redundant_p2p() {
    // q = 0 is within the files' own ~2 mm of closure for the three arms.
    for (name, inactive) in [
        ("mtm", None),
        ("psm", Some("yawlink-pitchendlink")),
        ("ecm", Some("baselink-pitchendlink")),
    ] {
        let m = load(name);
        let x = to_mjcf_closed(&m, name, &vec![0.0; m.nv]).unwrap();
        assert!(x.contains("<key name=\"closed\" qpos=\""), "{name}");
        assert_eq!(x.matches("B anchor placed on A").count(), m.loops.len());
        assert_eq!(x.matches("<connect ").count(), m.loops.len());
        match inactive {
            Some(l) => {
                assert_eq!(x.matches("active=\"false\"").count(), 1, "{name}");
                assert!(x.contains(&format!("<connect name=\"{l}\"")));
                let line = x.lines().find(|s| s.contains("active=\"false\"")).unwrap();
                assert!(line.contains(l), "{line}");
            }
            None => assert!(!x.contains("active=\"false\""), "{name}"),
        }
        // The plain export keeps every closure active and the file's frames.
        let plain = to_mjcf(&m, name);
        assert!(!plain.contains("active=\"false\"") && !plain.contains("<keyframe>"));
        assert!(plain.contains("solimp=\"0.9999 0.9999 0.001 0.5 2\""));
    }
}

#[test]
fn bad_closed_configurations_are_errors() {
    let m = load("ecm");
    let e = to_mjcf_closed(&m, "ecm", &[0.0; 3]).unwrap_err();
    assert!(
        e.contains("blender-ecm.yaml") && e.contains("3 values"),
        "{e}"
    );
    let mut q = vec![0.0; m.nv];
    q[2] = f64::NAN;
    let e = to_mjcf_closed(&m, "ecm", &q).unwrap_err();
    assert!(
        e.contains("not finite") && e.contains(&m.joints[3].name),
        "{e}"
    );
    // Far from closure: a passive parallelogram joint turned by 0.5 rad.
    let k = (0..m.nv).find(|&k| m.joints[k + 1].passive).unwrap();
    let mut q = vec![0.0; m.nv];
    q[k] = 0.5;
    let e = to_mjcf_closed(&m, "ecm", &q).unwrap_err();
    assert!(
        e.contains("is open by")
            && e.contains("solve the closure first")
            && e.contains("loop closure '"),
        "{e}"
    );
}
