//! The pick-and-place stack as `lfdctl demo` and `lfdctl soak` drive it: lfd-stack's processes,
//! with the daemon's status and arm-state topics and the client's goal service over iceoryx2.

use std::path::Path;
use std::time::Duration;

use anyhow::Context as _;
use lfd_client::ClientConfig;
use lfd_ipc::local::Connection;
use lfd_ipc::{ArmState, DaemonState, DaemonStatus, IpcService, Subscriber};
use lfd_motion::learning::{LearnOptions, Learning, learn};
use lfd_stack::scenario::{Answer, send_until_answered};
use lfd_stack::{Stack, StackOptions};

/// A running pick-and-place stack and lfdctl's ports on it.
pub(crate) struct Running {
    /// The processes.
    pub stack: Stack,
    /// The request side (goals, obstacles, control).
    pub conn: Connection,
    /// The daemon's status.
    pub status: Subscriber<IpcService, DaemonStatus>,
    /// The arm state the daemon republishes each tick.
    pub arm: Subscriber<IpcService, ArmState>,
}

/// A binary missing next to lfdctl is reported with how to build it.
pub(crate) fn with_build_hint(e: lfd_stack::Error) -> anyhow::Error {
    match e {
        lfd_stack::Error::MissingBinary { path, .. } => anyhow::anyhow!(
            "{} not found next to lfdctl; build everything with `cargo build --release --workspace --bins`",
            path.display()
        ),
        e => e.into(),
    }
}

impl Running {
    /// Starts plant, daemon and client (on `model`, with `--robot robot` if set) with
    /// `options`, and waits for lfdd to hold; returns the stack and that first holding status.
    pub fn start(
        options: StackOptions,
        model: &Path,
        robot: Option<&str>,
        role: &str,
    ) -> anyhow::Result<(Running, DaemonStatus)> {
        let prefix = options.prefix.clone();
        let mut stack = Stack::new(options)?;
        stack
            .spawn_pick_and_place(model, robot)
            .map_err(with_build_hint)?;
        let conn = Connection::open(&prefix, role)?;
        let status = conn.subscriber::<DaemonStatus>()?;
        let arm = conn.subscriber::<ArmState>()?;
        let holding = stack.await_up(
            Duration::from_secs(20),
            "lfdd did not reach holding within 20 s",
            "lfdd",
            |_| {
                Ok::<_, anyhow::Error>(
                    status
                        .receive_latest()?
                        .filter(|s| s.state() == Ok(DaemonState::Holding)),
                )
            },
        )?;
        let running = Running {
            stack,
            conn,
            status,
            arm,
        };
        Ok((running, holding))
    }

    /// Starts `name` in the stack with `args` (see [`Stack::spawn`]).
    pub fn spawn(&mut self, name: &str, args: &[&str]) -> anyhow::Result<()> {
        self.stack
            .spawn(name, args)
            .map(|_| ())
            .map_err(with_build_hint)
    }

    /// Sends `request` to the client until it is answered (see [`send_until_answered`]).
    pub fn request(&self, patience: Duration, request: &lfd_ipc::GoalRequest) -> Answer {
        send_until_answered(patience, || crate::goal::send(&self.conn, request))
    }
}

/// Learns the default model from the configured demonstrations and saves it as `model.toml` in
/// `report` (the client streams it, so a run does not depend on a file of the user's); the
/// learning and how many demonstrations it had.
pub(crate) fn learn_model(
    client: &ClientConfig,
    report: &Path,
) -> anyhow::Result<(Learning, usize)> {
    let demos = crate::learn::load_demos(None, client)?;
    let learning = learn(&demos, &LearnOptions::default()).context("learning the default model")?;
    learning.model.save(&report.join("model.toml"))?;
    Ok((learning, demos.len()))
}
