//! The daemon's end of the lockstep protocol (the plant's end is [`crate::serve_lockstep`]):
//! one command per fresh plant state, for that state's tick, then a bounded poll for the
//! answer. lfdd's loop and lfd-echo-probe's `loop` role drive a plant through this one link.
//! Allocation-free once open (iceoryx2 0.10: one small allocation per published command).

use lfd_ipc::{
    ArmIdentity, ArmMessage, ArmMismatch, CommandFlags, IpcError, IpcService, MESSAGE_VERSION,
    Notifier, PlantState, Publisher, ServiceNames, Subscriber, Topic, TorqueCommand, from_wire,
    to_wire,
};
use lfd_rt::monotonic_ns;

/// The command publisher, the state subscriber and the command event of one daemon.
#[derive(Debug)]
pub struct PlantLink {
    command: Publisher<IpcService, TorqueCommand>,
    state: Subscriber<IpcService, PlantState>,
    /// Wakes a plant that waits for commands by event (`[plant_process.wait] strategy =
    /// "sleep"`); with no listener connected a notify touches no kernel object.
    command_event: Notifier<IpcService>,
    arm: ArmIdentity,
    command_seq: u64,
    last_plant_seq: u64,
    /// A state received while polling for the answer, kept for the next tick.
    pending: Option<PlantState>,
    /// This tick's fresh state of the daemon's arm.
    fresh: Option<PlantState>,
    mismatch: ArmMismatch,
    refused: u64,
}

impl PlantLink {
    /// Opens the ports on `node`, the command publisher first: it is the single-daemon lock.
    pub fn open(
        node: &iceoryx2::node::Node<IpcService>,
        names: &ServiceNames,
        arm: ArmIdentity,
    ) -> Result<Self, IpcError> {
        let command = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(node, names)?;
        let state = lfd_ipc::open_subscriber::<IpcService, PlantState>(node, names)?;
        let command_event = lfd_ipc::open_notifier::<IpcService>(node, names, Topic::CommandEvent)?;
        Ok(PlantLink {
            command,
            state,
            command_event,
            arm,
            command_seq: 0,
            last_plant_seq: 0,
            pending: None,
            fresh: None,
            mismatch: ArmMismatch::None,
            refused: 0,
        })
    }

    /// The newest state since the last call, if it is new (a plant restarted, its `seq`
    /// starting again, is a new plant) and of the daemon's arm; each new state of another arm
    /// is counted once and is, to the caller, a tick without one.
    pub fn read(&mut self) -> Option<PlantState> {
        if let Ok(Some(s)) = self.state.receive_latest() {
            self.pending = Some(s);
        }
        self.fresh = None;
        let s = self.pending.take()?;
        if s.seq == self.last_plant_seq {
            return None;
        }
        self.last_plant_seq = s.seq;
        self.mismatch = self.mismatch_of(&s);
        if self.mismatch != ArmMismatch::None {
            self.refused += 1;
            return None;
        }
        self.fresh = Some(s);
        self.fresh
    }

    /// [`PlantLink::read`], as the joint positions and velocities of an `N`-joint arm.
    pub fn read_joints<const N: usize>(&mut self) -> Option<([f64; N], [f64; N])> {
        let s = self.read()?;
        Some((from_wire(&s.q_rad), from_wire(&s.qdot_rad_s)))
    }

    /// How `message`'s arm differs from the daemon's.
    pub fn mismatch_of(&self, message: &impl ArmMessage) -> ArmMismatch {
        let (joint_count, names_hash) = message.arm();
        self.arm.compare(joint_count, names_hash)
    }

    /// How the last state received differed from the daemon's arm.
    pub fn mismatch(&self) -> ArmMismatch {
        self.mismatch
    }

    /// States refused because their arm is not the daemon's.
    pub fn refused(&self) -> u64 {
        self.refused
    }

    /// The newest state of the daemon's arm seen: the one kept for the next tick, else this
    /// tick's.
    pub fn newest(&self) -> Option<PlantState> {
        self.pending
            .filter(|s| self.mismatch_of(s) == ArmMismatch::None)
            .or(self.fresh)
    }

    /// Answers this tick's fresh state (none: nothing sent) with `tau_nm` or the brake;
    /// returns when the command went out.
    pub fn answer<const N: usize>(&mut self, brake: bool, tau_nm: &[f64; N]) -> Option<u64> {
        let s = self.fresh?;
        self.send(s.tick, brake, tau_nm)
    }

    /// Sends a command for plant tick `plant_tick` and notifies its event; returns when it
    /// went out.
    pub fn send<const N: usize>(
        &mut self,
        plant_tick: u64,
        brake: bool,
        tau_nm: &[f64; N],
    ) -> Option<u64> {
        self.command_seq += 1;
        let mut flags = CommandFlags::EMPTY;
        flags.set(CommandFlags::BRAKE, brake);
        let sent_at = monotonic_ns();
        let mut cmd = TorqueCommand {
            version: MESSAGE_VERSION,
            flags: flags.0,
            seq: self.command_seq,
            tick: plant_tick,
            sent_at_ns: sent_at,
            tau_nm: to_wire(tau_nm),
            ..TorqueCommand::default()
        };
        cmd.set_arm(&self.arm);
        self.command.publish(&cmd).ok()?;
        let _ = self.command_event.notify();
        Some(sent_at)
    }

    /// Polls for the answer to the last command until `window_end_ns` (lockstep: it comes in
    /// µs); returns the round trip from `sent_at_ns` if it came. A state that answers an
    /// older command ends the poll too, and is kept for the next tick.
    pub fn await_answer(&mut self, sent_at_ns: u64, window_end_ns: u64) -> Option<u64> {
        loop {
            if let Ok(Some(s)) = self.state.receive_latest() {
                self.pending = Some(s);
                return (s.command_seq == self.command_seq)
                    .then(|| monotonic_ns().saturating_sub(sent_at_ns));
            }
            if monotonic_ns() >= window_end_ns {
                return None;
            }
            std::hint::spin_loop();
        }
    }

    /// Touches the state buffer (a warm tick's read of what the next tick polls).
    pub fn warm(&self) {
        let _ = std::hint::black_box(self.state.has_messages());
    }

    /// Before arming: waits up to `timeout_ns` for the first state of any arm (a plant
    /// heartbeats every few ms), sleeping between polls.
    pub fn first_state(&mut self, timeout_ns: u64) -> Option<PlantState> {
        let give_up = monotonic_ns() + timeout_ns;
        while monotonic_ns() < give_up {
            if let Ok(Some(s)) = self.state.receive_latest() {
                self.pending = Some(s);
                return Some(s);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        None
    }
}
