//! The client's motion policy as a plain type: which goals are taken, when a goal starts a new
//! motion and when it retargets the running one, which tick each setpoint is due at, and what
//! happens when the client runs late or the daemon stops the arm.
//!
//! It knows no IPC and no clock, so every rule can be exercised by a test that plays the
//! daemon: the caller feeds it the latest [`ArmView`] (the daemon's tick, state and joint
//! positions), hands it goal requests, and once per loop period calls
//! [`MotionClient::tick`], which passes the setpoints to publish to a sink and returns what
//! happened to the motion ([`MotionEvent`]).
//!
//! The rules:
//! - A goal is taken only while the daemon is Holding or Tracking; otherwise it is
//!   [`GoalReplyReason::NotReady`].
//! - A goal with the retarget flag moves the goal of a motion that is still streaming (its DMP
//!   state and motion id are kept, so the commanded motion stays continuous); any other goal,
//!   or a retarget with nothing streaming, starts a new motion from the measured joint
//!   position, with a new motion id, its first setpoint marked START.
//! - A new motion's first setpoint is due [`MotionClientParams::start_margin_ticks`] after the
//!   daemon's tick the goal was taken at: the daemon may tick again before it is sent.
//! - Setpoints are kept streamed up to [`MotionClientParams::lead_ticks`] ahead of the
//!   daemon's tick, one per tick, consecutive. The last one of a motion is marked FINAL.
//! - When the client was late (the daemon already passed ticks not yet sent), the DMP is
//!   stepped through the missed ticks without sending them: the setpoint for a tick is the
//!   one an on-time client would have sent for it, never one for a tick already passed. A
//!   motion that ends during that catch-up still sends its final sample, FINAL, for the first
//!   tick not yet passed, so the daemon has a setpoint to hold.
//! - When the daemon reports SafeStop before it reached the motion's final setpoint, the
//!   motion is aborted and nothing more is sent for it; the next goal starts afresh.
//! - A motion finishes when the daemon's tick reaches its FINAL setpoint; the end frame's
//!   distance to the goal is then measured at the joint positions the daemon reports.

use lfd_ipc::{DaemonState, GoalReplyReason, SetpointFlags};
use lfd_motion::quaternion::angular_distance_rad;
use nalgebra::{UnitQuaternion, Vector3};

use crate::streamer::{JointVector, ObstacleChange, PoseGoal, StreamError, Streamer};

/// Default ticks between the daemon's tick a motion starts at and its first setpoint's due
/// tick: the daemon may tick once more before the setpoint is sent, and a setpoint due at a
/// tick already passed would be rejected as stale.
pub const DEFAULT_START_MARGIN_TICKS: u64 = 2;

/// The timing policy of [`MotionClient`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MotionClientParams {
    /// Setpoints are streamed up to this many ticks ahead of the daemon's tick (at least 1;
    /// 0 is taken as 1).
    pub lead_ticks: u64,
    /// A new motion's first setpoint is due this many ticks after the daemon's tick at which
    /// the goal was taken.
    pub start_margin_ticks: u64,
}

impl MotionClientParams {
    /// Streaming `lead_ticks` ahead with the [`DEFAULT_START_MARGIN_TICKS`].
    pub fn with_lead_ticks(lead_ticks: u64) -> Self {
        MotionClientParams {
            lead_ticks,
            start_margin_ticks: DEFAULT_START_MARGIN_TICKS,
        }
    }
}

/// What the client knows about the daemon: its latest arm state, decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmView<const N: usize> {
    /// The daemon tick this state belongs to (the daemon has passed it).
    pub tick: u64,
    /// The daemon's safety state.
    pub state: DaemonState,
    /// Measured joint positions.
    pub q_rad: JointVector<N>,
}

/// A goal request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalCommand {
    /// End-frame goal position in the base frame.
    pub xyz_m: Vector3<f64>,
    /// End-frame goal orientation; `None`: the model's (see [`Streamer`]), or for a retarget
    /// the running motion's.
    pub orientation: Option<UnitQuaternion<f64>>,
    /// Motion duration τ_s of a new motion; `None`: the configured default. Ignored by a
    /// retarget (the running motion keeps its duration).
    pub tau_s: Option<f64>,
    /// Move the goal of the running motion instead of starting a new one.
    pub retarget: bool,
}

/// A goal that was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoalAccepted {
    /// The motion that now heads for the goal.
    pub motion_id: u64,
    /// Whether the goal retargeted the running motion (`false`: a new motion started).
    pub retargeted: bool,
}

/// One setpoint to send to the daemon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutgoingSetpoint<const N: usize> {
    /// The daemon tick it is due at.
    pub due_tick: u64,
    /// The motion it belongs to.
    pub motion_id: u64,
    /// START on a motion's first setpoint, FINAL on its last.
    pub flags: SetpointFlags,
    /// q_d.
    pub q_rad: JointVector<N>,
    /// q̇_d.
    pub qdot_rad_s: JointVector<N>,
    /// q̈_d.
    pub qddot_rad_s2: JointVector<N>,
    /// The Cartesian DMP position this setpoint tracks.
    pub x_m: Vector3<f64>,
}

/// What happened to a motion during a [`MotionClient::tick`].
#[derive(Debug, Clone, PartialEq)]
pub enum MotionEvent {
    /// The daemon reported SafeStop before it reached the motion's final setpoint; nothing
    /// more is sent for it.
    AbortedBySafeStop {
        /// The aborted motion.
        motion_id: u64,
    },
    /// A sample could not be computed (the DMP or inverse kinematics failed); nothing more is
    /// sent for the motion.
    AbortedByStreamError {
        /// The aborted motion.
        motion_id: u64,
        /// Why the sample failed.
        error: StreamError,
    },
    /// The daemon reached the motion's FINAL setpoint.
    Finished {
        /// The finished motion.
        motion_id: u64,
        /// End-frame distance to the goal at the joint positions the daemon reported then.
        distance_to_goal_m: f64,
        /// End-frame angle to the goal orientation there.
        angle_to_goal_rad: f64,
    },
}

/// Where the current motion is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// No motion, or the last one is over.
    Idle,
    /// Samples are still being computed and sent.
    Streaming {
        /// Due tick of the next sample.
        next_tick: u64,
        /// No sample of this motion has been sent yet.
        first: bool,
    },
    /// The FINAL setpoint is sent; the daemon has not reached it yet.
    AwaitingFinal {
        /// Due tick of the FINAL setpoint.
        final_tick: u64,
    },
}

/// The client's goal, retarget and lead-time policy around a [`Streamer`] of an `N`-joint
/// arm.
#[derive(Debug)]
pub struct MotionClient<const N: usize> {
    streamer: Streamer<N>,
    params: MotionClientParams,
    arm: Option<ArmView<N>>,
    motion_id: u64,
    phase: Phase,
}

impl<const N: usize> MotionClient<N> {
    /// A client streaming the motions of `streamer` with the timing `params`.
    pub fn new(streamer: Streamer<N>, params: MotionClientParams) -> Self {
        MotionClient {
            streamer,
            params: MotionClientParams {
                lead_ticks: params.lead_ticks.max(1),
                ..params
            },
            arm: None,
            motion_id: 0,
            phase: Phase::Idle,
        }
    }

    /// The timing policy in use.
    pub fn params(&self) -> MotionClientParams {
        self.params
    }

    /// The streamer (goal, forward kinematics).
    pub fn streamer(&self) -> &Streamer<N> {
        &self.streamer
    }

    /// Records the daemon's latest arm state.
    pub fn observe(&mut self, arm: ArmView<N>) {
        self.arm = Some(arm);
    }

    /// The daemon's latest arm state, if one was observed.
    pub fn arm(&self) -> Option<&ArmView<N>> {
        self.arm.as_ref()
    }

    /// The id of the latest motion (0 before the first).
    pub fn motion_id(&self) -> u64 {
        self.motion_id
    }

    /// Whether samples of a motion are still being computed and sent.
    pub fn streaming(&self) -> bool {
        matches!(self.phase, Phase::Streaming { .. })
    }

    /// Whether a motion is under way: streaming, or its FINAL setpoint not reached yet.
    pub fn in_motion(&self) -> bool {
        self.phase != Phase::Idle
    }

    /// Takes or refuses a goal (see the module rules).
    pub fn request_goal(&mut self, goal: &GoalCommand) -> Result<GoalAccepted, GoalReplyReason> {
        let arm = match self.arm {
            Some(a) if matches!(a.state, DaemonState::Holding | DaemonState::Tracking) => a,
            _ => return Err(GoalReplyReason::NotReady),
        };
        let pose = PoseGoal {
            xyz_m: goal.xyz_m,
            orientation: goal.orientation,
            tau_s: goal.tau_s,
        };
        if goal.retarget && self.streaming() {
            self.streamer.retarget(&pose)?;
            return Ok(GoalAccepted {
                motion_id: self.motion_id,
                retargeted: true,
            });
        }
        self.streamer.start(&arm.q_rad, &pose)?;
        self.motion_id += 1;
        self.phase = Phase::Streaming {
            next_tick: arm.tick + self.params.start_margin_ticks,
            first: true,
        };
        Ok(GoalAccepted {
            motion_id: self.motion_id,
            retargeted: false,
        })
    }

    /// Adds, moves or removes an obstacle, checked against where the end frame is: the running
    /// motion's DMP position while streaming, else the position the daemon measures. Needs an
    /// observed arm state ([`GoalReplyReason::NotReady`] before).
    pub fn request_obstacle(&mut self, change: &ObstacleChange) -> Result<(), GoalReplyReason> {
        let arm = self.arm.ok_or(GoalReplyReason::NotReady)?;
        let end_frame_m = if self.streaming() {
            Vector3::from(self.streamer.pose().sample().position_m)
        } else {
            self.streamer.position_at(&arm.q_rad)
        };
        self.streamer.change_obstacle(change, &end_frame_m)
    }

    /// One loop period: passes the setpoints now due for sending to `sink` (in due-tick order,
    /// none for a tick the daemon already passed) and returns what happened to the motion.
    /// Does nothing before an arm state was observed.
    pub fn tick(&mut self, mut sink: impl FnMut(&OutgoingSetpoint<N>)) -> Option<MotionEvent> {
        let arm = self.arm?;
        match self.phase {
            Phase::Idle => None,
            _ if arm.state == DaemonState::SafeStop => {
                // The daemon stopped the arm: this motion is over; a new goal starts afresh.
                self.streamer.abort();
                self.phase = Phase::Idle;
                Some(MotionEvent::AbortedBySafeStop {
                    motion_id: self.motion_id,
                })
            }
            Phase::AwaitingFinal { final_tick } => {
                if arm.tick < final_tick {
                    return None;
                }
                self.phase = Phase::Idle;
                let end = self.streamer.pose_at(&arm.q_rad);
                Some(MotionEvent::Finished {
                    motion_id: self.motion_id,
                    distance_to_goal_m: (end.translation.vector - self.streamer.goal()).norm(),
                    angle_to_goal_rad: angular_distance_rad(
                        &end.rotation,
                        &self.streamer.goal_orientation(),
                    ),
                })
            }
            Phase::Streaming { next_tick, first } => self.stream(&arm, next_tick, first, &mut sink),
        }
    }

    /// Computes the samples up to `lead_ticks` ahead of the daemon's tick and sends those not
    /// yet passed.
    fn stream(
        &mut self,
        arm: &ArmView<N>,
        mut next_tick: u64,
        mut first: bool,
        sink: &mut impl FnMut(&OutgoingSetpoint<N>),
    ) -> Option<MotionEvent> {
        let horizon = arm.tick + self.params.lead_ticks;
        while next_tick <= horizon {
            let sample = match self.streamer.step() {
                Ok(s) => s,
                Err(error) => {
                    self.streamer.abort();
                    self.phase = Phase::Idle;
                    return Some(MotionEvent::AbortedByStreamError {
                        motion_id: self.motion_id,
                        error,
                    });
                }
            };
            let last = !self.streamer.active();
            if next_tick <= arm.tick && !last {
                // Late: the daemon passed this tick. The DMP steps on so its time base stays
                // tied to the ticks.
                next_tick += 1;
                continue;
            }
            let due_tick = next_tick.max(arm.tick + 1);
            let mut flags = SetpointFlags::EMPTY;
            flags.set(SetpointFlags::START, first);
            flags.set(SetpointFlags::FINAL, last);
            sink(&OutgoingSetpoint {
                due_tick,
                motion_id: self.motion_id,
                flags,
                q_rad: sample.q_rad,
                qdot_rad_s: sample.qdot_rad_s,
                qddot_rad_s2: sample.qddot_rad_s2,
                x_m: sample.x_m,
            });
            first = false;
            next_tick = due_tick + 1;
            if last {
                self.phase = Phase::AwaitingFinal {
                    final_tick: due_tick,
                };
                return None;
            }
        }
        self.phase = Phase::Streaming { next_tick, first };
        None
    }
}
