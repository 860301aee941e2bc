//! Inertia from collision meshes: AMBF's AABB-box estimate (docs/adf.md §3.5), the vertex-mean
//! inertial offset, and an exact volume integration for [`crate::InertiaMode::Mesh`].
use crate::types::CollisionMeshType;
use ambf_spatial::{Mat3, Vec3};

/// Bullet's default convex margin, baked into a `btConvexHullShape`'s cached AABB.
pub const CONVEX_DISTANCE_MARGIN: f64 = 0.04;

/// Axis-aligned bounds of a point set: `(min, max)`; `None` if empty.
pub fn aabb(points: &[Vec3]) -> Option<(Vec3, Vec3)> {
    let first = points.first()?;
    Some(
        points
            .iter()
            .fold((*first, *first), |(lo, hi), p| (lo.inf(p), hi.sup(p))),
    )
}

/// AMBF's estimate: `btCompoundShape::calculateLocalInertia`, the inertia of a solid box of the
/// compound's AABB in the COM frame. The child (mesh) AABB is the vertex AABB of the scaled mesh
/// in the body frame, grown by the margin on every side — for a GImpact mesh (`CONCAVE_MESH`,
/// the default) then as its quantised BVH reports it ([`gimpact_bound`]), for CONVEX_HULL
/// grown by 0.04 m more (Bullet's cached hull AABB uses its default margin) — then transformed
/// by the child transform `T_ib⁻¹` (Bullet's `appy_transform`: the AABB of the rotated box).
/// Returns the principal moments (ix, iy, iz) along the COM-frame axes.
pub fn ambf_box_inertia(
    body_frame_vertices: &[Vec3],
    r_ib: &Mat3,
    mass: f64,
    margin: f64,
    mesh_type: CollisionMeshType,
) -> Vec3 {
    let (lo, hi) = aabb(body_frame_vertices).unwrap_or_default();
    let grow = Vec3::repeat(margin);
    let (lo, hi) = match mesh_type {
        CollisionMeshType::ConcaveMesh => gimpact_bound(lo - grow, hi + grow),
        CollisionMeshType::ConvexHull => {
            let g = Vec3::repeat(margin + CONVEX_DISTANCE_MARGIN);
            (lo - g, hi + g)
        }
        _ => (lo - grow, hi + grow),
    };
    let half = (hi - lo) * 0.5;
    let half_com = r_ib.transpose().abs() * half;
    box_inertia(mass, &(half_com * 2.0))
}

/// The bound a GImpact mesh reports for the triangle boxes' union `(lo, hi)`: the root of its
/// quantised BVH (`btGImpactQuantizedBvh`), whose corners are stored as 16-bit integers on a
/// grid over the bound grown by 1 m on every side (`bt_calc_quantization_parameters`,
/// `bt_quantize_clamp`: 65535 steps, rounded to the nearest), so each face moves by up to half
/// a step, ≈ (extent + 2 m)/131070 — 1.5e-5 m on a 1 cm link, 0.5 % of its inertia.
pub fn gimpact_bound(lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
    const QUANTIZATION_MARGIN: f64 = 1.0;
    let g_lo = lo - Vec3::repeat(QUANTIZATION_MARGIN);
    let g_hi = hi + Vec3::repeat(QUANTIZATION_MARGIN);
    let q = (g_hi - g_lo).map(|size| 65535.0 / size);
    let round_trip = |p: Vec3| {
        Vec3::from_fn(|i, _| {
            let v = (p[i].clamp(g_lo[i], g_hi[i]) - g_lo[i]) * q[i];
            let stored = (v + 0.5) as u16;
            f64::from(stored) / q[i] + g_lo[i]
        })
    };
    (round_trip(lo), round_trip(hi))
}

/// Principal moments of a solid box with edge lengths `l`.
pub fn box_inertia(mass: f64, l: &Vec3) -> Vec3 {
    let (x2, y2, z2) = (l.x * l.x, l.y * l.y, l.z * l.z);
    Vec3::new(y2 + z2, x2 + z2, x2 + y2) * (mass / 12.0)
}

/// AMBF's estimated inertial offset: the plain mean of the (de-duplicated) vertices.
pub fn vertex_mean(vertices: &[Vec3]) -> Option<Vec3> {
    if vertices.is_empty() {
        return None;
    }
    // `afInertialObject::computeInertialOffset` uses a running mean; do the same, bit for bit.
    let mut mean = Vec3::zeros();
    for (i, v) in vertices.iter().enumerate() {
        let idx = i as f64;
        mean = mean * (idx / (idx + 1.0)) + v * (1.0 / (idx + 1.0));
    }
    Some(mean)
}

/// Mass properties of a closed triangle mesh at unit density.
#[derive(Clone, Debug)]
pub struct VolumeProps {
    /// Enclosed volume (m³ for a mesh in metres).
    pub volume: f64,
    /// The centroid (the COM at uniform density), in the mesh axes.
    pub centroid: Vec3,
    /// The inertia tensor about the centroid (mesh axes) at unit density.
    pub inertia_about_centroid: Mat3,
}

/// Why the mesh volume cannot be integrated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum VolumeError {
    /// No triangles, an edge not matched by an opposite one ([`is_closed`] is false), or a
    /// triangle indexing a missing vertex.
    #[error("the mesh is not closed")]
    NotClosed,
    /// The enclosed volume is not finite or at most 1e-9 of the bounding box's largest side
    /// cubed (or there are no vertices).
    #[error("the mesh encloses (almost) no volume")]
    ZeroVolume,
}

/// `true` if every edge a→b is matched by as many edges b→a (a closed, consistently oriented
/// surface, which is what the divergence theorem needs).
pub fn is_closed(triangles: &[[usize; 3]]) -> bool {
    use std::collections::HashMap;
    let mut balance: HashMap<(usize, usize), i64> = HashMap::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if a == b {
                continue;
            }
            let (key, s) = if a < b { ((a, b), 1) } else { ((b, a), -1) };
            *balance.entry(key).or_insert(0) += s;
        }
    }
    balance.values().all(|&v| v == 0)
}

fn subexpressions(w0: f64, w1: f64, w2: f64) -> (f64, f64, f64, f64, f64, f64) {
    let temp0 = w0 + w1;
    let f1 = temp0 + w2;
    let temp1 = w0 * w0;
    let temp2 = temp1 + w1 * temp0;
    let f2 = temp2 + w2 * f1;
    let f3 = w0 * temp1 + w1 * temp2 + w2 * f2;
    let g0 = f2 + w0 * (f1 + w0);
    let g1 = f2 + w1 * (f1 + w1);
    let g2 = f2 + w2 * (f1 + w2);
    (f1, f2, f3, g0, g1, g2)
}

/// Volume integration of a closed triangle mesh (divergence theorem; D. Eberly, "Polyhedral
/// Mass Properties (Revisited)", 2009). Inward-facing meshes are handled (negative volume is
/// flipped). Integrals are taken about the AABB centre for accuracy.
pub fn volume_properties(
    vertices: &[Vec3],
    triangles: &[[usize; 3]],
) -> Result<VolumeProps, VolumeError> {
    if triangles.is_empty() || !is_closed(triangles) {
        return Err(VolumeError::NotClosed);
    }
    let (lo, hi) = aabb(vertices).ok_or(VolumeError::ZeroVolume)?;
    let origin = (lo + hi) * 0.5;
    let size = (hi - lo).max();
    let mut s = [0.0f64; 10];
    for t in triangles {
        let (Some(a), Some(b), Some(c)) =
            (vertices.get(t[0]), vertices.get(t[1]), vertices.get(t[2]))
        else {
            return Err(VolumeError::NotClosed);
        };
        let (p0, p1, p2) = (a - origin, b - origin, c - origin);
        let d = (p1 - p0).cross(&(p2 - p0));
        let (f1x, f2x, f3x, g0x, g1x, g2x) = subexpressions(p0.x, p1.x, p2.x);
        let (_, f2y, f3y, g0y, g1y, g2y) = subexpressions(p0.y, p1.y, p2.y);
        let (_, f2z, f3z, g0z, g1z, g2z) = subexpressions(p0.z, p1.z, p2.z);
        s[0] += d.x * f1x;
        s[1] += d.x * f2x;
        s[2] += d.y * f2y;
        s[3] += d.z * f2z;
        s[4] += d.x * f3x;
        s[5] += d.y * f3y;
        s[6] += d.z * f3z;
        s[7] += d.x * (p0.y * g0x + p1.y * g1x + p2.y * g2x);
        s[8] += d.y * (p0.z * g0y + p1.z * g1y + p2.z * g2y);
        s[9] += d.z * (p0.x * g0z + p1.x * g1z + p2.x * g2z);
    }
    let mult = [
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 24.0,
        1.0 / 24.0,
        1.0 / 60.0,
        1.0 / 60.0,
        1.0 / 60.0,
        1.0 / 120.0,
        1.0 / 120.0,
        1.0 / 120.0,
    ];
    for (v, m) in s.iter_mut().zip(mult) {
        *v *= m;
    }
    if s[0] < 0.0 {
        s.iter_mut().for_each(|v| *v = -*v);
    }
    let vol = s[0];
    if vol.is_nan() || vol <= 1e-9 * size * size * size || !vol.is_finite() {
        return Err(VolumeError::ZeroVolume);
    }
    let cm = Vec3::new(s[1], s[2], s[3]) / vol;
    let ixx = s[5] + s[6] - vol * (cm.y * cm.y + cm.z * cm.z);
    let iyy = s[4] + s[6] - vol * (cm.z * cm.z + cm.x * cm.x);
    let izz = s[4] + s[5] - vol * (cm.x * cm.x + cm.y * cm.y);
    let ixy = -(s[7] - vol * cm.x * cm.y);
    let iyz = -(s[8] - vol * cm.y * cm.z);
    let ixz = -(s[9] - vol * cm.z * cm.x);
    Ok(VolumeProps {
        volume: vol,
        centroid: cm + origin,
        inertia_about_centroid: Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
    })
}

/// Parallel-axis theorem: the inertia about a point displaced by `d` from the COM.
pub fn shift_inertia(i_com: &Mat3, mass: f64, d: &Vec3) -> Mat3 {
    i_com + (Mat3::identity() * d.norm_squared() - d * d.transpose()) * mass
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A box [0,a]×[0,b]×[0,c] + offset as 8 vertices and 12 outward triangles.
    pub(crate) fn box_mesh(a: f64, b: f64, c: f64, off: Vec3) -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let v: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 != 0 { a } else { 0.0 },
                    if i & 2 != 0 { b } else { 0.0 },
                    if i & 4 != 0 { c } else { 0.0 },
                ) + off
            })
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        (v, t)
    }

    #[test]
    fn box_volume_integration_is_analytic() {
        let (a, b, c) = (0.3, 0.5, 0.7);
        let (v, t) = box_mesh(a, b, c, Vec3::new(1.0, -2.0, 3.0));
        let p = volume_properties(&v, &t).unwrap();
        assert_relative_eq!(p.volume, a * b * c, epsilon = 1e-14);
        assert_relative_eq!(
            p.centroid,
            Vec3::new(1.0 + a / 2.0, -2.0 + b / 2.0, 3.0 + c / 2.0),
            epsilon = 1e-13
        );
        let m = p.volume;
        let expect = Mat3::from_diagonal(&box_inertia(m, &Vec3::new(a, b, c)));
        assert_relative_eq!(p.inertia_about_centroid, expect, epsilon = 1e-14);
        // Inward-facing: same result.
        let flipped: Vec<[usize; 3]> = t.iter().map(|x| [x[0], x[2], x[1]]).collect();
        let q = volume_properties(&v, &flipped).unwrap();
        assert_relative_eq!(q.inertia_about_centroid, expect, epsilon = 1e-14);
    }

    #[test]
    fn open_mesh_is_rejected() {
        let (v, mut t) = box_mesh(1.0, 1.0, 1.0, Vec3::zeros());
        t.pop();
        assert_eq!(
            volume_properties(&v, &t).unwrap_err(),
            VolumeError::NotClosed
        );
    }

    #[test]
    fn ambf_box_estimate_includes_margins() {
        let (v, _) = box_mesh(0.1, 0.2, 0.3, Vec3::zeros());
        let convex = CollisionMeshType::ConvexMesh;
        let i = ambf_box_inertia(&v, &Mat3::identity(), 2.0, 0.001, convex);
        assert_relative_eq!(
            i,
            box_inertia(2.0, &Vec3::new(0.102, 0.202, 0.302)),
            epsilon = 1e-15
        );
        let hull = CollisionMeshType::ConvexHull;
        let i = ambf_box_inertia(&v, &Mat3::identity(), 2.0, 0.001, hull);
        assert_relative_eq!(
            i,
            box_inertia(2.0, &Vec3::new(0.182, 0.282, 0.382)),
            epsilon = 1e-15
        );
        // A 90° rotation about z swaps the x and y extents.
        let r = ambf_spatial::axis_angle(&Vec3::z(), std::f64::consts::FRAC_PI_2);
        let i = ambf_box_inertia(&v, &r, 2.0, 0.0, convex);
        assert_relative_eq!(
            i,
            box_inertia(2.0, &Vec3::new(0.2, 0.1, 0.3)),
            epsilon = 1e-14
        );
    }

    /// The GImpact bound: each face on the 16-bit grid over the bound grown by 1 m, moved by
    /// at most half a grid step. (Against AMBF's own values: tests/ambf_inertia.rs.)
    #[test]
    fn a_gimpact_bound_lands_on_its_quantisation_grid() {
        let (lo, hi) = (
            Vec3::new(-0.0035, 0.002, -0.051),
            Vec3::new(0.0036, 0.0171, 0.049),
        );
        let (qlo, qhi) = gimpact_bound(lo, hi);
        for i in 0..3 {
            let step = (hi[i] - lo[i] + 2.0) / 65535.0;
            let origin = lo[i] - 1.0;
            for (q, p) in [(qlo[i], lo[i]), (qhi[i], hi[i])] {
                assert!((q - p).abs() <= 0.5 * step * (1.0 + 1e-9), "{q} vs {p}");
                let k = (q - origin) / step;
                assert!((k - k.round()).abs() < 1e-6, "{k} steps");
            }
        }
    }

    #[test]
    fn parallel_axis() {
        let i = shift_inertia(&Mat3::zeros(), 2.0, &Vec3::new(0.0, 0.0, 1.0));
        assert_relative_eq!(i, Mat3::from_diagonal(&Vec3::new(2.0, 2.0, 0.0)));
    }
}
