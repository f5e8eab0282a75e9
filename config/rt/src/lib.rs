//! Real-time plumbing of the lfd processes: the clock every process that ticks waits by
//! (lfdd, lfd-plant, lfd-client, the probes), the real-time set-up of lfdd, lfd-plant and the
//! probes, the latency histograms they record and lfdctl reads back, and the stop signal and
//! systemd notification of the long-running processes. No IPC and nothing of an arm.
//!
//! * [`clock`]: CLOCK_MONOTONIC in nanoseconds and waiting for an absolute deadline by
//!   `clock_nanosleep(TIMER_ABSTIME)`, optionally spinning the last microseconds (and
//!   running a warm-up in that spin window, [`wait_until_warming`]) — never relative sleeps
//!   (they drift), never an event loop as the clock.
//! * [`setup`]: mlockall, SCHED_FIFO and CPU pinning before arming, each applied when
//!   permitted and reported as a warning when not; moving a non-real-time thread off the
//!   loop's CPU.
//! * [`latency`]: fixed-bound hdrhistograms that never resize, their summaries and the
//!   HdrHistogram percentile-distribution (`.hgrm`) text format, written and parsed.
//! * [`signals`]: SIGTERM/SIGINT turned into a flag the loops poll.
//! * [`notify`]: the systemd notification protocol (`READY=1`, `WATCHDOG=1`, `STATUS=`).
//! * [`alloc_count`]: a counting global allocator, for the tests that prove the loops
//!   allocate nothing after arming.

pub mod alloc_count;
pub mod clock;
pub mod latency;
pub mod notify;
pub mod setup;
pub mod signals;

pub use clock::{WaitStrategy, Woke, monotonic_ns, wait_until, wait_until_warming};
pub use latency::{LatencyHistogram, LatencySummary};
pub use setup::{RealtimeSetup, SetupReport};
