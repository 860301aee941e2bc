//! The loader never panics on mutated shipped files (errors are fine).
mod common;
use ambf_description::{load_adf_str, InertiaMode, LoadOptions};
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

#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    /// Replace the n-th number in the file.
    Number(usize, &'static str),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let garbage = prop::sample::select(vec![
        ".nan", "-.inf", "1e308", "-1e308", "abc", "", "[1, 2]", "{x: 1}", "0", "-0.0", "1e-320",
        "~", "'3'", "\"", "- 1", ":",
    ]);
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), garbage).prop_map(|(i, g)| Mutation::Number(i, g)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(src: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = src.lines().collect();
    match m {
        Mutation::DeleteLine(i) => {
            let i = i % lines.len();
            let mut l = lines.clone();
            l.remove(i);
            l.join("\n")
        }
        Mutation::DuplicateLine(i) => {
            let i = i % lines.len();
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            l.join("\n")
        }
        Mutation::Number(i, g) => {
            // Positions of numbers after ": ".
            let spots: Vec<usize> = src
                .match_indices(": ")
                .map(|(k, _)| k + 2)
                .filter(|&k| {
                    src[k..]
                        .chars()
                        .next()
                        .is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '.')
                })
                .collect();
            if spots.is_empty() {
                return src.to_string();
            }
            let k = spots[i % spots.len()];
            let end = src[k..]
                .find(|c: char| !(c.is_ascii_digit() || "-.eE+".contains(c)))
                .map_or(src.len(), |e| k + e);
            format!("{}{}{}", &src[..k], g, &src[end..])
        }
        Mutation::Truncate(n) => {
            let mut k = n % (src.len() + 1);
            while !src.is_char_boundary(k) {
                k -= 1;
            }
            src[..k].to_string()
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_files_never_panic(
        file in 0usize..5,
        muts in prop::collection::vec(mutation(), 1..4),
        mesh_mode in any::<bool>(),
    ) {
        let srcs = sources();
        let (path, src) = &srcs[file];
        let mut s = src.clone();
        for m in &muts {
            s = apply(&s, m);
        }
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
