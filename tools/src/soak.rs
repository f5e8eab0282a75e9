//! `lfdctl soak --minutes N`: repeated pick-and-place moves against the real three-process
//! stack, reporting arrivals, final and tracking errors, deadline misses, faults and wake-up
//! latency.
//!
//! Starts `lfd-plant`, `lfdd` and `lfd-client` on a unique prefix (like `lfdctl demo`), then
//! alternates a "place" goal drawn uniformly from a conservative box around the shipped
//! demonstrations' goals with a "home" goal near their start — both placed for the robot like
//! the demonstrations themselves (`[client.demonstrations]`). Each move is one cycle: the goal
//! starts a new motion from where the arm is; the cycle arrives when the end frame first comes
//! within the arrival tolerance, is watched for `--hold-s` after that (the largest distance in
//! that window shows whether the arm stays there), and gives up at the timeout. The goal
//! sequence is a function of `--seed` only. A daemon in SafeStop is counted and reset, so one fault does not
//! end the soak. At the end every process is stopped with SIGTERM; the daemon's `stats.json`
//! gives the latency percentiles and its `telemetry.csv` the tracking errors `e1` per cycle.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use lfd_client::pick_and_place::{CycleKind, GoalSequence};
use lfd_client::{ClientConfig, ClientSection};
use lfd_config::Config;
use lfd_ipc::{ArmState, ControlCommand, ControlReplyReason, DaemonState, DaemonStatus};
use lfd_loop::{DaemonConfig, DaemonSection};
use lfd_stack::scenario::{Answer, POLL, STOP_ORDER, create_report_dir};
use lfd_stack::{StackOptions, try_wait_for};
use nalgebra::Vector3;

use crate::ConfigArgs;
use crate::arm::Arm;
use crate::pick_and_place::{Running, learn_model};

/// `lfdctl soak`.
#[derive(clap::Args, Debug)]
pub struct SoakArgs {
    /// How long to run, minutes (cycles in progress at the end are finished).
    #[arg(long, default_value_t = 10.0)]
    pub minutes: f64,
    /// Seed of the goal sequence (the same seed gives the same goals).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after this many cycles even if time remains.
    #[arg(long, value_name = "N")]
    pub max_cycles: Option<usize>,
    /// Motion duration τ_s (default: the client's configured one).
    #[arg(long, value_name = "S")]
    pub tau_s: Option<f64>,
    /// A cycle gives up this long past the motion's duration, s (the DMP's phase takes about
    /// 1.4 τ_s to bring the arm within a millimetre).
    #[arg(long, default_value_t = 5.0)]
    pub timeout_s: f64,
    /// After arrival, keep watching the end frame this long, s.
    #[arg(long, default_value_t = 1.0)]
    pub hold_s: f64,
    /// Report folder: logs, the daemon's state files, latency .hgrm files and plot,
    /// telemetry.csv, cycles.json, summary.json, index.html
    /// (default: ./lfd-soak-<unix seconds>).
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One move of the soak.
#[derive(Debug, Clone)]
struct Cycle {
    index: usize,
    kind: CycleKind,
    goal_m: [f64; 3],
    /// `None` if accepted, else the client's reason or the error.
    refused: Option<String>,
    arrived: bool,
    /// End-frame distance to the goal when the cycle ended (arrival or timeout).
    final_error_m: f64,
    /// The smallest distance seen during the cycle.
    min_error_m: f64,
    /// The distance at the first arm state after the motion ended (daemon back to holding).
    error_at_motion_end_m: Option<f64>,
    /// The largest distance in the `--hold-s` window after arrival.
    max_error_after_arrival_m: Option<f64>,
    /// Times the motion's tracking fell back to holding and resumed (e.g. a late setpoint).
    tracking_interruptions: u32,
    /// The fault, if the cycle ended with the daemon in SafeStop.
    safe_stop: Option<String>,
    duration_s: f64,
    start_tick: u64,
    end_tick: u64,
    deadline_misses: u64,
    faults: u64,
    /// Filled from the telemetry after the run (None: no telemetry row while tracking).
    max_tracking_error_rad: Option<f64>,
}

impl Cycle {
    /// A cycle to `goal_m` starting at `start_tick`, before anything happened.
    fn new(index: usize, kind: CycleKind, goal_m: [f64; 3], start_tick: u64) -> Cycle {
        Cycle {
            index,
            kind,
            goal_m,
            refused: None,
            arrived: false,
            final_error_m: f64::NAN,
            min_error_m: f64::INFINITY,
            error_at_motion_end_m: None,
            max_error_after_arrival_m: None,
            tracking_interruptions: 0,
            safe_stop: None,
            duration_s: 0.0,
            start_tick,
            end_tick: start_tick,
            deadline_misses: 0,
            faults: 0,
            max_tracking_error_rad: None,
        }
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "index": self.index,
            "kind": self.kind.as_str(),
            "goal_m": self.goal_m,
            "refused": self.refused,
            "arrived": self.arrived,
            "final_error_m": self.final_error_m,
            "min_error_m": self.min_error_m,
            "error_at_motion_end_m": self.error_at_motion_end_m,
            "max_error_after_arrival_m": self.max_error_after_arrival_m,
            "tracking_interruptions": self.tracking_interruptions,
            "safe_stop": self.safe_stop,
            "duration_s": self.duration_s,
            "start_tick": self.start_tick,
            "end_tick": self.end_tick,
            "deadline_misses": self.deadline_misses,
            "faults": self.faults,
            "max_tracking_error_rad": self.max_tracking_error_rad,
        })
    }
}

/// The telemetry rows the soak needs: tick, whether tracking, and max |e1| over the `joints`.
fn read_tracking_errors(path: &Path, joints: usize) -> anyhow::Result<Vec<(u64, bool, f64)>> {
    let t = crate::telemetry::read_joint_trace(path, joints)?;
    Ok((0..t.tick.len())
        .map(|k| {
            let e1 = t.e1[k].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            (t.tick[k], t.tracking[k], e1)
        })
        .collect())
}

/// What the soak has seen so far, across cycles.
struct Soak<'a> {
    /// The motion duration: `--tau-s`, else `client.tau_s`, else the model's demonstrated one.
    tau_s: f64,
    args: &'a SoakArgs,
    client: ClientConfig,
    daemon: DaemonConfig,
    arm: Arm,
    run: Running,
    status: Option<DaemonStatus>,
    arm_state: Option<ArmState>,
    cycles: Vec<Cycle>,
    resets: u64,
    fault_reasons: Vec<String>,
    process_lost: Option<String>,
    unrecovered: Option<String>,
    t0: Instant,
}

/// Runs `lfdctl soak`; returns whether every accepted cycle arrived with no fault, no deadline
/// miss and every process exiting cleanly.
pub fn run(args: &SoakArgs, flags: &ConfigArgs, config: &Config) -> anyhow::Result<bool> {
    if !(args.minutes.is_finite() && args.minutes > 0.0) {
        bail!("--minutes {}: expected a positive number", args.minutes);
    }
    if !(args.hold_s.is_finite() && args.hold_s >= 0.0) {
        bail!("--hold-s {}: expected a non-negative number", args.hold_s);
    }
    let arm = Arm::load(config)?;
    let report = create_report_dir(args.report_dir.as_deref(), "lfd-soak")?;
    let state_base = report.join("state");
    let (client, daemon) = (config.client()?, config.daemon()?);
    let (learning, _) = learn_model(&client, &report)?;
    let tau_s = args
        .tau_s
        .or(client.tau_s)
        .unwrap_or_else(|| learning.model.default_tau_s());
    let options = StackOptions {
        prefix: lfd_ipc::unique_prefix("soak"),
        bin_dir: lfd_stack::current_exe_dir()?,
        log_dir: report.clone(),
        config: flags.config.clone(),
        // The daemon appends the prefix to its base: the configured one, else
        // $STATE_DIRECTORY.
        state_base: daemon.state_dir.clone().unwrap_or(state_base.clone()),
        state_directory_env: Some(state_base),
    };
    let model = report.join("model.toml");
    let (run, holding) = Running::start(options, &model, flags.robot.as_deref(), "soak")?;
    let mut soak = Soak {
        args,
        client,
        daemon,
        arm,
        tau_s,
        run,
        status: Some(holding),
        arm_state: None,
        cycles: Vec::new(),
        resets: 0,
        fault_reasons: Vec::new(),
        process_lost: None,
        unrecovered: None,
        t0: Instant::now(),
    };
    soak.run_cycles()?;
    soak.finish(&report)
}

impl Soak<'_> {
    /// The cycles, until the time or the cycle count is up, a process is lost or a SafeStop
    /// cannot be reset.
    fn run_cycles(&mut self) -> anyhow::Result<()> {
        let soak_end = self.t0 + Duration::from_secs_f64(self.args.minutes * 60.0);
        let sequence = GoalSequence::new(self.args.seed, self.client.demonstrations);
        for (index, (kind, goal_m)) in sequence.enumerate() {
            if Instant::now() >= soak_end || self.args.max_cycles.is_some_and(|m| index >= m) {
                break;
            }
            if !self.recover(index)? {
                break;
            }
            let cycle = self.cycle(index, kind, goal_m)?;
            if !self.args.json {
                self.print_cycle(&cycle);
            }
            self.cycles.push(cycle);
            if self.process_lost.is_some() {
                break;
            }
        }
        Ok(())
    }

    /// A daemon in SafeStop is a finding; reset it so the soak goes on. `reset` is refused
    /// while the fault's cause persists (the arm still moving, a torque still saturated):
    /// retried for a while, then the soak ends with the finding (false).
    fn recover(&mut self, index: usize) -> anyhow::Result<bool> {
        if let Some(s) = self.run.status.receive_latest()? {
            self.status = Some(s);
        }
        let Some(s) = self
            .status
            .filter(|s| s.state() == Ok(DaemonState::SafeStop))
        else {
            return Ok(true);
        };
        let reason = s.fault().map_or("unknown", |f| f.as_str()).to_owned();
        if self.cycles.last().is_none_or(|c| c.safe_stop.is_none()) {
            self.fault_reasons
                .push(format!("between cycles, before {index}: {reason}"));
        }
        let run = &self.run;
        let mut last_answer = String::new();
        let back = try_wait_for::<_, anyhow::Error>(Duration::from_secs(10), POLL, || {
            let r = run.conn.control(ControlCommand::Reset)?;
            last_answer = ControlReplyReason::try_from(r.reason)
                .map_or("unknown", |r| r.as_str())
                .to_owned();
            std::thread::sleep(Duration::from_millis(400));
            Ok(run
                .status
                .receive_latest()?
                .filter(|s| s.state() == Ok(DaemonState::Holding)))
        })?;
        self.resets += 1;
        if back.is_none() {
            self.unrecovered = Some(format!(
                "SafeStop ({reason}) before cycle {index}: reset answered {last_answer} for 10 s"
            ));
            return Ok(false);
        }
        self.status = back;
        Ok(true)
    }

    /// One move: the goal sent (retried while the client answers not-ready, or not at all,
    /// as it does while it starts and right after a reset), then watched.
    fn cycle(&mut self, index: usize, kind: CycleKind, goal_m: [f64; 3]) -> anyhow::Result<Cycle> {
        let before = self.status.context("no daemon status")?;
        if let Some(a) = self.run.arm.receive_latest()? {
            self.arm_state = Some(a);
        }
        let start_tick = self.arm_state.map_or(0, |a| a.tick);
        let mut cycle = Cycle::new(index, kind, goal_m, start_tick);
        let patience = Duration::from_secs(if index == 0 { 20 } else { 5 });
        let request = crate::goal::goal_request(goal_m, None, self.args.tau_s, false);
        cycle.refused = match self.run.request(patience, &request) {
            Answer::Accepted => None,
            Answer::Refused(r) => Some(
                r.reason()
                    .map_or("unknown reason", |r| r.as_str())
                    .to_owned(),
            ),
            Answer::Unanswered(last) => Some(last),
        };
        let t0 = Instant::now();
        if cycle.refused.is_none() {
            self.watch(&mut cycle)?;
        }
        cycle.duration_s = t0.elapsed().as_secs_f64();
        if let Some(after) = self.status {
            cycle.deadline_misses = after.deadline_misses.saturating_sub(before.deadline_misses);
            cycle.faults = after.faults.saturating_sub(before.faults);
        }
        Ok(cycle)
    }

    /// Watches an accepted cycle until it has held for `--hold-s` after arrival, timed out,
    /// ended in SafeStop or lost a process.
    fn watch(&mut self, cycle: &mut Cycle) -> anyhow::Result<()> {
        let timeout = Duration::from_secs_f64(self.tau_s + self.args.timeout_s);
        let hold = Duration::from_secs_f64(self.args.hold_s);
        let t0 = Instant::now();
        let mut arrived_at: Option<Instant> = None;
        let mut tracking = TrackingWatch::default();
        while arrived_at.map_or(t0.elapsed() < timeout, |t| t.elapsed() < hold) {
            if let Some(a) = self.run.arm.receive_latest()? {
                self.arm_state = Some(a);
            }
            if let Some(s) = self.run.status.receive_latest()? {
                self.status = Some(s);
            }
            if let Some((name, s)) = self.run.stack.first_exited() {
                let index = cycle.index;
                self.process_lost = Some(format!("{name} exited during cycle {index} ({s})"));
            }
            if let Some(s) = self
                .status
                .filter(|s| s.state() == Ok(DaemonState::SafeStop))
            {
                let reason = s.fault().map_or("unknown", |f| f.as_str());
                self.fault_reasons
                    .push(format!("cycle {}: {reason}", cycle.index));
                cycle.safe_stop = Some(reason.to_owned());
                break;
            }
            if self.process_lost.is_some() {
                break;
            }
            if let Some(a) = self.arm_state {
                self.arm
                    .check_peer("lfdd's arm state", a.joint_count, a.arm_names_hash)?;
                let err = (self.arm.position_m(&a.q_rad) - Vector3::from(cycle.goal_m)).norm();
                tracking.observe(cycle, &a, err);
                if arrived_at.is_some() {
                    let m = cycle.max_error_after_arrival_m.get_or_insert(err);
                    *m = m.max(err);
                } else if err <= self.client.arrival_tolerance_m {
                    cycle.arrived = true;
                    arrived_at = Some(Instant::now());
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(())
    }

    fn print_cycle(&self, cycle: &Cycle) {
        let outcome = match (&cycle.refused, cycle.arrived) {
            (Some(r), _) => format!("refused: {r}"),
            (None, true) => "arrived".to_owned(),
            (None, false) => "NOT arrived".to_owned(),
        };
        let mm = |e: Option<f64>| e.map_or("-".to_owned(), |e| format!("{:.3}", e * 1000.0));
        println!(
            "[soak {:6.1} s] cycle {:4} {:5} goal ({:.3}, {:.3}, {:.3}) {outcome}: final error {:.3} mm (at motion end {}, min {:.3}, max after arrival {}) in {:.2} s, misses {}, faults {}, interruptions {}",
            self.t0.elapsed().as_secs_f64(),
            cycle.index,
            cycle.kind.as_str(),
            cycle.goal_m[0],
            cycle.goal_m[1],
            cycle.goal_m[2],
            cycle.final_error_m * 1000.0,
            mm(cycle.error_at_motion_end_m),
            cycle.min_error_m * 1000.0,
            mm(cycle.max_error_after_arrival_m),
            cycle.duration_s,
            cycle.deadline_misses,
            cycle.faults,
            cycle.tracking_interruptions,
        );
    }

    /// Stops the stack, writes the report and prints the result; whether the soak passed.
    fn finish(mut self, report: &Path) -> anyhow::Result<bool> {
        let final_status = self.run.status.receive_latest()?.or(self.status);
        if let Some(s) = final_status.filter(|s| s.state() == Ok(DaemonState::SafeStop)) {
            self.fault_reasons.push(format!(
                "at the end: {}",
                s.fault().map_or("unknown", |f| f.as_str())
            ));
        }
        // Stop everything gracefully; lfdd writes stats.json and flushes telemetry on SIGTERM.
        let clean = self.run.stack.shutdown(&STOP_ORDER);
        let healthy = self.process_lost.is_none() && clean;
        // Tracking errors per cycle: telemetry rows while tracking within the cycle's ticks.
        let telemetry_path = self.run.stack.telemetry_path();
        let telemetry = if telemetry_path.exists() {
            read_tracking_errors(&telemetry_path, self.arm.joint_count())?
        } else {
            Vec::new()
        };
        for c in &mut self.cycles {
            c.max_tracking_error_rad = telemetry
                .iter()
                .filter(|(tick, tracking, _)| {
                    *tracking && *tick >= c.start_tick && *tick <= c.end_tick
                })
                .map(|r| r.2)
                .reduce(f64::max);
        }
        let stats = self.run.stack.read_stats()?;
        let faults = final_status.map_or(0, |s| s.faults);
        let summary = self.summary(&telemetry, &stats, faults, healthy, report);
        std::fs::write(
            report.join("summary.json"),
            serde_json::to_vec_pretty(&summary)?,
        )?;
        let cycles: Vec<serde_json::Value> = self.cycles.iter().map(Cycle::json).collect();
        std::fs::write(
            report.join("cycles.json"),
            serde_json::to_vec_pretty(&cycles)?,
        )?;
        // The page shows the latency percentiles and plot from the report folder itself.
        self.run.stack.collect_run(report, ["telemetry.csv"])?;
        lfd_report::plot_hgrm_dir(report, &report.join("latency.svg"), "lfdd latency (soak)")?;
        let index = lfd_report::write_index(report, "lfdctl soak", &summary)?;
        if self.args.json {
            println!("{summary}");
        } else {
            print_result(&summary, self.args.hold_s, &index);
        }
        let misses = stats["deadline_misses"].as_u64().unwrap_or(u64::MAX);
        let arrived_all = summary["arrivals"] == summary["accepted"];
        Ok(healthy && self.unrecovered.is_none() && arrived_all && faults == 0 && misses == 0)
    }

    /// The soak's summary.json.
    fn summary(
        &self,
        telemetry: &[(u64, bool, f64)],
        stats: &serde_json::Value,
        faults: u64,
        healthy: bool,
        report: &Path,
    ) -> serde_json::Value {
        let accepted: Vec<&Cycle> = self.cycles.iter().filter(|c| c.refused.is_none()).collect();
        let max_of =
            |f: fn(&Cycle) -> Option<f64>| accepted.iter().filter_map(|c| f(c)).fold(0.0, f64::max);
        let max_tracking_error_rad = telemetry
            .iter()
            .filter(|r| r.1)
            .map(|r| r.2)
            .fold(0.0, f64::max);
        let tracking_interruptions: u32 = accepted.iter().map(|c| c.tracking_interruptions).sum();
        serde_json::json!({
            "seed": self.args.seed,
            "minutes": self.t0.elapsed().as_secs_f64() / 60.0,
            "tau_s": self.tau_s,
            "cycles": self.cycles.len(),
            "accepted": accepted.len(),
            "refused": self.cycles.len() - accepted.len(),
            "arrivals": accepted.iter().filter(|c| c.arrived).count(),
            "arrival_tolerance_m": self.client.arrival_tolerance_m,
            "max_final_error_m": max_of(|c| Some(c.final_error_m)),
            "max_error_at_motion_end_m": max_of(|c| c.error_at_motion_end_m),
            "hold_s": self.args.hold_s,
            "max_error_after_arrival_m": max_of(|c| c.max_error_after_arrival_m),
            "tracking_interruptions": tracking_interruptions,
            "max_tracking_error_rad": max_tracking_error_rad,
            "max_tracking_error_in_cycles_rad": max_of(|c| c.max_tracking_error_rad),
            "telemetry_every_ticks": self.daemon.telemetry_every_ticks,
            "ticks": stats["ticks"],
            "deadline_misses": stats["deadline_misses"],
            "overruns": stats["overruns"],
            "plant_late": stats["plant_late"],
            "setpoints_rejected": stats["setpoints_rejected"],
            "faults": faults,
            "fault_reasons": self.fault_reasons,
            "resets": self.resets,
            "wake_error_p99_ns": stats["histograms"]["wake_error_ns"]["p99"],
            "wake_error_max_ns": stats["histograms"]["wake_error_ns"]["max"],
            "compute_p99_ns": stats["histograms"]["compute_ns"]["p99"],
            "plant_rtt_p99_ns": stats["histograms"]["plant_rtt_ns"]["p99"],
            "process_lost": self.process_lost,
            "unrecovered_fault": self.unrecovered,
            "processes_exited_cleanly": healthy,
            "report_dir": report.display().to_string(),
        })
    }
}

/// The soak's one-line result.
fn print_result(s: &serde_json::Value, hold_s: f64, index: &Path) {
    let f = |key: &str| s[key].as_f64().unwrap_or(f64::NAN);
    let refused = s["refused"].as_u64().unwrap_or(0);
    println!(
        "{} cycles ({refused} refused), {} arrived within {:.1} mm; max error in the {hold_s} s after arrival {:.3} mm; max final error {:.3} mm; max tracking error {:.4} rad; tracking interruptions {}; deadline misses {}; faults {}; wake-up p99 {} ns",
        s["cycles"],
        s["arrivals"],
        f("arrival_tolerance_m") * 1000.0,
        f("max_error_after_arrival_m") * 1000.0,
        f("max_final_error_m") * 1000.0,
        f("max_tracking_error_rad"),
        s["tracking_interruptions"],
        s["deadline_misses"],
        s["faults"],
        s["wake_error_p99_ns"],
    );
    println!("report: {}", index.display());
}

/// Whether a cycle's motion ran, was interrupted (tracking fell back to holding and
/// resumed), and ended.
#[derive(Default)]
struct TrackingWatch {
    seen_tracking: bool,
    last_state: Option<DaemonState>,
}

impl TrackingWatch {
    /// Takes arm state `a`, at distance `err` from the goal, into `cycle`.
    fn observe(&mut self, cycle: &mut Cycle, a: &ArmState, err: f64) {
        cycle.final_error_m = err;
        cycle.min_error_m = cycle.min_error_m.min(err);
        cycle.end_tick = a.tick;
        let state = DaemonState::try_from(a.daemon_state).ok();
        match state {
            Some(DaemonState::Tracking) => {
                if self.seen_tracking && self.last_state == Some(DaemonState::Holding) {
                    cycle.tracking_interruptions += 1;
                }
                self.seen_tracking = true;
            }
            Some(DaemonState::Holding) if self.seen_tracking => {
                cycle.error_at_motion_end_m.get_or_insert(err);
            }
            _ => {}
        }
        self.last_state = state;
    }
}
