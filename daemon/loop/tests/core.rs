//! The loop core on a simulated clock: state flow, fallback to hold, rejection, faults — on
//! Baxter's 7 joints, the UR5's 6 and a synthetic 3-joint arm, by the same generic checks.

mod common;
mod door;

use common::{Arm, ToyPlant, baxter, three_joint, ur5};
use door::{offer, reset, tick};
use lfd_loop::codes::{DaemonState, FaultReason, SetpointRejectReason};
use lfd_loop::core::{LoopCore, PlantSample};
use lfd_loop::safety::Transition;
use lfd_loop::{JointVector, Reference};

/// Runs `check` on every test arm.
macro_rules! on_every_arm {
    ($check:ident) => {
        $check(&baxter());
        $check(&ur5());
        $check(&three_joint());
    };
}

fn run<const N: usize>(
    core: &mut LoopCore<N>,
    plant: &mut ToyPlant<N>,
    k: u64,
) -> lfd_loop::TickOutput<N> {
    let out = tick(core, k, Some(&plant.sample()), false);
    plant.step(&out.tau_nm, out.brake);
    out
}

fn waits_holds_tracks_and_falls_back_smoothly<const N: usize>(arm: &Arm<N>) {
    let name = arm.name;
    let mut core = arm.core();
    let mut plant = arm.plant();
    // No plant yet: nothing published.
    let out = tick(&mut core, 0, None, false);
    assert!(!out.publish);
    assert_eq!(out.state, DaemonState::WaitingForPlant);

    let mut k = 1;
    let out = run(&mut core, &mut plant, k);
    assert_eq!(out.transition, Transition::HoldAtMeasured);
    for _ in 0..200 {
        k += 1;
        assert_eq!(run(&mut core, &mut plant, k).state, DaemonState::Holding);
    }
    assert!((plant.q - arm.neutral).abs().max() < 0.01, "{name}");

    // Stream 1.5 s of setpoints, 5 ticks ahead.
    let start = k + 1;
    let mut max_err: f64 = 0.0;
    for i in 0..1500u64 {
        k += 1;
        for ahead in 0..5 {
            let due = k + ahead;
            let t = (due - start) as f64 * 1e-3;
            let _ = offer(&mut core, due, arm.setpoint(t), false, k);
        }
        let out = run(&mut core, &mut plant, k);
        assert_eq!(out.state, DaemonState::Tracking, "{name} tick {k}");
        if i > 500 {
            max_err = max_err.max(out.control.unwrap().e1_rad.abs().max());
        }
    }
    assert!(max_err < 0.05, "{name}: tracking error {max_err}");

    // Stream stops: stay Tracking (coasting) until the timeout, then Holding, with no
    // reference velocity step at any tick.
    let mut prev_ref_v = arm.setpoint((k - start) as f64 * 1e-3).qdot_rad_s;
    let mut fell_back_at = None;
    for i in 0..400u64 {
        k += 1;
        let out = run(&mut core, &mut plant, k);
        let dv = (out.reference.qdot_rad_s - prev_ref_v).abs().max();
        assert!(
            dv <= 4.0 * 1e-3 + 1e-9,
            "{name}: reference velocity stepped by {dv} at {i}"
        );
        prev_ref_v = out.reference.qdot_rad_s;
        if out.transition == Transition::HoldFromMotion {
            fell_back_at = Some(i);
        }
    }
    // The 4 setpoints already buffered ahead are used first (i = 0..3); then 20 ms without one.
    assert_eq!(
        fell_back_at,
        Some(23),
        "{name}: falls back 20 ms after the last setpoint"
    );
    assert_eq!(core.state(), DaemonState::Holding);
    assert_eq!(core.safety().last_hold_reason(), FaultReason::SetpointLost);
    assert!(
        plant.v.abs().max() < 0.05,
        "{name}: arm comes to rest: {}",
        plant.v
    );
}

#[test]
fn waits_holds_tracks_and_falls_back_smoothly_when_the_stream_stops() {
    on_every_arm!(waits_holds_tracks_and_falls_back_smoothly);
}

fn bad_setpoints_are_counted_and_never_tracked_on<const N: usize>(arm: &Arm<N>) {
    let name = arm.name;
    let mut core = arm.core();
    let plant = arm.plant();
    let neutral = arm.neutral;
    tick(&mut core, 1, Some(&plant.sample()), false);
    let mut bad = Reference::at_rest(neutral);
    bad.q_rad[0] = f64::NAN;
    assert_eq!(
        offer(&mut core, 5, bad, false, 2),
        Err(SetpointRejectReason::NonFinite)
    );
    let mut far = Reference::at_rest(neutral);
    far.q_rad[N - 1] += 0.5;
    assert_eq!(
        offer(&mut core, 5, far, false, 2),
        Err(SetpointRejectReason::JumpBeyondBound)
    );
    // Just past the upper limit of the last joint that has one.
    let limits = &arm.params.setpoint_limits;
    let bounded = (0..N)
        .rfind(|&j| limits.upper_rad[j].is_finite())
        .expect("a joint with limits");
    let mut outside = Reference::at_rest(neutral);
    outside.q_rad[bounded] = limits.upper_rad[bounded] + 1e-3;
    assert_eq!(
        offer(&mut core, 5, outside, false, 2),
        Err(SetpointRejectReason::OutsideJointLimits),
        "{name}"
    );
    assert_eq!(
        offer(&mut core, 1, Reference::at_rest(neutral), false, 2),
        Err(SetpointRejectReason::Stale)
    );
    assert_eq!(
        offer(&mut core, 1000, Reference::at_rest(neutral), false, 2),
        Err(SetpointRejectReason::Future)
    );
    // Starting to track away from the held position (a stream resuming after a SafeStop) is
    // refused even within k_b.
    let mut resumed = Reference::at_rest(neutral);
    resumed.q_rad[arm.moved] += 0.11;
    assert_eq!(
        offer(&mut core, 5, resumed, false, 2),
        Err(SetpointRejectReason::JumpBeyondBound)
    );
    let c = core.counters();
    assert_eq!(c.setpoints_rejected.iter().sum::<u64>(), 6);
    assert_eq!(c.setpoints_accepted, 0);
    assert_eq!(c.last_reject, Some(SetpointRejectReason::JumpBeyondBound));
    for k in 2..50 {
        let out = tick(&mut core, k, Some(&plant.sample()), false);
        assert_eq!(out.state, DaemonState::Holding, "{name}");
    }
}

#[test]
fn bad_setpoints_are_counted_and_never_tracked() {
    on_every_arm!(bad_setpoints_are_counted_and_never_tracked_on);
}

/// A joint without position limits (the synthetic arm's base yaw) takes setpoints any number
/// of turns away, the controller's CMAC clamping them to its one-turn axis.
#[test]
fn a_continuous_joint_tracks_beyond_a_turn() {
    let arm = three_joint();
    assert_eq!(arm.params.setpoint_limits.lower_rad[0], f64::NEG_INFINITY);
    let mut core = arm.core();
    let mut plant = arm.plant();
    let mut k = 0;
    for _ in 0..100 {
        k += 1;
        run(&mut core, &mut plant, k);
    }
    // The yaw accelerates for 1 s, then turns at 1.5 rad/s: 8.25 rad after 6 s, past a full turn
    // and the CMAC axis' end at neutral + π.
    let turning = |t: f64| {
        let mut r = Reference::at_rest(arm.neutral);
        let (q, v, a) = if t < 1.0 {
            (0.75 * t * t, 1.5 * t, 1.5)
        } else {
            (0.75 + 1.5 * (t - 1.0), 1.5, 0.0)
        };
        (r.q_rad[0], r.qdot_rad_s[0], r.qddot_rad_s2[0]) = (q, v, a);
        r
    };
    let start = k + 1;
    for due in start..start + 2 {
        offer(&mut core, due, turning(0.0), false, k).unwrap();
    }
    let mut max_err: f64 = 0.0;
    for _ in 0..6000 {
        k += 1;
        let due = k + 2;
        offer(
            &mut core,
            due,
            turning((due - start - 2) as f64 * 1e-3),
            false,
            k,
        )
        .unwrap();
        let out = run(&mut core, &mut plant, k);
        assert_eq!(out.state, DaemonState::Tracking, "tick {k}");
        max_err = max_err.max(out.control.unwrap().e1_rad.abs().max());
    }
    assert!(plant.q[0] > 8.2, "yaw at {}", plant.q[0]);
    assert!(max_err < 0.05, "tracking error {max_err}");
}

fn silent_plant_is_plant_lost_and_picked_up_on<const N: usize>(arm: &Arm<N>) {
    let name = arm.name;
    let mut core = arm.core();
    let mut plant = arm.plant();
    let mut k = 0;
    for _ in 0..50 {
        k += 1;
        run(&mut core, &mut plant, k);
    }
    let mut lost_after = None;
    for i in 0..30 {
        k += 1;
        let out = tick(&mut core, k, None, false);
        assert!(!out.publish);
        if out.transition == Transition::SafeStop(FaultReason::PlantLost) {
            lost_after = Some(i + 1);
        }
    }
    assert_eq!(
        lost_after,
        Some(10),
        "{name}: plant-lost after plant_timeout (10 ms)"
    );
    assert_eq!(core.state(), DaemonState::SafeStop);
    let mut back_at = None;
    for i in 0..200 {
        k += 1;
        let out = run(&mut core, &mut plant, k);
        if out.transition == Transition::HoldAtMeasured {
            back_at = Some(i + 1);
        }
    }
    assert_eq!(back_at, Some(100), "{name}");
    assert_eq!(core.state(), DaemonState::Holding);

    // `lfdctl stats --reset` clears the core's timing counters (30 late ticks) and nothing else.
    assert_eq!(core.counters().plant_late, 30);
    let ticks = core.counters().ticks;
    core.apply(&lfd_loop::LoopInput::ResetTimingCounters);
    assert_eq!(core.counters().plant_late, 0);
    assert_eq!(core.counters().setpoint_underruns, 0);
    assert_eq!(core.counters().ticks, ticks);
    k += 1;
    tick(&mut core, k, None, false);
    assert_eq!(core.counters().plant_late, 1, "counting resumes from zero");
}

#[test]
fn silent_plant_is_plant_lost_and_a_returning_plant_is_picked_up() {
    on_every_arm!(silent_plant_is_plant_lost_and_picked_up_on);
}

fn non_finite_plant_state_is_a_safe_stop_on<const N: usize>(arm: &Arm<N>) {
    let mut core = arm.core();
    let plant = arm.plant();
    tick(&mut core, 1, Some(&plant.sample()), false);
    tick(&mut core, 2, Some(&plant.sample()), false);
    let nan = PlantSample {
        q_rad: JointVector::<N>::repeat(f64::NAN),
        qdot_rad_s: JointVector::zeros(),
    };
    let out = tick(&mut core, 3, Some(&nan), false);
    assert_eq!(
        out.transition,
        Transition::SafeStop(FaultReason::PlantStateNonFinite)
    );
    assert!(out.brake);
    assert_eq!(out.tau_nm, JointVector::<N>::zeros());
    assert!(reset(&mut core).is_err(), "cause still present");
}

#[test]
fn non_finite_plant_state_is_a_safe_stop_with_zero_torque() {
    on_every_arm!(non_finite_plant_state_is_a_safe_stop_on);
}

/// Plant loss is judged by consecutive silent ticks of the loop, not by time: a plant that
/// misses nine ticks in ten (one answer resets the count) is never lost, and the ticks' wake-up
/// times do not enter the rule at all (a host stall that freezes the loop too is an overrun).
#[test]
fn only_consecutive_silent_ticks_make_the_plant_lost() {
    let arm = baxter();
    let mut core = arm.core();
    let mut plant = arm.plant();
    for k in 1..=50 {
        run(&mut core, &mut plant, k);
    }
    for k in 51..=550u64 {
        let answered = k % 10 == 0;
        let out = tick(
            &mut core,
            k,
            answered.then(|| plant.sample()).as_ref(),
            false,
        );
        assert_ne!(
            out.state,
            DaemonState::SafeStop,
            "tick {k}: {:?}",
            core.safety().reason()
        );
        if answered {
            plant.step(&out.tau_nm, out.brake);
        }
    }
    assert_eq!(core.counters().plant_late, 450);
}

/// `warm` (the dry run lfdd's hybrid wait makes) changes nothing: a core warmed before every
/// tick answers every tick — holding, tracking, falling back — bit for bit like one that is not.
fn warming_changes_nothing_on<const N: usize>(arm: &Arm<N>) {
    let name = arm.name;
    let (mut warmed, mut plain) = (arm.core(), arm.core());
    let mut plant = arm.plant();
    assert_eq!(
        warmed.warm(1),
        JointVector::<N>::zeros(),
        "{name}: no plant seen yet"
    );
    let mut warm_nonzero = 0;
    for k in 1..2000u64 {
        if (300..1500).contains(&k) {
            for ahead in 0..5 {
                let due = k + ahead;
                let r = arm.setpoint((due - 300) as f64 * 1e-3);
                let _ = offer(&mut warmed, due, r, false, k);
                let _ = offer(&mut plain, due, r, false, k);
            }
        }
        let dry = warmed.warm(k);
        assert!(dry.iter().all(|t| t.is_finite()), "{name} tick {k}");
        if dry != JointVector::<N>::zeros() {
            warm_nonzero += 1;
        }
        let s = plant.sample();
        let a = tick(&mut warmed, k, Some(&s), false);
        let b = tick(&mut plain, k, Some(&s), false);
        assert_eq!(a.state, b.state, "{name} tick {k}");
        for i in 0..N {
            assert_eq!(
                a.tau_nm[i].to_bits(),
                b.tau_nm[i].to_bits(),
                "{name} tick {k}"
            );
        }
        plant.step(&a.tau_nm, a.brake);
    }
    assert!(
        // The toy arm has no gravity: at rest on its hold reference the torque is exactly 0.
        warm_nonzero > 1000,
        "{name}: the dry run ran ({warm_nonzero})"
    );
    assert_eq!(warmed.counters(), plain.counters());
}

#[test]
fn warming_changes_nothing() {
    on_every_arm!(warming_changes_nothing_on);
}
