//! The loop core on a simulated clock: state flow, fallback to hold, rejection, faults.

mod common;

use common::{ToyPlant, core, neutral};
use lfd_loop::codes::{DaemonState, FaultReason, SetpointRejectReason};
use lfd_loop::core::PlantSample;
use lfd_loop::safety::Transition;
use lfd_loop::{JointVector, Reference};

fn setpoint(t_s: f64) -> Reference {
    // w0 moves 0.2·sin(2πt/2); everything else at neutral.
    let w = std::f64::consts::PI;
    let mut r = Reference::at_rest(neutral());
    r.q_rad[4] = 0.2 * (w * t_s).sin();
    r.qdot_rad_s[4] = 0.2 * w * (w * t_s).cos();
    r.qddot_rad_s2[4] = -0.2 * w * w * (w * t_s).sin();
    r
}

#[test]
fn waits_holds_tracks_and_falls_back_smoothly_when_the_stream_stops() {
    let mut core = core();
    let mut plant = ToyPlant::new(neutral());
    // No plant yet: nothing published.
    let out = core.tick(0, None, false);
    assert!(!out.publish);
    assert_eq!(out.state, DaemonState::WaitingForPlant);

    let mut k = 1;
    let run = |core: &mut lfd_loop::core::LoopCore, plant: &mut ToyPlant, k: u64| {
        let out = core.tick(k, Some(&plant.sample()), false);
        plant.step(&out.tau_nm, out.brake);
        out
    };
    let out = run(&mut core, &mut plant, k);
    assert_eq!(out.transition, Transition::HoldAtMeasured);
    for _ in 0..200 {
        k += 1;
        assert_eq!(run(&mut core, &mut plant, k).state, DaemonState::Holding);
    }
    assert!((plant.q - neutral()).abs().max() < 0.01);

    // Stream 1.5 s of setpoints, 5 ticks ahead.
    let start = k + 1;
    let mut max_err: f64 = 0.0;
    for i in 0..1500u64 {
        k += 1;
        for ahead in 0..5 {
            let due = k + ahead;
            let t = (due - start) as f64 * 1e-3;
            let _ = core.offer_setpoint(due, setpoint(t), false, k);
        }
        let out = run(&mut core, &mut plant, k);
        assert_eq!(out.state, DaemonState::Tracking, "tick {k}");
        if i > 500 {
            max_err = max_err.max(out.control.unwrap().e1_rad.abs().max());
        }
    }
    assert!(max_err < 0.05, "tracking error {max_err}");

    // Stream stops: stay Tracking (coasting) until the timeout, then Holding, with no
    // reference velocity step at any tick.
    let mut prev_ref_v = setpoint((k - start) as f64 * 1e-3).qdot_rad_s;
    let mut fell_back_at = None;
    for i in 0..400u64 {
        k += 1;
        let out = run(&mut core, &mut plant, k);
        let dv = (out.reference.qdot_rad_s - prev_ref_v).abs().max();
        assert!(
            dv <= 4.0 * 1e-3 + 1e-9,
            "reference velocity stepped by {dv} at {i}"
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
        "falls back 20 ms after the last setpoint"
    );
    assert_eq!(core.state(), DaemonState::Holding);
    assert_eq!(core.safety().last_hold_reason(), FaultReason::SetpointLost);
    assert!(plant.v.abs().max() < 0.05, "arm comes to rest: {}", plant.v);
}

#[test]
fn bad_setpoints_are_counted_and_never_tracked() {
    let mut core = core();
    let plant = ToyPlant::new(neutral());
    core.tick(1, Some(&plant.sample()), false);
    let mut bad = Reference::at_rest(neutral());
    bad.q_rad[0] = f64::NAN;
    assert_eq!(
        core.offer_setpoint(5, bad, false, 2),
        Err(SetpointRejectReason::NonFinite)
    );
    let mut far = Reference::at_rest(neutral());
    far.q_rad[1] += 0.5;
    assert_eq!(
        core.offer_setpoint(5, far, false, 2),
        Err(SetpointRejectReason::JumpBeyondBound)
    );
    let mut outside = Reference::at_rest(neutral());
    outside.q_rad[3] = 3.0;
    assert_eq!(
        core.offer_setpoint(5, outside, false, 2),
        Err(SetpointRejectReason::OutsideJointLimits)
    );
    assert_eq!(
        core.offer_setpoint(1, Reference::at_rest(neutral()), false, 2),
        Err(SetpointRejectReason::Stale)
    );
    assert_eq!(
        core.offer_setpoint(1000, Reference::at_rest(neutral()), false, 2),
        Err(SetpointRejectReason::Future)
    );
    // Starting to track away from the held position (a stream resuming after a SafeStop) is
    // refused even within k_b.
    let mut resumed = Reference::at_rest(neutral());
    resumed.q_rad[4] += 0.11;
    assert_eq!(
        core.offer_setpoint(5, resumed, false, 2),
        Err(SetpointRejectReason::JumpBeyondBound)
    );
    let c = core.counters();
    assert_eq!(c.setpoints_rejected.iter().sum::<u64>(), 6);
    assert_eq!(c.setpoints_accepted, 0);
    assert_eq!(c.last_reject, Some(SetpointRejectReason::JumpBeyondBound));
    for k in 2..50 {
        let out = core.tick(k, Some(&plant.sample()), false);
        assert_eq!(out.state, DaemonState::Holding);
    }
}

#[test]
fn silent_plant_is_plant_lost_and_a_returning_plant_is_picked_up() {
    let mut core = core();
    let mut plant = ToyPlant::new(neutral());
    let mut k = 0;
    for _ in 0..50 {
        k += 1;
        let out = core.tick(k, Some(&plant.sample()), false);
        plant.step(&out.tau_nm, out.brake);
    }
    let mut lost_after = None;
    for i in 0..30 {
        k += 1;
        let out = core.tick(k, None, false);
        assert!(!out.publish);
        if out.transition == Transition::SafeStop(FaultReason::PlantLost) {
            lost_after = Some(i + 1);
        }
    }
    assert_eq!(
        lost_after,
        Some(10),
        "plant-lost after plant_timeout (10 ms)"
    );
    assert_eq!(core.state(), DaemonState::SafeStop);
    let mut back_at = None;
    for i in 0..200 {
        k += 1;
        let out = core.tick(k, Some(&plant.sample()), false);
        plant.step(&out.tau_nm, out.brake);
        if out.transition == Transition::HoldAtMeasured {
            back_at = Some(i + 1);
        }
    }
    assert_eq!(back_at, Some(100));
    assert_eq!(core.state(), DaemonState::Holding);

    // `lfdctl stats --reset` clears the core's timing counters (30 late ticks) and nothing else.
    assert_eq!(core.counters().plant_late, 30);
    let ticks = core.counters().ticks;
    core.reset_timing_counters();
    assert_eq!(core.counters().plant_late, 0);
    assert_eq!(core.counters().setpoint_underruns, 0);
    assert_eq!(core.counters().ticks, ticks);
    k += 1;
    core.tick(k, None, false);
    assert_eq!(core.counters().plant_late, 1, "counting resumes from zero");
}

#[test]
fn non_finite_plant_state_is_a_safe_stop_with_zero_torque() {
    let mut core = core();
    let plant = ToyPlant::new(neutral());
    core.tick(1, Some(&plant.sample()), false);
    core.tick(2, Some(&plant.sample()), false);
    let nan = PlantSample {
        q_rad: JointVector::repeat(f64::NAN),
        qdot_rad_s: JointVector::zeros(),
    };
    let out = core.tick(3, Some(&nan), false);
    assert_eq!(
        out.transition,
        Transition::SafeStop(FaultReason::PlantStateNonFinite)
    );
    assert!(out.brake);
    assert_eq!(out.tau_nm, JointVector::zeros());
    assert!(core.request_reset().is_err(), "cause still present");
}

/// Plant loss is judged by consecutive silent ticks of the loop, not by time: a plant that
/// misses nine ticks in ten (one answer resets the count) is never lost, and the ticks' wake-up
/// times do not enter the rule at all (a host stall that freezes the loop too is an overrun).
#[test]
fn only_consecutive_silent_ticks_make_the_plant_lost() {
    let mut core = core();
    let mut plant = ToyPlant::new(neutral());
    for k in 1..=50 {
        let out = core.tick(k, Some(&plant.sample()), false);
        plant.step(&out.tau_nm, out.brake);
    }
    for k in 51..=550u64 {
        let answered = k % 10 == 0;
        let out = core.tick(k, answered.then(|| plant.sample()).as_ref(), false);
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
