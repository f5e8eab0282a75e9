//! The crate's one error type.

use std::fmt;
use std::io;
use std::path::PathBuf;
use std::process::ExitStatus;

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What failed, naming the binary, process, or file involved.
///
/// `Display` includes the underlying I/O error's text, so `source()` returns nothing (the
/// message would otherwise be repeated by error reporters that print the chain).
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// The binary `name` is not at `path` (not built, or the wrong bin directory).
    MissingBinary {
        /// The process name.
        name: String,
        /// Where it was looked for.
        path: PathBuf,
    },
    /// Starting `name` from `path` failed.
    Spawn {
        /// The process name.
        name: String,
        /// The executable.
        path: PathBuf,
        /// The error of `spawn`.
        source: io::Error,
    },
    /// Creating, opening or reading a process's log file failed.
    Log {
        /// The log file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// Another file-system step failed (`what` says which: creating the log directory,
    /// finding the running executable, …).
    Io {
        /// The step, e.g. "creating the log directory".
        what: &'static str,
        /// The path involved.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// The stack owns no process named `name`.
    NoProcess {
        /// The name asked for.
        name: String,
    },
    /// `name` has exited already, so no signal was sent.
    NotRunning {
        /// The process name.
        name: String,
        /// How it exited.
        status: ExitStatus,
    },
    /// `kill(2)` failed.
    Signal {
        /// The process name.
        name: String,
        /// Its pid.
        pid: u32,
        /// The signal number.
        signal: i32,
        /// The error of `kill`.
        source: io::Error,
    },
    /// Waiting for `name` failed (`waitpid`).
    Wait {
        /// The process name.
        name: String,
        /// Its pid.
        pid: u32,
        /// The error of `wait`.
        source: io::Error,
    },
    /// A process of the stack exited while the stack was waiting for it to come up.
    Exited {
        /// The process name.
        name: String,
        /// How it exited.
        status: ExitStatus,
        /// Its log file.
        log: PathBuf,
    },
    /// A state the stack was waiting for did not come by the deadline.
    NotUp {
        /// What did not happen, e.g. "lfdd did not reach holding within 20 s".
        what: String,
        /// The log file of the process that should have got there.
        log: PathBuf,
    },
    /// The daemon's state directory holds no `.hgrm` file.
    NoHgrm {
        /// The state directory.
        dir: PathBuf,
    },
    /// The daemon's `stats.json` could not be read or is not JSON.
    Stats {
        /// The file.
        path: PathBuf,
        /// The I/O or JSON error.
        reason: String,
    },
    /// Reading a telemetry file failed.
    TelemetryRead {
        /// The telemetry file.
        path: PathBuf,
        /// The I/O error.
        source: io::Error,
    },
    /// A telemetry file has no (complete) header line.
    TelemetryHeader {
        /// The telemetry file.
        path: PathBuf,
    },
    /// A telemetry file has no column `column`.
    TelemetryColumn {
        /// The telemetry file.
        path: PathBuf,
        /// The column asked for.
        column: String,
    },
    /// A telemetry row has a different number of fields than the header.
    TelemetryFields {
        /// The telemetry file.
        path: PathBuf,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// Fields on that line.
        found: usize,
        /// Fields in the header.
        expected: usize,
    },
    /// A telemetry field does not parse as the type asked for.
    TelemetryValue {
        /// The telemetry file.
        path: PathBuf,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// The field's column name.
        column: String,
        /// The field's text.
        value: String,
        /// What it should have been, e.g. "a number".
        expected: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::MissingBinary { name, path } => {
                write!(f, "{name}: {} not found", path.display())
            }
            Error::Spawn { name, path, source } => {
                write!(f, "starting {name} ({}): {source}", path.display())
            }
            Error::Log { path, source } => write!(f, "log file {}: {source}", path.display()),
            Error::Io { what, path, source } => {
                write!(f, "{what} {}: {source}", path.display())
            }
            Error::NoProcess { name } => write!(f, "the stack has no process {name}"),
            Error::NotRunning { name, status } => {
                write!(f, "{name} has already exited ({status})")
            }
            Error::Signal {
                name,
                pid,
                signal,
                source,
            } => write!(f, "sending signal {signal} to {name} (pid {pid}): {source}"),
            Error::Wait { name, pid, source } => {
                write!(f, "waiting for {name} (pid {pid}): {source}")
            }
            Error::Exited { name, status, log } => {
                write!(f, "{name} exited early ({status}); see {}", log.display())
            }
            Error::NotUp { what, log } => write!(f, "{what}; see {}", log.display()),
            Error::NoHgrm { dir } => write!(
                f,
                "no .hgrm files in the daemon's state directory {} (the daemon writes them every second)",
                dir.display()
            ),
            Error::Stats { path, reason } => {
                write!(f, "the daemon's stats.json {}: {reason}", path.display())
            }
            Error::TelemetryRead { path, source } => {
                write!(f, "reading telemetry {}: {source}", path.display())
            }
            Error::TelemetryHeader { path } => {
                write!(f, "telemetry {}: no header line", path.display())
            }
            Error::TelemetryColumn { path, column } => {
                write!(f, "telemetry {}: no column {column}", path.display())
            }
            Error::TelemetryFields {
                path,
                line,
                found,
                expected,
            } => write!(
                f,
                "telemetry {}: line {line} has {found} fields, the header {expected}",
                path.display()
            ),
            Error::TelemetryValue {
                path,
                line,
                column,
                value,
                expected,
            } => write!(
                f,
                "telemetry {}: line {line}, field {column}: {value:?} is not {expected}",
                path.display()
            ),
        }
    }
}

impl std::error::Error for Error {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_what_failed() {
        let e = Error::MissingBinary {
            name: "lfdd".into(),
            path: "/x/lfdd".into(),
        };
        assert_eq!(e.to_string(), "lfdd: /x/lfdd not found");
        let e = Error::TelemetryValue {
            path: "/s/telemetry.csv".into(),
            line: 3,
            column: "q_2".into(),
            value: "abc".into(),
            expected: "a number",
        };
        assert_eq!(
            e.to_string(),
            "telemetry /s/telemetry.csv: line 3, field q_2: \"abc\" is not a number"
        );
    }
}
