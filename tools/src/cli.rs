//! lfdctl's command line: the subcommands, and the flags several of them share.
//!
//! Each subcommand takes only the shared flags it uses: `--config`/`--robot` where the
//! configuration is read, `--prefix` where a stack is addressed, `--remote`/`--user`/
//! `--password-file` where a command can go through a gateway. The same flags are accepted
//! before the subcommand too (`lfdctl --remote E status`, `lfdctl --config F demo`), as they
//! always were; [`Cli::common`] merges both places into one [`CommonArgs`].

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use lfd_config::{Config, ConfigError};

use crate::{daemon_cmds, demo, demos, goal, learn, model, record, remote, replay};
use crate::{rollout, sim, soak};

/// `--config`, `--robot`: where the configuration comes from. Global within the subcommand
/// that takes them, so `lfdctl model dynamics --robot ur5` and `lfdctl model --robot ur5
/// dynamics` both work.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ConfigArgs {
    /// TOML configuration file (embedded defaults when absent).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Robot preset: baxter-left, baxter-right, panda, ur5 (overrides the file's
    /// `[robot] preset`; default baxter-left unless the file names its own URDF; for `stats`
    /// through a gateway, the robot's id).
    #[arg(long, global = true, value_name = "NAME")]
    pub robot: Option<String>,
}

impl ConfigArgs {
    /// The configuration, or exit status 2 with the reason (file, key, value, allowed).
    pub fn load(&self) -> Result<Config, ExitCode> {
        let fail = |e: ConfigError| {
            eprintln!("lfdctl: {e}");
            ExitCode::from(2)
        };
        let config =
            Config::load_for(self.config.as_deref(), self.robot.as_deref()).map_err(fail)?;
        check_sections(&config).map_err(fail)?;
        Ok(config)
    }
}

/// Reads every section whose owner needs no arm model as that owner will, so a mistake in any
/// of them stops lfdctl before it starts a process, not only the process that reads it.
/// (`[plant]` and `[controller]` are checked against the arm model where a command builds it.)
fn check_sections(config: &Config) -> Result<(), ConfigError> {
    use lfd_client::ClientSection;
    use lfd_gateway::config::GatewaySection;
    use lfd_loop::DaemonSection;
    use lfd_plant::PlantProcessSection;
    config.daemon()?;
    config.plant_process()?;
    config.client()?;
    config.gateway()?;
    demo::demo_goals(config)?;
    Ok(())
}

/// `--prefix`: the stack a command addresses.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct PrefixArgs {
    /// iceoryx2 service-name prefix of the stack (default `lfd`, or $LFD_PREFIX).
    #[arg(long, global = true, value_name = "NAME")]
    pub prefix: Option<String>,
}

/// `--remote`, `--user`, `--password-file`: going through robots' gateways over Zenoh.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct RemoteArgs {
    /// Talk to robots through their lfd-gateway at this Zenoh endpoint (e.g.
    /// `tcp/10.0.0.5:7447`; repeatable) instead of the local stack.
    #[arg(long, global = true, value_name = "ENDPOINT")]
    pub remote: Vec<String>,
    /// Zenoh user to authenticate as with `--remote` (a user of the gateway's dictionary;
    /// default $LFD_USER).
    #[arg(long, global = true, value_name = "NAME")]
    pub user: Option<String>,
    /// File holding that user's password (default $LFD_PASSWORD_FILE); never the password
    /// itself on the command line, where other users see it in `ps`.
    #[arg(long, global = true, value_name = "FILE")]
    pub password_file: Option<PathBuf>,
}

/// The flags of a command on a running stack, local (`--prefix`) or remote (`--remote`).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TargetArgs {
    /// With `--remote`: the id of the robot to talk to (default: the only one reachable).
    #[arg(long, global = true, value_name = "ID")]
    pub robot: Option<String>,
    #[command(flatten)]
    pub prefix: PrefixArgs,
    #[command(flatten)]
    pub remote: RemoteArgs,
}

/// `lfdctl stats`: a stack (local or remote) whose state directory the configuration names.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct StatsTargetArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub prefix: PrefixArgs,
    #[command(flatten)]
    pub remote: RemoteArgs,
}

/// `lfdctl record` and `view`: a local stack and the configuration its recorder loads.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LocalStackArgs {
    #[command(flatten)]
    pub config: ConfigArgs,
    #[command(flatten)]
    pub prefix: PrefixArgs,
}

/// No shared flag.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct NoArgs {}

/// Every shared flag, wherever it was given: the one struct the commands read them from.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct CommonArgs {
    /// TOML configuration file (embedded defaults when absent), for the commands that read it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Robot preset (see each command's help); with `--remote`, the robot's id.
    #[arg(long, value_name = "NAME")]
    pub robot: Option<String>,
    /// iceoryx2 service-name prefix of the stack (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    pub prefix: Option<String>,
    /// A gateway's Zenoh endpoint, for status, stats, goal, obstacle, reset, stop, fleet.
    #[arg(long, value_name = "ENDPOINT")]
    pub remote: Vec<String>,
    /// Zenoh user for `--remote` (default $LFD_USER).
    #[arg(long, value_name = "NAME")]
    pub user: Option<String>,
    /// File holding that user's password (default $LFD_PASSWORD_FILE).
    #[arg(long, value_name = "FILE")]
    pub password_file: Option<PathBuf>,
}

impl CommonArgs {
    /// `--config` and `--robot`.
    pub fn config_args(&self) -> ConfigArgs {
        ConfigArgs {
            config: self.config.clone(),
            robot: self.robot.clone(),
        }
    }
}

/// A group of shared flags a subcommand takes; it overrides the same flags given before the
/// subcommand.
pub trait Shared {
    /// Writes the flags given here over `into`.
    fn merge_into(&self, into: &mut CommonArgs);
}

impl Shared for NoArgs {
    fn merge_into(&self, _: &mut CommonArgs) {}
}

impl Shared for ConfigArgs {
    fn merge_into(&self, into: &mut CommonArgs) {
        over(&mut into.config, &self.config);
        over(&mut into.robot, &self.robot);
    }
}

impl Shared for PrefixArgs {
    fn merge_into(&self, into: &mut CommonArgs) {
        over(&mut into.prefix, &self.prefix);
    }
}

impl Shared for RemoteArgs {
    fn merge_into(&self, into: &mut CommonArgs) {
        // clap has already copied these global values over the ones before the subcommand.
        if !self.remote.is_empty() {
            into.remote.clone_from(&self.remote);
        }
        over(&mut into.user, &self.user);
        over(&mut into.password_file, &self.password_file);
    }
}

impl Shared for TargetArgs {
    fn merge_into(&self, into: &mut CommonArgs) {
        over(&mut into.robot, &self.robot);
        self.prefix.merge_into(into);
        self.remote.merge_into(into);
    }
}

impl Shared for StatsTargetArgs {
    fn merge_into(&self, into: &mut CommonArgs) {
        self.config.merge_into(into);
        self.prefix.merge_into(into);
        self.remote.merge_into(into);
    }
}

impl Shared for LocalStackArgs {
    fn merge_into(&self, into: &mut CommonArgs) {
        self.config.merge_into(into);
        self.prefix.merge_into(into);
    }
}

fn over<T: Clone>(into: &mut Option<T>, value: &Option<T>) {
    if value.is_some() {
        into.clone_from(value);
    }
}

// A subcommand's own arguments `A` with the shared flags `S` it takes. (No doc comment: clap
// would take it for the subcommand's description.)
#[derive(clap::Args, Debug)]
pub struct With<S: clap::Args, A: clap::Args> {
    #[command(flatten)]
    pub shared: S,
    #[command(flatten)]
    pub args: A,
}

/// `lfdctl reset` and `lfdctl stop`.
#[derive(clap::Args, Debug)]
pub struct ControlArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Parser)]
#[command(
    name = "lfdctl",
    version,
    about = "Learning from demonstration on a hard real-time loop"
)]
pub struct Cli {
    /// The shared flags given before the subcommand.
    #[command(flatten)]
    pub common: CommonArgs,
    #[command(subcommand)]
    pub command: Command,
}

impl Cli {
    /// The shared flags: those before the subcommand, overridden by the subcommand's own.
    pub fn common(&self) -> CommonArgs {
        let mut c = self.common.clone();
        self.command.shared().merge_into(&mut c);
        c
    }
}

#[derive(Subcommand)]
pub enum Command {
    /// The main job: learn, start plant, daemon and client, run the pick-and-place with goal
    /// changes, stop gracefully, write a report.
    Demo(With<ConfigArgs, demo::DemoArgs>),
    /// Learn a motion model from demonstrations (GMM/GMR, FGMM, LSM) and report Table II.
    Learn(With<ConfigArgs, learn::LearnArgs>),
    /// Demonstration files: synthesize human-like pick-and-place demonstrations, or import
    /// them from a pose stream in an MCAP robot log.
    Demos(With<NoArgs, demos::DemosArgs>),
    /// Send a goal pose to the running motion (or start one) through lfd-client.
    Goal(With<TargetArgs, goal::GoalArgs>),
    /// Add, move or remove a spherical obstacle the running client keeps out of.
    Obstacle(With<TargetArgs, goal::ObstacleArgs>),
    /// The arm model: joints, limits, masses; rigid-body dynamics at a configuration.
    Model(With<ConfigArgs, model::ModelArgs>),
    /// The controller on a simulated clock: the paper's Fig. 11 experiment and more.
    Sim(With<ConfigArgs, sim::SimArgs>),
    /// Integrate a learned model offline as the client would: new goal, orientation, τ_s,
    /// obstacles; CSV of poses, JSON summary, SVG plot.
    Rollout(With<ConfigArgs, rollout::RolloutArgs>),
    /// Replay a daemon's logged inputs through the loop core and compare every tick.
    Replay(With<NoArgs, replay::ReplayArgs>),
    /// Repeated pick-and-place cycles to random reachable goals against a real stack.
    Soak(With<ConfigArgs, soak::SoakArgs>),
    /// Record a running stack to an MCAP file for Foxglove (runs lfd-foxglove record).
    Record(With<LocalStackArgs, record::RecordArgs>),
    /// Serve a running stack live to Foxglove over its WebSocket protocol (runs lfd-foxglove
    /// view); connect Foxglove to ws://HOST:PORT.
    View(With<LocalStackArgs, record::ViewArgs>),
    /// The daemon's state, counters and latency percentiles.
    Status(With<TargetArgs, daemon_cmds::StatusArgs>),
    /// Latency histograms of the running daemon (JSON, .hgrm files, SVG plot).
    Stats(With<StatsTargetArgs, daemon_cmds::StatsArgs>),
    /// Leave SafeStop once the fault's cause is gone.
    Reset(With<TargetArgs, ControlArgs>),
    /// Every robot reachable through `--remote`: id, state, fault, uptime, deadline misses,
    /// how long ago its status arrived (`stale` after 1 s).
    Fleet(With<RemoteArgs, remote::FleetArgs>),
    /// Ask the daemon for a controlled stop (hold, write reports, exit).
    Stop(With<TargetArgs, ControlArgs>),
}

impl Command {
    /// The shared flags given after the subcommand.
    fn shared(&self) -> &dyn Shared {
        match self {
            Command::Demo(w) => &w.shared,
            Command::Learn(w) => &w.shared,
            Command::Demos(w) => &w.shared,
            Command::Goal(w) => &w.shared,
            Command::Obstacle(w) => &w.shared,
            Command::Model(w) => &w.shared,
            Command::Sim(w) => &w.shared,
            Command::Rollout(w) => &w.shared,
            Command::Replay(w) => &w.shared,
            Command::Soak(w) => &w.shared,
            Command::Record(w) => &w.shared,
            Command::View(w) => &w.shared,
            Command::Status(w) => &w.shared,
            Command::Stats(w) => &w.shared,
            Command::Reset(w) => &w.shared,
            Command::Fleet(w) => &w.shared,
            Command::Stop(w) => &w.shared,
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser as _;

    use super::Cli;

    fn common(args: &[&str]) -> super::CommonArgs {
        Cli::try_parse_from(args).expect("parses").common()
    }

    #[test]
    fn a_shared_flag_after_the_subcommand_overrides_the_one_before() {
        let c = common(&[
            "lfdctl", "--robot", "ur5", "model", "--robot", "panda", "info",
        ]);
        assert_eq!(c.robot.as_deref(), Some("panda"));
        let c = common(&["lfdctl", "--robot", "ur5", "model", "info"]);
        assert_eq!(c.robot.as_deref(), Some("ur5"));
        let c = common(&[
            "lfdctl", "--remote", "tcp/a:1", "status", "--remote", "tcp/b:2",
        ]);
        assert_eq!(c.remote, ["tcp/b:2"]);
        let c = common(&["lfdctl", "--remote", "tcp/a:1", "status"]);
        assert_eq!(c.remote, ["tcp/a:1"]);
        let c = common(&["lfdctl", "--prefix", "p1", "stats", "--config", "x.toml"]);
        assert_eq!(c.prefix.as_deref(), Some("p1"));
        assert_eq!(c.config.as_deref(), Some(std::path::Path::new("x.toml")));
    }

    #[test]
    fn a_flag_a_subcommand_does_not_use_is_refused_after_it() {
        for args in [
            ["lfdctl", "learn", "--remote", "tcp/a:1"],
            ["lfdctl", "rollout", "--user", "u"],
            ["lfdctl", "demo", "--prefix", "p"],
            ["lfdctl", "replay", "--config", "c"],
        ] {
            let e = Cli::try_parse_from(args).err().expect("refused");
            assert_eq!(
                e.kind(),
                clap::error::ErrorKind::UnknownArgument,
                "{args:?}"
            );
        }
    }
}
