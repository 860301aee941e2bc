//! The loader never panics on mutated shipped files (errors are fine).
mod common;
use ambf_description::{load_adf_str, InertiaMode, LoadOptions};
use ambf_test_support::mutate::{apply_all, line_or_value_mutation, yaml_values};
use proptest::prelude::*;

fn sources() -> Vec<(std::path::PathBuf, String)> {
    common::MODELS
        .iter()
        .map(|f| {
            let p = common::model_path(f);
            let s = std::fs::read_to_string(&p).unwrap();
            (p, s)
        })
        .collect()
}

/// What a YAML number may be replaced by.
const GARBAGE: &[&str] = &[
    ".nan", "-.inf", "1e308", "-1e308", "abc", "", "[1, 2]", "{x: 1}", "0", "-0.0", "1e-320", "~",
    "'3'", "\"", "- 1", ":",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_files_never_panic(
        file in 0usize..5,
        muts in prop::collection::vec(line_or_value_mutation(GARBAGE), 1..4),
        mesh_mode in any::<bool>(),
    ) {
        let srcs = sources();
        let (path, src) = &srcs[file];
        let s = apply_all(src, &muts, yaml_values);
        let opts = LoadOptions {
            inertia: if mesh_mode { InertiaMode::Mesh } else { InertiaMode::Ambf },
            gravity: None,
        };
        match load_adf_str(&s, path, &opts) {
            Ok(m) => prop_assert!(m.bodies.len() <= 64),
            Err(e) => {
                prop_assert_eq!(&e.loc.file, path);
                prop_assert!(!e.message.is_empty());
            }
        }
    }
}
