//! The one stack launcher of lfd, used by `lfdctl demo`, `lfdctl soak` and the end-to-end
//! tests.
//!
//! A [`Stack`] starts lfd's processes (`lfd-plant`, `lfdd`, `lfd-client`, …) from one bin
//! directory, each with `--config <file>` (when there is one) and `--prefix <prefix>`, its
//! standard output and error appended to `<log_dir>/<name>.log`, and `STATE_DIRECTORY` in its
//! environment where the caller wants it. Processes are addressed by name: signal one, wait for
//! its exit with a deadline, stop it (SIGTERM, then SIGKILL after a timeout, reporting whether
//! it exited cleanly). Whatever is still running when the stack is dropped is killed.
//!
//! Conditions are awaited with [`wait_for`] / [`try_wait_for`]: polling with a deadline, never
//! sleeping and hoping. The daemon's `telemetry.csv` is read by one parser, [`Telemetry`],
//! whose errors name the file, the line and the field.
//!
//! The scenarios run against a stack (`lfdctl demo`, `lfdctl soak`) are made of the blocks of
//! [`scenario`]: the report folder, the pick-and-place processes in start order, waits that fail
//! as soon as a process exits ([`Stack::await_up`]), goal requests retried while the client
//! starts, the stop in dependency order ([`Stack::shutdown`]) and the daemon's run files
//! collected into the report ([`Stack::collect_run`]).
//!
//! The crate takes the iceoryx2 prefix as a string (callers make a unique one with
//! `lfd_ipc::unique_prefix`); of lfd-ipc it uses only the goal reply's codes and the names of
//! the daemon's histograms.
//!
//! ```no_run
//! use std::time::Duration;
//! use lfd_stack::{Stack, StackOptions, wait_for, DEFAULT_POLL};
//!
//! # fn main() -> Result<(), lfd_stack::Error> {
//! let dir = std::env::temp_dir().join("lfd-example");
//! let mut stack = Stack::new(StackOptions {
//!     prefix: "example_1".to_owned(),
//!     bin_dir: lfd_stack::current_exe_dir()?,
//!     log_dir: dir.clone(),
//!     config: None,
//!     state_base: dir.join("state"),
//!     state_directory_env: Some(dir.join("state")),
//! })?;
//! stack.spawn("lfd-plant", &[])?;
//! stack.spawn("lfdd", &[])?;
//! let up = wait_for(Duration::from_secs(10), DEFAULT_POLL, || {
//!     stack.state_dir().join("stats.json").exists().then_some(())
//! });
//! let stopped = stack.stop("lfdd", Duration::from_secs(10))?;
//! assert!(stopped.clean());
//! # let _ = up;
//! # Ok(())
//! # }
//! ```

mod error;
mod process;
pub mod scenario;
mod stack;
mod telemetry;
mod wait;

pub use error::{Error, Result};
pub use process::{Process, Stopped};
pub use stack::{Stack, StackOptions, current_exe_dir, test_bin_dir};
pub use telemetry::{JointTrace, Row, Telemetry};
pub use wait::{DEFAULT_POLL, try_wait_for, wait_for};
