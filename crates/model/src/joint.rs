//! Tree joints: what a joint type means, in one place (`spatial_v2`'s `jcalc`).
//!
//! For each [`JointKind`]: its joint transform `X_J(q)` composed with the tree transform
//! (`x_tree · X_J(q)`), its motion subspace S (Featherstone 2008, §4.2; a column of `[v; ω]`),
//! the joint's velocity `S q̇`, the velocity-product term `v × S`, the world axis `oS = oX S`,
//! the force projection `Sᵀ f`, its numbers of position and velocity coordinates, and the
//! names the exporters write. Every algorithm, the simulator, the builders and the bindings
//! ask the joint through these methods; a new joint type is added here (and in the
//! exporters).
//!
//! Both 1-DOF joints move along the local z axis of the child link frame (the model chooses
//! link frames so that this holds): a revolute joint rotates about it, `S = (0, e_z)`; a
//! prismatic joint translates along it, `S = (e_z, 0)`.
use ambf_description::{JointType, Pid, UrdfJointType};
use ambf_spatial::{Force, Motion, PaddedForce, PaddedMotion, PaddedSe3, Se3, Vec3};

/// The motion of a tree joint, always along the z axis of the child link frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about z: motion subspace S = (0, e_z).
    Revolute,
    /// Translation along z: motion subspace S = (e_z, 0).
    Prismatic,
}

impl JointKind {
    /// The tree joint an ADF joint type becomes (`None`: fixed joints merge their child into
    /// the parent link, p2p joints only close loops).
    pub const fn from_adf(t: JointType) -> Option<Self> {
        match t {
            JointType::Revolute => Some(Self::Revolute),
            JointType::Prismatic => Some(Self::Prismatic),
            JointType::Fixed | JointType::P2p => None,
        }
    }

    /// The ADF joint type of this joint (recorded for models built from other files).
    pub const fn adf_type(self) -> JointType {
        match self {
            Self::Revolute => JointType::Revolute,
            Self::Prismatic => JointType::Prismatic,
        }
    }

    /// The tree joint a URDF joint type becomes (`None`: fixed joints merge).
    pub const fn from_urdf(t: UrdfJointType) -> Option<Self> {
        match t {
            UrdfJointType::Revolute | UrdfJointType::Continuous => Some(Self::Revolute),
            UrdfJointType::Prismatic => Some(Self::Prismatic),
            UrdfJointType::Fixed => None,
        }
    }

    /// Number of position coordinates (entries of q) of the joint.
    #[inline(always)]
    pub const fn nq(self) -> usize {
        match self {
            Self::Revolute | Self::Prismatic => 1,
        }
    }

    /// Number of velocity coordinates (entries of q̇, q̈, τ) of the joint.
    #[inline(always)]
    pub const fn nv(self) -> usize {
        match self {
            Self::Revolute | Self::Prismatic => 1,
        }
    }

    /// Whether `X_J(q)` needs sin q and cos q (the algorithms compute them for all joints in
    /// one batch and pass them to [`Self::joint_placement_at`]).
    #[inline(always)]
    pub const fn uses_sin_cos(self) -> bool {
        match self {
            Self::Revolute => true,
            Self::Prismatic => false,
        }
    }

    /// `x_tree · X_J(q)`: `x_tree · Rz(q)` (revolute) or `x_tree · Tz(q)` (prismatic).
    #[inline(always)]
    pub fn joint_placement(self, x_tree: &Se3, q: f64) -> Se3 {
        match self {
            Self::Revolute => {
                let (s, c) = q.sin_cos();
                x_tree.mul_rot_z(s, c)
            }
            Self::Prismatic => x_tree.mul_trans_z(q),
        }
    }

    /// [`Self::joint_placement`] for the joint whose coordinates start at `q[k]`, given the
    /// sines and cosines of all of q (`sin_q[k] = sin q[k]`, as the algorithms batch them):
    /// the joint reads only what it needs (see [`Self::uses_sin_cos`]).
    #[inline(always)]
    pub fn joint_placement_at(
        self,
        x_tree: &Se3,
        q: &[f64],
        sin_q: &[f64],
        cos_q: &[f64],
        k: usize,
    ) -> Se3 {
        match self {
            Self::Revolute => x_tree.mul_rot_z(sin_q[k], cos_q[k]),
            Self::Prismatic => x_tree.mul_trans_z(q[k]),
        }
    }

    /// [`Self::joint_placement_at`] in the padded layout.
    #[inline(always)]
    pub fn joint_placement_padded_at(
        self,
        x_tree: &PaddedSe3,
        q: &[f64],
        sin_q: &[f64],
        cos_q: &[f64],
        k: usize,
    ) -> PaddedSe3 {
        match self {
            Self::Revolute => x_tree.mul_rot_z(sin_q[k], cos_q[k]),
            Self::Prismatic => x_tree.mul_trans_z(q[k]),
        }
    }

    /// The index of the joint axis in a `[v; ω]` 6-vector: S is that unit column, so
    /// `Sᵀ x = x[k]` and `I S` is column k of I.
    #[inline(always)]
    pub const fn axis_index(self) -> usize {
        match self {
            Self::Revolute => 5,
            Self::Prismatic => 2,
        }
    }

    /// The motion subspace S (link coordinates).
    #[inline(always)]
    pub fn motion_subspace(self) -> Motion {
        self.joint_motion(1.0)
    }

    /// [`Self::motion_subspace`] in the padded layout.
    #[inline(always)]
    pub fn motion_subspace_padded(self) -> PaddedMotion {
        self.plus_joint_motion_padded(PaddedMotion::default(), 1.0)
    }

    /// The joint velocity `S q̇`.
    #[inline(always)]
    pub fn joint_motion(self, qd: f64) -> Motion {
        match self {
            Self::Revolute => Motion::new(Vec3::zeros(), Vec3::new(0.0, 0.0, qd)),
            Self::Prismatic => Motion::new(Vec3::new(0.0, 0.0, qd), Vec3::zeros()),
        }
    }

    /// `m + S q̇`.
    #[inline(always)]
    pub fn plus_joint_motion(self, mut m: Motion, qd: f64) -> Motion {
        match self {
            Self::Revolute => m.ang.z += qd,
            Self::Prismatic => m.lin.z += qd,
        }
        m
    }

    /// [`Self::plus_joint_motion`] in the padded layout.
    #[inline(always)]
    pub fn plus_joint_motion_padded(self, mut m: PaddedMotion, qd: f64) -> PaddedMotion {
        match self {
            Self::Revolute => m.ang[2] += qd,
            Self::Prismatic => m.lin[2] += qd,
        }
        m
    }

    /// `v × S` for a velocity v in link coordinates: times q̇, the velocity-product
    /// acceleration `c = v × S q̇` of RNEA and ABA (S constant in link coordinates).
    #[inline(always)]
    pub fn cross_joint_axis(self, v: &Motion) -> Motion {
        match self {
            Self::Revolute => v.cross_rot_z(),
            Self::Prismatic => v.cross_trans_z(),
        }
    }

    /// [`Self::cross_joint_axis`] in the padded layout.
    #[inline(always)]
    pub fn cross_joint_axis_padded(self, v: &PaddedMotion) -> PaddedMotion {
        match self {
            Self::Revolute => v.cross_rot_z(),
            Self::Prismatic => v.cross_trans_z(),
        }
    }

    /// The world axis `oS = oX S` from the joint's link placement `o` (its z axis
    /// `z = oR e_z` through `t = o.trans`): `(t × z, z)` (revolute) or `(z, 0)` (prismatic).
    #[inline(always)]
    pub fn world_axis(self, o: &Se3) -> Motion {
        let z = o.rot.column(2).into_owned();
        match self {
            Self::Revolute => Motion::new(o.trans.cross(&z), z),
            Self::Prismatic => Motion::new(z, Vec3::zeros()),
        }
    }

    /// [`Self::world_axis`] in the padded layout.
    #[inline(always)]
    pub fn world_axis_padded(self, o: &PaddedSe3) -> PaddedMotion {
        match self {
            Self::Revolute => o.rot_z_axis(),
            Self::Prismatic => o.trans_z_axis(),
        }
    }

    /// The world axis as the velocity of the world point `p` per unit joint rate (a column
    /// of a Jacobian at p): `(z × (p − t), z)` (revolute) or `(z, 0)` (prismatic), the
    /// [`Self::world_axis`] moved from the world origin to p.
    #[inline(always)]
    pub fn world_axis_at(self, o: &Se3, p: &Vec3) -> Motion {
        let z = Vec3::new(o.rot[(0, 2)], o.rot[(1, 2)], o.rot[(2, 2)]);
        match self {
            Self::Revolute => Motion::new(z.cross(&(p - o.trans)), z),
            Self::Prismatic => Motion::new(z, Vec3::zeros()),
        }
    }

    /// The joint force `Sᵀ f` of a force f in link coordinates.
    #[inline(always)]
    pub fn joint_force(self, f: &Force) -> f64 {
        match self {
            Self::Revolute => f.ang.z,
            Self::Prismatic => f.lin.z,
        }
    }

    /// [`Self::joint_force`] in the padded layout.
    #[inline(always)]
    pub fn joint_force_padded(self, f: &PaddedForce) -> f64 {
        match self {
            Self::Revolute => f.ang[2],
            Self::Prismatic => f.lin[2],
        }
    }

    /// The display name (`revolute`, `prismatic`), as the bindings and the summary print it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Prismatic => "prismatic",
        }
    }

    /// The URDF joint type: `revolute` with finite limits, else `continuous`; `prismatic`.
    pub const fn urdf_type(self, limited: bool) -> &'static str {
        match (self, limited) {
            (Self::Revolute, true) => "revolute",
            (Self::Revolute, false) => "continuous",
            (Self::Prismatic, _) => "prismatic",
        }
    }

    /// The MJCF joint type (`hinge`, `slide`).
    pub const fn mjcf_type(self) -> &'static str {
        match self {
            Self::Revolute => "hinge",
            Self::Prismatic => "slide",
        }
    }
}

/// What the model keeps of an ADF joint that became a tree joint.
#[derive(Clone, Debug)]
pub struct JointInfo {
    /// AMBF's joint name (spaces removed).
    pub name: String,
    /// The YAML identifier.
    pub id: String,
    /// Index into the description's joint list.
    pub adf_index: usize,
    /// The joint's type in the file.
    pub adf_type: JointType,
    /// AMBF name of the parent body.
    pub parent_body: String,
    /// AMBF name of the child body.
    pub child_body: String,
    /// ADF `passive` (communication only).
    pub passive: bool,
    /// The file's joint `damping` (not applied by AMBF 2.0; kept for display).
    pub damping: f64,
    /// The file's `max motor impulse` (kept, unused).
    pub max_motor_impulse: f64,
    /// The file's `controller {P, I, D}` block (kept, unused).
    pub controller: Option<Pid>,
}

impl JointInfo {
    /// A joint record with only a name (for the world entry and programmatic models).
    pub fn placeholder(name: &str) -> Self {
        Self {
            name: name.to_string(),
            id: name.to_string(),
            adf_index: usize::MAX,
            adf_type: JointType::Revolute,
            parent_body: String::new(),
            child_body: String::new(),
            passive: true,
            damping: 0.0,
            max_motor_impulse: 0.0,
            controller: None,
        }
    }
}

#[cfg(test)]
mod tests {
    //! Each method against its definition, computed another way: S from the derivative of
    //! the joint transform, the products from the general spatial operations.
    use super::*;
    use ambf_spatial::{axis_angle, Mat3};

    const KINDS: [JointKind; 2] = [JointKind::Revolute, JointKind::Prismatic];

    /// A few deterministic, irregular samples in [−1, 1).
    fn samples(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect()
    }

    fn vec3(x: &[f64]) -> Vec3 {
        Vec3::new(x[0], x[1], x[2])
    }

    fn placement(x: &[f64]) -> Se3 {
        Se3::new(axis_angle(&vec3(x), 3.0 * x[3]), vec3(&x[4..]))
    }

    fn close(a: &Motion, b: &Motion, tol: f64) -> bool {
        (a.to_vec6() - b.to_vec6()).amax() <= tol
    }

    #[test]
    fn motion_subspace_is_the_derivative_of_the_joint_transform() {
        // S = X_J(q)⁻¹ dX_J/dq (the joint's twist per unit rate in link coordinates), from
        // central differences of the transform, whatever x_tree.
        let h = 1e-6;
        for kind in KINDS {
            for k in 0..5 {
                let x = samples(8, 10 + k);
                let (x_tree, q) = (placement(&x), 2.0 * x[7]);
                let base = kind.joint_placement(&x_tree, q);
                let rel = |d: f64| base.inv_mul(&kind.joint_placement(&x_tree, q + d));
                let (p, m) = (rel(h), rel(-h));
                let dr: Mat3 = (p.rot - m.rot) / (2.0 * h);
                let s = Motion::new(
                    (p.trans - m.trans) / (2.0 * h),
                    Vec3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]),
                );
                assert!(close(&s, &kind.motion_subspace(), 1e-8), "{kind:?}: {s:?}");
                let e = kind.motion_subspace().to_vec6();
                assert_eq!(e.iamax(), kind.axis_index(), "{kind:?}");
                assert_eq!(e.norm(), 1.0, "{kind:?}");
                let padded = Motion::from(&kind.motion_subspace_padded());
                assert_eq!(padded, kind.motion_subspace(), "{kind:?}");
            }
        }
    }

    #[test]
    fn placements_from_q_and_from_its_sine_and_cosine_agree() {
        for kind in KINDS {
            for k in 0..5 {
                let x = samples(8, 20 + k);
                let (x_tree, q) = (placement(&x), 3.0 * x[7]);
                let from_q = kind.joint_placement(&x_tree, q);
                // At offset 1 of a configuration; a joint that does not use sin/cos must not
                // read them, and none reads the other entries.
                let (s, c) = if kind.uses_sin_cos() {
                    q.sin_cos()
                } else {
                    (f64::NAN, f64::NAN)
                };
                let (qs, ss, cs) = ([f64::NAN, q], [f64::NAN, s], [f64::NAN, c]);
                let from_sc = kind.joint_placement_at(&x_tree, &qs, &ss, &cs, 1);
                let x_padded = PaddedSe3::from(&x_tree);
                let padded =
                    Se3::from(&kind.joint_placement_padded_at(&x_padded, &qs, &ss, &cs, 1));
                for other in [from_sc, padded] {
                    assert!((other.rot - from_q.rot).amax() < 1e-15, "{kind:?}");
                    assert!((other.trans - from_q.trans).amax() < 1e-15, "{kind:?}");
                }
            }
        }
    }

    #[test]
    fn axis_products_match_the_general_spatial_operations() {
        for kind in KINDS {
            let s = kind.motion_subspace();
            for k in 0..5 {
                let x = samples(20, 30 + k);
                let v = Motion::new(vec3(&x[0..]), vec3(&x[3..]));
                let f = Force::new(vec3(&x[6..]), vec3(&x[9..]));
                let o = placement(&x[12..]);
                let (qd, p) = (x[19], vec3(&x[16..]));
                let tol = 1e-15;
                assert!(close(&kind.joint_motion(qd), &(s * qd), tol));
                assert!(close(&kind.plus_joint_motion(v, qd), &(v + s * qd), tol));
                let padded = kind.plus_joint_motion_padded(PaddedMotion::from(&v), qd);
                assert!(close(&Motion::from(&padded), &(v + s * qd), tol));
                assert!(close(&kind.cross_joint_axis(&v), &v.cross(&s), tol));
                let padded = kind.cross_joint_axis_padded(&PaddedMotion::from(&v));
                assert!(close(&Motion::from(&padded), &v.cross(&s), tol));
                let os = o.act_motion(&s);
                assert!(close(&kind.world_axis(&o), &os, 1e-14), "{kind:?}");
                let padded = kind.world_axis_padded(&PaddedSe3::from(&o));
                assert!(close(&Motion::from(&padded), &os, 1e-14), "{kind:?}");
                // The velocity of the world point p: v(p) = v(0) + ω × p.
                let at_p = Motion::new(os.lin + os.ang.cross(&p), os.ang);
                assert!(close(&kind.world_axis_at(&o, &p), &at_p, 1e-14), "{kind:?}");
                assert!((kind.joint_force(&f) - s.dot(&f)).abs() <= tol);
                let padded = kind.joint_force_padded(&PaddedForce::from(&f));
                assert!((padded - s.dot(&f)).abs() <= tol);
            }
        }
    }

    #[test]
    fn file_types_map_both_ways() {
        for kind in KINDS {
            assert_eq!(JointKind::from_adf(kind.adf_type()), Some(kind));
        }
        assert_eq!(JointKind::from_adf(JointType::Fixed), None);
        assert_eq!(JointKind::from_adf(JointType::P2p), None);
        assert_eq!(
            JointKind::from_urdf(UrdfJointType::Continuous),
            Some(JointKind::Revolute)
        );
        assert_eq!(JointKind::from_urdf(UrdfJointType::Fixed), None);
    }
}
