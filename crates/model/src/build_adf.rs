//! Building the model from a description: the spanning tree, merged fixed joints, loop
//! closures, link inertias, and the consistency checks `inspect` reports.
use crate::model::CoordinateOffsets;
use crate::{BodyFrame, ClosureKind, JointInfo, JointKind, LoopClosure, Model, ModelError};
use ambf_description::{AdfModel, JointType, SourceLoc, Warning};
use ambf_spatial::{Inertia, Mat3, Se3, Vec3};
use std::collections::VecDeque;

/// Options for [`build_model`] (none yet; kept for forward compatibility).
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {}

/// Rotation taking the local z axis onto x: a prismatic joint slides along frame A's x axis
/// in AMBF, and along the link's z axis here.
fn z_to_x() -> Mat3 {
    Mat3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0)
}

/// The fixed rotation that turns an AMBF joint frame into a link frame whose z axis is the
/// joint's motion axis.
fn motion_axis_frame(t: JointType) -> Se3 {
    match t {
        JointType::Prismatic => Se3::from_rotation(z_to_x()),
        _ => Se3::identity(),
    }
}

struct Placement {
    link: usize,
    /// The body's COM frame in its link frame.
    com_in_link: Se3,
}

/// Builds the tree from the static bodies along the file's joints (breadth first, joints in
/// file order, parent → child, p2p joints never as tree edges), and keeps the joints left
/// out as loop closures. This reproduces the tree AMBF's own bookkeeping builds.
pub fn build_model(adf: &AdfModel, _opts: &BuildOptions) -> Result<Model, ModelError> {
    let nb = adf.bodies.len();
    let file_loc = SourceLoc {
        file: adf.path.clone(),
        line: 1,
        column: 1,
    };
    let mut warnings = adf.warnings.clone();

    // --- Connectivity: every jointed component must contain exactly one set of static roots.
    let mut has_joint = vec![false; nb];
    let mut uf = UnionFind::new(nb);
    for j in &adf.joints {
        has_joint[j.parent] = true;
        has_joint[j.child] = true;
        uf.union(j.parent, j.child);
    }
    let roots: Vec<usize> = (0..nb)
        .filter(|&b| adf.bodies[b].is_static() && has_joint[b])
        .collect();
    let Some(&root0) = roots.first() else {
        return Err(ModelError::new(
            &file_loc,
            "",
            "no static body (mass 0) is connected to a joint: the model needs a fixed base (floating bases are not supported yet)",
        ));
    };
    for &r in &roots[1..] {
        if uf.find(r) != uf.find(root0) {
            let (a, b) = (&adf.bodies[root0], &adf.bodies[r]);
            return Err(ModelError::new(
                &b.loc,
                &b.id,
                format!(
                    "two static roots with no path between them: '{}' and '{}' ({}); load one robot per file",
                    a.id, b.id, a.loc
                ),
            ));
        }
    }
    for (bi, b) in adf.bodies.iter().enumerate() {
        if has_joint[bi] && uf.find(bi) != uf.find(root0) {
            return Err(ModelError::new(
                &b.loc,
                &b.id,
                "this body and the bodies jointed to it are not connected to any static body (floating bases are not supported yet)",
            ));
        }
    }

    // --- Spanning tree, breadth first from the static roots.
    let mut place: Vec<Option<Placement>> = (0..nb).map(|_| None).collect();
    for &r in &roots {
        place[r] = Some(Placement {
            link: 0,
            com_in_link: adf.bodies[r].com_pose(),
        });
    }
    let mut used = vec![false; adf.joints.len()];
    let mut parents = vec![0usize];
    let mut kinds = vec![JointKind::Revolute];
    let mut joint_placements = vec![Se3::identity()];
    let mut joints = vec![JointInfo::placeholder("universe")];
    let mut link_names = vec!["world".to_string()];
    let mut lower = Vec::new();
    let mut upper = Vec::new();

    // Each body's joints as parent, in file order (one pass instead of a scan per body).
    let mut by_parent: Vec<Vec<usize>> = vec![Vec::new(); nb];
    for (ji, j) in adf.joints.iter().enumerate() {
        if let Some(v) = by_parent.get_mut(j.parent) {
            v.push(ji);
        }
    }
    let mut queue: VecDeque<usize> = roots.iter().copied().collect();
    while let Some(b) = queue.pop_front() {
        for &ji in &by_parent[b] {
            let j = &adf.joints[ji];
            if j.parent != b
                || j.joint_type == JointType::P2p
                || used[ji]
                || place[j.child].is_some()
            {
                continue;
            }
            used[ji] = true;
            let (parent_link, parent_com) = match &place[b] {
                Some(p) => (p.link, p.com_in_link),
                None => continue,
            };
            let axis = motion_axis_frame(j.joint_type);
            // P2p joints never reach here (filtered above); fixed joints merge.
            let child_place = match JointKind::from_adf(j.joint_type) {
                None => Placement {
                    link: parent_link,
                    com_in_link: parent_com * j.frame_a * j.frame_b.inverse(),
                },
                Some(kind) => {
                    let link = parents.len();
                    parents.push(parent_link);
                    kinds.push(kind);
                    joint_placements.push(parent_com * j.frame_a * axis);
                    joints.push(JointInfo {
                        name: j.name.clone(),
                        id: j.id.clone(),
                        adf_index: ji,
                        adf_type: j.joint_type,
                        parent_body: adf.bodies[j.parent].name.clone(),
                        child_body: adf.bodies[j.child].name.clone(),
                        passive: j.passive,
                        damping: j.damping,
                        max_motor_impulse: j.max_motor_impulse,
                        controller: j.controller,
                    });
                    link_names.push(adf.bodies[j.child].name.clone());
                    let (lo, hi) = j.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                    lower.push(lo);
                    upper.push(hi);
                    Placement {
                        link,
                        com_in_link: (j.frame_b * axis).inverse(),
                    }
                }
            };
            place[j.child] = Some(child_place);
            queue.push_back(j.child);
        }
    }

    // --- Joints left out of the tree: loop closures, or bodies we cannot reach.
    let mut loops = Vec::new();
    for (ji, j) in adf.joints.iter().enumerate() {
        if used[ji] {
            continue;
        }
        let (Some(pp), Some(cp)) = (&place[j.parent], &place[j.child]) else {
            let missing = if place[j.child].is_none() {
                j.child
            } else {
                j.parent
            };
            let body = &adf.bodies[missing];
            let why = if j.joint_type == JointType::P2p {
                format!("is connected to the robot only through the p2p joint '{}'; p2p joints are supported as loop closures only", j.id)
            } else {
                format!(
                    "is reached only against the direction of joint '{}' (from its child to its parent); reversed tree joints are not supported yet",
                    j.id
                )
            };
            return Err(ModelError::new(&body.loc, &body.id, why));
        };
        if pp.link == 0 && cp.link == 0 {
            warnings.push(Warning {
                loc: j.loc.clone(),
                object: j.id.clone(),
                message: "joint between two static bodies: ignored".into(),
            });
            continue;
        }
        let axis = motion_axis_frame(j.joint_type);
        let kind = match j.joint_type {
            JointType::Revolute => ClosureKind::Revolute,
            JointType::Prismatic => ClosureKind::Prismatic,
            JointType::Fixed => ClosureKind::Fixed,
            JointType::P2p => ClosureKind::Point,
        };
        loops.push(LoopClosure {
            name: j.name.clone(),
            id: j.id.clone(),
            adf_index: ji,
            kind,
            parent_link: pp.link,
            child_link: cp.link,
            parent_body: j.parent,
            child_body: j.child,
            frame_a: pp.com_in_link * j.frame_a * axis,
            frame_b: cp.com_in_link * j.frame_b * axis,
            passive: j.passive,
            limits: j.limits,
        });
    }

    // --- Bodies on links, link inertias, gravity.
    let nlinks = parents.len();
    let mut inertias = vec![Inertia::zero(); nlinks];
    let mut bodies = Vec::new();
    let mut unreached_bodies = Vec::new();
    let mut gravity: Option<(Vec3, usize)> = None;
    for (bi, b) in adf.bodies.iter().enumerate() {
        let Some(p) = &place[bi] else {
            unreached_bodies.push(b.name.clone());
            warnings.push(Warning {
                loc: b.loc.clone(),
                object: b.id.clone(),
                message: "no joint reaches this body: left out of the model".into(),
            });
            continue;
        };
        if !b.is_static() {
            inertias[p.link] +=
                Inertia::from_com(b.mass, Vec3::zeros(), b.inertia).transformed(&p.com_in_link);
            match gravity {
                None => gravity = Some((b.gravity, bi)),
                Some((g, first)) if (g - b.gravity).norm() > 1e-12 => {
                    return Err(ModelError::new(
                        &b.loc,
                        &b.id,
                        format!(
                            "gravity {:?} differs from '{}' ({:?}); per-body gravity that differs within one robot is not supported yet",
                            b.gravity.as_slice(),
                            adf.bodies[first].id,
                            g.as_slice()
                        ),
                    ));
                }
                _ => {}
            }
        }
        bodies.push(BodyFrame {
            name: b.name.clone(),
            id: b.id.clone(),
            adf_index: bi,
            link: p.link,
            body_placement: p.com_in_link * b.inertial_offset.inverse(),
            com_placement: p.com_in_link,
            mass: b.mass,
            inertia: b.inertia,
            inertia_source: b.inertia_source,
            com_source: b.com_source,
            damping_linear: b.damping_linear,
            damping_angular: b.damping_angular,
            passive: b.passive,
        });
    }

    let offsets = CoordinateOffsets::of(&kinds);
    let mut model = Model {
        source: adf.path.clone(),
        source_format: crate::SourceFormat::Adf,
        namespace: adf.namespace.clone(),
        nq: offsets.nq,
        nv: offsets.nv,
        parents,
        kinds,
        idx_q: offsets.idx_q,
        idx_v: offsets.idx_v,
        joint_placements,
        inertias,
        joints,
        link_names,
        lower,
        upper,
        gravity: gravity.map(|g| g.0).unwrap_or(Vec3::new(0.0, 0.0, -9.81)),
        bodies,
        loops,
        unreached_bodies,
        ambf_active_joints: crate::active::ambf_active_joints(adf),
        ambf_root: crate::active::ambf_root_name(adf).unwrap_or_default(),
        warnings,
        effort_application: Vec::new(),
    };
    model.effort_application = crate::actuation::ambf_effort_application(&model);
    check_zero_configuration(adf, &mut model);
    Ok(model)
}

/// Link placements at q = 0 by plain composition (no algorithms layer needed here).
pub(crate) fn zero_placements(model: &Model) -> Vec<Se3> {
    let mut o = vec![Se3::identity(); model.parents.len()];
    for i in 1..o.len() {
        o[i] = o[model.parents[i]] * model.joint_placements[i];
    }
    o
}

/// Warn where the file contradicts itself: a body whose `location` is not where its joints put
/// it at q = 0 (the LBR Med's Link1 sits 1 m above its joint), or a loop that is open at q = 0.
fn check_zero_configuration(adf: &AdfModel, model: &mut Model) {
    let o = zero_placements(model);
    for bf in &model.bodies {
        if bf.link == 0 {
            continue;
        }
        let b = &adf.bodies[bf.adf_index];
        let from_joints = o[bf.link] * bf.com_placement;
        let from_file = b.com_pose();
        let dp = (from_joints.trans - from_file.trans).norm();
        let dr = (from_joints.rot - from_file.rot).norm();
        if dp > 1e-3 || dr > 1e-2 {
            model.warnings.push(Warning {
                loc: b.loc.clone(),
                object: b.id.clone(),
                message: format!(
                    "the file's location disagrees with where the joints put this body at q = 0: COM {dp:.4} m away, rotation off by {dr:.4} (Frobenius)"
                ),
            });
        }
    }
    for l in &model.loops {
        let a = o[l.parent_link] * l.frame_a;
        let b = o[l.child_link] * l.frame_b;
        let dp = (a.trans - b.trans).norm();
        if dp > 1e-3 {
            let j = &adf.joints[l.adf_index];
            model.warnings.push(Warning {
                loc: j.loc.clone(),
                object: j.id.clone(),
                message: format!("loop closure is open by {dp:.4} m at q = 0"),
            });
        }
    }
}

struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        Self((0..n).collect())
    }
    fn find(&mut self, mut a: usize) -> usize {
        while self.0[a] != a {
            self.0[a] = self.0[self.0[a]];
            a = self.0[a];
        }
        a
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        self.0[ra] = rb;
    }
}
