//! `lfdctl record` and `lfdctl view`: run `lfd-foxglove record` / `lfd-foxglove view` (found
//! beside lfdctl, as the stack launcher finds lfdd) in place of lfdctl, with the same
//! configuration, robot and prefix, so the Foxglove SDK links into that one binary only and
//! SIGTERM/SIGINT reach the recorder or server itself.

use std::ffi::OsString;
use std::net::IpAddr;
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

/// `lfdctl view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// TCP port Foxglove connects to (0: any free port; the one taken is printed).
    #[arg(long, value_name = "PORT", default_value_t = 8765)]
    pub port: u16,
    /// IP address to listen on: loopback unless told otherwise (0.0.0.0 for every
    /// interface; the protocol has no authentication).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Send joint states, link transforms and the loop's series every this many ticks
    /// (default 10: 100 Hz).
    #[arg(long, value_name = "K")]
    pub every_ticks: Option<u64>,
}

/// Replaces lfdctl with the recorder; returns only if that fails.
pub fn run(args: &RecordArgs, flags: &ConfigArgs, prefix: &str) -> anyhow::Result<bool> {
    let mut sub: Vec<OsString> = vec!["record".into(), "--out".into(), args.out.clone().into()];
    if let Some(s) = args.seconds {
        sub.extend(["--seconds".into(), s.to_string().into()]);
    }
    if let Some(k) = args.every_ticks {
        sub.extend(["--every-ticks".into(), k.to_string().into()]);
    }
    exec_foxglove(flags, prefix, &sub)
}

/// Replaces lfdctl with the live server; returns only if that fails.
pub fn run_view(args: &ViewArgs, flags: &ConfigArgs, prefix: &str) -> anyhow::Result<bool> {
    let mut sub: Vec<OsString> = vec![
        "view".into(),
        "--port".into(),
        args.port.to_string().into(),
        "--bind".into(),
        args.bind.to_string().into(),
    ];
    if let Some(k) = args.every_ticks {
        sub.extend(["--every-ticks".into(), k.to_string().into()]);
    }
    exec_foxglove(flags, prefix, &sub)
}

/// Replaces lfdctl with `lfd-foxglove [--config] [--robot] --prefix P <sub>`.
fn exec_foxglove(flags: &ConfigArgs, prefix: &str, sub: &[OsString]) -> anyhow::Result<bool> {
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
    cmd.arg("--prefix").arg(prefix).args(sub);
    let err = cmd.exec();
    bail!("starting {}: {err}", bin.display())
}
