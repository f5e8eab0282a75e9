//! Service names: every lfd service lives under one prefix (`--prefix`, `LFD_PREFIX`, default
//! `lfd`), so two full stacks on different prefixes run side by side without seeing each other.

use core::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

/// The default service-name prefix.
pub const DEFAULT_PREFIX: &str = "lfd";

/// Longest accepted prefix, in bytes. iceoryx2 allows 255-byte service names; the longest
/// suffix here is `/command_event` (14 bytes), so 64 leaves ample room.
pub const MAX_PREFIX_LEN: usize = 64;

/// Why a prefix was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PrefixError {
    /// The prefix is empty.
    Empty,
    /// The prefix is longer than [`MAX_PREFIX_LEN`].
    TooLong {
        /// The refused prefix.
        prefix: String,
        /// Its length in bytes.
        len: usize,
    },
    /// The prefix contains a character outside `[A-Za-z0-9_.-]` and inner `/`.
    InvalidChar {
        /// The refused prefix.
        prefix: String,
        /// The offending character.
        ch: char,
        /// Its byte index.
        index: usize,
    },
    /// The prefix starts or ends with `/` or contains `//`.
    BadSeparator {
        /// The refused prefix.
        prefix: String,
    },
}

impl fmt::Display for PrefixError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PrefixError::Empty => write!(f, "invalid prefix: it is empty"),
            PrefixError::TooLong { prefix, len } => write!(
                f,
                "invalid prefix '{prefix}': {len} bytes long, at most {MAX_PREFIX_LEN} allowed"
            ),
            PrefixError::InvalidChar { prefix, ch, index } => write!(
                f,
                "invalid prefix '{prefix}': character {ch:?} at byte {index}; allowed are \
                 A-Z a-z 0-9 _ . - and '/' between segments"
            ),
            PrefixError::BadSeparator { prefix } => write!(
                f,
                "invalid prefix '{prefix}': '/' may only separate non-empty segments"
            ),
        }
    }
}

impl std::error::Error for PrefixError {}

/// Checks a prefix: 1..=[`MAX_PREFIX_LEN`] bytes of `[A-Za-z0-9_.-]`, segments separated by
/// single `/`.
pub fn validate_prefix(prefix: &str) -> Result<(), PrefixError> {
    if prefix.is_empty() {
        return Err(PrefixError::Empty);
    }
    if prefix.len() > MAX_PREFIX_LEN {
        return Err(PrefixError::TooLong {
            prefix: prefix.to_owned(),
            len: prefix.len(),
        });
    }
    for (index, ch) in prefix.char_indices() {
        let ok = ch.is_ascii_alphanumeric() || matches!(ch, '_' | '.' | '-' | '/');
        if !ok {
            return Err(PrefixError::InvalidChar {
                prefix: prefix.to_owned(),
                ch,
                index,
            });
        }
    }
    if prefix.starts_with('/') || prefix.ends_with('/') || prefix.contains("//") {
        return Err(PrefixError::BadSeparator {
            prefix: prefix.to_owned(),
        });
    }
    Ok(())
}

/// The prefix a binary should use: the `--prefix` value if given, else `LFD_PREFIX` if set
/// and non-empty, else [`DEFAULT_PREFIX`]; validated.
pub fn resolve_prefix(cli: Option<&str>) -> Result<String, PrefixError> {
    let env = std::env::var("LFD_PREFIX").ok().filter(|v| !v.is_empty());
    let prefix = match (cli, env) {
        (Some(p), _) => p.to_owned(),
        (None, Some(p)) => p,
        (None, None) => DEFAULT_PREFIX.to_owned(),
    };
    validate_prefix(&prefix)?;
    Ok(prefix)
}

/// A prefix unique to this process and call, for tests that start real processes
/// (`<tag>_<pid>_<nanos>_<counter>`); it passes [`validate_prefix`] for tags of
/// `[A-Za-z0-9_-]` up to 20 bytes.
pub fn unique_prefix(tag: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = crate::monotonic_now_ns() % 1_000_000_000_000;
    format!("{tag}_{}_{nanos}_{n}", std::process::id())
}

/// Every service the lfd processes talk over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    /// [`crate::PlantState`], plant → daemon.
    State,
    /// [`crate::TorqueCommand`], daemon → plant.
    Command,
    /// [`crate::Setpoint`], client → daemon.
    Setpoint,
    /// Request-response service: [`crate::GoalRequest`] lfdctl → client, answered by a
    /// [`crate::GoalReply`].
    Goal,
    /// [`crate::ArmState`], daemon → clients.
    ArmState,
    /// [`crate::DaemonStatus`], daemon → lfdctl (10 Hz).
    Status,
    /// Request-response service: [`crate::ControlRequest`] lfdctl → daemon, answered by a
    /// [`crate::ControlReply`].
    Control,
    /// Event service: the daemon notifies after publishing a command (plant `event` wait).
    CommandEvent,
    /// Event service: the plant notifies after publishing a state.
    StateEvent,
    /// [`crate::LoopTelemetry`], daemon's supervisor → recorders and viewers (every tick).
    Telemetry,
    /// [`crate::MotionScene`], client → recorders and viewers (on change).
    Scene,
}

impl Topic {
    /// Every topic.
    pub const ALL: [Topic; 11] = [
        Topic::State,
        Topic::Command,
        Topic::Setpoint,
        Topic::Goal,
        Topic::ArmState,
        Topic::Status,
        Topic::Control,
        Topic::CommandEvent,
        Topic::StateEvent,
        Topic::Telemetry,
        Topic::Scene,
    ];

    /// The suffix after `<prefix>/`.
    pub const fn suffix(self) -> &'static str {
        match self {
            Topic::State => "state",
            Topic::Command => "command",
            Topic::Setpoint => "setpoint",
            Topic::Goal => "goal",
            Topic::ArmState => "arm_state",
            Topic::Status => "status",
            Topic::Control => "control",
            Topic::CommandEvent => "command_event",
            Topic::StateEvent => "state_event",
            Topic::Telemetry => "telemetry",
            Topic::Scene => "scene",
        }
    }
}

/// The full iceoryx2 service names of one stack, built from its prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    prefix: String,
}

impl ServiceNames {
    /// Validates `prefix` and builds the names `<prefix>/state`, `<prefix>/command`, ….
    pub fn new(prefix: &str) -> Result<Self, PrefixError> {
        validate_prefix(prefix)?;
        Ok(Self {
            prefix: prefix.to_owned(),
        })
    }

    /// The prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// `<prefix>/<suffix of topic>`.
    pub fn name(&self, topic: Topic) -> String {
        format!("{}/{}", self.prefix, topic.suffix())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_prefix_slash_suffix() {
        let names = ServiceNames::new("lfd").unwrap();
        assert_eq!(names.name(Topic::State), "lfd/state");
        assert_eq!(names.name(Topic::Command), "lfd/command");
        assert_eq!(names.name(Topic::Setpoint), "lfd/setpoint");
        assert_eq!(names.name(Topic::Goal), "lfd/goal");
        assert_eq!(names.name(Topic::Status), "lfd/status");
        assert_eq!(names.name(Topic::Control), "lfd/control");
        let nested = ServiceNames::new("site-a/arm_1").unwrap();
        assert_eq!(nested.name(Topic::ArmState), "site-a/arm_1/arm_state");
    }

    #[test]
    fn suffixes_are_distinct() {
        let mut seen = std::collections::HashSet::new();
        for t in Topic::ALL {
            assert!(seen.insert(t.suffix()), "{t:?}");
        }
    }

    #[test]
    fn prefix_validation_rejects_with_clear_errors() {
        assert_eq!(validate_prefix(""), Err(PrefixError::Empty));
        let long = "a".repeat(MAX_PREFIX_LEN + 1);
        assert!(matches!(
            validate_prefix(&long),
            Err(PrefixError::TooLong { len, .. }) if len == MAX_PREFIX_LEN + 1
        ));
        assert!(validate_prefix(&"a".repeat(MAX_PREFIX_LEN)).is_ok());
        let err = validate_prefix("lfd test").unwrap_err();
        assert_eq!(
            err,
            PrefixError::InvalidChar {
                prefix: "lfd test".into(),
                ch: ' ',
                index: 3
            }
        );
        assert!(err.to_string().contains("' '"));
        for bad in ["/lfd", "lfd/", "a//b"] {
            assert!(matches!(
                validate_prefix(bad),
                Err(PrefixError::BadSeparator { .. })
            ));
        }
        assert!(validate_prefix("iox2://x").is_err());
        assert!(validate_prefix("lfd_test-1.2/x").is_ok());
    }

    #[test]
    fn unique_prefixes_are_valid_and_distinct() {
        let a = unique_prefix("ipc_test");
        let b = unique_prefix("ipc_test");
        assert_ne!(a, b);
        validate_prefix(&a).unwrap();
    }

    #[test]
    fn cli_prefix_wins() {
        assert_eq!(resolve_prefix(Some("abc")).unwrap(), "abc");
        assert!(resolve_prefix(Some("a b")).is_err());
    }
}
