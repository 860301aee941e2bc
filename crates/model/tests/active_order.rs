//! AMBF's active-joint bookkeeping (model/src/active.rs keeps only the lists it reads again)
//! against a plain transcription of AMBF's algorithm that keeps every list, on random joint
//! graphs: trees in any file order, loops, repeated and self joints.
use ambf_model::active::ambf_root_pairs;
use proptest::prelude::*;

/// AMBF's `addChildBodyJointPair` / `updateUpwardHeirarchyForAddition` as written: every
/// body keeps its (child, joint) list and its ancestor list. O(n³) on a chain.
fn reference(nb: usize, joints: &[(usize, usize)], root: usize) -> Vec<(usize, usize)> {
    let mut all: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nb];
    let mut ancestors: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (ji, &(p, c)) in joints.iter().enumerate() {
        if p == c {
            continue;
        }
        let mut candidates = all[c].clone();
        candidates.push((c, ji));
        let mut up = ancestors[p].clone();
        up.push(p);
        for &a in &up {
            for &(child, joint) in &candidates {
                if !all[a].iter().any(|&(x, _)| x == child) {
                    all[a].push((child, joint));
                }
            }
        }
        let mut down: Vec<usize> = all[c].iter().map(|&(x, _)| x).collect();
        down.push(c);
        for d in down {
            for &q in &up {
                if !ancestors[d].contains(&q) {
                    ancestors[d].push(q);
                }
            }
        }
    }
    all[root].clone()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn the_kept_lists_give_ambf_s_order(
        nb in 1usize..12,
        raw in prop::collection::vec((0usize..12, 0usize..12), 0..20),
        root in 0usize..12,
    ) {
        let joints: Vec<(usize, usize)> = raw.iter().map(|&(p, c)| (p % nb, c % nb)).collect();
        let root = root % nb;
        prop_assert_eq!(ambf_root_pairs(nb, &joints, root), reference(nb, &joints, root));
    }
}

#[test]
fn a_long_chain_in_any_order() {
    let n = 300;
    let forward: Vec<(usize, usize)> = (1..=n).map(|i| (i - 1, i)).collect();
    let backward: Vec<(usize, usize)> = forward.iter().rev().copied().collect();
    for joints in [forward, backward] {
        assert_eq!(
            ambf_root_pairs(n + 1, &joints, 0),
            reference(n + 1, &joints, 0)
        );
    }
}
