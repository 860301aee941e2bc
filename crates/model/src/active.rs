//! AMBF's active-joint order: the joints a root body publishes in its `RigidBodyState` and
//! accepts in `joint_cmds`, in that order (docs/adf.md §6, docs/stepping.md §7).
//!
//! AMBF 2.0 (`afRigidBody::addChildBodyJointPair` / `updateUpwardHeirarchyForAddition`)
//! processes the joints in the order of the file's `joints` list. Every body keeps the list of
//! (child body, joint) pairs below it and the list of its ancestors. Adding joint P→C appends,
//! to P and to each of P's ancestors, first C's own pairs and then (C, joint), skipping any
//! pair whose child body the list already holds (the first route to a body wins); then C and
//! everything below it learn P and P's ancestors as ancestors. The active list is that list
//! without the passive joints.
use ambf_description::AdfModel;

/// The root's (child body, joint index) list after AMBF's bookkeeping of `joints` (parent,
/// child body pairs, in the file's order) over `nb` bodies.
///
/// Only the lists that are read again are kept: the root's, and those of bodies that are
/// the child of a joint still to come (a list is read when its body is attached); ancestor
/// sets are kept, with only such bodies in them, for bodies that are the parent of a joint
/// still to come. A body leaves both roles for good, so what is dropped is never needed, and
/// a chain of n bodies takes O(n) memory and time instead of AMBF's O(n²) lists.
pub fn ambf_root_pairs(nb: usize, joints: &[(usize, usize)], root: usize) -> Vec<(usize, usize)> {
    use std::collections::HashSet;
    let (mut last_child, mut last_parent) = (vec![None; nb], vec![None; nb]);
    for (ji, &(p, c)) in joints.iter().enumerate() {
        if p != c && p < nb && c < nb {
            last_child[c] = Some(ji);
            last_parent[p] = Some(ji);
        }
    }
    // A list with its set of children (the first route to a body wins).
    type List = (Vec<(usize, usize)>, HashSet<usize>);
    let mut lists: Vec<Option<List>> = (0..nb)
        .map(|b| (b == root || last_child[b].is_some()).then(|| (Vec::new(), HashSet::new())))
        .collect();
    let mut ancestors: Vec<HashSet<usize>> = vec![HashSet::new(); nb];
    for (ji, &(p, c)) in joints.iter().enumerate() {
        if p == c || p >= nb || c >= nb {
            continue;
        }
        let candidates: Vec<(usize, usize)> = match &lists[c] {
            Some((l, _)) => l.iter().copied().chain([(c, ji)]).collect(),
            None => vec![(c, ji)],
        };
        let mut up: Vec<usize> = ancestors[p].iter().copied().collect();
        up.push(p);
        for &a in &up {
            if let Some((l, set)) = &mut lists[a] {
                for &(child, joint) in &candidates {
                    if set.insert(child) {
                        l.push((child, joint));
                    }
                }
            }
        }
        // Below c: its list's children (as they are now) and c itself.
        let mut down: Vec<usize> = match &lists[c] {
            Some((l, _)) => l.iter().map(|&(x, _)| x).collect(),
            None => Vec::new(),
        };
        down.push(c);
        // c's list is read only when c is attached: after its last attachment it is dropped.
        if c != root && last_child[c] == Some(ji) {
            lists[c] = None;
        }
        let keeps = |b: usize| b == root || last_child[b].is_some_and(|k| k > ji);
        for d in &down {
            if last_parent[*d].is_some_and(|k| k > ji) {
                for &q in &up {
                    if keeps(q) {
                        ancestors[*d].insert(q);
                    }
                }
            }
        }
        for b in [p, c] {
            if last_parent[b].is_some_and(|k| k <= ji) {
                ancestors[b] = HashSet::new();
            }
        }
        ancestors[p].retain(|&q| keeps(q));
    }
    lists[root].take().map(|(l, _)| l).unwrap_or_default()
}

/// The model's root as AMBF finds it: the first static body that has joints (its index).
fn ambf_root(adf: &AdfModel) -> Option<usize> {
    let mut has_children = vec![false; adf.bodies.len()];
    for j in &adf.joints {
        if let Some(h) = has_children.get_mut(j.parent) {
            *h = true;
        }
    }
    adf.bodies
        .iter()
        .enumerate()
        .find(|(bi, b)| b.is_static() && has_children[*bi])
        .map(|(bi, _)| bi)
}

/// The AMBF name of the model's root body (the body whose `State` topic reports the joints),
/// if the model has one.
pub fn ambf_root_name(adf: &AdfModel) -> Option<String> {
    ambf_root(adf).map(|bi| adf.bodies[bi].name.clone())
}

/// The active joints (AMBF names) of the model's root: the first static body that has joints.
pub fn ambf_active_joints(adf: &AdfModel) -> Vec<String> {
    let Some(root) = ambf_root(adf) else {
        return Vec::new();
    };
    let joints: Vec<(usize, usize)> = adf.joints.iter().map(|j| (j.parent, j.child)).collect();
    ambf_root_pairs(adf.bodies.len(), &joints, root)
        .iter()
        .filter(|&&(_, ji)| !adf.joints[ji].passive)
        .map(|&(_, ji)| adf.joints[ji].name.clone())
        .collect()
}
