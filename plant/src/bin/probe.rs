//! lfd-plant-probe: measures a running lfd-plant the way lfdd drives it.
//!
//! It plays the daemon's part of the lockstep protocol at 1 kHz (absolute CLOCK_MONOTONIC
//! deadlines, hybrid wait), sends a gravity-compensating PD hold command for the tick of the
//! newest state (one per fresh state, as lfdd does), spins for the answer and records the round trip (command `sent_at_ns` →
//! state of that command received). With `--notify` it wakes an `event`-waiting plant.
//! With `--plant-pid` it reports the plant's CPU use over the run from `/proc`.
//!
//! `lfd-plant-probe --prefix NAME --seconds N [--notify] [--plant-pid PID]`

use std::time::Duration;

use anyhow::{Context, bail};
use clap::Parser;
use lfd_ipc::{IpcService, PlantState, ServiceNames, Topic, TorqueCommand};
use lfd_model::RobotSection;
use lfd_rt::clock::{WaitStrategy, monotonic_ns, wait_until};
use lfd_rt::latency::LatencyHistogram;
use nalgebra::SVector;

#[derive(Parser, Debug)]
#[command(
    name = "lfd-plant-probe",
    about = "Round-trip measurement against lfd-plant"
)]
struct Cli {
    /// Prefix the plant serves.
    #[arg(long)]
    prefix: String,
    /// Measurement length.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Notify `command_event` after each command (plant started with `--wait event`).
    #[arg(long)]
    notify: bool,
    /// The plant's pid, to report its CPU use.
    #[arg(long)]
    plant_pid: Option<u32>,
    /// How long to poll for each answer, µs (lfdd's `plant_wait_us` default).
    #[arg(long, default_value_t = 500)]
    answer_window_us: u64,
}

/// utime + stime of a process, in clock ticks.
fn cpu_ticks(pid: u32) -> anyhow::Result<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')').context("malformed /proc stat")?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let utime: u64 = fields.get(11).context("no utime")?.parse()?;
    let stime: u64 = fields.get(12).context("no stime")?.parse()?;
    Ok(utime + stime)
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let names = ServiceNames::new(&cli.prefix)?;
    let config = lfd_config::Config::default();
    // The embedded defaults' arm (Baxter's left, 7 joints): a probe of the IPC path, not of arms.
    let model = config.robot.load_model::<7>(&config.source)?;
    let arm = lfd_ipc::ArmIdentity::new(&config.robot.joints)?;
    let node = lfd_ipc::create_node::<IpcService>("lfd-plant-probe")?;
    let command = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(&node, &names)?;
    let state = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &names)?;
    let notifier = if cli.notify {
        Some(lfd_ipc::open_notifier::<IpcService>(
            &node,
            &names,
            Topic::CommandEvent,
        )?)
    } else {
        None
    };

    // The plant heartbeats every few ms: wait for its state.
    let give_up = monotonic_ns() + 5_000_000_000;
    let mut latest = loop {
        if let Some(s) = state.receive_latest()? {
            break s;
        }
        if monotonic_ns() > give_up {
            bail!("no state from a plant on '{}' within 5 s", cli.prefix);
        }
        std::thread::sleep(Duration::from_millis(1));
    };
    let hold_q = SVector::<f64, 7>::from(lfd_ipc::from_wire::<7>(&latest.q_rad));

    let period = 1_000_000u64;
    let wait = WaitStrategy::Hybrid {
        spin_window_ns: 100_000,
    };
    let mut rtt = LatencyHistogram::new();
    let (mut sent, mut answered, mut late, mut stale) = (0u64, 0u64, 0u64, 0u64);
    let mut used_seq = 0u64;
    let cpu0 = cli.plant_pid.map(cpu_ticks).transpose()?;
    let start = monotonic_ns();
    let end = start + (cli.seconds * 1e9) as u64;
    let mut deadline = start + period;
    let mut seq = 0u64;
    while deadline < end {
        wait_until(wait, deadline);
        if let Some(s) = state.receive_latest()? {
            latest = s;
        }
        // Like lfdd: one command per fresh state (a new `seq`), for that state's tick.
        if latest.seq == used_seq {
            stale += 1;
            deadline += period;
            continue;
        }
        used_seq = latest.seq;
        let q = SVector::<f64, 7>::from(lfd_ipc::from_wire::<7>(&latest.q_rad));
        let qdot = SVector::<f64, 7>::from(lfd_ipc::from_wire::<7>(&latest.qdot_rad_s));
        let tau = model.gravity(&q) + (hold_q - q) * 50.0 - qdot * 5.0;
        seq += 1;
        let sent_at = monotonic_ns();
        let mut cmd = TorqueCommand {
            seq,
            tick: latest.tick,
            sent_at_ns: sent_at,
            tau_nm: lfd_ipc::to_wire::<7>(&tau.into()),
            ..TorqueCommand::default()
        };
        lfd_ipc::ArmMessage::set_arm(&mut cmd, &arm);
        command.publish(&cmd)?;
        if let Some(n) = &notifier {
            n.notify()?;
        }
        sent += 1;
        let window_end = sent_at + cli.answer_window_us * 1000;
        loop {
            if let Some(s) = state.receive_latest()? {
                latest = s;
                if s.command_seq == seq {
                    rtt.record(monotonic_ns() - sent_at);
                    answered += 1;
                    break;
                }
            }
            if monotonic_ns() > window_end {
                late += 1;
                break;
            }
            std::hint::spin_loop();
        }
        deadline += period;
    }
    let elapsed_s = (monotonic_ns() - start) as f64 * 1e-9;
    let cpu = match (cli.plant_pid, cpu0) {
        (Some(pid), Some(t0)) => {
            // SAFETY: sysconf has no preconditions.
            let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
            Some((cpu_ticks(pid)? - t0) as f64 / hz / elapsed_s * 100.0)
        }
        _ => None,
    };
    let s = rtt.summary();
    println!(
        "commands {sent} answered {answered} late(>{} us) {late} ticks-without-fresh-state {stale} | rtt_ns p50 {} p90 {} p99 {} \
         p99.9 {} max {} | plant cpu {}",
        cli.answer_window_us,
        s.p50,
        s.p90,
        s.p99,
        s.p999,
        s.max,
        cpu.map_or("n/a".to_owned(), |c| format!("{c:.1}%"))
    );
    Ok(())
}
