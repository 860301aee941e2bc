//! Errors raised while building a model from a description.
use ambf_description::{AdfError, SourceLoc};
use std::fmt;

/// A model-building error, naming the file, line and object like [`AdfError`].
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub loc: SourceLoc,
    pub object: String,
    pub message: String,
}

impl ModelError {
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

impl std::error::Error for ModelError {}

impl From<AdfError> for ModelError {
    fn from(e: AdfError) -> Self {
        Self {
            loc: e.loc,
            object: e.object,
            message: e.message,
        }
    }
}
