//! What the loop thread hands to the supervisor: per-tick records and histogram snapshots.
//!
//! Both cross threads through crossbeam bounded (array) channels used only with `try_send`
//! and `try_recv`: no allocation, no lock on the loop side (the supervisor never blocks in
//! `recv`, so the channel's waker mutex is never contended).

use lfd_rt::LatencyHistogram;

/// One tick of an `N`-joint arm, as recorded for telemetry and status (`Copy`, fixed size).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord<const N: usize> {
    /// Daemon tick.
    pub tick: u64,
    /// CLOCK_MONOTONIC at wake-up.
    pub woke_ns: u64,
    /// DaemonState code after the tick.
    pub state: u32,
    /// FaultReason code (current SafeStop reason, or 0).
    pub fault: u32,
    /// Joint positions measured.
    pub q_rad: [f64; N],
    /// Joint velocities measured.
    pub qdot_rad_s: [f64; N],
    /// Reference position.
    pub q_d_rad: [f64; N],
    /// Reference velocity.
    pub qdot_d_rad_s: [f64; N],
    /// e1 = q − q_d.
    pub e1_rad: [f64; N],
    /// Torque commanded (the last one sent, when this tick sent none).
    pub tau_nm: [f64; N],
    /// CMAC compensation ŴᵀB.
    pub compensation_nm: [f64; N],
    /// Column norms of Ŵ.
    pub weight_norms: [f64; N],
    /// Tick start error: the tick's start (the wait's return; with `hybrid`, after the spin)
    /// − its deadline.
    pub wake_error_ns: u64,
    /// Compute time (plant read → command published).
    pub compute_ns: u64,
    /// Plant round trip, 0 when the answer did not arrive in the window.
    pub plant_rtt_ns: u64,
    /// Ticks since the plant's last fresh state, as the loss rule counts them.
    pub plant_silent_ticks: u64,
    /// [`lfd_ipc::ArmMismatch`] code of the last plant state received: how its arm differs
    /// from lfdd's (0 once a matching one arrives).
    pub plant_mismatch: u32,
    /// [`lfd_ipc::ArmMismatch`] code of the last setpoint received, likewise.
    pub client_mismatch: u32,
}

// Written out: `[f64; N]` has no `Default` for a generic `N`.
impl<const N: usize> Default for TickRecord<N> {
    fn default() -> Self {
        TickRecord {
            tick: 0,
            woke_ns: 0,
            state: 0,
            fault: 0,
            q_rad: [0.0; N],
            qdot_rad_s: [0.0; N],
            q_d_rad: [0.0; N],
            qdot_d_rad_s: [0.0; N],
            e1_rad: [0.0; N],
            tau_nm: [0.0; N],
            compensation_nm: [0.0; N],
            weight_norms: [0.0; N],
            wake_error_ns: 0,
            compute_ns: 0,
            plant_rtt_ns: 0,
            plant_silent_ticks: 0,
            plant_mismatch: 0,
            client_mismatch: 0,
        }
    }
}

/// Report name of [`LoopStats::sleep_wake_error_ns`] (its `.hgrm` stem and `stats.json` key).
pub const SLEEP_WAKE_ERROR_NAME: &str = "sleep_wake_error_ns";

/// The loop's histograms and counters, copied out without allocating.
#[derive(Debug, Clone, Default)]
pub struct LoopStats {
    /// Tick start error: the tick's start (the wait's return; with `hybrid`, after the spin to
    /// the deadline) − its deadline. Reported as `wake_error_ns`.
    pub wake_error_ns: LatencyHistogram,
    /// The wait's sleep alone: how late `clock_nanosleep` returned against the time it asked
    /// for (the deadline with `sleep`, the deadline − the spin window with `hybrid`; no sample
    /// with `spin` or a hybrid wait begun inside its window). The kernel's wake-up latency,
    /// what cyclictest measures.
    pub sleep_wake_error_ns: LatencyHistogram,
    /// Compute time per tick.
    pub compute_ns: LatencyHistogram,
    /// Command sent → state of that tick received.
    pub plant_rtt_ns: LatencyHistogram,
    /// Actual tick period.
    pub period_ns: LatencyHistogram,
    /// Setpoint used: now − client stamp.
    pub setpoint_age_ns: LatencyHistogram,
    /// Counters.
    pub counters: LoopCounters,
}

/// Loop counters (plain integers).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoopCounters {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose command went out after the next tick's scheduled start.
    pub deadline_misses: u64,
    /// Ticks skipped because the loop woke a full period late or later.
    pub overruns: u64,
    /// Setpoints accepted.
    pub setpoints_accepted: u64,
    /// Setpoints rejected.
    pub setpoints_rejected: u64,
    /// Last rejection reason code.
    pub last_setpoint_reject: u32,
    /// Faults entered.
    pub faults: u64,
    /// Ticks the plant did not answer in time.
    pub plant_late: u64,
    /// Tracking ticks with no setpoint due (the reference held and decelerated instead).
    pub setpoint_underruns: u64,
    /// Tick records dropped because the supervisor fell behind.
    pub records_dropped: u64,
    /// Replay-log entries dropped (the supervisor fell behind, or the log reached its size
    /// bound): the log is replayable only up to the first.
    pub replay_dropped: u64,
    /// Plant states refused because their arm (joint count or names) is not lfdd's.
    pub plant_states_refused: u64,
    /// Setpoints refused because their arm is not lfdd's (never offered to the core).
    pub setpoints_refused_arm: u64,
    /// Nanoseconds since arming.
    pub uptime_ns: u64,
}

impl LoopStats {
    /// Copies `other` in without allocating (same histogram bounds).
    pub fn copy_from(&mut self, other: &LoopStats) {
        self.wake_error_ns.copy_from(&other.wake_error_ns);
        self.sleep_wake_error_ns
            .copy_from(&other.sleep_wake_error_ns);
        self.compute_ns.copy_from(&other.compute_ns);
        self.plant_rtt_ns.copy_from(&other.plant_rtt_ns);
        self.period_ns.copy_from(&other.period_ns);
        self.setpoint_age_ns.copy_from(&other.setpoint_age_ns);
        self.counters = other.counters;
    }

    /// Forgets histograms and the loop's timing counters (`lfdctl stats --reset`); `plant_late`
    /// and `setpoint_underruns` are the core's, copied every tick, and reset there
    /// (`lfd_loop::LoopCore::reset_timing_counters`).
    pub fn reset(&mut self) {
        self.wake_error_ns.reset();
        self.sleep_wake_error_ns.reset();
        self.compute_ns.reset();
        self.plant_rtt_ns.reset();
        self.period_ns.reset();
        self.setpoint_age_ns.reset();
        self.counters.deadline_misses = 0;
        self.counters.overruns = 0;
        self.counters.records_dropped = 0;
    }

    /// The histograms with their report names: [`lfd_ipc::HISTOGRAM_NAMES`] (those the status
    /// message carries) in order, then [`SLEEP_WAKE_ERROR_NAME`] (`stats.json` and `.hgrm`
    /// only).
    pub fn histograms(&self) -> [(&'static str, &LatencyHistogram); 6] {
        let h = [
            &self.wake_error_ns,
            &self.compute_ns,
            &self.plant_rtt_ns,
            &self.period_ns,
            &self.setpoint_age_ns,
        ];
        let names = lfd_ipc::HISTOGRAM_NAMES;
        std::array::from_fn(|i| match i {
            5 => (SLEEP_WAKE_ERROR_NAME, &self.sleep_wake_error_ns),
            _ => (names[i], h[i]),
        })
    }
}
