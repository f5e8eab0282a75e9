//! The one error type of configuration loading: every variant names the file and the key.

use std::fmt;
use std::path::PathBuf;

/// Why a configuration could not be loaded. Every variant names where the problem is.
#[derive(Debug)]
pub enum ConfigError {
    /// The file could not be read.
    Io {
        /// The file asked for.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not valid TOML, or a key has the wrong type or is unknown.
    Parse {
        /// The file (or `<embedded defaults>`).
        file: String,
        /// Dotted key path, e.g. `daemon.rate_hz` (empty for a syntax error at top level).
        key: String,
        /// Line and column, 1-based, where known.
        line_col: Option<(usize, usize)>,
        /// The parser's message.
        message: String,
    },
    /// A key parsed but its value is outside what the system accepts.
    Invalid {
        /// The file (or `<embedded defaults>`).
        file: String,
        /// Dotted key path, e.g. `controller.k_b_rad[4]`.
        key: String,
        /// The value found, as written.
        value: String,
        /// What would be accepted.
        allowed: String,
    },
    /// A credentials file a key names is unusable.
    Credentials {
        /// The config file (or `<embedded defaults>`).
        file: String,
        /// Dotted key path of the key naming the credentials file.
        key: String,
        /// What is wrong with the credentials file.
        source: crate::CredentialsError,
    },
    /// The robot description named by `robot.urdf` could not be turned into an arm model.
    Model {
        /// The file (or `<embedded defaults>`) that configured the robot.
        file: String,
        /// The model library's error (lfd-model's `ModelError`, which builds the model).
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl ConfigError {
    /// A value outside what is accepted: `key` in `file` (the layer that set it) is `value`,
    /// and `allowed` says what would be.
    pub fn invalid(
        file: &str,
        key: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        ConfigError::Invalid {
            file: file.to_owned(),
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// The dotted key path the error is about, if it is about one key.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Parse { key, .. }
            | ConfigError::Invalid { key, .. }
            | ConfigError::Credentials { key, .. } => Some(key),
            ConfigError::Io { .. } | ConfigError::Model { .. } => None,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Io { path, source } => {
                write!(f, "cannot read config file {}: {source}", path.display())
            }
            ConfigError::Parse {
                file,
                key,
                line_col,
                message,
            } => {
                write!(f, "{file}")?;
                if let Some((line, col)) = line_col {
                    write!(f, ":{line}:{col}")?;
                }
                if key.is_empty() {
                    write!(f, ": {message}")
                } else {
                    write!(f, ": key `{key}`: {message}")
                }
            }
            ConfigError::Invalid {
                file,
                key,
                value,
                allowed,
            } => write!(
                f,
                "{file}: key `{key}`: invalid value {value}; allowed: {allowed}"
            ),
            ConfigError::Model { file, source } => {
                write!(f, "{file}: key `robot`: {source}")
            }
            ConfigError::Credentials { file, key, source } => {
                write!(f, "{file}: key `{key}`: {source}")
            }
        }
    }
}

/// No `source`: every variant's message already ends with its cause's, so a caller that prints
/// the chain (`anyhow`'s `{:#}`) would repeat it.
impl std::error::Error for ConfigError {}

#[cfg(test)]
mod tests {
    use super::ConfigError;

    /// The message names the cause, and no source repeats it in a printed chain (`anyhow`'s
    /// `{:#}` appends every source's message).
    #[test]
    fn the_message_names_the_cause_once() {
        let e = ConfigError::Io {
            path: "/x/lfd.toml".into(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        };
        assert_eq!(
            e.to_string(),
            "cannot read config file /x/lfd.toml: no such file"
        );
        assert!(std::error::Error::source(&e).is_none());
    }
}
