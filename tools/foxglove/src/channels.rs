//! lfd's messages as Foxglove channels: what the recorder (and a live view) logs, topic by
//! topic, in Foxglove's well-known schemas where one exists and in a JSON schema of lfd's
//! own for the loop's time series.
//!
//! | topic | schema | from |
//! |---|---|---|
//! | `/joint_states` | `foxglove.JointStates` (q, q̇, τ) | `<prefix>/telemetry` |
//! | `/joint_states/reference` | `foxglove.JointStates` (q_d, q̇_d) | `<prefix>/telemetry` |
//! | `/joint_states/setpoint` | `foxglove.JointStates` (q_d, q̇_d as sent ahead) | `<prefix>/setpoint` |
//! | `/tf` | `foxglove.FrameTransforms`, one per URDF joint (parent → child link) | FK of q |
//! | `/arm/skeleton` | `foxglove.SceneUpdate`, a line through the chain's body frames | FK of q |
//! | `/end_frame/path` | `foxglove.PosesInFrame`, the path so far (2 Hz, 50 poses/s) | FK of q |
//! | `/scene` | `foxglove.SceneUpdate`: every goal (green) and obstacle (red) | `<prefix>/scene` |
//! | `/lfd/loop` | JSON: e1, τ, CMAC compensation, weight norms, timing, losses | `<prefix>/telemetry` |
//! | `/lfd/status` | JSON: the daemon's counters and latency p99s (10 Hz) | `<prefix>/status` |
//! | `/lfd/log` | `foxglove.Log`: state changes, faults, lost samples | all of the above |
//! | `/robot_description` | JSON `{ "data": URDF }`, once | the configuration |
//!
//! `/robot_description` and `/scene` change rarely, so a live viewer that subscribes late is
//! sent their last message again ([`LATCHED_TOPICS`], [`Converter::republish_latched`]), as
//! ROS latches them.
//!
//! Times: each message is stamped with the tick's CLOCK_MONOTONIC wake-up moved onto the
//! wall clock by one offset taken at start, so the recording's time axis is the loop's.

use std::sync::Arc;

use foxglove::messages::{
    Color, FrameTransform, FrameTransforms, JointState, JointStates, LinePrimitive, Log, Point3,
    Pose, PosesInFrame, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use foxglove::{Channel, Context, RawChannel, Schema};
use lfd_ipc::{DaemonStatus, LoopTelemetry, MotionScene, Setpoint};
use nalgebra::Isometry3;

use crate::arm::RecordedArm;

/// The JSON schema of `/lfd/loop`.
const LOOP_SCHEMA: &str = r#"{
  "type": "object",
  "properties": {
    "tick": {"type": "integer"},
    "state": {"type": "string"},
    "fault": {"type": "string"},
    "e1_rad": {"type": "array", "items": {"type": "number"}},
    "tau_nm": {"type": "array", "items": {"type": "number"}},
    "compensation_nm": {"type": "array", "items": {"type": "number"}},
    "weight_norms": {"type": "array", "items": {"type": "number"}},
    "wake_error_us": {"type": "number"},
    "compute_us": {"type": "number"},
    "plant_rtt_us": {"type": "number"},
    "plant_silent_ticks": {"type": "integer"},
    "records_dropped": {"type": "integer"},
    "samples_lost": {"type": "integer"}
  }
}"#;

/// The JSON schema of `/lfd/status`.
const STATUS_SCHEMA: &str = r#"{
  "type": "object",
  "properties": {
    "state": {"type": "string"},
    "fault": {"type": "string"},
    "ticks": {"type": "integer"},
    "deadline_misses": {"type": "integer"},
    "overruns": {"type": "integer"},
    "faults": {"type": "integer"},
    "setpoints_received": {"type": "integer"},
    "setpoints_rejected": {"type": "integer"},
    "wake_error_p99_us": {"type": "number"},
    "compute_p99_us": {"type": "number"},
    "plant_rtt_p99_us": {"type": "number"}
  }
}"#;

/// The JSON schema of `/robot_description` (the shape of ROS's `std_msgs/String`, which
/// Foxglove's URDF layer reads from a topic).
const URDF_SCHEMA: &str = r#"{"type": "object", "properties": {"data": {"type": "string"}}}"#;

/// Every `/end_frame/path` pose is this many ns after the previous one (50 per second).
const PATH_STEP_NS: u64 = 20_000_000;
/// `/end_frame/path` is republished this often.
const PATH_PERIOD_NS: u64 = 500_000_000;

/// The Foxglove topics in [`Channels`], for the layout and the tests.
pub const TOPICS: [&str; 11] = [
    "/joint_states",
    "/joint_states/reference",
    "/joint_states/setpoint",
    "/tf",
    "/arm/skeleton",
    "/end_frame/path",
    "/scene",
    "/lfd/loop",
    "/lfd/status",
    "/lfd/log",
    "/robot_description",
];

/// The topics whose last message a late subscriber is sent again: they are logged once or
/// only when they change.
pub const LATCHED_TOPICS: [&str; 2] = ["/robot_description", "/scene"];

fn json_channel(ctx: &Arc<Context>, topic: &str, schema: &str) -> anyhow::Result<Arc<RawChannel>> {
    Ok(ctx
        .channel_builder(topic)
        .message_encoding("json")
        .schema(Schema::new(
            topic.trim_start_matches('/').replace('/', "."),
            "jsonschema",
            schema.as_bytes().to_vec(),
        ))
        .build_raw()?)
}

/// The channels, created on one Foxglove context (its sinks: an MCAP file, a live server).
pub struct Channels {
    joint_states: Channel<JointStates>,
    reference: Channel<JointStates>,
    setpoint: Channel<JointStates>,
    tf: Channel<FrameTransforms>,
    skeleton: Channel<SceneUpdate>,
    path: Channel<PosesInFrame>,
    scene: Channel<SceneUpdate>,
    log: Channel<Log>,
    loop_series: Arc<RawChannel>,
    status: Arc<RawChannel>,
    robot_description: Arc<RawChannel>,
}

impl Channels {
    /// Every channel of [`TOPICS`] on `ctx`.
    pub fn new(ctx: &Arc<Context>) -> anyhow::Result<Channels> {
        Ok(Channels {
            joint_states: ctx.channel_builder(TOPICS[0]).build(),
            reference: ctx.channel_builder(TOPICS[1]).build(),
            setpoint: ctx.channel_builder(TOPICS[2]).build(),
            tf: ctx.channel_builder(TOPICS[3]).build(),
            skeleton: ctx.channel_builder(TOPICS[4]).build(),
            path: ctx.channel_builder(TOPICS[5]).build(),
            scene: ctx.channel_builder(TOPICS[6]).build(),
            loop_series: json_channel(ctx, TOPICS[7], LOOP_SCHEMA)?,
            status: json_channel(ctx, TOPICS[8], STATUS_SCHEMA)?,
            log: ctx.channel_builder(TOPICS[9]).build(),
            robot_description: json_channel(ctx, TOPICS[10], URDF_SCHEMA)?,
        })
    }
}

/// CLOCK_MONOTONIC → wall clock, by the offset between the two at start.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    offset_ns: i128,
}

impl Clock {
    /// The offset now.
    pub fn new() -> Clock {
        let wall_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i128);
        Clock {
            offset_ns: wall_ns - i128::from(lfd_ipc::monotonic_now_ns()),
        }
    }

    /// `monotonic_ns` on the wall clock, ns since the Unix epoch.
    pub fn unix_ns(&self, monotonic_ns: u64) -> u64 {
        u64::try_from(i128::from(monotonic_ns) + self.offset_ns).unwrap_or(0)
    }
}

fn timestamp(unix_ns: u64) -> Option<Timestamp> {
    Some(Timestamp::new(
        u32::try_from(unix_ns / 1_000_000_000).unwrap_or(u32::MAX),
        (unix_ns % 1_000_000_000) as u32,
    ))
}

fn pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation;
    Pose {
        position: Some(Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        }),
        orientation: Some(Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }),
    }
}

fn state_name(code: u32) -> &'static str {
    lfd_ipc::DaemonState::try_from(code).map_or("unknown", |s| s.as_str())
}

fn fault_name(code: u32) -> &'static str {
    lfd_ipc::FaultReason::try_from(code).map_or("unknown", |f| f.as_str())
}

/// What the recorder has counted so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Telemetry samples received.
    pub samples: u64,
    /// Samples logged (every `every_ticks`-th tick).
    pub logged: u64,
    /// Samples lost between the daemon and the recorder (gaps in `seq`).
    pub lost: u64,
}

/// Turns lfd's messages into messages on [`Channels`].
pub struct Converter {
    arm: RecordedArm,
    channels: Channels,
    clock: Clock,
    every_ticks: u64,
    counts: Counts,
    last_seq: Option<u64>,
    last_state: Option<(u32, u32)>,
    poses: Vec<Isometry3<f64>>,
    path: Vec<Pose>,
    last_path_ns: u64,
    last_path_publish_ns: u64,
    goals: Vec<[f64; 3]>,
    last_scene: Option<SceneUpdate>,
}

impl Converter {
    /// A converter logging every `every_ticks`-th tick of `arm` on `channels`.
    pub fn new(arm: RecordedArm, channels: Channels, every_ticks: u64) -> Converter {
        Converter {
            arm,
            channels,
            clock: Clock::new(),
            every_ticks: every_ticks.max(1),
            counts: Counts::default(),
            last_seq: None,
            last_state: None,
            poses: Vec::new(),
            path: Vec::new(),
            last_path_ns: 0,
            last_path_publish_ns: 0,
            goals: Vec::new(),
            last_scene: None,
        }
    }

    /// What was counted so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The URDF, once, on `/robot_description`.
    pub fn log_robot_description(&self) {
        let msg = serde_json::json!({ "data": self.arm.urdf });
        self.channels
            .robot_description
            .log_with_meta(msg.to_string().as_bytes(), meta(now_unix_ns()));
    }

    /// The last message of every [`LATCHED_TOPICS`] topic again, stamped now: for a viewer
    /// that subscribed after it was logged.
    pub fn republish_latched(&self) {
        self.log_robot_description();
        if let Some(scene) = &self.last_scene {
            self.channels.scene.log_with_time(scene, now_unix_ns());
        }
    }

    /// One line on `/lfd/log`.
    pub fn log_line(&self, unix_ns: u64, level: foxglove::messages::log::Level, text: String) {
        self.channels.log.log_with_time(
            &Log {
                timestamp: timestamp(unix_ns),
                level: level as i32,
                message: text,
                name: "lfd-foxglove".into(),
                file: String::new(),
                line: 0,
            },
            unix_ns,
        );
    }

    fn joint_states(&self, q: &[f64], qdot: &[f64], tau: Option<&[f64]>, t: u64) -> JointStates {
        JointStates {
            timestamp: timestamp(t),
            joints: self
                .arm
                .joint_names
                .iter()
                .enumerate()
                .map(|(j, name)| JointState {
                    name: name.clone(),
                    position: Some(q[j]),
                    velocity: Some(qdot[j]),
                    acceleration: None,
                    effort: tau.map(|t| t[j]),
                })
                .collect(),
        }
    }

    /// One tick of the loop: state changes and losses always, the rest every
    /// `every_ticks`-th tick.
    pub fn on_telemetry(&mut self, m: &LoopTelemetry) -> anyhow::Result<()> {
        self.arm
            .check_peer("lfdd's telemetry", m.joint_count, m.arm_names_hash)?;
        self.counts.samples += 1;
        let t = self.clock.unix_ns(m.woke_ns);
        if let Some(last) = self.last_seq
            && m.seq > last + 1
        {
            let lost = m.seq - last - 1;
            self.counts.lost += lost;
            self.log_line(
                t,
                foxglove::messages::log::Level::Warning,
                format!("{lost} telemetry samples lost before tick {}", m.tick),
            );
        }
        self.last_seq = Some(m.seq);
        self.log_state_change(t, m);
        if !m.tick.is_multiple_of(self.every_ticks) {
            return Ok(());
        }
        self.counts.logged += 1;
        let n = self.arm.joint_names.len();
        self.channels.joint_states.log_with_time(
            &self.joint_states(&m.q_rad, &m.qdot_rad_s, Some(&m.tau_nm), t),
            t,
        );
        self.channels
            .reference
            .log_with_time(&self.joint_states(&m.q_d_rad, &m.qdot_d_rad_s, None, t), t);
        self.log_kinematics(&m.q_rad, t);
        let us = |ns: u64| ns as f64 * 1e-3;
        let series = serde_json::json!({
            "tick": m.tick,
            "state": state_name(m.state),
            "fault": fault_name(m.fault),
            "e1_rad": &m.e1_rad[..n],
            "tau_nm": &m.tau_nm[..n],
            "compensation_nm": &m.compensation_nm[..n],
            "weight_norms": &m.weight_norms[..n],
            "wake_error_us": us(m.wake_error_ns),
            "compute_us": us(m.compute_ns),
            "plant_rtt_us": us(m.plant_rtt_ns),
            "plant_silent_ticks": m.plant_silent_ticks,
            "records_dropped": m.records_dropped,
            "samples_lost": self.counts.lost,
        });
        self.channels
            .loop_series
            .log_with_meta(series.to_string().as_bytes(), meta(t));
        Ok(())
    }

    fn log_state_change(&mut self, t: u64, m: &LoopTelemetry) {
        let now = (m.state, m.fault);
        let Some(before) = self.last_state.replace(now) else {
            self.log_line(
                t,
                foxglove::messages::log::Level::Info,
                format!("recording from tick {}: {}", m.tick, state_name(m.state)),
            );
            return;
        };
        if before == now {
            return;
        }
        let level = if m.fault != 0 {
            foxglove::messages::log::Level::Error
        } else {
            foxglove::messages::log::Level::Info
        };
        let text = if m.fault != 0 {
            format!(
                "tick {}: {} → {}, fault {}",
                m.tick,
                state_name(before.0),
                state_name(m.state),
                fault_name(m.fault)
            )
        } else {
            format!(
                "tick {}: {} → {}",
                m.tick,
                state_name(before.0),
                state_name(m.state)
            )
        };
        self.log_line(t, level, text);
    }

    /// Link transforms, the skeleton and the end-frame path at `q`.
    fn log_kinematics(&mut self, q: &[f64], t: u64) {
        let mut poses = std::mem::take(&mut self.poses);
        self.arm.link_poses(q, &mut poses);
        let transforms = self
            .arm
            .links
            .iter()
            .zip(&poses)
            .filter_map(|(link, child)| {
                let parent = link.parent?;
                let rel = poses[parent].inverse() * child;
                let p = pose(&rel);
                Some(FrameTransform {
                    timestamp: timestamp(t),
                    parent_frame_id: self.arm.links[parent].name.clone(),
                    child_frame_id: link.name.clone(),
                    translation: p.position,
                    rotation: p.orientation,
                })
            })
            .collect();
        self.channels
            .tf
            .log_with_time(&FrameTransforms { transforms }, t);
        let points = self
            .arm
            .chain
            .iter()
            .map(|&l| {
                let v = poses[l].translation.vector;
                Point3 {
                    x: v.x,
                    y: v.y,
                    z: v.z,
                }
            })
            .collect();
        let skeleton = SceneEntity {
            timestamp: timestamp(t),
            frame_id: self.arm.root_frame.clone(),
            id: "arm".into(),
            lines: vec![LinePrimitive {
                r#type: foxglove::messages::line_primitive::Type::LineStrip as i32,
                pose: Some(pose(&Isometry3::identity())),
                thickness: 0.03,
                scale_invariant: false,
                points,
                color: Some(color(0.3, 0.5, 0.9, 1.0)),
                ..Default::default()
            }],
            ..Default::default()
        };
        self.channels.skeleton.log_with_time(
            &SceneUpdate {
                deletions: Vec::new(),
                entities: vec![skeleton],
            },
            t,
        );
        if let Some(&end) = self.arm.chain.last()
            && t >= self.last_path_ns + PATH_STEP_NS
        {
            self.last_path_ns = t;
            self.path.push(pose(&poses[end]));
        }
        if t >= self.last_path_publish_ns + PATH_PERIOD_NS {
            self.last_path_publish_ns = t;
            self.channels.path.log_with_time(
                &PosesInFrame {
                    timestamp: timestamp(t),
                    frame_id: self.arm.root_frame.clone(),
                    poses: self.path.clone(),
                },
                t,
            );
        }
        self.poses = poses;
    }

    /// A setpoint as the client sent it, every `every_ticks`-th due tick.
    pub fn on_setpoint(&mut self, s: &Setpoint) -> anyhow::Result<()> {
        self.arm
            .check_peer("lfd-client's setpoint", s.joint_count, s.arm_names_hash)?;
        if s.tick.is_multiple_of(self.every_ticks) {
            let t = self.clock.unix_ns(s.client_stamp_ns);
            self.channels
                .setpoint
                .log_with_time(&self.joint_states(&s.q_d_rad, &s.qdot_d_rad_s, None, t), t);
        }
        Ok(())
    }

    /// Every goal accepted so far (green) and the current obstacles (red).
    pub fn on_scene(&mut self, s: &MotionScene) {
        let t = self.clock.unix_ns(s.stamp_ns);
        if s.has_goal == 1 && self.goals.last() != Some(&s.goal_xyz_m) {
            self.goals.push(s.goal_xyz_m);
        }
        let sphere = |[x, y, z]: [f64; 3], d: f64, c: Color| SpherePrimitive {
            pose: Some(pose(&Isometry3::translation(x, y, z))),
            size: Some(Vector3 { x: d, y: d, z: d }),
            color: Some(c),
        };
        let goals = self.goals.iter().enumerate().map(|(k, g)| {
            self.entity(
                t,
                format!("goal {}", k + 1),
                sphere(*g, 0.03, color(0.1, 0.8, 0.2, 0.9)),
            )
        });
        let count = (s.obstacle_count as usize).min(lfd_ipc::MAX_SCENE_OBSTACLES);
        let obstacles = (0..count).map(|k| {
            let [x, y, z, r] = s.obstacles_xyzr_m[k];
            self.entity(
                t,
                format!("obstacle {}", s.obstacle_ids[k]),
                sphere([x, y, z], 2.0 * r, color(0.9, 0.2, 0.1, 0.5)),
            )
        });
        let entities = goals.chain(obstacles).collect();
        // Obstacles removed since the last scene go with the entities not re-sent.
        let deletions = vec![foxglove::messages::SceneEntityDeletion {
            timestamp: timestamp(t),
            r#type: foxglove::messages::scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }];
        let update = SceneUpdate {
            deletions,
            entities,
        };
        self.channels.scene.log_with_time(&update, t);
        self.last_scene = Some(update);
    }

    fn entity(&self, t: u64, id: String, sphere: SpherePrimitive) -> SceneEntity {
        SceneEntity {
            timestamp: timestamp(t),
            frame_id: self.arm.root_frame.clone(),
            id,
            spheres: vec![sphere],
            ..Default::default()
        }
    }

    /// The daemon's counters and latency p99s.
    pub fn on_status(&mut self, s: &DaemonStatus) -> anyhow::Result<()> {
        self.arm
            .check_peer("lfdd's status", s.joint_count, s.arm_names_hash)?;
        let us = |ns: u64| ns as f64 * 1e-3;
        let msg = serde_json::json!({
            "state": state_name(s.state),
            "fault": fault_name(s.fault),
            "ticks": s.ticks,
            "deadline_misses": s.deadline_misses,
            "overruns": s.overruns,
            "faults": s.faults,
            "setpoints_received": s.setpoints_received,
            "setpoints_rejected": s.setpoints_rejected,
            "wake_error_p99_us": us(s.wake_error.p99_ns),
            "compute_p99_us": us(s.compute.p99_ns),
            "plant_rtt_p99_us": us(s.plant_rtt.p99_ns),
        });
        self.channels.status.log_with_meta(
            msg.to_string().as_bytes(),
            meta(self.clock.unix_ns(s.stamp_ns)),
        );
        Ok(())
    }
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn meta(unix_ns: u64) -> foxglove::PartialMetadata {
    foxglove::PartialMetadata {
        log_time: Some(unix_ns),
    }
}

/// The wall clock now, ns since the Unix epoch.
pub fn now_unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}
