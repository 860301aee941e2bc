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

/// Every body's pair list (body index → [(child body, joint index)]) after AMBF's bookkeeping.
fn ambf_child_joint_pairs(adf: &AdfModel) -> Vec<Vec<(usize, usize)>> {
    let nb = adf.bodies.len();
    let mut all: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nb];
    let mut ancestors: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (ji, j) in adf.joints.iter().enumerate() {
        let (p, c) = (j.parent, j.child);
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
    all
}

/// The active joints (AMBF names) of the model's root: the first static body that has joints.
pub fn ambf_active_joints(adf: &AdfModel) -> Vec<String> {
    let root = adf
        .bodies
        .iter()
        .enumerate()
        .find(|(bi, b)| b.is_static() && adf.joints.iter().any(|j| j.parent == *bi))
        .map(|(bi, _)| bi);
    let Some(root) = root else { return Vec::new() };
    ambf_child_joint_pairs(adf)[root]
        .iter()
        .filter(|&&(_, ji)| !adf.joints[ji].passive)
        .map(|&(_, ji)| adf.joints[ji].name.clone())
        .collect()
}
