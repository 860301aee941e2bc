//! How far a file's loop closures are from consistent over the workspace: what a simulator
//! that enforces every row of a closing joint (AMBF: Bullet's hinge, slider, fixed and p2p
//! constraints) will push on.
//!
//! The exact closure ([`solve_closure`]) meets the rows the mechanism can meet (the primary
//! rows, and the secondary ones as far as their null space allows); where a file's geometry is
//! slightly inconsistent (a parallelogram that is not quite one, a redundant remote-centre p2p
//! off its place) the remaining rows stay open, and how far depends on the pose. Sampling the
//! actuated coordinates that move the closures' frames relative to each other, closing at each
//! sample (continued from the last, in steps of at most [`MAX_STEP`]), and measuring every
//! closing joint's frames A and B at the closed pose gives, per closure, the largest
//! separation of its pivots in the directions it forbids and the largest angle between its
//! frames about the axes it forbids:
//!
//! - hinge: `|p_B − p_A|` and `∠(z_A, z_B)`;
//! - slider: the part of `p_B − p_A` across the slide axis, and the angle of `R_Aᵀ R_B`;
//! - fixed: `|p_B − p_A|` and the angle of `R_Aᵀ R_B`;
//! - p2p: `|p_B − p_A|` (no angle).
//!
//! For a p2p or hinge closure the report also fits the joint to the sampled poses: the pivots
//! `a` (in the parent's link frame) and `b` (in the child's) that minimise
//! `Σ_k |o_B,k b − o_A,k a|²` over the closed poses k, a linear least-squares problem, solved
//! for the minimum-norm change from the file's pivots by SVD with singular values below 1e-10
//! of the largest dropped (a shift the motion cannot see, of both pivots along a common
//! rotation axis, keeps the file's values; along an axis only nearly common the fit may move
//! them further); for a hinge also how far the
//! best-fitting child axis, the unit `z_b ∝ Σ_k R_B,kᵀ z_A,k` minimising
//! `Σ_k |R_B,k z_b − z_A,k|²`, stays from the parent's (no axis is proposed: AMBF builds a
//! hinge's frames with a rotation between the two axes that, below 1 mrad, turns about the
//! z axis instead, so a file cannot express a sub-milliradian correction). What the fitted
//! joint still leaves open is the mechanism's own inexactness (a parallelogram that is not
//! one, a planar loop whose hinge axes are not parallel); the rest was the joint's placement.

use crate::loops::closure_frames;
use crate::{solve_closure, Data, LoopData, LoopError};
use ambf_model::{ClosureKind, Model};
use ambf_spatial::{angle_between, rotation_angle, Vec3};
use nalgebra::{Matrix3x6, Matrix6, Vector6};
use std::f64::consts::PI;

/// The largest change of a sampled coordinate (rad or m) between two closures of the walk.
pub const MAX_STEP: f64 = 0.05;
/// Poses sampled by default (at most): the grid has `⌊POSE_BUDGET^(1/k)⌋` points per
/// coordinate (41 for one), at least 2.
pub const POSE_BUDGET: usize = 256;
/// The most poses a grid may have (an explicit `points_per_axis` is reduced to fit).
pub const MAX_POSES: usize = 4096;
/// At most this many coordinates are sampled (2⁸ = [`POSE_BUDGET`]); the others stay at the
/// neutral pose.
pub const MAX_SAMPLED: usize = 8;
/// The sampled range of a hinge (rad) and a slider (m) about zero, within its limits.
pub const REVOLUTE_RANGE: f64 = PI;
/// See [`REVOLUTE_RANGE`].
pub const PRISMATIC_RANGE: f64 = 0.5;
/// The closure's tolerance (m) at each sample.
const TOL: f64 = 1e-12;

/// One closing joint's strain over the sampled poses.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosureStrain {
    /// The closing joint's name.
    pub name: String,
    /// Its kind.
    pub kind: ClosureKind,
    /// The largest separation of its pivots in the directions it forbids (m).
    pub pivot_gap: f64,
    /// The sampled coordinates' values where `pivot_gap` was found.
    pub pivot_gap_at: Vec<f64>,
    /// The largest angle between its frames about the axes it forbids (rad; `None` for a
    /// p2p, which forbids none).
    pub axis_angle: Option<f64>,
    /// The sampled coordinates' values where `axis_angle` was found.
    pub axis_angle_at: Vec<f64>,
    /// For a p2p or hinge closure, the joint fitted to the sampled poses.
    pub fitted: Option<FittedClosure>,
}

/// A p2p or hinge closure fitted to the closed poses (see the module documentation), in the
/// ADF's terms: each pivot in its body's frame, as the file's `parent pivot` and `child
/// pivot`.
#[derive(Clone, Debug, PartialEq)]
pub struct FittedClosure {
    /// The file's parent pivot (m, the parent body's frame).
    pub parent_pivot_file: Vec3,
    /// The fitted parent pivot.
    pub parent_pivot: Vec3,
    /// The file's child pivot (m, the child body's frame).
    pub child_pivot_file: Vec3,
    /// The fitted child pivot.
    pub child_pivot: Vec3,
    /// The largest separation the fitted pivots leave over the sampled poses (m).
    pub gap: f64,
    /// A hinge's largest angle between its parent's axis and the best-fitting child axis over
    /// the sampled poses (rad).
    pub angle: Option<f64>,
}

/// The strain of every closure over a grid of closed poses.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopConsistency {
    /// The sampled coordinates (actuated, moving some closure's frames relative to each
    /// other; the first [`MAX_SAMPLED`] of them), ascending; the others stay at the neutral
    /// pose.
    pub sampled: Vec<usize>,
    /// Actuated coordinates that move a closure but were not sampled (beyond [`MAX_SAMPLED`]).
    pub not_sampled: Vec<usize>,
    /// The range of each sampled coordinate: its limits, within ±[`REVOLUTE_RANGE`] rad or
    /// ±[`PRISMATIC_RANGE`] m.
    pub ranges: Vec<(f64, f64)>,
    /// Grid points per sampled coordinate, evenly spaced over its range.
    pub points_per_axis: usize,
    /// Poses the loops closed at.
    pub closed_poses: usize,
    /// Grid points where they did not close (counted, left out).
    pub unclosed_poses: usize,
    /// Per closure, in the model's order.
    pub closures: Vec<ClosureStrain>,
}

/// Grid points per coordinate for `k` sampled coordinates: at most [`POSE_BUDGET`] poses.
fn default_points(k: usize) -> usize {
    if k <= 1 {
        return 41;
    }
    let mut p = 2;
    while (p + 1usize)
        .checked_pow(k as u32)
        .is_some_and(|t| t <= POSE_BUDGET)
    {
        p += 1;
    }
    p
}

/// The strain of `model`'s closures over a grid of `points_per_axis` (default: at most
/// [`POSE_BUDGET`] poses in all; an explicit count is reduced to at most [`MAX_POSES`] poses)
/// points per sampled coordinate (see the module documentation).
pub fn loop_consistency(
    model: &Model,
    points_per_axis: Option<usize>,
) -> Result<LoopConsistency, LoopError> {
    let mut data = Data::new(model);
    let mut ld = LoopData::new(model);
    let link_of = |k: usize| (1..=model.nv).find(|&i| model.idx_q[i] == k);
    // Actuated coordinates whose joint carries one frame of some closure but not the other.
    let mut sampled: Vec<usize> =
        ld.actuated
            .iter()
            .copied()
            .filter(|&k| {
                link_of(k).is_some_and(|j| {
                    model.loops.iter().any(|l| {
                        model.supports(j, l.parent_link) != model.supports(j, l.child_link)
                    })
                })
            })
            .collect();
    let not_sampled = sampled.split_off(sampled.len().min(MAX_SAMPLED));
    let k = sampled.len() as u32;
    let mut points = points_per_axis
        .unwrap_or_else(|| default_points(sampled.len()))
        .max(2);
    while points > 2 && points.checked_pow(k).is_none_or(|t| t > MAX_POSES) {
        points -= 1;
    }
    let span: Vec<(f64, f64)> = sampled
        .iter()
        .map(|&c| {
            let range = match link_of(c).map(|j| model.kinds[j]) {
                Some(ambf_model::JointKind::Prismatic) => PRISMATIC_RANGE,
                _ => REVOLUTE_RANGE,
            };
            // NaN-safe: max/min take the finite side.
            let lo = model.lower[c].max(-range).min(range);
            let hi = model.upper[c].min(range).max(lo);
            (lo, hi)
        })
        .collect();
    let mut out = LoopConsistency {
        sampled,
        not_sampled,
        ranges: span,
        points_per_axis: points,
        closed_poses: 0,
        unclosed_poses: 0,
        closures: model
            .loops
            .iter()
            .map(|l| ClosureStrain {
                name: l.name.clone(),
                kind: l.kind,
                pivot_gap: 0.0,
                pivot_gap_at: vec![],
                axis_angle: (l.kind != ClosureKind::Point).then_some(0.0),
                axis_angle_at: vec![],
                fitted: None,
            })
            .collect(),
    };
    let mut q = model.neutral();
    solve_closure(model, &mut data, &mut ld, &mut q, TOL, 50)?;
    let total = points.checked_pow(k).unwrap_or(MAX_POSES).min(MAX_POSES);
    let mut target = vec![0.0; out.sampled.len()];
    let mut poses = Vec::new();
    for index in 0..total {
        grid_point(index, points, &out.ranges, &mut target);
        match walk_to(model, &mut data, &mut ld, &mut q, &out.sampled, &target) {
            Ok(()) => {
                out.closed_poses += 1;
                measure(model, &mut data, &q, &target, &mut out.closures)?;
                poses.push(q.clone());
            }
            Err(_) => out.unclosed_poses += 1,
        }
    }
    for (l, c) in model.loops.iter().zip(out.closures.iter_mut()) {
        let fits = matches!(l.kind, ClosureKind::Point | ClosureKind::Revolute);
        if fits && !poses.is_empty() {
            c.fitted = Some(fit_closure(model, &mut data, l, &poses)?);
        }
    }
    Ok(out)
}

/// The p2p or hinge closure `l` fitted to the closed `poses` (module documentation).
fn fit_closure(
    model: &Model,
    data: &mut Data,
    l: &ambf_model::LoopClosure,
    poses: &[Vec<f64>],
) -> Result<FittedClosure, LoopError> {
    // r_k(x) = R_B b + t_B − R_A a − t_A = J_k x + c_k with x = [a; b], J_k = [−R_A, R_B].
    let x0 = Vector6::new(
        l.frame_a.trans.x,
        l.frame_a.trans.y,
        l.frame_a.trans.z,
        l.frame_b.trans.x,
        l.frame_b.trans.y,
        l.frame_b.trans.z,
    );
    let mut normal = Matrix6::zeros();
    let mut rhs = Vector6::zeros();
    let mut frames = Vec::with_capacity(poses.len());
    let z_a = l.frame_a.rot.column(2).into_owned();
    let mut axis_sum = Vec3::zeros();
    for q in poses {
        crate::forward_kinematics(model, data, q)?;
        let (oa, ob) = (data.o_m_i[l.parent_link], data.o_m_i[l.child_link]);
        let mut j = Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-oa.rot));
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&ob.rot);
        let r = j * x0 + (ob.trans - oa.trans);
        normal += j.transpose() * j;
        rhs -= j.transpose() * r;
        // z_A in the child's link frame (R_Bᵀ R_A z_a, the link rotations only: the frame
        // offsets are constant).
        axis_sum += ob.rot.transpose() * (oa.rot * z_a);
        frames.push((oa, ob));
    }
    let svd = normal.svd(true, true);
    let eps = 1e-10 * svd.singular_values.max();
    let dx = svd.solve(&rhs, eps).unwrap_or_else(|_| Vector6::zeros());
    let x = x0 + dx;
    let (a, b) = (
        x.fixed_rows::<3>(0).into_owned(),
        x.fixed_rows::<3>(3).into_owned(),
    );
    let gap = frames
        .iter()
        .map(|(oa, ob)| (ob.act_point(&b) - oa.act_point(&a)).norm())
        .fold(0.0, f64::max);
    // Link frame → the body's (mesh) frame, where the file gives its pivots and axes.
    let body_of = |body: usize| {
        model
            .bodies
            .iter()
            .find(|f| f.adf_index == body)
            .map_or(ambf_spatial::Se3::identity(), |f| {
                f.body_placement.inverse()
            })
    };
    let in_body = |body: usize, p: &Vec3| body_of(body).act_point(p);
    let angle = (l.kind == ClosureKind::Revolute && axis_sum.norm() > 0.0).then(|| {
        let z_b = axis_sum.normalize();
        frames
            .iter()
            .map(|(oa, ob)| angle_between(&(oa.rot * z_a), &(ob.rot * z_b)))
            .fold(0.0, f64::max)
    });
    Ok(FittedClosure {
        parent_pivot_file: in_body(l.parent_body, &l.frame_a.trans),
        parent_pivot: in_body(l.parent_body, &a),
        child_pivot_file: in_body(l.child_body, &l.frame_b.trans),
        child_pivot: in_body(l.child_body, &b),
        gap,
        angle,
    })
}

/// The `index`-th point of the grid in boustrophedon order (each coordinate runs up and down
/// alternately, so consecutive points are neighbours).
fn grid_point(index: usize, points: usize, span: &[(f64, f64)], out: &mut [f64]) {
    let mut rest = index;
    let mut reversed = false;
    // The last coordinate varies slowest.
    let mut digits = vec![0usize; span.len()];
    for d in digits.iter_mut() {
        *d = rest % points;
        rest /= points;
    }
    for c in (0..span.len()).rev() {
        let d = if reversed {
            points - 1 - digits[c]
        } else {
            digits[c]
        };
        if d % 2 == 1 {
            reversed = !reversed;
        }
        let (lo, hi) = span[c];
        out[c] = lo + (hi - lo) * d as f64 / (points - 1) as f64;
    }
}

/// Moves the sampled coordinates of the closed pose `q` to `target` in steps of at most
/// [`MAX_STEP`], closing after each; on failure `q` keeps the last closed pose.
fn walk_to(
    model: &Model,
    data: &mut Data,
    ld: &mut LoopData,
    q: &mut [f64],
    sampled: &[usize],
    target: &[f64],
) -> Result<(), LoopError> {
    let start: Vec<f64> = sampled.iter().map(|&k| q[k]).collect();
    let far = start
        .iter()
        .zip(target)
        .map(|(a, b)| (b - a).abs())
        .fold(0.0, f64::max);
    let steps = (far / MAX_STEP).ceil().max(1.0) as usize;
    let last_closed = q.to_vec();
    for s in 1..=steps {
        let f = s as f64 / steps as f64;
        for (c, &k) in sampled.iter().enumerate() {
            q[k] = start[c] + f * (target[c] - start[c]);
        }
        if let Err(e) = solve_closure(model, data, ld, q, TOL, 50) {
            q.copy_from_slice(&last_closed);
            return Err(e);
        }
    }
    Ok(())
}

/// Every closure's strain at the closed pose `q` (sampled values `at`), kept where largest.
fn measure(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    at: &[f64],
    closures: &mut [ClosureStrain],
) -> Result<(), LoopError> {
    crate::forward_kinematics(model, data, q)?;
    for (l, c) in model.loops.iter().zip(closures.iter_mut()) {
        let (a, b) = closure_frames(data, l);
        let d = b.trans - a.trans;
        let z_a = a.rot.column(2).into_owned();
        let relative = || rotation_angle(&(a.rot.transpose() * b.rot));
        let (gap, angle) = match l.kind {
            ClosureKind::Revolute => (
                d.norm(),
                Some(angle_between(&z_a, &b.rot.column(2).into_owned())),
            ),
            ClosureKind::Prismatic => ((d - z_a * z_a.dot(&d)).norm(), Some(relative())),
            ClosureKind::Fixed => (d.norm(), Some(relative())),
            ClosureKind::Point => (d.norm(), None),
        };
        if gap >= c.pivot_gap {
            c.pivot_gap = gap;
            c.pivot_gap_at = at.to_vec();
        }
        if let (Some(a), Some(best)) = (angle, c.axis_angle) {
            if a >= best {
                c.axis_angle = Some(a);
                c.axis_angle_at = at.to_vec();
            }
        }
    }
    Ok(())
}
