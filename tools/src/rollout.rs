//! `lfdctl rollout`: integrate a learned model offline exactly as the client does
//! (`lfd_motion::rollout`, the same `PoseDmp` stepping in 1 ms sub-steps), to a new goal
//! position and orientation, at another τ_s, around spherical obstacles; write the poses as CSV
//! (`t,x,y,z,qw,qx,qy,qz`), the summary as JSON, and a plot.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context as _, bail};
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
    /// Duration factor τ_s (s); default the learned one.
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

/// The goal orientation of `--goal-rpy` or `--goal-quat` (clap refuses both).
fn goal_orientation(args: &RolloutArgs) -> anyhow::Result<Option<UnitQuaternion<f64>>> {
    crate::arm::orientation_arg("--goal-quat", args.goal_rpy, args.goal_quat)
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
    let [r, p, y] = config.client.orientation_rpy_rad;
    let opts = RolloutOptions {
        target: PoseTarget {
            goal_m: args.goal,
            goal_orientation: goal_orientation(args)?,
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
        let g = s.goal_orientation;
        let out = serde_json::json!({
            "final_position_error_m": s.final_position_error_m,
            "final_orientation_error_rad": s.final_orientation_error_rad,
            "min_obstacle_clearance_m": s.min_obstacle_clearance_m,
            "samples": result.samples.len(),
            "duration_s": s.duration_s,
            "settled": s.settled,
            "tau_s": s.tau_s,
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
            "{} samples over {:.3} s (tau {:.3} s, {}): final position error {:.3e} m, \
             orientation error {:.3e} rad{}",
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
