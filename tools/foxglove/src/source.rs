//! The stack's topics the recorder subscribes to, drained into a [`Converter`] each round.
//!
//! `telemetry` carries every tick (a 256-sample buffer, see lfd-ipc's QoS table), so a round
//! every few ms loses nothing; `arm_state` is not read: it repeats telemetry's q, q̇ and τ
//! with a buffer of 4, too small for a process that is not real-time.

use lfd_ipc::{
    DaemonStatus, IpcService, LoopTelemetry, MotionScene, ServiceNames, Setpoint, Subscriber,
};

use crate::channels::Converter;

/// The subscriptions on one prefix.
pub struct Source {
    _node: lfd_ipc::iceoryx2::node::Node<IpcService>,
    telemetry: Subscriber<IpcService, LoopTelemetry>,
    setpoint: Subscriber<IpcService, Setpoint>,
    status: Subscriber<IpcService, DaemonStatus>,
    scene: Subscriber<IpcService, MotionScene>,
}

impl Source {
    /// Subscribes on `prefix`; the services are created if the stack is not up yet.
    pub fn open(prefix: &str) -> anyhow::Result<Source> {
        let names = ServiceNames::new(prefix)?;
        let node =
            lfd_ipc::create_node::<IpcService>(&format!("lfd-foxglove-{}", std::process::id()))?;
        lfd_ipc::cleanup_dead_nodes(&node);
        Ok(Source {
            telemetry: lfd_ipc::open_subscriber(&node, &names)?,
            setpoint: lfd_ipc::open_subscriber(&node, &names)?,
            status: lfd_ipc::open_subscriber(&node, &names)?,
            scene: lfd_ipc::open_subscriber(&node, &names)?,
            _node: node,
        })
    }

    /// Everything waiting, into `conv`; how many telemetry samples arrived.
    pub fn poll(&self, conv: &mut Converter) -> anyhow::Result<u64> {
        let mut samples = 0;
        while let Some(m) = self.telemetry.receive()? {
            conv.on_telemetry(&m)?;
            samples += 1;
        }
        while let Some(s) = self.setpoint.receive()? {
            conv.on_setpoint(&s)?;
        }
        while let Some(s) = self.status.receive()? {
            conv.on_status(&s)?;
        }
        while let Some(s) = self.scene.receive()? {
            conv.on_scene(&s);
        }
        Ok(samples)
    }
}
