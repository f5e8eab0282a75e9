//! lfd-client's motion streaming, without IPC: the learned Cartesian DMP stepped at the loop
//! rate and turned into joint setpoints by inverse kinematics ([`streamer`]).

pub mod streamer;

pub use streamer::{JointSample, StreamError, Streamer, StreamerParams};
