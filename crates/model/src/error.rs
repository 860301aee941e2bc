//! Errors raised while building a model from a description.
//!
//! A description error becomes a [`ModelError`] by copying its file position, object and
//! message ([`From<AdfError>`]): the same positioned message, not a wrapper around it, so it
//! has no `source()` and its `Display` is the description error's, character for character.
use ambf_description::{AdfError, SourceLoc};
use std::fmt;

/// A model-building error, naming the file, line and object like [`AdfError`]. `Display` is
/// `file:line:column: object: message` (the object left out when empty).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct ModelError {
    /// Where in the robot file (line and column 0 when the error is of the whole file).
    pub loc: SourceLoc,
    /// The object (`BODY x`, `JOINT y`, a URDF `link`/`joint`), or empty.
    pub object: String,
    /// What is wrong.
    pub message: String,
}

impl ModelError {
    /// The error `message` about `object` at `loc`.
    pub fn new(loc: &SourceLoc, object: &str, message: impl Into<String>) -> Self {
        Self {
            loc: loc.clone(),
            object: object.to_string(),
            message: message.into(),
        }
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.object.is_empty() {
            write!(f, "{}: {}", self.loc, self.message)
        } else {
            write!(f, "{}: {}: {}", self.loc, self.object, self.message)
        }
    }
}

impl From<AdfError> for ModelError {
    fn from(e: AdfError) -> Self {
        Self {
            loc: e.loc,
            object: e.object,
            message: e.message,
        }
    }
}
