//! What travels over Zenoh: key expressions under `lfd/<robot_id>/…` and the JSON payloads
//! (serde; debuggable with any Zenoh tool). Requests mirror the iceoryx2 messages field for
//! field, so the gateway forwards exactly what a local `lfdctl` would send.

use lfd_ipc::{
    ArmState, ControlReply, DaemonState, GoalReply, GoalRequest, MESSAGE_VERSION, monotonic_now_ns,
};
use serde::{Deserialize, Serialize};

/// The first chunk of every key.
pub const ROOT: &str = "lfd";

/// Commands the gateway answers (the last key chunk) that move or stop an arm.
pub const COMMANDS: [&str; 4] = ["goal", "obstacle", "reset", "stop"];

/// `lfd/<robot_id>`: the robot's liveliness token.
pub fn robot_key(robot_id: &str) -> String {
    format!("{ROOT}/{robot_id}")
}

/// `lfd/<robot_id>/<leaf>`.
pub fn key(robot_id: &str, leaf: &str) -> String {
    format!("{ROOT}/{robot_id}/{leaf}")
}

/// The robot id of a key `lfd/<robot_id>[/…]`, if it is one.
pub fn robot_of(key: &str) -> Option<&str> {
    let rest = key.strip_prefix(ROOT)?.strip_prefix('/')?;
    let id = rest.split('/').next()?;
    (!id.is_empty()).then_some(id)
}

/// A query's payload: for `goal`/`obstacle`, the request. Who sent it is Zenoh's business:
/// the session authenticated with user and password, and access control decided which users
/// see the command queryables at all.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Command {
    /// The goal or obstacle request (required for `goal` and `obstacle`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request: Option<WireGoalRequest>,
}

/// [`GoalRequest`] without version and stamp (the gateway sets those when it forwards).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireGoalRequest {
    /// [`lfd_ipc::GoalFlags`] bits.
    pub flags: u32,
    /// Goal position or obstacle centre, m.
    pub xyz_m: [f64; 3],
    /// Motion duration when the flags say so, s.
    pub tau_s: f64,
    /// Goal orientation (w, x, y, z) when the flags say so.
    pub orientation_wxyz: [f64; 4],
    /// A [`lfd_ipc::MotionRequestKind`] code.
    pub kind: u32,
    /// Obstacle id.
    pub obstacle_id: u32,
    /// Obstacle radius, m.
    pub radius_m: f64,
}

impl From<&GoalRequest> for WireGoalRequest {
    fn from(r: &GoalRequest) -> Self {
        WireGoalRequest {
            flags: r.flags,
            xyz_m: r.xyz_m,
            tau_s: r.tau_s,
            orientation_wxyz: r.orientation_wxyz,
            kind: r.kind,
            obstacle_id: r.obstacle_id,
            radius_m: r.radius_m,
        }
    }
}

impl WireGoalRequest {
    /// The iceoryx2 request, stamped now. lfd-client validates it as it does a local one.
    pub fn to_request(&self) -> GoalRequest {
        GoalRequest {
            version: MESSAGE_VERSION,
            flags: self.flags,
            stamp_ns: monotonic_now_ns(),
            xyz_m: self.xyz_m,
            tau_s: self.tau_s,
            orientation_wxyz: self.orientation_wxyz,
            kind: self.kind,
            obstacle_id: self.obstacle_id,
            radius_m: self.radius_m,
        }
    }
}

/// lfd-client's [`GoalReply`] codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireGoalReply {
    /// 1 when accepted.
    pub accepted: u32,
    /// A [`lfd_ipc::GoalReplyReason`] code.
    pub reason: u32,
}

impl From<&GoalReply> for WireGoalReply {
    fn from(r: &GoalReply) -> Self {
        WireGoalReply {
            accepted: r.accepted,
            reason: r.reason,
        }
    }
}

impl WireGoalReply {
    /// The reply as lfdctl's local code reads it.
    pub fn to_reply(self) -> GoalReply {
        GoalReply {
            version: MESSAGE_VERSION,
            accepted: self.accepted,
            reason: self.reason,
            reserved: 0,
            stamp_ns: monotonic_now_ns(),
        }
    }
}

/// lfdd's [`ControlReply`] codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireControlReply {
    /// A [`lfd_ipc::ControlReplyReason`] code.
    pub reason: u32,
    /// A [`DaemonState`] code.
    pub state: u32,
    /// A [`lfd_ipc::FaultReason`] code.
    pub fault: u32,
}

impl From<&ControlReply> for WireControlReply {
    fn from(r: &ControlReply) -> Self {
        WireControlReply {
            reason: r.reason,
            state: r.state,
            fault: r.fault,
        }
    }
}

impl WireControlReply {
    /// The reply as lfdctl's local code reads it.
    pub fn to_reply(self) -> ControlReply {
        ControlReply {
            version: MESSAGE_VERSION,
            reason: self.reason,
            state: self.state,
            fault: self.fault,
            stamp_ns: monotonic_now_ns(),
        }
    }
}

/// Why the gateway refused a query before (or instead of) forwarding it: sent as the query's
/// error reply, so a caller tells a refusal from the arm's own answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refusal {
    /// `unauthenticated`, `read-only`, `bad-request`, `unknown-key` or `local-error`.
    pub code: String,
    /// A sentence for the operator.
    pub reason: String,
}

/// The downsampled `arm_state` publication: the first `joint_count` joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireArmState {
    /// The daemon's state name.
    pub state: String,
    /// Daemon tick.
    pub tick: u64,
    /// CLOCK_MONOTONIC of the robot's host when lfdd published it, ns.
    pub stamp_ns: u64,
    /// Joint positions, rad.
    pub q_rad: Vec<f64>,
    /// Joint velocities, rad/s.
    pub qdot_rad_s: Vec<f64>,
    /// Commanded torques, N·m.
    pub tau_nm: Vec<f64>,
}

impl From<&ArmState> for WireArmState {
    fn from(a: &ArmState) -> Self {
        let n = (a.joint_count as usize).min(lfd_ipc::MAX_JOINTS);
        WireArmState {
            state: DaemonState::try_from(a.daemon_state)
                .map_or("unknown", |s| s.as_str())
                .to_owned(),
            tick: a.tick,
            stamp_ns: a.stamp_ns,
            q_rad: a.q_rad[..n].to_vec(),
            qdot_rad_s: a.qdot_rad_s[..n].to_vec(),
            tau_nm: a.tau_nm[..n].to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_robot_ids() {
        assert_eq!(key("arm-1", "goal"), "lfd/arm-1/goal");
        assert_eq!(robot_of("lfd/arm-1/status"), Some("arm-1"));
        assert_eq!(robot_of("lfd/arm-1"), Some("arm-1"));
        assert_eq!(robot_of("other/arm-1"), None);
        assert_eq!(robot_of("lfd/"), None);
    }

    #[test]
    fn a_goal_request_survives_the_wire() {
        let r = GoalRequest {
            flags: 5,
            xyz_m: [0.5, -0.2, 0.3],
            tau_s: 2.0,
            orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
            kind: 2,
            obstacle_id: 7,
            radius_m: 0.1,
            ..GoalRequest::default()
        };
        let json = serde_json::to_string(&Command {
            request: Some(WireGoalRequest::from(&r)),
        })
        .unwrap();
        let back: Command = serde_json::from_str(&json).unwrap();
        let got = back.request.unwrap().to_request();
        assert_eq!(got.xyz_m, r.xyz_m);
        assert_eq!((got.flags, got.kind, got.obstacle_id), (5, 2, 7));
        assert_eq!(got.version, MESSAGE_VERSION);
        assert!(serde_json::from_str::<Command>(r#"{"secret":"s"}"#).is_err());
    }
}
