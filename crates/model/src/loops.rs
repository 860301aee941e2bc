//! Loop closures: the ADF joints left out of the spanning tree.
use ambf_spatial::Se3;

/// What a closure constrains between its two frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClosureKind {
    /// A hinge: the frame origins coincide and the z axes align (5 rows; rotation about z free).
    Revolute,
    /// A slider along the z axis of frame A (5 rows; translation along z free).
    Prismatic,
    /// All six rows.
    Fixed,
    /// A ball joint: the pivots coincide (3 rows).
    Point,
}

/// A loop-closing joint: frame A fixed on the parent link, frame B on the child link.
/// Closed when `oM(parent)·frame_a` and `oM(child)·frame_b` agree in the rows of `kind`.
#[derive(Clone, Debug)]
pub struct LoopClosure {
    /// AMBF's joint name.
    pub name: String,
    /// The YAML identifier.
    pub id: String,
    /// Index into the description's joint list.
    pub adf_index: usize,
    /// What the closure constrains.
    pub kind: ClosureKind,
    /// The link carrying frame A (the ADF joint's parent body).
    pub parent_link: usize,
    /// The link carrying frame B (the ADF joint's child body).
    pub child_link: usize,
    /// The ADF joint's parent body (index into the description's body list, as
    /// [`crate::BodyFrame::adf_index`]).
    pub parent_body: usize,
    /// The ADF joint's child body (as `parent_body`).
    pub child_body: usize,
    /// Frame A in the parent link frame (z = the joint axis; for prismatic z = slide axis).
    pub frame_a: Se3,
    /// Frame B in the child link frame.
    pub frame_b: Se3,
    /// ADF `passive`.
    pub passive: bool,
    /// The file's `(low, high)` joint limits (rad or m), when both are given; not enforced on
    /// a closure.
    pub limits: Option<(f64, f64)>,
}
