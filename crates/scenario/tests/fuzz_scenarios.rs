//! Mutated shipped scenario files (single-robot and teleoperation) never panic the loader or
//! a short run: errors are fine, a panic, an abort, a huge allocation or a hang is not. The
//! runs are cut to 20 ms.
//! `AMBF_FUZZ_CASES=N` sets the number of cases (the suite runs a short form).
use ambf_scenario::{run_scenario, run_teleoperation, RunOptions, Scenario, TeleopScenario};
use ambf_test_support::mutate::{apply_all, fuzz_cases, mutation, yaml_values, HOSTILE_YAML};
use proptest::prelude::*;
use std::path::PathBuf;

fn sources() -> &'static [(PathBuf, String)] {
    static S: std::sync::OnceLock<Vec<(PathBuf, String)>> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
        let mut v: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
            .unwrap()
            .chain(std::fs::read_dir(dir.join("teleoperation")).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "yaml"))
            .map(|p| {
                let s = std::fs::read_to_string(&p).unwrap();
                (p, s)
            })
            .collect();
        v.sort();
        v
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases(24), failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_scenarios_never_panic(
        file in 0usize..64,
        muts in prop::collection::vec(mutation(HOSTILE_YAML), 1..4),
    ) {
        let srcs = sources();
        let (path, src) = &srcs[file % srcs.len()];
        let text = apply_all(src, &muts, yaml_values);
        let opts = RunOptions { duration: Some(0.02), ..RunOptions::default() };
        if path.parent().is_some_and(|d| d.ends_with("teleoperation")) {
            if let Ok(s) = TeleopScenario::from_str_with(&text, path, &[]) {
                let _ = run_teleoperation(&s, &opts);
            }
        } else if let Ok(s) = Scenario::from_str_with(&text, path, &[]) {
            let _ = run_scenario(s, &opts);
        }
    }
}
