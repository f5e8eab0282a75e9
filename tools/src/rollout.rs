//! `lfdctl rollout`: integrate a learned model offline exactly as the client does
//! (`lfd_motion::rollout`, the same `PoseDmp` stepping in 1 ms sub-steps), from a new start and
//! to a new goal (position and orientation), at another τ_s (default the demonstrated duration),
//! around spherical obstacles; write the poses as CSV
//! (`t,x,y,z,qw,qx,qy,qz`), the summary as JSON, and a plot.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context as _, bail};
use lfd_client::ClientSection;
use lfd_config::Config;
use lfd_motion::learning::LearnedModel;
use lfd_motion::obstacle::{AvoidanceParams, MAX_OBSTACLES, Obstacle, Obstacles};
use lfd_motion::quaternion::angular_distance_rad;
use lfd_motion::rollout::{PoseTarget, Rollout, RolloutOptions, rollout};
use nalgebra::UnitQuaternion;

use crate::arm::{UsageError, parse_n, parse_positive};
use crate::svg::{Figure, Panel};

/// Arguments of `lfdctl rollout`.
#[derive(clap::Args, Debug)]
pub struct RolloutArgs {
    /// Learned model (TOML, from `lfdctl learn --out`).
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// Start position x,y,z (m); default the model's.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_n::<3>, allow_hyphen_values = true)]
    pub start: Option<[f64; 3]>,
    /// Start orientation as roll,pitch,yaw (rad, extrinsic X-Y-Z about the base frame's axes);
    /// default the model's.
    #[arg(long, value_name = "R,P,Y", value_parser = parse_n::<3>, allow_hyphen_values = true,
          conflicts_with = "start_quat")]
    pub start_rpy: Option<[f64; 3]>,
    /// Start orientation as a unit quaternion w,x,y,z.
    #[arg(long, value_name = "W,X,Y,Z", value_parser = parse_n::<4>, allow_hyphen_values = true)]
    pub start_quat: Option<[f64; 4]>,
    /// Goal position x,y,z (m); default the model's.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_n::<3>, allow_hyphen_values = true)]
    pub goal: Option<[f64; 3]>,
    /// Goal orientation as roll,pitch,yaw (rad, extrinsic X-Y-Z about the base frame's axes).
    #[arg(long, value_name = "R,P,Y", value_parser = parse_n::<3>, allow_hyphen_values = true,
          conflicts_with = "goal_quat")]
    pub goal_rpy: Option<[f64; 3]>,
    /// Goal orientation as a unit quaternion w,x,y,z.
    #[arg(long, value_name = "W,X,Y,Z", value_parser = parse_n::<4>, allow_hyphen_values = true)]
    pub goal_quat: Option<[f64; 4]>,
    /// Duration factor τ_s (s); default the demonstrations' mean duration kept in the model (1 s
    /// for a model file without `[timing]`).
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    pub tau: Option<f64>,
    /// A spherical obstacle x,y,z,radius (m); repeatable.
    #[arg(long, value_name = "X,Y,Z,R", value_parser = parse_n::<4>, allow_hyphen_values = true)]
    pub obstacle: Vec<[f64; 4]>,
    /// Spacing of the output samples (s, 1e-4 to 1); integration always uses ≤ 1 ms sub-steps.
    #[arg(long, value_name = "S", default_value_t = 0.01, value_parser = parse_positive,
          allow_hyphen_values = true)]
    pub dt: f64,
    /// Write the poses as CSV `t,x,y,z,qw,qx,qy,qz` here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write an SVG plot (position per axis and the angle to the goal orientation over time).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

/// A position flag's value inside the configured workspace box (`[client] workspace_min_m`,
/// `workspace_max_m`, where the client takes goals), else a usage error naming both.
fn in_workspace(flag: &str, p: Option<[f64; 3]>, config: &Config) -> anyhow::Result<()> {
    let client = config.client()?;
    let (lo, hi) = (client.workspace_min_m, client.workspace_max_m);
    if let Some(p) = p
        && (0..3).any(|i| !(lo[i]..=hi[i]).contains(&p[i]))
    {
        let [x, y, z] = p;
        bail!(UsageError(format!(
            "{flag} {x},{y},{z}: outside the workspace {lo:?}..{hi:?} m \
             ([client] workspace_min_m, workspace_max_m)"
        )));
    }
    Ok(())
}

/// Where τ_s comes from, said in the summary (and aloud for an old file).
fn tau_source(args: &RolloutArgs, model: &LearnedModel) -> &'static str {
    match (args.tau, model.timing) {
        (Some(_), _) => "--tau",
        (None, Some(_)) => "the demonstrations' mean duration",
        (None, None) => "1 s default: the model file has no [timing] (format_version < 4)",
    }
}

fn obstacles(list: &[[f64; 4]]) -> anyhow::Result<Obstacles> {
    if list.len() > MAX_OBSTACLES {
        bail!(UsageError(format!(
            "{} obstacles: at most {MAX_OBSTACLES}",
            list.len()
        )));
    }
    let mut o = Obstacles::with_capacity(list.len())?;
    for (i, [x, y, z, r]) in list.iter().enumerate() {
        o.add(Obstacle {
            id: i as u32,
            centre_m: [*x, *y, *z],
            radius_m: *r,
        })
        .map_err(|e| UsageError(format!("--obstacle {x},{y},{z},{r}: {e}")))?;
    }
    Ok(o)
}

/// Runs `lfdctl rollout`; the task orientation of a model without orientation is the
/// configured robot's (`[client] orientation_rpy_rad`), as the client holds it.
pub fn run(args: &RolloutArgs, config: &Config) -> anyhow::Result<()> {
    let model = LearnedModel::load(&args.model)
        .with_context(|| format!("--model {}", args.model.display()))?;
    in_workspace("--start", args.start, config)?;
    in_workspace("--goal", args.goal, config)?;
    let tau_from = tau_source(args, &model);
    if args.tau.is_none() && model.timing.is_none() {
        eprintln!(
            "lfdctl rollout: {}: no demonstrated duration in the file, τ_s defaults to {} s \
             (give --tau)",
            args.model.display(),
            model.default_tau_s()
        );
    }
    let [r, p, y] = config.client()?.orientation_rpy_rad;
    let orientation = crate::arm::orientation_arg;
    let opts = RolloutOptions {
        target: PoseTarget {
            start_m: args.start,
            start_orientation: orientation("--start-quat", args.start_rpy, args.start_quat)?,
            goal_m: args.goal,
            goal_orientation: orientation("--goal-quat", args.goal_rpy, args.goal_quat)?,
            tau_s: args.tau,
            task_orientation: UnitQuaternion::from_euler_angles(r, p, y),
        },
        dt_s: args.dt,
        avoidance: AvoidanceParams::default(),
        max_duration_s: None,
    };
    let result = rollout(&model, obstacles(&args.obstacle)?, &opts).map_err(|e| match e {
        lfd_motion::MotionError::GoalInObstacle(c) => {
            anyhow::Error::new(UsageError(format!("--goal / --obstacle: {c}")))
        }
        lfd_motion::MotionError::InvalidParam { field: "dt_s", .. } => {
            anyhow::Error::new(UsageError(format!("--dt {}: {e}", args.dt)))
        }
        e => anyhow::Error::new(e).context("rollout"),
    })?;
    if let Some(path) = &args.csv {
        std::fs::write(path, csv(&result))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot(&result, path)?;
    }
    let s = &result.summary;
    if args.json {
        let (g, q0) = (s.goal_orientation, s.start_orientation);
        let out = serde_json::json!({
            "final_position_error_m": s.final_position_error_m,
            "final_orientation_error_rad": s.final_orientation_error_rad,
            "min_obstacle_clearance_m": s.min_obstacle_clearance_m,
            "samples": result.samples.len(),
            "duration_s": s.duration_s,
            "settled": s.settled,
            "tau_s": s.tau_s,
            "tau_s_from": tau_from,
            "start_m": s.start_m,
            "start_wxyz": [q0.w, q0.i, q0.j, q0.k],
            "dt_s": args.dt,
            "goal_m": s.goal_m,
            "goal_wxyz": [g.w, g.i, g.j, g.k],
            "obstacle_margin_m": opts.avoidance.margin_m,
            "projected_steps": s.projected_steps,
            "model_has_orientation": model.orientation.is_some(),
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} samples over {:.3} s (tau {:.3} s from {tau_from}, {}): final position error \
             {:.3e} m, orientation error {:.3e} rad{}",
            result.samples.len(),
            s.duration_s,
            s.tau_s,
            if s.settled { "settled" } else { "NOT settled" },
            s.final_position_error_m,
            s.final_orientation_error_rad,
            s.min_obstacle_clearance_m
                .map_or(String::new(), |c| format!(
                    ", min obstacle clearance {c:.4} m"
                ))
        );
    }
    Ok(())
}

/// `t,x,y,z,qw,qx,qy,qz`, one row per sample.
fn csv(r: &Rollout) -> String {
    let mut s = String::with_capacity(80 * (r.samples.len() + 1));
    s.push_str("t,x,y,z,qw,qx,qy,qz\n");
    for p in &r.samples {
        let [x, y, z] = p.position_m;
        let q = p.orientation;
        let _ = writeln!(
            s,
            "{:.4},{x:.6},{y:.6},{z:.6},{:.6},{:.6},{:.6},{:.6}",
            p.t_s, q.w, q.i, q.j, q.k
        );
    }
    s
}

/// Position per axis over time, and the angle to the goal orientation over time.
fn plot(r: &Rollout, path: &std::path::Path) -> anyhow::Result<()> {
    let mut fig = Figure::new("Rollout", 2);
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        let mut p = Panel::new(
            &format!("{name} over time"),
            "t (s)",
            &format!("{name} (m)"),
        );
        let pts = r.samples.iter().map(|s| (s.t_s, s.position_m[a])).collect();
        p.line(name, pts, a).width = 2.0;
        let goal = r.summary.goal_m[a];
        let t_end = r.summary.duration_s;
        p.dashed("goal", vec![(0.0, goal), (t_end, goal)], 7);
        fig.panels.push(p);
    }
    let mut p = Panel::new("angle to the goal orientation", "t (s)", "angle (rad)");
    let g = r.summary.goal_orientation;
    let pts = r
        .samples
        .iter()
        .map(|s| (s.t_s, angular_distance_rad(&s.orientation, &g)))
        .collect();
    p.line("angle to goal", pts, 3).width = 2.0;
    fig.panels.push(p);
    Ok(fig.save(path)?)
}
