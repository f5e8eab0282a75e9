//! The client's motion policy ([`MotionClient`]) driven against a simulated daemon: a tick
//! counter advanced by one per loop period (or jumped ahead, for a late client) that tracks
//! perfectly, reporting as its joint positions the q_d of the setpoint due at its tick.
//!
//! Each test checks the values the daemon would receive: due ticks, flags, motion ids and the
//! setpoints themselves. Every test is a generic function over the arm, run on Baxter's left
//! arm (configured as lfd-client configures it) and on the UR5 (configured here).

mod common;

use std::collections::BTreeMap;

use common::{Arm, LEAD_TICKS, client};
use lfd_client::{
    ArmView, GoalAccepted, GoalCommand, JointVector, MotionClient, MotionEvent, OutgoingSetpoint,
};
use lfd_ipc::{DaemonState, GoalReplyReason, SetpointFlags};
use nalgebra::Vector3;

/// The daemon's tick when a test starts (arbitrary, not 0, so offsets show).
const START_TICK: u64 = 1_000;

on_arms!([baxter, ur5]:
    a_goal_streams_lead_ticks_ahead_without_gaps_starts_with_start_and_ends_final_at_the_goal,
    a_retarget_mid_motion_keeps_the_motion_id_without_a_jump_and_ends_at_the_new_goal,
    the_number_of_setpoints_scales_with_tau_and_an_invalid_tau_is_refused,
    a_late_client_skips_passed_ticks_and_keeps_the_dmp_time_base,
    a_motion_that_ends_while_the_client_is_late_still_sends_its_final_setpoint,
    safe_stop_aborts_the_motion_and_the_next_goal_starts_a_fresh_one,
    safe_stop_before_the_final_setpoint_is_reached_aborts_the_motion,
    a_plain_goal_mid_motion_starts_a_new_motion,
    goals_need_a_holding_or_tracking_daemon,
);

/// A daemon that tracks perfectly: at each tick it applies the setpoint due then, if any.
struct SimDaemon<const N: usize> {
    tick: u64,
    state: DaemonState,
    q_rad: JointVector<N>,
    /// Setpoints received, by due tick (a later one for the same tick replaces the earlier).
    received: BTreeMap<u64, OutgoingSetpoint<N>>,
}

impl<const N: usize> SimDaemon<N> {
    fn view(&self) -> ArmView<N> {
        ArmView {
            tick: self.tick,
            state: self.state,
            q_rad: self.q_rad,
        }
    }

    /// Advances `n` ticks, applying the setpoints due on the way.
    fn advance(&mut self, n: u64) {
        for _ in 0..n {
            self.tick += 1;
            if let Some(s) = self.received.get(&self.tick) {
                self.q_rad = s.q_rad;
                if self.state != DaemonState::SafeStop {
                    self.state = if s.flags.contains(SetpointFlags::FINAL) {
                        DaemonState::Holding
                    } else {
                        DaemonState::Tracking
                    };
                }
            }
        }
    }
}

/// A setpoint as sent, with the daemon's tick at the time.
#[derive(Debug, Clone, Copy)]
struct Sent<const N: usize> {
    daemon_tick: u64,
    setpoint: OutgoingSetpoint<N>,
}

/// The client and the simulated daemon, with everything the client sent.
struct Rig<const N: usize> {
    client: MotionClient<N>,
    daemon: SimDaemon<N>,
    sent: Vec<Sent<N>>,
}

impl<const N: usize> Rig<N> {
    /// A rig whose daemon holds `arm` at its start position.
    fn new(arm: &Arm<N>) -> Self {
        let mut client = client(arm);
        let daemon = SimDaemon {
            tick: START_TICK,
            state: DaemonState::Holding,
            q_rad: arm.start_q_rad,
            received: BTreeMap::new(),
        };
        client.observe(daemon.view());
        Rig {
            client,
            daemon,
            sent: Vec::new(),
        }
    }

    fn goal(
        &mut self,
        xyz_m: [f64; 3],
        tau_s: Option<f64>,
        retarget: bool,
    ) -> Result<GoalAccepted, GoalReplyReason> {
        self.client.request_goal(&GoalCommand {
            xyz_m: Vector3::from(xyz_m),
            orientation: None,
            tau_s,
            retarget,
        })
    }

    /// The client's part of a loop period: streams against the last observed arm state.
    /// Returns the event and how many setpoints were sent.
    fn tick(&mut self) -> (Option<MotionEvent>, usize) {
        let daemon_tick = self.client.arm().expect("observed").tick;
        let before = self.sent.len();
        let (sent, received) = (&mut self.sent, &mut self.daemon.received);
        let event = self.client.tick(|s| {
            sent.push(Sent {
                daemon_tick,
                setpoint: *s,
            });
            received.insert(s.due_tick, *s);
        });
        (event, self.sent.len() - before)
    }

    /// One loop period: the daemon advances `ticks`, the client observes it and streams.
    fn period_after(&mut self, ticks: u64) -> (Option<MotionEvent>, usize) {
        self.daemon.advance(ticks);
        self.client.observe(self.daemon.view());
        self.tick()
    }

    /// One on-time loop period.
    fn period(&mut self) -> (Option<MotionEvent>, usize) {
        self.period_after(1)
    }

    /// Runs on-time periods until an event; panics after `max_periods`.
    fn run_to_event(&mut self, max_periods: usize) -> MotionEvent {
        for _ in 0..max_periods {
            if let (Some(e), _) = self.period() {
                return e;
            }
        }
        panic!("no motion event within {max_periods} periods");
    }

    /// The setpoints of `motion_id`, in the order sent.
    fn of_motion(&self, motion_id: u64) -> Vec<OutgoingSetpoint<N>> {
        self.sent
            .iter()
            .filter(|s| s.setpoint.motion_id == motion_id)
            .map(|s| s.setpoint)
            .collect()
    }
}

/// Largest absolute difference between two joint vectors.
fn max_abs_diff<const N: usize>(a: &JointVector<N>, b: &JointVector<N>) -> f64 {
    (a - b).amax()
}

fn a_goal_streams_lead_ticks_ahead_without_gaps_starts_with_start_and_ends_final_at_the_goal<
    const N: usize,
>(
    arm: &Arm<N>,
) {
    let mut rig = Rig::new(arm);
    let goal_tick = rig.daemon.tick;
    let accepted = rig
        .goal(arm.goal_a_m, Some(1.0), false)
        .expect("goal accepted");
    assert_eq!(
        accepted,
        GoalAccepted {
            motion_id: 1,
            retargeted: false
        }
    );
    // The first period sends from the start margin up to the lead.
    let (event, n) = rig.period();
    assert_eq!(event, None);
    let first = rig.sent[0].setpoint;
    assert_eq!(
        first.due_tick,
        goal_tick + rig.client.params().start_margin_ticks
    );
    assert_eq!(
        rig.sent.last().unwrap().setpoint.due_tick,
        rig.daemon.tick + LEAD_TICKS
    );
    assert_eq!(n as u64, rig.daemon.tick + LEAD_TICKS - first.due_tick + 1);
    // The first sample starts from the measured position.
    assert!(max_abs_diff(&first.q_rad, &rig.daemon.q_rad) < 1e-3);

    // While streaming, every period tops the stream up to exactly `lead` ticks ahead.
    let event = loop {
        let (event, n) = rig.period();
        if let Some(event) = event {
            break event;
        }
        if rig.client.streaming() {
            assert_eq!(n, 1, "one setpoint per on-time period");
            assert_eq!(
                rig.sent.last().unwrap().setpoint.due_tick,
                rig.daemon.tick + LEAD_TICKS
            );
        }
        assert!(rig.daemon.tick < START_TICK + 10_000, "never finished");
    };

    let sp = rig.of_motion(1);
    assert_eq!(sp.len(), rig.sent.len());
    for w in sp.windows(2) {
        assert_eq!(w[1].due_tick, w[0].due_tick + 1, "consecutive due ticks");
    }
    for s in &rig.sent {
        assert!(
            s.setpoint.due_tick > s.daemon_tick,
            "never for a passed tick"
        );
        assert!(s.setpoint.due_tick <= s.daemon_tick + LEAD_TICKS);
    }
    assert_eq!(sp[0].flags, SetpointFlags::START);
    assert_eq!(sp.last().unwrap().flags, SetpointFlags::FINAL);
    assert!(
        sp[1..sp.len() - 1]
            .iter()
            .all(|s| s.flags == SetpointFlags::EMPTY)
    );
    // τ_s = 1 s at 1 kHz: at least τ_s of samples (arrival needs t ≥ τ_s).
    assert!(sp.len() >= 1000, "{} setpoints", sp.len());
    assert!(sp.len() < 3000, "{} setpoints", sp.len());

    // Finished once the daemon reached the FINAL setpoint, measured where it is then.
    let last = *sp.last().unwrap();
    assert_eq!(rig.daemon.tick, last.due_tick);
    let goal = Vector3::from(arm.goal_a_m);
    let MotionEvent::Finished {
        motion_id,
        distance_to_goal_m,
        angle_to_goal_rad,
    } = event
    else {
        panic!("expected Finished, got {event:?}");
    };
    assert_eq!(motion_id, 1);
    let expected_m = (rig.client.streamer().position_at(&last.q_rad) - goal).norm();
    assert!((distance_to_goal_m - expected_m).abs() < 1e-12);
    let tolerance_m = arm.params.arrival_tolerance_m;
    assert!(
        distance_to_goal_m < 2.0 * tolerance_m,
        "{distance_to_goal_m} m"
    );
    // A position-only model ends at the task orientation.
    assert!(
        angle_to_goal_rad < 2.0 * arm.params.arrival_tolerance_rad,
        "{angle_to_goal_rad} rad"
    );
    let end = rig.client.streamer().pose_at(&last.q_rad).rotation;
    assert!(end.angle_to(&arm.params.task_orientation()) < 2.0 * arm.params.arrival_tolerance_rad);
    assert!((last.x_m - goal).norm() <= tolerance_m);
    assert!(
        last.qdot_rad_s.amax() < 1e-2,
        "at rest: {}",
        last.qdot_rad_s
    );

    // Nothing more: no setpoints, no second arrival.
    for _ in 0..50 {
        assert_eq!(rig.period(), (None, 0));
    }
    assert!(!rig.client.in_motion());
}

fn a_retarget_mid_motion_keeps_the_motion_id_without_a_jump_and_ends_at_the_new_goal<
    const N: usize,
>(
    arm: &Arm<N>,
) {
    let mut rig = Rig::new(arm);
    rig.goal(arm.goal_a_m, Some(1.5), false)
        .expect("goal accepted");
    for _ in 0..500 {
        assert_eq!(rig.period().0, None);
    }
    let before = rig.sent.len();
    let accepted = rig
        .goal(arm.goal_b_m, None, true)
        .expect("retarget accepted");
    assert_eq!(
        accepted,
        GoalAccepted {
            motion_id: 1,
            retargeted: true
        }
    );
    let event = rig.run_to_event(10_000);
    let MotionEvent::Finished {
        motion_id,
        distance_to_goal_m,
        ..
    } = event
    else {
        panic!("expected Finished, got {event:?}");
    };
    assert_eq!(motion_id, 1);
    let tolerance_m = arm.params.arrival_tolerance_m;
    assert!(
        distance_to_goal_m < 2.0 * tolerance_m,
        "{distance_to_goal_m} m from the new goal"
    );
    assert_eq!(rig.client.streamer().goal(), Vector3::from(arm.goal_b_m));

    let sp = rig.of_motion(1);
    assert_eq!(sp.len(), rig.sent.len(), "one motion id throughout");
    for w in sp.windows(2) {
        assert_eq!(w[1].due_tick, w[0].due_tick + 1);
    }
    assert_eq!(
        sp.iter()
            .filter(|s| s.flags.contains(SetpointFlags::START))
            .count(),
        1,
        "START only on the first"
    );
    let last = sp.last().unwrap();
    assert!((last.x_m - Vector3::from(arm.goal_b_m)).norm() <= tolerance_m);

    // The first sample stepped toward the new goal: `change`. Its step in q_d is like the
    // steps before it (the DMP state is kept): no jump, no reversal.
    let change = before;
    let step = |k: usize| sp[k].q_rad - sp[k - 1].q_rad;
    let typical = (change - 50..change).map(|k| step(k).norm()).sum::<f64>() / 50.0;
    let at_change = step(change);
    assert!(typical > 1e-5, "the arm moves mid-motion: {typical}");
    assert!(
        at_change.norm() < 1.2 * typical,
        "step at the retarget {} vs typical {typical}",
        at_change.norm()
    );
    assert!(
        (at_change - step(change - 1)).norm() < 0.02 * typical,
        "step change at the retarget {} vs typical step {typical}",
        (at_change - step(change - 1)).norm()
    );
    // And the retarget did change the course: the motion ends elsewhere than it would have.
    assert!((last.x_m - Vector3::from(arm.goal_a_m)).norm() > 0.1);
}

fn the_number_of_setpoints_scales_with_tau_and_an_invalid_tau_is_refused<const N: usize>(
    arm: &Arm<N>,
) {
    // The DMP positions of a whole motion of duration τ_s, one per tick.
    let path_m = |tau_s: f64| {
        let mut rig = Rig::new(arm);
        rig.goal(arm.goal_a_m, Some(tau_s), false)
            .expect("goal accepted");
        let event = rig.run_to_event(20_000);
        assert!(matches!(event, MotionEvent::Finished { .. }), "{event:?}");
        rig.of_motion(1).iter().map(|s| s.x_m).collect::<Vec<_>>()
    };
    let x2 = path_m(2.0);
    let x4 = path_m(4.0);
    let (n2, n4) = (x2.len(), x4.len());
    assert!(n2 >= 2000, "τ_s = 2 s: {n2} setpoints");
    assert!(n4 >= 4000, "τ_s = 4 s: {n4} setpoints");
    // Not exactly 2: arrival also needs the speed under an absolute bound, which the slower
    // motion reaches a little earlier in its own time.
    let ratio = n4 as f64 / n2 as f64;
    assert!((1.8..=2.2).contains(&ratio), "{n4} / {n2} = {ratio}");
    // The same path, twice as slow: the τ_s = 4 s motion is at tick 2k where the τ_s = 2 s
    // one is at tick k.
    let mut worst_m: f64 = 0.0;
    for k in 0..n2.min(n4 / 2) {
        worst_m = worst_m.max((x4[2 * k + 1] - x2[k]).norm());
    }
    assert!(worst_m < 1e-5, "paths differ by up to {worst_m} m");
    let mid = n2 / 4;
    assert!(
        (x4[mid] - x2[mid]).norm() > 0.01,
        "the two durations move at different speeds"
    );

    let mut rig = Rig::new(arm);
    for tau_s in [0.0, -1.0, 0.01, 1e3, f64::NAN, f64::INFINITY] {
        assert_eq!(
            rig.goal(arm.goal_a_m, Some(tau_s), false),
            Err(GoalReplyReason::InvalidDuration),
            "τ_s = {tau_s}"
        );
    }
    assert_eq!(rig.client.motion_id(), 0);
    assert!(!rig.client.in_motion());
    assert_eq!(rig.period(), (None, 0));
}

/// Runs a τ_s = 1 s motion to its end; after `late_after` on-time periods the daemon jumps
/// `jump_ticks` ahead in one period. Returns the rig.
fn run_with_jump<const N: usize>(arm: &Arm<N>, late_after: usize, jump_ticks: u64) -> Rig<N> {
    let mut rig = Rig::new(arm);
    rig.goal(arm.goal_a_m, Some(1.0), false)
        .expect("goal accepted");
    for _ in 0..late_after {
        assert_eq!(rig.period().0, None);
    }
    if jump_ticks > 0 {
        let (event, _) = rig.period_after(jump_ticks);
        assert_eq!(event, None);
    }
    rig.run_to_event(10_000);
    rig
}

fn a_late_client_skips_passed_ticks_and_keeps_the_dmp_time_base<const N: usize>(arm: &Arm<N>) {
    let on_time = run_with_jump(arm, 300, 0);
    let reference: BTreeMap<u64, OutgoingSetpoint<N>> = on_time
        .sent
        .iter()
        .map(|s| (s.setpoint.due_tick, s.setpoint))
        .collect();
    let late = run_with_jump(arm, 300, 20);

    for s in &late.sent {
        assert!(
            s.setpoint.due_tick > s.daemon_tick,
            "setpoint for tick {} sent at daemon tick {}",
            s.setpoint.due_tick,
            s.daemon_tick
        );
    }
    // The ticks sent before the jump, then a gap where the daemon had passed them, then on.
    let before_jump = START_TICK + 300 + LEAD_TICKS;
    let after_jump = START_TICK + 300 + 20;
    let due: Vec<u64> = late.sent.iter().map(|s| s.setpoint.due_tick).collect();
    let expected: Vec<u64> = reference
        .keys()
        .copied()
        .filter(|&k| k <= before_jump || k > after_jump)
        .collect();
    assert_eq!(due, expected);
    assert!(before_jump < after_jump);

    // Each setpoint is the one the on-time run sent for that tick.
    for s in &late.sent {
        let r = &reference[&s.setpoint.due_tick];
        let k = s.setpoint.due_tick;
        assert!(
            max_abs_diff(&s.setpoint.q_rad, &r.q_rad) <= 1e-9,
            "q at {k}"
        );
        assert!(
            max_abs_diff(&s.setpoint.qdot_rad_s, &r.qdot_rad_s) <= 1e-9,
            "q̇ at {k}"
        );
        assert!(
            max_abs_diff(&s.setpoint.qddot_rad_s2, &r.qddot_rad_s2) <= 1e-9,
            "q̈ at {k}"
        );
        assert_eq!(s.setpoint.flags, r.flags, "flags at {k}");
    }
    // The motion ends at the same tick: the DMP's time base did not slip by the 20 ticks.
    assert_eq!(
        late.sent.last().unwrap().setpoint.due_tick,
        *reference.keys().last().unwrap()
    );
}

fn a_motion_that_ends_while_the_client_is_late_still_sends_its_final_setpoint<const N: usize>(
    arm: &Arm<N>,
) {
    let on_time = run_with_jump(arm, 300, 0);
    let final_on_time = on_time.sent.last().unwrap().setpoint;
    assert_eq!(final_on_time.flags, SetpointFlags::FINAL);

    // The daemon jumps 100 ticks past the on-time run's final tick.
    let mut rig = Rig::new(arm);
    rig.goal(arm.goal_a_m, Some(1.0), false)
        .expect("goal accepted");
    for _ in 0..300 {
        rig.period();
    }
    let jump = final_on_time.due_tick + 100 - rig.daemon.tick;
    let before = rig.sent.len();
    let (event, n) = rig.period_after(jump);
    assert_eq!(event, None);
    assert_eq!(n, 1, "only the final sample");
    let last = rig.sent[before];
    assert_eq!(last.setpoint.due_tick, last.daemon_tick + 1);
    assert_eq!(last.setpoint.flags, SetpointFlags::FINAL);
    assert!(max_abs_diff(&last.setpoint.q_rad, &final_on_time.q_rad) <= 1e-9);
    let event = rig.run_to_event(10);
    assert!(matches!(event, MotionEvent::Finished { motion_id: 1, .. }));
}

fn safe_stop_aborts_the_motion_and_the_next_goal_starts_a_fresh_one<const N: usize>(arm: &Arm<N>) {
    let mut rig = Rig::new(arm);
    rig.goal(arm.goal_a_m, Some(1.0), false)
        .expect("goal accepted");
    for _ in 0..300 {
        assert_eq!(rig.period().0, None);
    }
    assert!(rig.client.streaming());
    rig.daemon.state = DaemonState::SafeStop;
    assert_eq!(
        rig.period(),
        (Some(MotionEvent::AbortedBySafeStop { motion_id: 1 }), 0)
    );
    assert!(!rig.client.in_motion());
    for _ in 0..200 {
        assert_eq!(rig.period(), (None, 0), "nothing after the abort");
    }
    assert_eq!(
        rig.goal(arm.goal_b_m, None, false),
        Err(GoalReplyReason::NotReady)
    );

    // Reset: the daemon holds where it stopped. A goal (even one flagged retarget, as nothing
    // runs) starts motion 2 from there.
    rig.daemon.state = DaemonState::Holding;
    rig.period();
    let sent_before = rig.sent.len();
    let goal_tick = rig.daemon.tick;
    assert_eq!(
        rig.goal(arm.goal_b_m, Some(1.0), true),
        Ok(GoalAccepted {
            motion_id: 2,
            retargeted: false
        })
    );
    rig.period();
    let first = rig.sent[sent_before].setpoint;
    assert_eq!(first.motion_id, 2);
    assert_eq!(first.flags, SetpointFlags::START);
    assert_eq!(
        first.due_tick,
        goal_tick + rig.client.params().start_margin_ticks
    );
    assert!(max_abs_diff(&first.q_rad, &rig.daemon.q_rad) < 1e-3);
    let event = rig.run_to_event(10_000);
    assert!(
        matches!(event, MotionEvent::Finished { motion_id: 2, .. }),
        "{event:?}"
    );
    assert!((rig.of_motion(2).last().unwrap().x_m - Vector3::from(arm.goal_b_m)).norm() < 2e-3);
}

fn safe_stop_before_the_final_setpoint_is_reached_aborts_the_motion<const N: usize>(arm: &Arm<N>) {
    let mut rig = Rig::new(arm);
    rig.goal(arm.goal_a_m, Some(1.0), false)
        .expect("goal accepted");
    while rig.client.streaming() {
        rig.period();
    }
    // FINAL is sent, the daemon is still `lead` ticks short of it.
    assert!(rig.client.in_motion());
    rig.daemon.state = DaemonState::SafeStop;
    assert_eq!(
        rig.period(),
        (Some(MotionEvent::AbortedBySafeStop { motion_id: 1 }), 0)
    );
    for _ in 0..50 {
        assert_eq!(rig.period(), (None, 0));
    }
}

fn a_plain_goal_mid_motion_starts_a_new_motion<const N: usize>(arm: &Arm<N>) {
    let mut rig = Rig::new(arm);
    rig.goal(arm.goal_a_m, Some(1.0), false)
        .expect("goal accepted");
    for _ in 0..300 {
        rig.period();
    }
    let goal_tick = rig.daemon.tick;
    let before = rig.sent.len();
    assert_eq!(
        rig.goal(arm.goal_b_m, Some(1.0), false),
        Ok(GoalAccepted {
            motion_id: 2,
            retargeted: false
        })
    );
    rig.period();
    let first = rig.sent[before].setpoint;
    assert_eq!(first.motion_id, 2);
    assert_eq!(first.flags, SetpointFlags::START);
    assert_eq!(
        first.due_tick,
        goal_tick + rig.client.params().start_margin_ticks
    );
    let event = rig.run_to_event(10_000);
    assert!(matches!(event, MotionEvent::Finished { motion_id: 2, .. }));
    assert_eq!(
        rig.of_motion(1).len() + rig.of_motion(2).len(),
        rig.sent.len()
    );
}

fn goals_need_a_holding_or_tracking_daemon<const N: usize>(arm: &Arm<N>) {
    let mut client = client(arm);
    let goal = GoalCommand {
        xyz_m: Vector3::from(arm.goal_a_m),
        orientation: None,
        tau_s: None,
        retarget: false,
    };
    // No arm state yet.
    assert_eq!(client.request_goal(&goal), Err(GoalReplyReason::NotReady));
    let mut sent = 0;
    assert_eq!(client.tick(|_| sent += 1), None);
    assert_eq!(sent, 0);

    let q_rad = arm.start_q_rad;
    for state in [DaemonState::WaitingForPlant, DaemonState::SafeStop] {
        client.observe(ArmView {
            tick: START_TICK,
            state,
            q_rad,
        });
        assert_eq!(
            client.request_goal(&goal),
            Err(GoalReplyReason::NotReady),
            "{state}"
        );
    }
    for (state, id) in [(DaemonState::Holding, 1), (DaemonState::Tracking, 2)] {
        client.observe(ArmView {
            tick: START_TICK,
            state,
            q_rad,
        });
        assert_eq!(
            client.request_goal(&goal),
            Ok(GoalAccepted {
                motion_id: id,
                retargeted: false
            }),
            "{state}"
        );
    }
    // Refusals other than readiness come from the goal check: just beyond each face of the
    // parameters' workspace box.
    let (lo, hi) = (arm.params.workspace_min_m, arm.params.workspace_max_m);
    let centre = Vector3::from(std::array::from_fn(|i| 0.5 * (lo[i] + hi[i])));
    for axis in 0..3 {
        for beyond_m in [lo[axis] - 0.01, hi[axis] + 0.01] {
            let mut xyz_m = centre;
            xyz_m[axis] = beyond_m;
            let outside = GoalCommand { xyz_m, ..goal };
            assert_eq!(
                client.request_goal(&outside),
                Err(GoalReplyReason::OutsideWorkspace),
                "{}: {xyz_m:?}",
                arm.name
            );
        }
    }
    assert_eq!(client.motion_id(), 2);
}
