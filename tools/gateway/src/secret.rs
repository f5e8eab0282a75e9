//! The shared secret that authenticates a command: read from a file (never a command-line
//! argument, which other users see in `ps`), compared in constant time.

use std::fmt;
use std::path::{Path, PathBuf};

/// Fewer bytes than this is guessable; `openssl rand -hex 32` gives 64.
pub const MIN_SECRET_LEN: usize = 16;

/// Why a secret file is unusable.
#[derive(Debug)]
pub enum SecretError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file holds fewer than [`MIN_SECRET_LEN`] bytes (after trimming white space).
    TooShort {
        /// The file.
        path: PathBuf,
        /// Its length.
        len: usize,
    },
}

impl fmt::Display for SecretError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SecretError::Io { path, source } => {
                write!(f, "cannot read secret file {}: {source}", path.display())
            }
            SecretError::TooShort { path, len } => write!(
                f,
                "secret file {} holds {len} bytes; at least {MIN_SECRET_LEN} are needed \
                 (e.g. `openssl rand -hex 32 > FILE`)",
                path.display()
            ),
        }
    }
}

impl std::error::Error for SecretError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SecretError::Io { source, .. } => Some(source),
            SecretError::TooShort { .. } => None,
        }
    }
}

/// The secret in `path`, surrounding white space (a trailing newline) removed.
pub fn read_secret(path: &Path) -> Result<String, SecretError> {
    let text = std::fs::read_to_string(path).map_err(|source| SecretError::Io {
        path: path.to_owned(),
        source,
    })?;
    let secret = text.trim().to_owned();
    if secret.len() < MIN_SECRET_LEN {
        return Err(SecretError::TooShort {
            path: path.to_owned(),
            len: secret.len(),
        });
    }
    Ok(secret)
}

/// `a == b` in time independent of where they differ (only their lengths leak), so a
/// remote caller cannot find the secret byte by byte from answer times.
pub fn secrets_equal(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compares_and_reads() {
        assert!(secrets_equal("abc", "abc"));
        assert!(!secrets_equal("abc", "abd"));
        assert!(!secrets_equal("abc", "abcd"));
        let dir = std::env::temp_dir().join(format!("lfd-secret-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("s");
        std::fs::write(&f, "short\n").unwrap();
        assert!(matches!(
            read_secret(&f),
            Err(SecretError::TooShort { len: 5, .. })
        ));
        std::fs::write(&f, "0123456789abcdef0123\n").unwrap();
        assert_eq!(read_secret(&f).unwrap(), "0123456789abcdef0123");
        assert!(matches!(
            read_secret(&dir.join("none")),
            Err(SecretError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
