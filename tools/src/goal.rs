//! `lfdctl goal X Y Z [--rpy R,P,Y | --quat W,X,Y,Z]` and `lfdctl obstacle add|move|remove`:
//! requests on lfd-client's goal service, answered with the client's accept/refuse reason.

use lfd_ipc::{
    GoalFlags, GoalReply, GoalReplyReason, GoalRequest, MESSAGE_VERSION, MotionRequestKind,
    monotonic_now_ns,
};
use nalgebra::UnitQuaternion;

use crate::arm::{orientation_arg, parse_n};
use lfd_ipc::local::Connection;

/// A point in the base frame, as three positional numbers X Y Z (m).
#[derive(clap::Args, Debug)]
pub struct Xyz {
    /// x, m.
    #[arg(allow_hyphen_values = true)]
    pub x: f64,
    /// y, m.
    #[arg(allow_hyphen_values = true)]
    pub y: f64,
    /// z, m.
    #[arg(allow_hyphen_values = true)]
    pub z: f64,
}

impl Xyz {
    fn array(&self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }
}

/// `lfdctl goal`.
#[derive(clap::Args, Debug)]
pub struct GoalArgs {
    /// Goal position of the end frame in the base frame.
    #[command(flatten)]
    pub at: Xyz,
    /// Goal orientation as roll,pitch,yaw (rad, extrinsic X-Y-Z about the base frame's axes);
    /// default the learned goal orientation (or the running motion's, for a retarget).
    #[arg(long, value_name = "R,P,Y", value_parser = parse_n::<3>, allow_hyphen_values = true,
          conflicts_with = "quat")]
    pub rpy: Option<[f64; 3]>,
    /// Goal orientation as a unit quaternion w,x,y,z.
    #[arg(long, value_name = "W,X,Y,Z", value_parser = parse_n::<4>, allow_hyphen_values = true)]
    pub quat: Option<[f64; 4]>,
    /// Motion duration τ_s (default: the client's configured one).
    #[arg(long, value_name = "S")]
    pub tau_s: Option<f64>,
    /// Start a new motion from where the arm is, instead of moving the running motion's goal.
    #[arg(long)]
    pub restart: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// A goal request: position, optional orientation and τ_s, retarget or a new motion.
pub fn goal_request(
    xyz: [f64; 3],
    orientation: Option<UnitQuaternion<f64>>,
    tau_s: Option<f64>,
    retarget: bool,
) -> GoalRequest {
    let mut flags = GoalFlags::EMPTY;
    flags.set(GoalFlags::HAS_TAU, tau_s.is_some());
    flags.set(GoalFlags::RETARGET, retarget);
    flags.set(GoalFlags::HAS_ORIENTATION, orientation.is_some());
    let q = orientation.unwrap_or_else(UnitQuaternion::identity);
    GoalRequest {
        version: MESSAGE_VERSION,
        flags: flags.0,
        stamp_ns: monotonic_now_ns(),
        xyz_m: xyz,
        tau_s: tau_s.unwrap_or(0.0),
        orientation_wxyz: [q.w, q.i, q.j, q.k],
        ..GoalRequest::default()
    }
}

/// Sends a goal and waits for the client's answer.
pub fn send_goal(
    conn: &Connection,
    xyz: [f64; 3],
    tau_s: Option<f64>,
    retarget: bool,
) -> anyhow::Result<GoalReply> {
    send(conn, &goal_request(xyz, None, tau_s, retarget))
}

/// Sends any request of the goal service and waits for the client's answer.
pub fn send(conn: &Connection, request: &GoalRequest) -> anyhow::Result<GoalReply> {
    Ok(conn.goal("goal", request)?)
}

/// A reply's reason in words (the code's name, or what was wrong with the code), for messages.
pub(crate) fn reason_words<T: std::fmt::Display, E: std::fmt::Display>(r: Result<T, E>) -> String {
    match r {
        Ok(reason) => reason.to_string(),
        Err(e) => e.to_string(),
    }
}

/// Prints the answer to `what` (text or `--json`); returns whether it was accepted.
pub(crate) fn report(what: &str, r: &GoalReply, json: bool) -> bool {
    let reason = r.reason().unwrap_or(GoalReplyReason::NotReady);
    let accepted = r.accepted == 1;
    if json {
        println!(
            "{}",
            serde_json::json!({
                "accepted": accepted,
                "reason": if accepted { serde_json::Value::Null } else { reason.as_str().into() },
            })
        );
    } else if accepted {
        println!("{what} accepted");
    } else {
        println!("{what} refused: {}", reason.as_str());
    }
    accepted
}

/// `lfdctl goal`'s request and its name in the answer (`goal X Y Z`).
pub(crate) fn goal_of(args: &GoalArgs) -> anyhow::Result<(GoalRequest, String)> {
    let orientation = orientation_arg("--quat", args.rpy, args.quat)?;
    let request = goal_request(args.at.array(), orientation, args.tau_s, !args.restart);
    let [x, y, z] = args.at.array();
    Ok((request, format!("goal {x} {y} {z}")))
}

/// Runs `lfdctl goal`; returns whether the goal was accepted.
pub fn run(args: &GoalArgs, prefix: &str) -> anyhow::Result<bool> {
    let (request, what) = goal_of(args)?;
    let conn = Connection::open(prefix, "goal")?;
    let r = send(&conn, &request)?;
    Ok(report(&what, &r, args.json))
}

/// `lfdctl obstacle`.
#[derive(clap::Args, Debug)]
pub struct ObstacleArgs {
    #[command(subcommand)]
    pub action: ObstacleAction,
    /// Print JSON.
    #[arg(long, global = true)]
    pub json: bool,
}

/// What to do with an obstacle.
#[derive(clap::Subcommand, Debug)]
pub enum ObstacleAction {
    /// Add a sphere the motion keeps out of, under a new id.
    Add(SphereArgs),
    /// Move and/or resize an obstacle (also mid-motion).
    Move(SphereArgs),
    /// Remove an obstacle.
    Remove {
        /// The obstacle's id.
        id: u32,
    },
}

/// An obstacle's id, centre and radius.
#[derive(clap::Args, Debug)]
pub struct SphereArgs {
    /// The obstacle's id.
    pub id: u32,
    /// Centre in the base frame.
    #[command(flatten)]
    pub centre: Xyz,
    /// Radius, m.
    pub r: f64,
}

/// An obstacle request.
pub fn obstacle_request(kind: MotionRequestKind, id: u32, xyz: [f64; 3], r: f64) -> GoalRequest {
    GoalRequest {
        version: MESSAGE_VERSION,
        stamp_ns: monotonic_now_ns(),
        kind: kind.code(),
        obstacle_id: id,
        xyz_m: xyz,
        radius_m: r,
        ..GoalRequest::default()
    }
}

/// `lfdctl obstacle`'s request and its name in the answer.
pub(crate) fn obstacle_of(args: &ObstacleArgs) -> (GoalRequest, String) {
    match &args.action {
        ObstacleAction::Add(s) | ObstacleAction::Move(s) => {
            let (kind, verb) = match args.action {
                ObstacleAction::Add(_) => (MotionRequestKind::ObstacleAdd, "add"),
                _ => (MotionRequestKind::ObstacleMove, "move"),
            };
            let [x, y, z] = s.centre.array();
            (
                obstacle_request(kind, s.id, [x, y, z], s.r),
                format!("obstacle {verb} {} {x} {y} {z} {}", s.id, s.r),
            )
        }
        ObstacleAction::Remove { id } => (
            obstacle_request(MotionRequestKind::ObstacleRemove, *id, [0.0; 3], 0.0),
            format!("obstacle remove {id}"),
        ),
    }
}

/// Runs `lfdctl obstacle`; returns whether the change was accepted.
pub fn run_obstacle(args: &ObstacleArgs, prefix: &str) -> anyhow::Result<bool> {
    let (request, what) = obstacle_of(args);
    let conn = Connection::open(prefix, "goal")?;
    let r = send(&conn, &request)?;
    Ok(report(&what, &r, args.json))
}

#[cfg(test)]
mod tests {
    use super::reason_words;
    use lfd_ipc::GoalReplyReason;

    #[test]
    fn a_refusal_reads_as_the_reasons_name_not_rust_debug_text() {
        let ok: Result<GoalReplyReason, String> = Ok(GoalReplyReason::NotReady);
        assert_eq!(reason_words(ok), GoalReplyReason::NotReady.as_str());
        let bad: Result<GoalReplyReason, String> = Err("unknown reason code 99".into());
        assert_eq!(reason_words(bad), "unknown reason code 99");
    }
}
