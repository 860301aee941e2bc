//! Errors of the algorithms layer: wrong input sizes and unknown frames.
use ambf_model::Model;

/// Why an algorithm refused its inputs (it checks sizes before touching the workspace).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// An input vector has the wrong length.
    #[error("{what} has {got} entries, the model has {expected} joint coordinates")]
    Dimension {
        /// The argument's name (`q`, `qd`, `tau`, …).
        what: &'static str,
        /// The length the model needs (`nq` or `nv`).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A per-link input (one entry per link, the world included) has the wrong length.
    #[error("{what} has {got} entries, the model has {expected} links (the world included)")]
    LinkCount {
        /// The argument's name (`fext`, `f`).
        what: &'static str,
        /// The number of links, the world included (`model.parents.len()`).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A link index outside the model.
    #[error("link index {0} is not in the model")]
    UnknownLink(usize),
    /// M(q) is not positive definite (a body without inertia about a moving axis).
    #[error("the joint-space inertia M(q) is not positive definite")]
    NotPositiveDefinite,
    /// The actuation map B(q) cannot be inverted (a slider whose effort does not move it
    /// along its axis).
    #[error(
        "the actuation map B(q) is singular: no effort commands produce these generalized forces"
    )]
    SingularActuation,
}

/// `Ok` when a per-link input has one entry per link, the world included.
#[inline(always)]
pub(crate) fn check_links<T>(
    what: &'static str,
    v: &[T],
    model: &Model,
) -> Result<(), DynamicsError> {
    let expected = model.parents.len();
    if v.len() == expected {
        Ok(())
    } else {
        Err(DynamicsError::LinkCount {
            what,
            expected,
            got: v.len(),
        })
    }
}

#[inline(always)]
pub(crate) fn check(what: &'static str, v: &[f64], n: usize) -> Result<(), DynamicsError> {
    if v.len() == n {
        Ok(())
    } else {
        Err(DynamicsError::Dimension {
            what,
            expected: n,
            got: v.len(),
        })
    }
}
