//! lfd-gateway: one non-real-time Zenoh gateway per robot, and the remote side `lfdctl
//! --remote` uses.
//!
//! The gateway subscribes locally (iceoryx2) to `<prefix>/status` and `<prefix>/arm_state`
//! and publishes under `lfd/<robot_id>/`: `status` (10 Hz), `arm_state` (downsampled,
//! `[gateway] arm_state_hz`), `stats` (1 Hz), with a liveliness token `lfd/<robot_id>`. It
//! answers queries on `lfd/<robot_id>/{status,stats,goal,obstacle,reset,stop}`, forwarding the
//! commands through the same iceoryx2 request-response path local `lfdctl` takes
//! ([`lfd_ipc::local::Connection`]); Zenoh's user/password authentication admits the session and its
//! access control shows the command keys only to the command users. The hard loop
//! never waits on any of this: lfdd publishes into shared memory whether or not a gateway
//! reads, and answers commands as it does a local `lfdctl`.
//!
//! * [`status`]: the status as JSON and text (`lfdctl status`'s rendering, local and remote).
//! * [`wire`]: keys and JSON payloads.
//! * [`config`]: its section, `[gateway]` ([`config::GatewaySection`]).
//! * [`net`]: the Zenoh session configuration.
//! * [`gateway`]: the gateway's loops.
//! * [`remote`]: the caller's side (`lfdctl --remote`).

pub mod config;
pub mod gateway;
pub mod net;
pub mod remote;
pub mod status;
pub mod wire;
