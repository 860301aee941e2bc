//! Logged motion: joint positions and effort commands sampled at a fixed step, from a CSV file
//! — the logs `ambf-force run` writes (`t`, `q[JOINT]`, `tau[JOINT]`, …), AMBF recordings
//! (`t`, `q_JOINT`, `tau_JOINT`, …) or any file with a time column and those two per joint.
//! Other columns (velocities, desired values) are ignored: velocities and accelerations are
//! derived from q by [`crate::Preprocessing`], as AMBF's own velocities are backward
//! differences of float32 positions.
use std::path::{Path, PathBuf};

/// Why a log cannot be used; every message names the file, and the line and column where
/// there is one.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file's content is not a usable log.
    #[error("{path}:{line}:{column}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line (0: the file as a whole).
        line: usize,
        /// 1-based column of the field (0: the line as a whole).
        column: usize,
        /// What is wrong.
        message: String,
    },
}

/// The largest log accepted, in bytes (60 s at 1 kHz of a 10-joint arm is about 15 MB).
pub const MAX_LOG_BYTES: u64 = 2 << 30;

/// A motion log: rows at `t[k] = t[0] + k·dt`, per row the positions and the effort commands
/// of `joints` (AMBF names), in that order.
#[derive(Clone, Debug)]
pub struct MotionLog {
    /// The file it came from.
    pub source: PathBuf,
    /// The logged joints (AMBF names, as in the header).
    pub joints: Vec<String>,
    /// The sample times (s).
    pub t: Vec<f64>,
    /// The step (s), constant over the log.
    pub dt: f64,
    /// Positions, `q[row][joint]` (rad or m).
    pub q: Vec<Vec<f64>>,
    /// Effort commands, `tau[row][joint]` (N·m or N).
    pub tau: Vec<Vec<f64>>,
}

/// `q[NAME]` (`bracketed`) or `q_NAME` → NAME for the group `q` (`q_des[NAME]` is another
/// group).
fn column_joint<'a>(header: &'a str, group: &str, bracketed: bool) -> Option<&'a str> {
    let rest = header.strip_prefix(group)?;
    if bracketed {
        return rest.strip_prefix('[')?.strip_suffix(']');
    }
    let name = rest.strip_prefix('_')?;
    (!name.contains(['[', ']'])).then_some(name)
}

impl MotionLog {
    /// Reads and checks a CSV log (see the module documentation).
    pub fn read(path: &Path) -> Result<MotionLog, LogError> {
        let io = |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let meta = std::fs::metadata(path).map_err(io)?;
        if !meta.is_file() {
            return Err(LogError::Format {
                path: path.to_path_buf(),
                line: 0,
                column: 0,
                message: "is not a regular file".into(),
            });
        }
        if meta.len() > MAX_LOG_BYTES {
            return Err(LogError::Format {
                path: path.to_path_buf(),
                line: 0,
                column: 0,
                message: format!(
                    "is {} bytes, more than the {MAX_LOG_BYTES} a log may have",
                    meta.len()
                ),
            });
        }
        let bytes = std::fs::read(path).map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|e| LogError::Format {
            path: path.to_path_buf(),
            line: 0,
            column: 0,
            message: format!("is not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })?;
        Self::parse(&text, path)
    }

    /// Parses CSV text; `source` names it in errors.
    pub fn parse(text: &str, source: &Path) -> Result<MotionLog, LogError> {
        let fail = |line: usize, column: usize, message: String| LogError::Format {
            path: source.to_path_buf(),
            line,
            column,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((h_line, header)) = lines.next() else {
            return Err(fail(0, 0, "is empty: a log needs a header and rows".into()));
        };
        let header: Vec<&str> = header.split(',').map(str::trim).collect();
        let t_col = header
            .iter()
            .position(|h| *h == "t" || *h == "time")
            .ok_or_else(|| fail(h_line + 1, 0, "the header has no time column `t`".into()))?;
        // `q[NAME]` columns (the logs of `ambf-force run`, which also have `q_err`) when there
        // are any, else `q_NAME` (AMBF recordings).
        let bracketed = header.iter().any(|h| column_joint(h, "q", true).is_some());
        let mut joints = Vec::new();
        let mut q_cols = Vec::new();
        for (c, h) in header.iter().enumerate() {
            if let Some(name) = column_joint(h, "q", bracketed) {
                if joints.iter().any(|j| j == name) {
                    return Err(fail(
                        h_line + 1,
                        c + 1,
                        format!("joint '{name}' has two position columns"),
                    ));
                }
                joints.push(name.to_string());
                q_cols.push(c);
            }
        }
        if joints.is_empty() {
            return Err(fail(
                h_line + 1,
                0,
                "the header has no position column (`q_JOINT` or `q[JOINT]`)".into(),
            ));
        }
        let tau_cols = joints
            .iter()
            .map(|j| {
                header
                    .iter()
                    .position(|h| column_joint(h, "tau", bracketed) == Some(j))
                    .ok_or_else(|| {
                        fail(
                            h_line + 1,
                            0,
                            format!("joint '{j}' has a position column but no effort column `tau_{j}` or `tau[{j}]`"),
                        )
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (mut t, mut q, mut tau) = (Vec::new(), Vec::new(), Vec::new());
        for (i, line) in lines {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != header.len() {
                return Err(fail(
                    i + 1,
                    0,
                    format!("has {} fields, the header {}", fields.len(), header.len()),
                ));
            }
            let num = |c: usize| -> Result<f64, LogError> {
                let v: f64 = fields[c].parse().map_err(|_| {
                    fail(
                        i + 1,
                        c + 1,
                        format!("`{}` ({}) is not a number", fields[c], header[c]),
                    )
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(fail(
                        i + 1,
                        c + 1,
                        format!("{} is {v}: a log must be finite", header[c]),
                    ))
                }
            };
            t.push(num(t_col)?);
            q.push(
                q_cols
                    .iter()
                    .map(|&c| num(c))
                    .collect::<Result<Vec<_>, _>>()?,
            );
            tau.push(
                tau_cols
                    .iter()
                    .map(|&c| num(c))
                    .collect::<Result<Vec<_>, _>>()?,
            );
        }
        if t.len() < 3 {
            return Err(fail(
                0,
                0,
                format!("has {} rows: differentiating needs at least 3", t.len()),
            ));
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if dt.is_nan() || dt <= 0.0 {
            return Err(fail(0, 0, "its times do not increase".into()));
        }
        // Evenly spaced to 1e-3 of a step (logs print times to a microsecond or better).
        if let Some(k) = (1..t.len()).find(|&k| ((t[k] - t[k - 1]) - dt).abs() > 1e-3 * dt) {
            return Err(fail(
                0,
                0,
                format!(
                    "its rows are not evenly spaced: t = {} s follows t = {} s, the mean step is {dt} s (row {})",
                    t[k],
                    t[k - 1],
                    k + 1
                ),
            ));
        }
        Ok(MotionLog {
            source: source.to_path_buf(),
            joints,
            t,
            dt,
            q,
            tau,
        })
    }
}
