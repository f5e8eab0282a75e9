//! Zenoh user/password credentials: the gateway's dictionary (`[gateway.security] users_file`,
//! the file Zenoh's `transport/auth/usrpwd/dictionary_file` reads) and a caller's password file
//! (`lfdctl --password-file`). Checked here, with the file and line named, before Zenoh reads
//! them, because Zenoh's own message names neither and silently keeps the last of two entries
//! for one user.

use std::fmt;
use std::path::{Path, PathBuf};

/// Fewer bytes than this is guessable; `openssl rand -hex 16` gives 32.
pub const MIN_PASSWORD_LEN: usize = 12;

/// Why a credentials file is unusable.
#[derive(Debug)]
pub enum CredentialsError {
    /// The file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// One line of a dictionary is not `user:password`.
    Line {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A dictionary names no user at all.
    NoUsers {
        /// The file.
        path: PathBuf,
    },
    /// A password file's password is shorter than [`MIN_PASSWORD_LEN`].
    ShortPassword {
        /// The file.
        path: PathBuf,
        /// Its length, bytes.
        len: usize,
    },
}

impl fmt::Display for CredentialsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CredentialsError::Io { path, source } => {
                write!(f, "cannot read {}: {source}", path.display())
            }
            CredentialsError::Line { path, line, reason } => {
                write!(f, "{}:{line}: {reason}", path.display())
            }
            CredentialsError::NoUsers { path } => write!(
                f,
                "{}: no `user:password` line (one user per line is expected)",
                path.display()
            ),
            CredentialsError::ShortPassword { path, len } => write!(
                f,
                "{}: the password holds {len} bytes; at least {MIN_PASSWORD_LEN} are needed \
                 (e.g. `openssl rand -hex 16`)",
                path.display()
            ),
        }
    }
}

impl std::error::Error for CredentialsError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CredentialsError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Whether `user` is a user name the dictionary and the access-control rules can both hold:
/// 1 to 64 of `A-Z a-z 0-9 _ - .`.
pub fn valid_user_name(user: &str) -> bool {
    crate::valid_robot_id(user)
}

/// The user names of a dictionary's text, in file order: one `user:password` per line (split
/// at the first `:`, both sides trimmed, blank lines skipped, as Zenoh reads it). On error, the
/// 1-based line and the reason; the password never appears in it.
pub fn parse_users(text: &str) -> Result<Vec<String>, (usize, String)> {
    let mut users: Vec<String> = Vec::new();
    for (i, l) in text.lines().enumerate() {
        let line = l.trim();
        if line.is_empty() {
            continue;
        }
        let Some((user, password)) = line.split_once(':') else {
            return Err((i + 1, "no `:` between user and password".to_owned()));
        };
        let (user, password) = (user.trim(), password.trim());
        if !valid_user_name(user) {
            return Err((
                i + 1,
                format!("user {user:?}: 1 to 64 characters of A-Z a-z 0-9 _ - . are allowed"),
            ));
        }
        if password.len() < MIN_PASSWORD_LEN {
            return Err((
                i + 1,
                format!(
                    "user {user:?}: the password holds {} bytes; at least {MIN_PASSWORD_LEN} are needed",
                    password.len()
                ),
            ));
        }
        if users.iter().any(|u| u == user) {
            return Err((i + 1, format!("user {user:?} is listed twice")));
        }
        users.push(user.to_owned());
    }
    Ok(users)
}

fn read(path: &Path) -> Result<String, CredentialsError> {
    std::fs::read_to_string(path).map_err(|source| CredentialsError::Io {
        path: path.to_owned(),
        source,
    })
}

/// The user names of the dictionary in `path` (at least one).
pub fn read_users(path: &Path) -> Result<Vec<String>, CredentialsError> {
    let users = parse_users(&read(path)?).map_err(|(line, reason)| CredentialsError::Line {
        path: path.to_owned(),
        line,
        reason,
    })?;
    if users.is_empty() {
        return Err(CredentialsError::NoUsers {
            path: path.to_owned(),
        });
    }
    Ok(users)
}

/// The password in `path`, surrounding white space (a trailing newline) removed.
pub fn read_password(path: &Path) -> Result<String, CredentialsError> {
    let password = read(path)?.trim().to_owned();
    if password.len() < MIN_PASSWORD_LEN {
        return Err(CredentialsError::ShortPassword {
            path: path.to_owned(),
            len: password.len(),
        });
    }
    Ok(password)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dictionary_lines_are_checked_and_named() {
        let ok = "operator: 0123456789abcdef\n\n  viewer:pass:with:colons\n";
        assert_eq!(parse_users(ok).unwrap(), ["operator", "viewer"]);
        assert_eq!(parse_users("").unwrap(), Vec::<String>::new());
        for (text, line, needle) in [
            ("a:0123456789ab\nnocolon\n", 2, "no `:`"),
            (":0123456789ab\n", 1, "user \"\""),
            ("#x:0123456789ab\n", 1, "user \"#x\""),
            ("a:short\n", 1, "5 bytes"),
            ("a:0123456789ab\n\na:0123456789ab\n", 3, "twice"),
        ] {
            let (l, reason) = parse_users(text).unwrap_err();
            assert_eq!(l, line, "{text:?}: {reason}");
            assert!(reason.contains(needle), "{text:?}: {reason}");
            assert!(!reason.contains("0123456789ab"), "no password in {reason}");
        }
    }

    #[test]
    fn files_name_themselves() {
        let dir = std::env::temp_dir().join(format!("lfd-cred-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("users");
        std::fs::write(&f, "\n\n").unwrap();
        let e = read_users(&f).unwrap_err();
        assert!(matches!(e, CredentialsError::NoUsers { .. }), "{e}");
        std::fs::write(&f, "op:0123456789ab\nbad\n").unwrap();
        let e = read_users(&f).unwrap_err();
        assert!(
            e.to_string().starts_with(&format!("{}:2:", f.display())),
            "{e}"
        );
        std::fs::write(&f, "short\n").unwrap();
        assert!(matches!(
            read_password(&f),
            Err(CredentialsError::ShortPassword { len: 5, .. })
        ));
        std::fs::write(&f, "0123456789abcdef\n").unwrap();
        assert_eq!(read_password(&f).unwrap(), "0123456789abcdef");
        assert!(matches!(
            read_password(&dir.join("none")),
            Err(CredentialsError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
