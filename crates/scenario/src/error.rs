//! Scenario errors: file, line, column, the object being read and what is wrong, and the
//! library error it was made from (its `source()`).
use crate::origin::Origin;
use ambf_algorithms::{DynamicsError, LoopError};
use ambf_control::ControlError;
use ambf_model::ModelError;
use ambf_simulation::{PlantError, SimError};
use std::fmt;
use std::path::{Path, PathBuf};

/// The library error a [`ScenarioError`] was made from. Each variant displays as the error it
/// holds, and its `source()` is that error's.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LibraryError {
    /// The robot file could not be loaded.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A kinematics or dynamics algorithm refused its inputs.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// The loops could not be closed.
    #[error(transparent)]
    Loop(#[from] LoopError),
    /// The controller could not be built or failed.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The simulator refused a setting or the initial state.
    #[error(transparent)]
    Simulation(#[from] SimError),
    /// The plant failed during the run.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

/// An error in a scenario (or in running it). `Display` is
/// `file:line:column: object: message`, `file (command-line override …): object: message` for a
/// value from the command line, or `file: message` for an error of the whole file; the
/// library error it was made from, if any, is its `source()` (its text is already in the
/// message): the boxed [`LibraryError`], which displays and chains as the error it holds.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    /// The scenario file.
    pub file: PathBuf,
    /// 1-based line (0 when the value came from the command line).
    pub line: usize,
    /// 1-based column (0 with line 0).
    pub column: usize,
    /// A command-line override the value came from (`--sweep controller.stiffness_scale=…`).
    pub from_override: Option<String>,
    /// The object being read (`controller`, `disturbances[1]`, …).
    pub object: String,
    /// What is wrong.
    pub message: String,
    /// The library error this error was made from, if any (boxed, so that a scenario error
    /// stays small).
    pub source: Option<Box<LibraryError>>,
}

impl ScenarioError {
    /// The error `message` about `object`, at the position `origin` in `file`.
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
            source: None,
        }
    }

    /// The same error, with the library error it was made from as its `source()`.
    pub fn with_source(mut self, source: impl Into<LibraryError>) -> Self {
        self.source = Some(Box::new(source.into()));
        self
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
