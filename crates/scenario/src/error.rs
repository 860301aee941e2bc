//! Scenario errors: file, line, column, the object being read and what is wrong.
use crate::origin::Origin;
use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    pub file: PathBuf,
    /// 1-based line (0 when the value came from the command line).
    pub line: usize,
    pub column: usize,
    /// A command-line override the value came from (`--sweep controller.stiffness_scale=…`).
    pub from_override: Option<String>,
    /// The object being read (`controller`, `disturbances[1]`, …).
    pub object: String,
    pub message: String,
}

impl ScenarioError {
    pub fn at(file: &Path, origin: &Origin, object: &str, message: impl Into<String>) -> Self {
        let (line, column, from_override) = match origin {
            Origin::File { line, column } => (*line, *column, None),
            Origin::Override(o) => (0, 0, Some(o.clone())),
        };
        Self {
            file: file.to_path_buf(),
            line,
            column,
            from_override,
            object: object.to_string(),
            message: message.into(),
        }
    }

    /// An error of the whole file (no position).
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        Self::at(file, &Origin::File { line: 0, column: 0 }, "", message)
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.from_override {
            Some(o) => write!(f, "{} (command-line override {o})", self.file.display())?,
            None if self.line > 0 => {
                write!(f, "{}:{}:{}", self.file.display(), self.line, self.column)?
            }
            None => write!(f, "{}", self.file.display())?,
        }
        if !self.object.is_empty() {
            write!(f, ": {}", self.object)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}
