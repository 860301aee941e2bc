//! Where a value of a scenario came from: a line and column of the file, or a command-line
//! override (what errors point at).

/// Where a node came from: a line/column of the file, or a command-line override.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// A position in the scenario file (1-based line and column).
    File {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// A `--sweep` or `--duration` override, as written (`controller.stiffness_scale=0.5`).
    Override(String),
}
