//! lfd-client's motion streaming for an arm of `N` joints, without IPC: the learned pose DMP
//! (position with obstacle avoidance, and orientation) stepped at the loop rate and turned into
//! joint setpoints by inverse kinematics ([`streamer`]), and the policy that decides which goals are taken and which tick each
//! setpoint is due at ([`core`]), and the goal sequence of repeated pick-and-place cycles
//! ([`pick_and_place`]). The `lfd-client` binary only moves messages between
//! iceoryx2 and these types, and logs.

pub mod config;
pub mod core;
pub mod demos;
pub mod pick_and_place;
pub mod streamer;

pub use crate::config::{ClientConfig, ClientSection, DemonstrationPlacement, ObstacleConfig};
pub use crate::core::{
    ArmView, DEFAULT_START_MARGIN_TICKS, GoalAccepted, GoalCommand, MotionClient,
    MotionClientParams, MotionEvent, OutgoingSetpoint,
};
pub use crate::demos::shipped_demonstrations;
pub use streamer::{
    JointSample, JointVector, MAX_OBSTACLE_RADIUS_M, MAX_TAU_S, MIN_TAU_S, ObstacleChange,
    PoseGoal, StreamError, Streamer, StreamerParams,
};
