//! `lfdctl sim track`: the paper's controller experiment (section IV-C, Fig. 11) in one process
//! on a simulated clock — lfdd's loop core (CMAC-BLF, safety, hold, setpoint buffer) against
//! the plant with its unknown dynamics, lockstep at the control period, far faster than real
//! time — on the configured arm, whatever its joint count.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use lfd_client::ClientSection;
use lfd_config::{Config, for_joint_count};
use lfd_experiment::{Experiment, ExperimentError, TrackingConfig, TrackingReport, run_tracking};
use lfd_loop::CoreSection;
use lfd_model::ArmModel;
use lfd_model::RobotSection;
use lfd_sim::PlantSection;
use serde_json::{Map, Value, json};

use crate::arm::{UsageError, unsupported_joint_count};
use crate::svg::{Figure, Panel};

/// `lfdctl sim …`
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    #[command(subcommand)]
    command: SimCommand,
}

#[derive(clap::Subcommand, Debug)]
enum SimCommand {
    /// Track the experiment's trajectory with the CMAC-BLF controller and report the errors.
    Track(TrackArgs),
}

/// The experiments by command-line name.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ExperimentArg {
    /// Baxter's test: joint 4 (w0) = 0.5·sin(2πt/3) + 1.0, joint 5 (w1) = 0.5·cos(2πt/3) + 0.2
    /// rad, the others hold the neutral pose (arms of ≥ 6 joints whose limits allow it).
    PaperJoints,
    /// Every joint follows a sinusoid around the neutral pose sized from its limits, at once.
    AllJoints,
}

#[derive(clap::Args, Debug)]
struct TrackArgs {
    /// Which trajectory to track.
    #[arg(long, value_enum, default_value = "paper-joints")]
    experiment: ExperimentArg,
    /// Run with the update law (eq. 44) off: Ŵ stays zero (Fig. 11 a/c).
    #[arg(long)]
    no_learning: bool,
    /// Simulated duration, s.
    #[arg(long, default_value_t = 40.0, value_name = "S")]
    duration_s: f64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Write Fig. 11 (a)–(f) as SVG files into DIR (runs with and without learning).
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// Runs `lfdctl sim` on the loop core and plant of `config`, whatever the arm's joint count.
pub fn run(args: &SimArgs, config: &Config) -> anyhow::Result<()> {
    let n = config.robot.joint_count();
    for_joint_count!(n, run_on(args, config), unsupported_joint_count(n))
}

/// The run's settings for `learning` on the arm `model` of `config`: its loop core and plant,
/// the plant starting at the neutral pose the experiment is built around.
fn tracking_config<const N: usize>(
    t: &TrackArgs,
    config: &Config,
    model: &ArmModel<N>,
    learning: bool,
) -> anyhow::Result<TrackingConfig<N>> {
    let experiment = match t.experiment {
        ExperimentArg::PaperJoints => Experiment::PaperJoints,
        ExperimentArg::AllJoints => Experiment::AllJoints,
    };
    let mut core = config.core_params(model)?;
    core.controller.learning = learning;
    let mut plant = config.plant_params(model)?;
    let neutral = config
        .robot
        .neutral_for(model, config.origin_of("robot.neutral_rad"))?;
    plant.initial_q_rad = neutral;
    let mut c = TrackingConfig::new(experiment, core, plant);
    c.neutral_rad = neutral;
    c.duration_s = t.duration_s;
    c.lead_ticks = u64::from(config.client()?.lead_ticks);
    Ok(c)
}

/// One run; an experiment that does not fit the arm is the command line's mistake.
fn track<const N: usize>(
    model: &ArmModel<N>,
    config: &TrackingConfig<N>,
) -> anyhow::Result<TrackingReport<N>> {
    run_tracking(model, config).map_err(|e| match e {
        ExperimentError::Trajectory(e) => {
            anyhow::Error::new(UsageError(format!("--experiment: {e}")))
        }
        e => anyhow::Error::new(e).context("sim track"),
    })
}

fn run_on<const N: usize>(args: &SimArgs, config: &Config) -> anyhow::Result<()> {
    let SimCommand::Track(t) = &args.command;
    let model = config.robot.load_model::<N>(&config.source)?;
    let tracking = |learning| tracking_config(t, config, &model, learning);
    let learning = !t.no_learning;
    let started = Instant::now();
    let report = track(&model, &tracking(learning)?)?;
    let wall_s = started.elapsed().as_secs_f64();

    let mut written = Vec::new();
    if let Some(dir) = &t.plot {
        // Fig. 11 compares both runs; do the one not asked for as well.
        let other = track(&model, &tracking(!learning)?)?;
        let (on, off) = if learning {
            (&report, &other)
        } else {
            (&other, &report)
        };
        written = write_fig11(dir, on, off)?;
    }

    if t.json {
        let mut out = report_json(&report);
        out["wall_s"] = json!(wall_s);
        out["plots"] = json!(
            written
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
        );
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        print_report(&report, wall_s);
        for p in &written {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// The report as the JSON object of the issue, plus diagnostics.
fn report_json<const N: usize>(r: &TrackingReport<N>) -> Value {
    let mut joints = Map::new();
    for j in &r.joints {
        joints.insert(
            j.name.clone(),
            json!({
                "max_abs_error_rad_last_10s": j.max_abs_error_rad_last_10s,
                "rms_error_rad": j.rms_error_rad,
                "rms_error_rad_last_10s": j.rms_error_rad_last_10s,
                "max_abs_error_rad": j.max_abs_error_rad,
            }),
        );
    }
    let column_converged: Option<Map<String, Value>> = r.column_converged_s.map(|c| {
        r.joints
            .iter()
            .zip(c)
            .map(|(j, s)| (j.name.clone(), json!(s)))
            .collect()
    });
    json!({
        "experiment": r.experiment.name(),
        "joint_count": N,
        "learning": r.learning,
        "duration_s": r.duration_s,
        "joints": joints,
        "weights_converged_s": r.weights_converged_s,
        "column_converged_s": column_converged,
        "constraint_violations": r.constraint_violations,
        "faults": r.faults,
        "first_fault": r.first_fault.map(|(t, f)| json!({"t_s": t, "fault": f.to_string()})),
        "saturated_ticks": r.saturated_ticks,
        "core": {
            "final_state": r.final_state.as_str(),
            "safe_stops": r.safe_stops,
            "first_safe_stop": r.first_safe_stop.map(|(t, f)| json!({"t_s": t, "reason": f.as_str()})),
            "hold_entries": r.core.hold_entries,
            "setpoints_accepted": r.core.setpoints_accepted,
            "setpoints_rejected": r.core.setpoints_rejected.iter().sum::<u64>(),
            "last_setpoint_reject": r.core.last_reject.map(|x| x.as_str()),
            "setpoint_underruns": r.core.setpoint_underruns,
            "plant_late": r.core.plant_late,
        },
    })
}

fn print_report<const N: usize>(r: &TrackingReport<N>, wall_s: f64) {
    println!(
        "{} ({} learning): {:.1} s simulated in {:.3} s wall ({:.0}× real time)",
        r.experiment.name(),
        if r.learning { "with" } else { "without" },
        r.duration_s,
        wall_s,
        r.duration_s / wall_s.max(1e-9)
    );
    let w = r.joints.iter().map(|j| j.name.len()).fold(10, usize::max);
    println!(
        "{:<w$} {:>22} {:>16}",
        "joint", "max |e1| last 10 s rad", "RMS e1 rad"
    );
    for j in &r.joints {
        println!(
            "{:<w$} {:>22.5} {:>16.5}",
            j.name, j.max_abs_error_rad_last_10s, j.rms_error_rad
        );
    }
    match r.weights_converged_s {
        Some(s) => println!("weights converged (all column norms within 5 %) after {s:.2} s"),
        None => println!("weights: learning off"),
    }
    println!(
        "loop core: ends {}, {} safe stop(s), {} hold entries, {} setpoints accepted, {} rejected, {} underruns",
        r.final_state.as_str(),
        r.safe_stops,
        r.core.hold_entries,
        r.core.setpoints_accepted,
        r.core.setpoints_rejected.iter().sum::<u64>(),
        r.core.setpoint_underruns
    );
    println!(
        "constraint violations (|e1| ≥ k_b): {}   fault ticks: {}{}",
        r.constraint_violations,
        r.faults,
        r.first_fault
            .map(|(t, f)| format!(" (first at {t:.3} s: {f})"))
            .unwrap_or_default()
    );
}

/// (t, value) points of column `j` of a series.
fn column<const N: usize>(t_s: &[f64], rows: &[[f64; N]], j: usize) -> Vec<(f64, f64)> {
    t_s.iter().zip(rows).map(|(&t, r)| (t, r[j])).collect()
}

/// Saves `panels` as `dir/file` titled `title` (two panels a row) and adds it to `files`.
fn save_figure(
    dir: &Path,
    files: &mut Vec<PathBuf>,
    (file, title): (&str, &str),
    panels: Vec<Panel>,
) -> anyhow::Result<()> {
    let mut fig = Figure::new(title, panels.len().min(2));
    fig.panels = panels;
    let path = dir.join(file);
    fig.save(&path)?;
    files.push(path);
    Ok(())
}

/// Writes Fig. 11 (a)–(f) and returns the files written.
fn write_fig11<const N: usize>(
    dir: &Path,
    on: &TrackingReport<N>,
    off: &TrackingReport<N>,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let joints = &on.experiment.tracked_joints(N);
    let name = |j: usize| on.joints[j].name.as_str();
    let mut files = Vec::new();
    for (figure, r) in [
        (
            (
                "fig11a_tracking_no_learning.svg",
                "Fig. 11(a) without NN learning",
            ),
            off,
        ),
        (
            (
                "fig11b_tracking_learning.svg",
                "Fig. 11(b) with NN learning",
            ),
            on,
        ),
    ] {
        let s = &r.series;
        let panels = joints
            .iter()
            .map(|&j| {
                let mut p = Panel::new(name(j), "t (s)", "q (rad)");
                p.dashed("desired", column(&s.t_s, &s.q_d_rad, j), 0);
                p.line("actual", column(&s.t_s, &s.q_rad, j), 1);
                p
            })
            .collect();
        save_figure(dir, &mut files, figure, panels)?;
    }
    for (figure, r) in [
        (
            (
                "fig11c_errors_no_learning.svg",
                "Fig. 11(c) tracking errors without NN learning",
            ),
            off,
        ),
        (
            (
                "fig11d_errors_learning.svg",
                "Fig. 11(d) tracking errors with NN learning",
            ),
            on,
        ),
    ] {
        let s = &r.series;
        let mut p = Panel::new("e1 = q − q_d", "t (s)", "e1 (rad)");
        for (c, &j) in joints.iter().enumerate() {
            p.line(name(j), column(&s.t_s, &s.e1_rad, j), c);
        }
        save_figure(dir, &mut files, figure, vec![p])?;
    }
    write_fig11_nn(dir, &mut files, on, joints)?;
    Ok(files)
}

/// Fig. 11 (e) and (f): the NN's compensation torques and the norms of its weight columns.
fn write_fig11_nn<const N: usize>(
    dir: &Path,
    files: &mut Vec<PathBuf>,
    on: &TrackingReport<N>,
    joints: &[usize],
) -> anyhow::Result<()> {
    let name = |j: usize| on.joints[j].name.as_str();
    let s = &on.series;
    let mut p = Panel::new("compensation ŴᵀB", "t (s)", "torque (N·m)");
    for (c, &j) in joints.iter().enumerate() {
        p.line(name(j), column(&s.t_s, &s.compensation_nm, j), c);
    }
    let e = (
        "fig11e_compensation.svg",
        "Fig. 11(e) compensation torques of the NN",
    );
    save_figure(dir, files, e, vec![p])?;
    let mut all = Panel::new("‖Ŵ_j‖, every column (joint)", "t (s)", "norm");
    for j in 0..N {
        all.line(name(j), column(&s.t_s, &s.weight_column_norms, j), j);
    }
    // The shoulder's gravity columns dwarf the wrist's: show the tracked joints on their own.
    let mut tracked = Panel::new("‖Ŵ_j‖, tracked joints", "t (s)", "norm");
    for &j in joints {
        tracked.line(name(j), column(&s.t_s, &s.weight_column_norms, j), j);
    }
    let f = (
        "fig11f_weight_norms.svg",
        "Fig. 11(f) norm of each column of Ŵ",
    );
    save_figure(dir, files, f, vec![all, tracked])
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        sim: SimArgs,
    }

    #[test]
    fn parses_track_flags() {
        let cli = Cli::try_parse_from([
            "x",
            "track",
            "--experiment",
            "all-joints",
            "--no-learning",
            "--duration-s",
            "12.5",
            "--json",
            "--plot",
            "out",
        ])
        .unwrap();
        let SimCommand::Track(t) = cli.sim.command;
        assert_eq!(t.experiment, ExperimentArg::AllJoints);
        assert!(t.no_learning && t.json);
        assert_eq!(t.duration_s, 12.5);
        assert_eq!(t.plot, Some(PathBuf::from("out")));
        let cli = Cli::try_parse_from(["x", "track"]).unwrap();
        let SimCommand::Track(t) = cli.sim.command;
        assert_eq!(t.experiment, ExperimentArg::PaperJoints);
        assert!(!t.no_learning && !t.json);
        assert_eq!(t.duration_s, 40.0);
        assert!(Cli::try_parse_from(["x", "track", "--experiment", "paper"]).is_err());
    }
}
