//! The whole pipeline never panics on mutated shipped files (the five ADF robots and the three
//! URDFs of models/rbd-benchmarks): load, build, `inspect`'s
//! summary, the neutral pose, the tree dynamics, the loop closure and closed dynamics, and
//! the IK (tree and closed). Errors are fine; a panic, an abort or a hang is not.
//!
//! Mutations: line deletion, duplication and truncation, swapped values, and values replaced
//! by extreme numbers (0, ±1e308, 1e-308, 5e-324, .nan, ±.inf, huge integers) or garbage.
//! `AMBF_FUZZ_CASES=N` sets the number of cases (the suite runs a short form).
use ambf_algorithms::{aba, crba, gravity, model_summary, rnea, solve_closure, Data, LoopData};
use ambf_control::{solve_ik, solve_ik_closed, IkMode, IkOptions, ToolFrame};
use ambf_description::{load_adf_str, LoadOptions};
use ambf_model::{build_model, BuildOptions};
use ambf_spatial::Se3;
use ambf_test_support::mutate::{
    apply_all, fuzz_cases, mutation, xml_values, yaml_values, HOSTILE_XML, HOSTILE_YAML,
};
use proptest::prelude::*;

const MODELS: [&str; 5] = ["kuka", "kuka-lbr-med", "mtm", "psm", "ecm"];

fn sources() -> &'static [(std::path::PathBuf, String)] {
    static S: std::sync::OnceLock<Vec<(std::path::PathBuf, String)>> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        MODELS
            .iter()
            .map(|m| {
                let p = ambf_test_support::models::shipped_path(m);
                let s = std::fs::read_to_string(&p).unwrap();
                (p, s)
            })
            .collect()
    })
}

/// The shipped URDFs (models/rbd-benchmarks).
fn urdf_sources() -> &'static [(std::path::PathBuf, String)] {
    static S: std::sync::OnceLock<Vec<(std::path::PathBuf, String)>> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        ["iiwa.urdf", "hyq.urdf", "atlas.urdf"]
            .iter()
            .map(|f| {
                let p = ambf_test_support::models::models_dir()
                    .join("rbd-benchmarks")
                    .join(f);
                let s = std::fs::read_to_string(&p).unwrap();
                (p, s)
            })
            .collect()
    })
}

/// Everything a user can run on an ADF file; errors are returned, not raised.
fn pipeline(src: &str, path: &std::path::Path) {
    let Ok(adf) = load_adf_str(src, path, &LoadOptions::default()) else {
        return;
    };
    let Ok(model) = build_model(&adf, &BuildOptions::default()) else {
        return;
    };
    on_model(&model);
}

/// Everything a user can run on a loaded model.
fn on_model(model: &ambf_model::Model) {
    let _ = model_summary(model);
    let q = model.neutral();
    let n = model.nv;
    let v = vec![0.5; n];
    let mut d = Data::new(model);
    let _ = rnea(model, &mut d, &q, &v, &v);
    let _ = gravity(model, &mut d, &q);
    let _ = crba(model, &mut d, &q);
    let _ = aba(model, &mut d, &q, &v, &v);
    if n == 0 {
        return;
    }
    let tool = ToolFrame {
        link: n,
        placement: Se3::identity(),
    };
    let opts = IkOptions {
        max_iterations: 20,
        ..IkOptions::default()
    };
    let target = Se3::from_translation(ambf_spatial::Vec3::new(0.1, 0.1, 0.1));
    let _ = solve_ik(model, &mut d, tool, &target, IkMode::Position, &q, &opts);
    if !model.loops.is_empty() {
        let mut ld = LoopData::new(model);
        let mut qc = q.clone();
        let _ = solve_closure(model, &mut d, &mut ld, &mut qc, 1e-12, 20);
        let _ = solve_ik_closed(
            model,
            &mut d,
            &mut ld,
            tool,
            &target,
            IkMode::Position,
            &q,
            &opts,
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(48), failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_models_never_panic_anywhere(
        file in 0usize..MODELS.len(),
        muts in prop::collection::vec(mutation(HOSTILE_YAML), 1..4),
    ) {
        let (path, src) = &sources()[file];
        pipeline(&apply_all(src, &muts, yaml_values), path);
    }

    #[test]
    fn mutated_urdfs_never_panic_anywhere(
        file in 0usize..3,
        muts in prop::collection::vec(mutation(HOSTILE_XML), 1..5),
    ) {
        let (path, src) = &urdf_sources()[file];
        let text = apply_all(src, &muts, xml_values);
        if let Ok(model) = ambf_model::Model::from_urdf_str(&text, path, &Default::default()) {
            on_model(&model);
        }
    }
}
