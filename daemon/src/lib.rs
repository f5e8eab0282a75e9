//! The runtime of `lfdd` around the one loop core ([`lfd_loop`]).
//!
//! * [`rt_loop`]: the armed loop thread — lfdd's iceoryx2 ports and the absolute-deadline
//!   clock under the one tick driver, [`lfd_loop::TickDriver`].
//! * [`supervisor`]: signals, systemd notification, status, `lfdctl` requests, files.
//! * [`report`]: the files of the state directory; [`record`]: its replay log.
//! * [`telemetry`]: what the loop thread hands to the supervisor.

pub mod record;
pub mod report;
pub mod rt_loop;
pub mod supervisor;
pub mod telemetry;

pub use lfd_loop::{JointVector, Reference};
