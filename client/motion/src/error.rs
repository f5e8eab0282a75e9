//! The one error type of `lfd-motion`.

use std::fmt;

/// Everything that can go wrong while reading demonstrations, learning or stepping a motion model.
/// Each variant names the offending file, line, column, field or value and what was allowed.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionError {
    /// A parameter is outside its allowed range.
    InvalidParam {
        /// Field name, e.g. `"d1"` or `"dt_s"`.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Human-readable allowed range, e.g. `"finite and > 0"`.
        allowed: &'static str,
    },
    /// A demonstration CSV file is malformed.
    Csv {
        /// File path (or embedded name).
        file: String,
        /// 1-based line number (0 when the problem concerns the whole file).
        line: usize,
        /// 1-based column number (0 when the problem concerns the whole line or file).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read or written.
    Io {
        /// File or directory path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The set of demonstrations cannot be learned from (none, differing axes, ...).
    Demos(String),
    /// A learned-model TOML file is invalid.
    ModelFile {
        /// File path (or `"<string>"`).
        path: String,
        /// What is wrong (the key and value where known).
        message: String,
    },
    /// A mixture fit has no sound solution for the data (e.g. all points identical in s).
    Degenerate(String),
    /// A goal lies inside an obstacle (plus margin): the motion could not reach it.
    GoalInObstacle(crate::obstacle::GoalConflict),
}

impl fmt::Display for MotionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MotionError::InvalidParam {
                field,
                value,
                allowed,
            } => {
                write!(f, "invalid {field} = {value}: allowed {allowed}")
            }
            MotionError::Csv {
                file,
                line,
                column,
                message,
            } => {
                write!(f, "{file}")?;
                if *line > 0 {
                    write!(f, ":{line}")?;
                }
                if *column > 0 {
                    write!(f, ":{column}")?;
                }
                write!(f, ": {message}")
            }
            MotionError::Io { path, message } => write!(f, "{path}: {message}"),
            MotionError::Demos(m) => write!(f, "demonstrations: {m}"),
            MotionError::ModelFile { path, message } => write!(f, "model file {path}: {message}"),
            MotionError::Degenerate(m) => write!(f, "degenerate data: {m}"),
            MotionError::GoalInObstacle(c) => write!(f, "{c}"),
        }
    }
}

impl std::error::Error for MotionError {}
