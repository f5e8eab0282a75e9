//! lfd-zenoh-router: a Zenoh router from a `zenohd`-style JSON5 configuration, with this
//! build's Zenoh (TCP transport, user/password authentication, access control) and without
//! zenohd's plugins. It is the site router of README's "A site router" where `zenohd` is not
//! installed, and the router the e2e test runs that configuration on.
//!
//! `lfd-zenoh-router --config ROUTER.json5`: prints `lfd-zenoh-router: routing as <zid> on
//! [<endpoints>]` once it listens, routes until SIGTERM/SIGINT, then closes its session.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use zenoh::Wait;

#[derive(Parser)]
#[command(
    name = "lfd-zenoh-router",
    about = "A Zenoh router (mode \"router\") from a zenohd-style JSON5 configuration"
)]
struct Cli {
    /// The router's configuration (zenohd's format; `mode` must be "router").
    #[arg(long, short = 'c', value_name = "FILE")]
    config: PathBuf,
}

fn router_config(path: &PathBuf) -> anyhow::Result<zenoh::Config> {
    let config = zenoh::Config::from_file(path)
        .map_err(|e| anyhow::anyhow!("{}: not a Zenoh configuration: {e}", path.display()))?;
    let mode = config.get_json("mode").unwrap_or_default();
    anyhow::ensure!(
        mode == "\"router\"",
        "{}: mode is {mode}, a router needs mode: \"router\"",
        path.display()
    );
    Ok(config)
}

fn run(cli: &Cli) -> anyhow::Result<()> {
    let config = router_config(&cli.config)?;
    let listening = config.get_json("listen/endpoints").unwrap_or_default();
    lfd_rt::signals::install_stop_handler().context("installing SIGTERM/SIGINT handlers")?;
    // Returns once every listener is bound (a port in use fails here).
    let session = zenoh::open(config)
        .wait()
        .map_err(|e| anyhow::anyhow!("opening the router session: {e}"))?;
    eprintln!(
        "lfd-zenoh-router: routing as {} on {listening}",
        session.zid()
    );
    // The signal handler only sets a flag; the sessions live on Zenoh's own threads.
    while lfd_rt::signals::stop_requested().is_none() {
        std::thread::sleep(Duration::from_millis(100));
    }
    session
        .close()
        .wait()
        .map_err(|e| anyhow::anyhow!("closing the router session: {e}"))?;
    eprintln!("lfd-zenoh-router: stopped");
    Ok(())
}

fn main() -> ExitCode {
    match run(&Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lfd-zenoh-router: {e:#}");
            ExitCode::from(2)
        }
    }
}
