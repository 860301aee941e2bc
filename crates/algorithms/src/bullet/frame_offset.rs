//! What Bullet's hinge and slider share in their frame-offset formulation
//! (`m_useOffsetForConstraintFrame`, Bullet's default): the joint frames in the world, the
//! bodies' weights `f_A = m_B⁻¹/(m_A⁻¹ + m_B⁻¹)`, `f_B = 1 − f_A`, and the lever arms at which
//! the linear rows act — each body's offset to the axis, with the part along the axis shared
//! out by the weights, and `p`, the weighted direction from the axis to the two COMs.
use super::body::RigidBody;
use ambf_spatial::{Mat3, Se3, Vec3};

/// A joint frame (given in a body's COM frame) in the world: its axes and origin.
pub(crate) fn world_frame(body: &RigidBody, frame: &Se3) -> (Mat3, Vec3) {
    (body.rot * frame.rot, body.pos + body.rot * frame.trans)
}

/// The two bodies' weights, and whether one of them is static.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Weights {
    pub a: f64,
    pub b: f64,
    pub has_static: bool,
}

impl Weights {
    pub fn of(a: &RigidBody, b: &RigidBody) -> Self {
        let (mi_a, mi_b) = (a.inv_mass, b.inv_mass);
        let mi_s = mi_a + mi_b;
        let wa = if mi_s > 0.0 { mi_b / mi_s } else { 0.5 };
        Weights {
            a: wa,
            b: 1.0 - wa,
            has_static: mi_a < f64::EPSILON || mi_b < f64::EPSILON,
        }
    }
}

/// The lever arms of the linear rows and the two directions across the axis.
pub(crate) struct LeverArms {
    pub rel_a: Vec3,
    pub rel_b: Vec3,
    /// The weighted direction from the axis to the COMs (`fallback` when they lie on it).
    pub p: Vec3,
    /// `axis × p`.
    pub q: Vec3,
}

/// The lever arms for frame origins `oa`, `ob` on bodies `a`, `b` about the unit `axis`; the
/// slider's position less its overshoot, `slide`, moves A's share along the axis (0 for a
/// hinge).
#[allow(clippy::too_many_arguments)]
pub(crate) fn lever_arms(
    a: &RigidBody,
    b: &RigidBody,
    oa: &Vec3,
    ob: &Vec3,
    axis: &Vec3,
    w: &Weights,
    slide: f64,
    fallback: Vec3,
) -> LeverArms {
    let rel_b = ob - b.pos;
    let proj_b = axis * rel_b.dot(axis);
    let ortho_b = rel_b - proj_b;
    let rel_a = oa - a.pos;
    let proj_a = axis * rel_a.dot(axis);
    let ortho_a = rel_a - proj_a;
    let total = proj_a + axis * slide - proj_b;
    let mut p = ortho_b * w.a + ortho_a * w.b;
    let len2 = p.norm_squared();
    if len2 > f64::EPSILON {
        p /= len2.sqrt();
    } else {
        p = fallback;
    }
    LeverArms {
        rel_a: ortho_a + total * w.a,
        rel_b: ortho_b - total * w.b,
        p,
        q: axis.cross(&p),
    }
}
