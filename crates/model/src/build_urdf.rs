//! Building the model from a URDF robot ([`ambf_description::UrdfRobot`]), fixed base.
//!
//! URDF frames: the joint frame is `parent link frame · origin`, the child link frame is the
//! joint frame, the joint moves about / along `axis` (unit, joint frame). The model's joints
//! move along the z axis of their link frame, so a moving joint's link frame is the URDF joint
//! frame turned by `R_a` with `R_a e_z = axis` and the URDF child link frame sits at `R_aᵀ` in
//! it; the coordinate is unchanged (rotation by q about `axis` = rotation by q about `R_a e_z`).
//! Fixed joints merge the child link into the parent's model link (inertias added). The root
//! link is welded to the world (link 0). Links are numbered depth first from the root, child
//! joints in file order (as Pinocchio's URDF parser does).
use crate::model::CoordinateOffsets;
use crate::{BodyFrame, JointInfo, JointKind, Model, ModelError, SourceFormat};
use ambf_description::{
    load_urdf, load_urdf_str, ComSource, InertiaSource, UrdfJointType, UrdfRobot,
};
use ambf_spatial::{skew, Inertia, Mat3, Se3, Vec3};
use std::path::Path;

/// Options for [`Model::from_urdf`].
#[derive(Clone, Debug, Default)]
pub struct UrdfOptions {
    /// Uniform gravity (m/s², world frame); `None`: (0, 0, −9.81) (URDF has no gravity).
    pub gravity: Option<Vec3>,
}

/// The default gravity of URDF models (m/s²).
const STANDARD_GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.81);

/// The smallest rotation taking `e_z` onto the unit vector `a`:
/// `R = 1 + [v]× + [v]×² / (1 + c)`, `v = e_z × a`, `c = e_z · a` (for `c ≥ 0`). For `c < 0`,
/// `R = R(e_z → −a) · Rx(π)`, which stays well conditioned. Exact for the coordinate axes.
fn z_onto(a: &Vec3) -> Mat3 {
    let minimal = |b: &Vec3| {
        let v = Vec3::z().cross(b);
        let c = b.z;
        let k = skew(&v);
        Mat3::identity() + k + k * k / (1.0 + c)
    };
    if a.z >= 0.0 {
        minimal(a)
    } else {
        minimal(&-a) * Mat3::from_diagonal(&Vec3::new(1.0, -1.0, -1.0))
    }
}

/// Where a URDF link ended up: its model link and its frame in that link frame.
#[derive(Clone, Copy)]
struct Placement {
    link: usize,
    frame_in_link: Se3,
}

impl Model {
    /// Reads a URDF file and builds its fixed-base model (see [`build_from_urdf`]).
    pub fn from_urdf(path: &Path, opts: &UrdfOptions) -> Result<Model, ModelError> {
        let robot = load_urdf(path)?;
        build_from_urdf(&robot, opts)
    }

    /// As [`Model::from_urdf`] from the text of a URDF file; `path` names it in messages.
    pub fn from_urdf_str(
        source: &str,
        path: &Path,
        opts: &UrdfOptions,
    ) -> Result<Model, ModelError> {
        let robot = load_urdf_str(source, path)?;
        build_from_urdf(&robot, opts)
    }
}

/// The fixed-base model of a URDF robot: one model link per revolute, continuous or
/// prismatic joint (continuous: limits ±∞), fixed joints merged, joint and link names as in
/// the file, one body frame per URDF link (its link frame), gravity (0, 0, −9.81) unless
/// overridden.
pub fn build_from_urdf(robot: &UrdfRobot, opts: &UrdfOptions) -> Result<Model, ModelError> {
    let nl = robot.links.len();
    let mut place: Vec<Option<Placement>> = vec![None; nl];
    place[robot.root] = Some(Placement {
        link: 0,
        frame_in_link: Se3::identity(),
    });
    let mut parents = vec![0usize];
    let mut kinds = vec![JointKind::Revolute];
    let mut joint_placements = vec![Se3::identity()];
    let mut joints = vec![JointInfo::placeholder("universe")];
    let mut link_names = vec!["world".to_string()];
    let mut lower = Vec::new();
    let mut upper = Vec::new();

    // Depth first (preorder) from the root, child joints in file order: a joint is numbered
    // when it is popped, and pushes its child link's joints (reversed, so the first pops first).
    let child_joints = |l: usize| {
        let mut v: Vec<usize> = (0..robot.joints.len())
            .filter(|&ji| robot.joints[ji].parent == l)
            .collect();
        v.reverse();
        v
    };
    let mut stack = child_joints(robot.root);
    while let Some(ji) = stack.pop() {
        let j = &robot.joints[ji];
        let Some(p) = place[j.parent] else { continue };
        let joint_frame = p.frame_in_link * j.origin.pose();
        let child = match JointKind::from_urdf(j.joint_type) {
            None => Placement {
                link: p.link,
                frame_in_link: joint_frame,
            },
            Some(kind) => {
                let r_a = z_onto(&j.axis);
                let link = parents.len();
                parents.push(p.link);
                kinds.push(kind);
                joint_placements.push(joint_frame * Se3::from_rotation(r_a));
                joints.push(JointInfo {
                    name: j.name.clone(),
                    id: j.name.clone(),
                    adf_index: ji,
                    adf_type: kind.adf_type(),
                    parent_body: robot.links[j.parent].name.clone(),
                    child_body: robot.links[j.child].name.clone(),
                    passive: false,
                    damping: j.dynamics.map_or(0.0, |d| d.damping),
                    max_motor_impulse: 0.0,
                    controller: None,
                });
                link_names.push(robot.links[j.child].name.clone());
                let (lo, hi) = match (j.joint_type, j.limit) {
                    (UrdfJointType::Continuous, _) | (_, None) => {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    }
                    (_, Some(lim)) => (lim.lower, lim.upper),
                };
                lower.push(lo);
                upper.push(hi);
                Placement {
                    link,
                    frame_in_link: Se3::from_rotation(r_a.transpose()),
                }
            }
        };
        place[j.child] = Some(child);
        stack.extend(child_joints(j.child));
    }

    let nlinks = parents.len();
    let mut inertias = vec![Inertia::zero(); nlinks];
    let mut bodies = Vec::with_capacity(nl);
    for (li, l) in robot.links.iter().enumerate() {
        let Some(p) = place[li] else {
            // check_tree guarantees every link is reached from the root.
            return Err(ModelError::new(
                &l.loc,
                &format!("link {}", l.name),
                "internal error: link not reached from the root",
            ));
        };
        let (mass, inertia, com_in_link, com_source) = match &l.inertial {
            Some(i) => (
                i.mass,
                i.tensor(),
                p.frame_in_link * i.origin.pose(),
                ComSource::Given,
            ),
            None => (0.0, Mat3::zeros(), p.frame_in_link, ComSource::Identity),
        };
        if p.link > 0 {
            inertias[p.link] +=
                Inertia::from_com(mass, Vec3::zeros(), inertia).transformed(&com_in_link);
        }
        bodies.push(BodyFrame {
            name: l.name.clone(),
            id: l.name.clone(),
            adf_index: li,
            link: p.link,
            body_placement: p.frame_in_link,
            com_placement: com_in_link,
            mass,
            inertia,
            inertia_source: if p.link == 0 {
                InertiaSource::Static
            } else {
                InertiaSource::Given
            },
            com_source,
            damping_linear: 0.0,
            damping_angular: 0.0,
            passive: false,
        });
    }

    let offsets = CoordinateOffsets::of(&kinds);
    let active = joints.iter().skip(1).map(|j| j.name.clone()).collect();
    Ok(Model {
        source: robot.path.clone(),
        source_format: SourceFormat::Urdf,
        namespace: String::new(),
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
        gravity: opts.gravity.unwrap_or(STANDARD_GRAVITY),
        bodies,
        loops: Vec::new(),
        unreached_bodies: Vec::new(),
        ambf_active_joints: active,
        // A URDF robot is no AMBF object.
        ambf_root: String::new(),
        warnings: robot.warnings.clone(),
        effort_application: vec![crate::EffortApplication::Generalized; offsets.nv],
    })
}
