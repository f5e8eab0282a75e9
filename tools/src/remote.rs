//! `lfdctl --remote ENDPOINT …`: the stack commands through a robot's lfd-gateway over Zenoh,
//! printed by the same code as the local ones (`goal::report`, `daemon_cmds::control_report`,
//! the status rendering in `lfd_gateway::status`), and `fleet`, the view of every robot
//! reachable.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use lfd_gateway::net::Credentials;
use lfd_gateway::remote::{FleetEntry, Remote, fleet_json, fleet_text};
use lfd_gateway::status::{stats_json, status_text};
use lfd_gateway::wire::{Command, Refusal, WireControlReply, WireGoalReply, WireGoalRequest};
use lfd_ipc::{ControlCommand, GoalRequest};

use crate::arm::UsageError;
use crate::daemon_cmds::{StatsArgs, StatusArgs, control_report};
use crate::goal::{GoalArgs, ObstacleArgs, goal_of, obstacle_of, report};

/// Where the robot is and how to prove the right to command it.
pub struct RemoteTarget {
    /// Zenoh endpoints (`--remote`).
    pub endpoints: Vec<String>,
    /// The robot id (`--robot`), or the only one reachable.
    pub robot: Option<String>,
    /// The Zenoh user (`--user` or $LFD_USER).
    pub user: Option<String>,
    /// Its password's file (`--password-file` or $LFD_PASSWORD_FILE).
    pub password_file: Option<PathBuf>,
}

impl RemoteTarget {
    fn credentials(&self) -> anyhow::Result<Option<Credentials>> {
        match (&self.user, &self.password_file) {
            (None, None) => Ok(None),
            (Some(user), Some(path)) => Ok(Some(Credentials {
                user: user.clone(),
                password: lfd_config::credentials::read_password(path)
                    .context("--password-file")?,
            })),
            (Some(_), None) => Err(UsageError(
                "--user needs --password-file FILE (or $LFD_PASSWORD_FILE)".into(),
            )
            .into()),
            (None, Some(_)) => {
                Err(UsageError("--password-file needs --user NAME (or $LFD_USER)".into()).into())
            }
        }
    }

    fn open(&self) -> anyhow::Result<Remote> {
        Ok(Remote::open(&self.endpoints, self.credentials()?)?)
    }

    fn connect(&self) -> anyhow::Result<(Remote, String)> {
        let remote = self.open()?;
        let robot = remote.pick_robot(self.robot.as_deref())?;
        Ok((remote, robot))
    }

    fn command(&self, request: Option<&GoalRequest>) -> anyhow::Result<String> {
        let c = Command {
            request: request.map(WireGoalRequest::from),
        };
        Ok(serde_json::to_string(&c)?)
    }
}

/// Prints a gateway's refusal of `what` like a stack's (text or `--json`).
fn refused(what: &str, r: &Refusal, json: bool) -> bool {
    if json {
        println!(
            "{}",
            serde_json::json!({"accepted": false, "done": false, "reason": r.code, "detail": r.reason})
        );
    } else {
        println!("{what} refused: {} ({})", r.code, r.reason);
    }
    false
}

fn goal_request(
    t: &RemoteTarget,
    request: &GoalRequest,
    what: &str,
    json: bool,
    leaf: &str,
) -> anyhow::Result<bool> {
    let payload = t.command(Some(request))?;
    let (remote, robot) = t.connect()?;
    match remote.query(&robot, leaf, Some(payload))? {
        Ok(v) => {
            let reply: WireGoalReply =
                serde_json::from_value(v).context("the gateway's goal reply")?;
            Ok(report(what, &reply.to_reply(), json))
        }
        Err(r) => Ok(refused(what, &r, json)),
    }
}

/// `lfdctl --remote … goal`.
pub fn goal(args: &GoalArgs, t: &RemoteTarget) -> anyhow::Result<bool> {
    let (request, what) = goal_of(args)?;
    goal_request(t, &request, &what, args.json, "goal")
}

/// `lfdctl --remote … obstacle`.
pub fn obstacle(args: &ObstacleArgs, t: &RemoteTarget) -> anyhow::Result<bool> {
    let (request, what) = obstacle_of(args);
    goal_request(t, &request, &what, args.json, "obstacle")
}

/// `lfdctl --remote … reset|stop`.
pub fn control(command: ControlCommand, json: bool, t: &RemoteTarget) -> anyhow::Result<bool> {
    let leaf = command.as_str();
    let payload = t.command(None)?;
    let (remote, robot) = t.connect()?;
    match remote.query(&robot, leaf, Some(payload))? {
        Ok(v) => {
            let reply: WireControlReply =
                serde_json::from_value(v).context("the gateway's reply")?;
            Ok(control_report(command, &reply.to_reply(), json))
        }
        Err(r) => Ok(refused(leaf, &r, json)),
    }
}

fn status_of(remote: &Remote, robot: &str, leaf: &str) -> anyhow::Result<serde_json::Value> {
    match remote.query(robot, leaf, None)? {
        Ok(v) => Ok(v),
        Err(r) => anyhow::bail!("{leaf} of robot {robot}: {} ({})", r.code, r.reason),
    }
}

/// `lfdctl --remote … status`.
pub fn status(args: &StatusArgs, t: &RemoteTarget) -> anyhow::Result<()> {
    let (remote, robot) = t.connect()?;
    loop {
        let v = status_of(&remote, &robot, "status")?;
        if args.json {
            println!("{v}");
        } else {
            print!("{}", status_text(&v));
        }
        if !args.watch {
            return Ok(());
        }
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// `lfdctl --remote … stats` (JSON or text; the `.hgrm` files stay on the robot's host).
pub fn stats(args: &StatsArgs, t: &RemoteTarget) -> anyhow::Result<()> {
    if args.hgrm.is_some() || args.plot.is_some() || args.reset {
        return Err(UsageError(
            "stats --hgrm, --plot and --reset read or change the robot's state directory: run them on the robot's host".into(),
        )
        .into());
    }
    let (remote, robot) = t.connect()?;
    let v = status_of(&remote, &robot, "status")?;
    if args.json {
        println!("{}", stats_json(&v));
    } else {
        print!("{}", status_text(&v));
    }
    Ok(())
}

/// `lfdctl fleet`.
#[derive(clap::Args, Debug)]
pub struct FleetArgs {
    /// Print JSON: `{"robots":[{"id", "state", "fault", "uptime_s", "deadline_misses",
    /// "last_seen_ms"}]}`.
    #[arg(long)]
    pub json: bool,
    /// Keep printing, 4 times a second, until interrupted (one JSON document per line).
    #[arg(long)]
    pub watch: bool,
}

/// How long a one-shot `fleet` waits for the gateways' answers.
const FLEET_WAIT: Duration = lfd_gateway::remote::FLEET_WAIT;

fn print_fleet(entries: &[FleetEntry], json: bool) {
    if json {
        println!("{}", fleet_json(entries));
    } else {
        print!("{}", fleet_text(entries));
    }
}

fn age_ms(v: &serde_json::Value) -> Option<f64> {
    v["age_ms"].as_f64()
}

/// `lfdctl --remote … fleet`: every robot with a liveliness token or a status; returns false
/// when none is reachable.
pub fn fleet(args: &FleetArgs, t: &RemoteTarget) -> anyhow::Result<bool> {
    let remote = t.open()?;
    if !args.watch {
        let entries = remote.fleet(FLEET_WAIT)?;
        print_fleet(&entries, args.json);
        return Ok(!entries.is_empty());
    }
    // Watching: the status publications, timed here; a robot is kept (and shown stale) after
    // its status stops, and fresh again when it comes back.
    let sub = remote.watch_statuses()?;
    let mut seen: BTreeMap<String, (serde_json::Value, Instant)> = BTreeMap::new();
    let mut next_print = Instant::now() + Duration::from_millis(250);
    loop {
        while let Some(sample) = sub.try_recv().map_err(|e| anyhow::anyhow!("fleet: {e}"))? {
            if let Some(id) = lfd_gateway::wire::robot_of(sample.key_expr().as_str())
                && let Ok(text) = sample.payload().try_to_string()
                && let Ok(v) = serde_json::from_str::<serde_json::Value>(&text)
            {
                // Seen when the gateway received it from lfdd, not when it got here.
                let age =
                    Duration::from_secs_f64(age_ms(&v).unwrap_or(0.0).clamp(0.0, 3600e3) / 1e3);
                let at = Instant::now().checked_sub(age).unwrap_or_else(Instant::now);
                seen.insert(id.to_owned(), (v, at));
            }
        }
        if Instant::now() >= next_print {
            // A robot whose token shows but whose status never came is listed, stale.
            for id in remote.robots(Duration::from_millis(100))? {
                seen.entry(id)
                    .or_insert((serde_json::Value::Null, Instant::now()));
            }
            let entries: Vec<FleetEntry> = seen
                .iter()
                .map(|(id, (v, at))| FleetEntry {
                    id: id.clone(),
                    status: (!v.is_null()).then(|| v.clone()),
                    last_seen_ms: (!v.is_null()).then(|| at.elapsed().as_secs_f64() * 1e3),
                })
                .collect();
            print_fleet(&entries, args.json);
            next_print += Duration::from_millis(250);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
