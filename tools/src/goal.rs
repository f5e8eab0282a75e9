//! `lfdctl goal X Y Z`: send a Cartesian goal to lfd-client and print its answer.

use lfd_ipc::{
    GoalFlags, GoalReply, GoalReplyReason, GoalRequest, MESSAGE_VERSION, monotonic_now_ns,
};

use crate::ipc_client::Connection;

/// `lfdctl goal`.
#[derive(clap::Args, Debug)]
pub struct GoalArgs {
    /// Goal x of the end frame in the base frame, m.
    #[arg(allow_hyphen_values = true)]
    pub x: f64,
    /// Goal y, m.
    #[arg(allow_hyphen_values = true)]
    pub y: f64,
    /// Goal z, m.
    #[arg(allow_hyphen_values = true)]
    pub z: f64,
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

/// Sends `xyz` and waits for the client's answer.
pub fn send_goal(
    conn: &Connection,
    xyz: [f64; 3],
    tau_s: Option<f64>,
    retarget: bool,
) -> anyhow::Result<GoalReply> {
    let mut flags = GoalFlags::EMPTY;
    flags.set(GoalFlags::HAS_TAU, tau_s.is_some());
    flags.set(GoalFlags::RETARGET, retarget);
    conn.request(
        "lfd-client",
        "goal",
        &GoalRequest {
            version: MESSAGE_VERSION,
            flags: flags.0,
            stamp_ns: monotonic_now_ns(),
            xyz_m: xyz,
            tau_s: tau_s.unwrap_or(0.0),
        },
    )
}

/// Runs `lfdctl goal`; returns whether the goal was accepted.
pub fn run(args: &GoalArgs, prefix: &str) -> anyhow::Result<bool> {
    let conn = Connection::open(prefix, "goal")?;
    let r = send_goal(&conn, [args.x, args.y, args.z], args.tau_s, !args.restart)?;
    let reason = r.reason().unwrap_or(GoalReplyReason::NotReady);
    let accepted = r.accepted == 1;
    if args.json {
        println!(
            "{}",
            serde_json::json!({
                "accepted": accepted,
                "reason": if accepted { serde_json::Value::Null } else { reason.as_str().into() },
            })
        );
    } else if accepted {
        println!("goal {} {} {} accepted", args.x, args.y, args.z);
    } else {
        println!(
            "goal {} {} {} refused: {}",
            args.x,
            args.y,
            args.z,
            reason.as_str()
        );
    }
    Ok(accepted)
}
