//! lfd-client's motion streaming, without IPC: the learned Cartesian DMP stepped at the loop
//! rate and turned into joint setpoints by inverse kinematics ([`streamer`]), and the policy
//! that decides which goals are taken and which tick each setpoint is due at ([`core`]). The
//! `lfd-client` binary only moves messages between iceoryx2 and these types, and logs.

pub mod core;
pub mod streamer;

pub use crate::core::{
    ArmView, DEFAULT_START_MARGIN_TICKS, GoalAccepted, GoalCommand, MotionClient,
    MotionClientParams, MotionEvent, OutgoingSetpoint,
};
pub use streamer::{JointSample, JointVector, StreamError, Streamer, StreamerParams};
