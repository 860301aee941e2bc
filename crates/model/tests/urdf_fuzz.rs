//! The URDF reader and the model builder never panic on mutated shipped URDFs (errors are
//! fine, and name the file).
use ambf_description::load_urdf_str;
use ambf_model::{Model, UrdfOptions};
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

#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    /// Replace the n-th attribute value with a garbage string.
    Value(usize, &'static str),
    /// Give the n-th attribute value the m-th attribute value (link names swapped, ...).
    SwapValues(usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let garbage = prop::sample::select(vec![
        "nan",
        "-inf",
        "1e308",
        "-1e308",
        "abc",
        "",
        "0 0 0",
        "1 2",
        "1 2 3 4",
        "0",
        "-0.0",
        "1e-320",
        "floating",
        "planar",
        "fixed",
        "continuous",
        "prismatic",
        "world",
        "&amp;",
        "-1",
        "0 0 -1",
    ]);
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), garbage).prop_map(|(i, g)| Mutation::Value(i, g)),
        (any::<usize>(), any::<usize>()).prop_map(|(i, j)| Mutation::SwapValues(i, j)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

/// Byte ranges of the attribute values (between the quotes after `="`).
fn value_spans(src: &str) -> Vec<(usize, usize)> {
    src.match_indices("=\"")
        .filter_map(|(k, _)| {
            let start = k + 2;
            src[start..].find('"').map(|e| (start, start + e))
        })
        .collect()
}

fn apply(src: &str, m: &Mutation) -> String {
    let lines: Vec<&str> = src.lines().collect();
    match m {
        Mutation::DeleteLine(i) => {
            let mut l = lines.clone();
            l.remove(i % lines.len());
            l.join("\n")
        }
        Mutation::DuplicateLine(i) => {
            let i = i % lines.len();
            let mut l = lines.clone();
            l.insert(i, lines[i]);
            l.join("\n")
        }
        Mutation::Value(i, g) => {
            let spans = value_spans(src);
            if spans.is_empty() {
                return src.to_string();
            }
            let (a, b) = spans[i % spans.len()];
            format!("{}{}{}", &src[..a], g, &src[b..])
        }
        Mutation::SwapValues(i, j) => {
            let spans = value_spans(src);
            if spans.is_empty() {
                return src.to_string();
            }
            let (a, b) = spans[i % spans.len()];
            let (c, d) = spans[j % spans.len()];
            format!("{}{}{}", &src[..a], &src[c..d], &src[b..])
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
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn mutated_urdfs_never_panic(
        file in 0usize..3,
        muts in prop::collection::vec(mutation(), 1..5),
    ) {
        let srcs = sources();
        let (path, src) = &srcs[file];
        let mut s = src.clone();
        for m in &muts {
            s = apply(&s, m);
        }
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
