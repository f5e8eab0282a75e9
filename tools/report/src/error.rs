//! Why a plot or a report page could not be written.

use std::fmt;
use std::path::PathBuf;

/// A failed read or write, or a latency file that does not parse.
#[derive(Debug)]
pub enum Error {
    /// Reading or writing a file or directory failed.
    Io {
        /// What was being done (`writing`, `reading`).
        what: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A `.hgrm` file is not a percentile distribution.
    Hgrm {
        /// The file.
        path: PathBuf,
        /// The line and what is wrong with it.
        reason: String,
    },
    /// A latency plot was asked for a directory holding no `.hgrm` file.
    NoHgrm {
        /// The directory.
        dir: PathBuf,
    },
}

impl Error {
    pub(crate) fn io(
        what: &'static str,
        path: &std::path::Path,
    ) -> impl FnOnce(std::io::Error) -> Error {
        let path = path.to_path_buf();
        move |source| Error::Io { what, path, source }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { what, path, source } => write!(f, "{what} {}: {source}", path.display()),
            Error::Hgrm { path, reason } => write!(f, "{}: {reason}", path.display()),
            Error::NoHgrm { dir } => write!(f, "no .hgrm files to plot in {}", dir.display()),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
