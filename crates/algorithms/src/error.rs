//! Errors of the algorithms layer: wrong input sizes and unknown frames.
use ambf_model::Model;
use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum DynamicsError {
    /// An input vector has the wrong length.
    Dimension {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A per-link input (one entry per link, the world included) has the wrong length.
    LinkCount {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A link index outside the model.
    UnknownLink(usize),
    /// M(q) is not positive definite (a body without inertia about a moving axis).
    NotPositiveDefinite,
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Dimension {
                what,
                expected,
                got,
            } => {
                write!(
                    f,
                    "{what} has {got} entries, the model has {expected} joint coordinates"
                )
            }
            Self::LinkCount {
                what,
                expected,
                got,
            } => write!(
                f,
                "{what} has {got} entries, the model has {expected} links (the world included)"
            ),
            Self::UnknownLink(i) => write!(f, "link index {i} is not in the model"),
            Self::NotPositiveDefinite => {
                write!(f, "the joint-space inertia M(q) is not positive definite")
            }
        }
    }
}

impl std::error::Error for DynamicsError {}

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
