//! `lfdctl record`: runs `lfd-foxglove record` (found beside lfdctl, as the stack launcher
//! finds lfdd) in place of lfdctl, with the same configuration, robot and prefix, so the
//! Foxglove SDK links into that one binary only and SIGTERM/SIGINT reach the recorder itself.

use std::os::unix::process::CommandExt as _;
use std::path::PathBuf;

use anyhow::bail;

use crate::ConfigArgs;

/// `lfdctl record`.
#[derive(clap::Args, Debug)]
pub struct RecordArgs {
    /// The MCAP file to write; a Foxglove layout goes beside it (`<stem>.layout.json`).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: PathBuf,
    /// Stop after this many seconds (default: at Ctrl-C / SIGTERM).
    #[arg(long, value_name = "S", value_parser = crate::arm::parse_positive)]
    pub seconds: Option<f64>,
    /// Log joint states, link transforms and the loop's series every this many ticks.
    #[arg(long, value_name = "K")]
    pub every_ticks: Option<u64>,
}

/// Replaces lfdctl with the recorder; returns only if that fails.
pub fn run(args: &RecordArgs, flags: &ConfigArgs, prefix: &str) -> anyhow::Result<bool> {
    let bin = lfd_stack::current_exe_dir()?.join("lfd-foxglove");
    if !bin.is_file() {
        bail!(
            "{} not found next to lfdctl; build it with `cargo build --release -p lfd-foxglove`",
            bin.display()
        );
    }
    let mut cmd = std::process::Command::new(&bin);
    if let Some(c) = &flags.config {
        cmd.arg("--config").arg(c);
    }
    if let Some(r) = &flags.robot {
        cmd.arg("--robot").arg(r);
    }
    cmd.arg("--prefix")
        .arg(prefix)
        .arg("record")
        .arg("--out")
        .arg(&args.out);
    if let Some(s) = args.seconds {
        cmd.arg("--seconds").arg(s.to_string());
    }
    if let Some(k) = args.every_ticks {
        cmd.arg("--every-ticks").arg(k.to_string());
    }
    let err = cmd.exec();
    bail!("starting {}: {err}", bin.display())
}
