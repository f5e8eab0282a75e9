//! The plant process's protocol logic, free of IPC: which command is applied, when the
//! brakes engage, what the published state says. See `lfd_ipc`'s crate docs for the protocol.

use lfd_ipc::{
    ArmIdentity, ArmMessage, ArmMismatch, CommandFlags, NO_COMMAND, PlantFlags, PlantState,
    TorqueCommand,
};
use lfd_sim::{JointVector, Plant};

/// How the plant advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coupling {
    /// One period integrated per accepted command (deterministic).
    Lockstep,
    /// Its own clock, zero-order hold on the newest command.
    FreeRunning,
}

impl Coupling {
    /// The name `[timing] coupling` takes.
    pub fn name(self) -> &'static str {
        match self {
            Coupling::Lockstep => "lockstep",
            Coupling::FreeRunning => "free_running",
        }
    }
}

/// What became of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandOutcome {
    /// Lockstep: integrated one period; the state of the next tick is due.
    Stepped,
    /// Free-running: held for the following steps.
    Held,
    /// Its tick is not the plant's current tick (lockstep); not applied.
    TickMismatch,
    /// Non-finite torque; not applied.
    Invalid,
    /// Sent by a daemon of another arm (joint count or names); not applied.
    ArmMismatch(ArmMismatch),
}

/// Counters reported at exit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CoreCounters {
    /// Periods integrated.
    pub steps: u64,
    /// Commands applied (lockstep) or taken for the hold (free-running).
    pub commands_accepted: u64,
    /// Commands not applied (tick mismatch or non-finite).
    pub commands_rejected: u64,
    /// Times the command timeout engaged the brakes.
    pub timeouts: u64,
}

/// The plant side of the lockstep / free-running protocol, for an `N`-joint arm.
#[derive(Debug, Clone)]
pub struct PlantCore<const N: usize> {
    plant: Plant<N>,
    arm: ArmIdentity,
    coupling: Coupling,
    period_ns: u64,
    dt_s: f64,
    timeout_ns: u64,
    tick: u64,
    seq: u64,
    last_command_ns: u64,
    first_command_seen: bool,
    timed_out: bool,
    brake_requested: bool,
    held_tau: JointVector<N>,
    last_seq: u64,
    last_tick: u64,
    last_sent_at_ns: u64,
    transient: PlantFlags,
    counters: CoreCounters,
}

impl<const N: usize> PlantCore<N> {
    /// Starts braked at tick 0, waiting for the first command. `now_ns` starts the command
    /// timeout clock; `arm` is stamped on every state and required of every command.
    pub fn new(
        mut plant: Plant<N>,
        arm: ArmIdentity,
        coupling: Coupling,
        period_ns: u64,
        timeout_ns: u64,
        now_ns: u64,
    ) -> Self {
        // Baxter starts with its brakes on until it is enabled and commanded.
        plant.set_brake(true);
        Self {
            plant,
            arm,
            coupling,
            period_ns,
            dt_s: period_ns as f64 * 1e-9,
            timeout_ns,
            tick: 0,
            seq: 0,
            last_command_ns: now_ns,
            first_command_seen: false,
            timed_out: false,
            brake_requested: false,
            held_tau: JointVector::zeros(),
            last_seq: NO_COMMAND,
            last_tick: NO_COMMAND,
            last_sent_at_ns: 0,
            transient: PlantFlags::EMPTY,
            counters: CoreCounters::default(),
        }
    }

    /// Handles one received command at `now_ns`.
    pub fn on_command(&mut self, cmd: &TorqueCommand, now_ns: u64) -> CommandOutcome {
        let (joints, names) = cmd.arm();
        let mismatch = self.arm.compare(joints, names);
        if mismatch != ArmMismatch::None {
            self.counters.commands_rejected += 1;
            self.transient = PlantFlags::COMMAND_INVALID | PlantFlags::ARM_MISMATCH;
            return CommandOutcome::ArmMismatch(mismatch);
        }
        let tau = JointVector::from(lfd_ipc::from_wire::<N>(&cmd.tau_nm));
        if tau.iter().any(|t| !t.is_finite()) {
            self.counters.commands_rejected += 1;
            self.transient = PlantFlags::COMMAND_INVALID;
            return CommandOutcome::Invalid;
        }
        if self.coupling == Coupling::Lockstep && cmd.tick != self.tick {
            self.counters.commands_rejected += 1;
            self.transient = PlantFlags::TICK_MISMATCH;
            return CommandOutcome::TickMismatch;
        }
        self.counters.commands_accepted += 1;
        self.transient = PlantFlags::EMPTY;
        self.first_command_seen = true;
        self.timed_out = false;
        self.last_command_ns = now_ns;
        self.brake_requested = cmd.command_flags().contains(CommandFlags::BRAKE);
        self.held_tau = tau;
        self.last_seq = cmd.seq;
        self.last_tick = cmd.tick;
        self.last_sent_at_ns = cmd.sent_at_ns;
        match self.coupling {
            Coupling::Lockstep => {
                self.step();
                CommandOutcome::Stepped
            }
            Coupling::FreeRunning => CommandOutcome::Held,
        }
    }

    /// Engages the brakes once no command was accepted for the timeout; returns whether
    /// that happened now. Before the first command the plant is braked anyway.
    pub fn check_timeout(&mut self, now_ns: u64) -> bool {
        if self.first_command_seen
            && !self.timed_out
            && now_ns.saturating_sub(self.last_command_ns) >= self.timeout_ns
        {
            self.timed_out = true;
            self.counters.timeouts += 1;
            self.plant.set_brake(true);
            return true;
        }
        false
    }

    /// The time at which the command timeout fires (if it has not yet).
    pub fn timeout_deadline_ns(&self) -> u64 {
        self.last_command_ns.saturating_add(self.timeout_ns)
    }

    /// Free-running: integrates one period with the held command (zero torque and braked
    /// before the first command or after the timeout).
    pub fn step_free_running(&mut self) {
        self.step();
    }

    fn step(&mut self) {
        let braked = !self.first_command_seen || self.timed_out || self.brake_requested;
        self.plant.set_brake(braked);
        // The torque was checked finite and dt is the validated period: step cannot fail.
        // Should it ever, the state stays as it was and the tick still advances (counted).
        if self.plant.step(&self.held_tau, self.dt_s).is_err() {
            self.counters.commands_rejected += 1;
        }
        self.tick += 1;
        self.counters.steps += 1;
    }

    /// Lockstep: precomputes the torque-independent part of the next step while waiting for
    /// its command ([`Plant::prepare`]; results stay bit-identical).
    pub fn prepare(&mut self) {
        if self.coupling == Coupling::Lockstep {
            self.plant.prepare(self.dt_s);
        }
    }

    /// The state message for the current tick, with the next publication `seq`.
    pub fn state_message(&mut self, now_ns: u64) -> PlantState {
        self.seq += 1;
        let sim = self.plant.flags();
        let mut flags = self.transient;
        flags.set(PlantFlags::BRAKING, sim.braking);
        flags.set(PlantFlags::AT_POSITION_LIMIT, sim.at_position_limit);
        flags.set(PlantFlags::TORQUE_SATURATED, sim.torque_saturated);
        flags.set(PlantFlags::COMMAND_TIMEOUT, self.timed_out);
        flags.set(
            PlantFlags::FREE_RUNNING,
            self.coupling == Coupling::FreeRunning,
        );
        flags.set(
            PlantFlags::WAITING_FOR_FIRST_COMMAND,
            !self.first_command_seen,
        );
        let mut state = PlantState {
            flags: flags.0,
            seq: self.seq,
            tick: self.tick,
            command_seq: self.last_seq,
            command_tick: self.last_tick,
            command_sent_at_ns: self.last_sent_at_ns,
            sim_time_ns: self.plant.sim_time_ns(),
            stamp_ns: now_ns,
            commands_rejected: self.counters.commands_rejected,
            ..PlantState::default()
        };
        state.set_arm(&self.arm);
        for i in 0..N {
            state.q_rad[i] = self.plant.q()[i];
            state.qdot_rad_s[i] = self.plant.qdot()[i];
            state.tau_nm[i] = self.plant.applied_torque_nm()[i];
        }
        state
    }

    /// The plant's current tick.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The integration period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// `sent_at_ns` of the last accepted command (0 before the first).
    pub fn last_command_sent_at_ns(&self) -> u64 {
        self.last_sent_at_ns
    }

    /// Whether the command timeout has engaged the brakes.
    pub fn timed_out(&self) -> bool {
        self.timed_out
    }

    /// The coupling.
    pub fn coupling(&self) -> Coupling {
        self.coupling
    }

    /// Counters so far.
    pub fn counters(&self) -> CoreCounters {
        self.counters
    }

    /// The arm it simulates, as its messages carry it.
    pub fn arm(&self) -> &ArmIdentity {
        &self.arm
    }

    /// The simulated arm.
    pub fn plant(&self) -> &Plant<N> {
        &self.plant
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_sim::PlantParams;

    const PERIOD_NS: u64 = 1_000_000;
    const TIMEOUT_NS: u64 = 20_000_000;
    const N_JOINTS: usize = 7;

    /// The core of robot preset `name` (lfd-testkit reads `config/robots/<name>.toml`).
    fn core_of<const N: usize>(name: &str, coupling: Coupling) -> PlantCore<N> {
        let preset = lfd_testkit::preset(name);
        let nominal = preset.model::<N>();
        let plant = Plant::new(&nominal, &PlantParams::for_arm(&nominal)).unwrap();
        let arm = ArmIdentity::new(&preset.joints).unwrap();
        PlantCore::new(plant, arm, coupling, PERIOD_NS, TIMEOUT_NS, 0)
    }

    fn baxter(coupling: Coupling) -> PlantCore<N_JOINTS> {
        core_of("baxter-left", coupling)
    }

    fn ur5() -> PlantCore<6> {
        core_of("ur5", Coupling::Lockstep)
    }

    fn baxter_arm() -> ArmIdentity {
        ArmIdentity::new(&lfd_testkit::preset("baxter-left").joints).unwrap()
    }

    fn command(seq: u64, tick: u64, tau: f64) -> TorqueCommand {
        let mut cmd = TorqueCommand {
            seq,
            tick,
            sent_at_ns: 1000 + seq,
            tau_nm: [tau; N_JOINTS],
            ..TorqueCommand::default()
        };
        cmd.set_arm(&baxter_arm());
        cmd
    }

    fn gravity_command<const N: usize>(core: &PlantCore<N>, seq: u64) -> TorqueCommand {
        let g = core.plant().true_model().gravity(core.plant().q());
        let mut cmd = TorqueCommand {
            seq,
            tick: core.tick(),
            sent_at_ns: seq,
            tau_nm: lfd_ipc::to_wire(&g.into()),
            ..TorqueCommand::default()
        };
        cmd.set_arm(core.arm());
        cmd
    }

    fn lockstep_answers_tick_k_with_k_plus_1<const N: usize>(mut core: PlantCore<N>) {
        let s0 = core.state_message(5);
        assert_eq!((s0.tick, s0.seq, s0.command_seq), (0, 1, NO_COMMAND));
        assert_eq!(s0.arm(), (N as u32, core.arm().names_hash));
        let f = s0.plant_flags();
        assert!(f.contains(PlantFlags::BRAKING | PlantFlags::WAITING_FOR_FIRST_COMMAND));
        assert!(!f.contains(PlantFlags::COMMAND_TIMEOUT));

        for k in 0..10 {
            let cmd = gravity_command(&core, 100 + k);
            assert_eq!(
                core.on_command(&cmd, k * PERIOD_NS),
                CommandOutcome::Stepped
            );
            let s = core.state_message(k * PERIOD_NS + 10);
            assert_eq!(s.tick, k + 1);
            assert_eq!(s.command_tick, k);
            assert_eq!(s.command_seq, 100 + k);
            assert_eq!(s.command_sent_at_ns, cmd.sent_at_ns);
            assert_eq!(s.sim_time_ns, (k + 1) * PERIOD_NS);
            assert!(!s.plant_flags().contains(PlantFlags::BRAKING));
            assert!(s.q_rad[N..].iter().all(|q| *q == 0.0), "unused tail zero");
        }
    }

    #[test]
    fn lockstep_answers_tick_k_with_k_plus_1_for_every_arm() {
        lockstep_answers_tick_k_with_k_plus_1(baxter(Coupling::Lockstep));
        lockstep_answers_tick_k_with_k_plus_1(ur5());
    }

    #[test]
    fn a_command_of_another_arm_is_refused_and_flagged() {
        let mut core = ur5();
        let baxter_cmd = command(1, 0, 0.0);
        assert_eq!(
            core.on_command(&baxter_cmd, 0),
            CommandOutcome::ArmMismatch(ArmMismatch::JointCount)
        );
        let mut renamed = gravity_command(&core, 2);
        let other = ["a", "b", "c", "d", "e", "f"];
        renamed.set_arm(&ArmIdentity::new(&other).unwrap());
        assert_eq!(
            core.on_command(&renamed, 1),
            CommandOutcome::ArmMismatch(ArmMismatch::JointNames)
        );
        assert_eq!(core.tick(), 0, "nothing applied");
        let s = core.state_message(2);
        assert!(
            s.plant_flags()
                .contains(PlantFlags::ARM_MISMATCH | PlantFlags::COMMAND_INVALID)
        );
        assert_eq!(s.commands_rejected, 2);
        let good = gravity_command(&core, 3);
        assert_eq!(core.on_command(&good, 3), CommandOutcome::Stepped);
    }

    #[test]
    fn a_command_for_another_tick_is_refused_and_flagged() {
        let mut core = baxter(Coupling::Lockstep);
        assert_eq!(
            core.on_command(&command(1, 0, 0.0), 0),
            CommandOutcome::Stepped
        );
        let before = *core.plant().q();
        assert_eq!(
            core.on_command(&command(2, 0, 0.0), 1),
            CommandOutcome::TickMismatch
        );
        assert_eq!(
            core.on_command(&command(3, 7, 0.0), 2),
            CommandOutcome::TickMismatch
        );
        assert_eq!(*core.plant().q(), before);
        let s = core.state_message(3);
        assert_eq!(s.tick, 1);
        assert_eq!(s.commands_rejected, 2);
        assert!(s.plant_flags().contains(PlantFlags::TICK_MISMATCH));
        // The next good command clears the flag.
        assert_eq!(
            core.on_command(&command(4, 1, 0.0), 4),
            CommandOutcome::Stepped
        );
        assert!(
            !core
                .state_message(5)
                .plant_flags()
                .contains(PlantFlags::TICK_MISMATCH)
        );
    }

    #[test]
    fn non_finite_torque_is_refused() {
        let mut core = baxter(Coupling::Lockstep);
        let mut cmd = command(1, 0, 0.0);
        cmd.tau_nm[2] = f64::NAN;
        assert_eq!(core.on_command(&cmd, 0), CommandOutcome::Invalid);
        assert_eq!(core.tick(), 0);
        assert!(
            core.state_message(1)
                .plant_flags()
                .contains(PlantFlags::COMMAND_INVALID)
        );
    }

    #[test]
    fn timeout_brakes_and_the_next_command_resumes() {
        let mut core = baxter(Coupling::Lockstep);
        assert!(
            !core.check_timeout(TIMEOUT_NS * 10),
            "no timeout before the first command"
        );
        core.on_command(&command(1, 0, 5.0), 1_000);
        assert!(!core.check_timeout(1_000 + TIMEOUT_NS - 1));
        assert!(core.check_timeout(1_000 + TIMEOUT_NS));
        assert!(!core.check_timeout(1_000 + 2 * TIMEOUT_NS), "fires once");
        let s = core.state_message(0);
        assert!(
            s.plant_flags()
                .contains(PlantFlags::BRAKING | PlantFlags::COMMAND_TIMEOUT)
        );
        assert_eq!(s.qdot_rad_s, [0.0; N_JOINTS]);
        assert_eq!(s.tick, 1, "lockstep: braked time does not advance the tick");

        let cmd = gravity_command(&core, 2);
        assert_eq!(core.on_command(&cmd, 50_000_000), CommandOutcome::Stepped);
        let s = core.state_message(0);
        assert_eq!(s.tick, 2);
        assert!(!s.plant_flags().contains(PlantFlags::BRAKING));
        assert!(!s.plant_flags().contains(PlantFlags::COMMAND_TIMEOUT));
        assert_eq!(core.counters().timeouts, 1);
    }

    #[test]
    fn brake_flag_holds_while_ticks_advance() {
        let mut core = baxter(Coupling::Lockstep);
        let q0 = *core.plant().q();
        for k in 0..5 {
            let mut cmd = command(k + 1, k, 30.0);
            cmd.flags = CommandFlags::BRAKE.0;
            assert_eq!(core.on_command(&cmd, k), CommandOutcome::Stepped);
        }
        assert_eq!(core.tick(), 5);
        assert_eq!(*core.plant().q(), q0);
        let s = core.state_message(0);
        assert!(s.plant_flags().contains(PlantFlags::BRAKING));
        assert_eq!(s.tau_nm, [0.0; N_JOINTS]);
    }

    #[test]
    fn free_running_holds_the_newest_command() {
        let mut core = baxter(Coupling::FreeRunning);
        core.step_free_running();
        let s = core.state_message(0);
        assert_eq!(s.tick, 1);
        assert!(
            s.plant_flags()
                .contains(PlantFlags::FREE_RUNNING | PlantFlags::BRAKING)
        );
        // Any tick is taken in free-running mode.
        assert_eq!(
            core.on_command(&command(1, 999, 2.0), 0),
            CommandOutcome::Held
        );
        assert_eq!(core.tick(), 1, "holding does not step");
        core.step_free_running();
        core.step_free_running();
        let s = core.state_message(0);
        assert_eq!(s.tick, 3);
        assert_eq!(s.tau_nm, [2.0; N_JOINTS]);
        assert_eq!(s.command_seq, 1);
    }

    #[test]
    fn same_commands_same_states_bit_for_bit_with_or_without_prepare() {
        let run = |prepare: bool| {
            let mut core = baxter(Coupling::Lockstep);
            let mut out = Vec::new();
            for k in 0..500u64 {
                let mut cmd = gravity_command(&core, k + 1);
                cmd.tau_nm[k as usize % N_JOINTS] += ((k % 13) as f64 - 6.0) * 0.5;
                core.on_command(&cmd, k * PERIOD_NS);
                let s = core.state_message(0);
                out.extend(s.q_rad.iter().chain(&s.qdot_rad_s).map(|x| x.to_bits()));
                if prepare {
                    core.prepare();
                    assert!(k == 0 || core.plant().is_prepared_for(1e-3));
                }
            }
            out
        };
        assert_eq!(run(false), run(true));
        assert_eq!(run(false), run(false));
    }
}
