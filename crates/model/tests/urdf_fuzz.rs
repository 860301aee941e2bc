//! The URDF reader and the model builder never panic on mutated shipped URDFs (errors are
//! fine, and name the file).
use ambf_description::load_urdf_str;
use ambf_model::{Model, UrdfOptions};
use ambf_test_support::mutate::{apply_all, mutation, xml_values, HOSTILE_XML};
use proptest::prelude::*;
use std::path::PathBuf;

fn sources() -> Vec<(PathBuf, String)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/rbd-benchmarks");
    ["iiwa.urdf", "hyq.urdf", "atlas.urdf"]
        .iter()
        .map(|f| {
            let p = dir.join(f);
            let s = std::fs::read_to_string(&p).unwrap();
            (p, s)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_urdfs_never_panic(
        file in 0usize..3,
        muts in prop::collection::vec(mutation(HOSTILE_XML), 1..5),
    ) {
        let srcs = sources();
        let (path, src) = &srcs[file];
        let s = apply_all(src, &muts, xml_values);
        match load_urdf_str(&s, path) {
            Ok(r) => prop_assert!(r.root < r.links.len()),
            Err(e) => {
                prop_assert_eq!(&e.loc.file, path);
                prop_assert!(!e.message.is_empty());
                prop_assert!(e.loc.line >= 1, "{}", e);
            }
        }
        match Model::from_urdf_str(&s, path, &UrdfOptions::default()) {
            Ok(m) => {
                prop_assert!((1..=m.nv).all(|i| m.parents[i] < i));
                // The neutral configuration clamps into the limits (which must be ordered).
                prop_assert_eq!(m.neutral().len(), m.nv);
            }
            Err(e) => {
                prop_assert_eq!(&e.loc.file, path);
                prop_assert!(!e.message.is_empty());
            }
        }
    }
}
