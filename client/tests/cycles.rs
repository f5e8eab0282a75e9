//! The soak's pick-and-place cycles played in-process: the goal sequence `lfdctl soak` sends
//! (seed 1), each goal starting a new motion from where the arm is, against a daemon that
//! follows the setpoints — exactly, or with the lag and overshoot of a real tracking loop.
//! Every cycle must be accepted and arrive: a per-tick IK stuck at a joint limit, or a motion
//! that cannot start from a pose the daemon holds slightly past a limit, shows up here.

mod common;

use common::Arm;
use lfd_client::pick_and_place::GoalSequence;
use lfd_client::{ArmView, ClientSection, GoalCommand, JointVector, MotionClient, MotionEvent};
use lfd_config::Config;
use lfd_ipc::DaemonState;
use nalgebra::Vector3;

/// How the simulated daemon's arm follows the setpoints.
#[derive(Debug, Clone, Copy)]
enum Follower {
    /// The arm is at every setpoint at its due tick.
    Exact,
    /// Second-order tracking: the arm lags the setpoint and overshoots it, as a real loop does
    /// when a motion stops abruptly (natural frequency, rad/s; damping ratio).
    Lagging { omega_rad_s: f64, zeta: f64 },
}

impl Follower {
    /// One period `dt_s` of the arm (`q`, `qdot`) following the setpoint `q_d`.
    fn step<const N: usize>(
        self,
        q: &mut JointVector<N>,
        qdot: &mut JointVector<N>,
        q_d: &JointVector<N>,
        dt_s: f64,
    ) {
        match self {
            Follower::Exact => *q = *q_d,
            Follower::Lagging { omega_rad_s, zeta } => {
                let qddot = (q_d - *q) * omega_rad_s.powi(2) - *qdot * (2.0 * zeta * omega_rad_s);
                *qdot += qddot * dt_s;
                *q += *qdot * dt_s;
            }
        }
    }
}

/// The outcome of one cycle.
struct Outcome {
    index: usize,
    goal_m: [f64; 3],
    event: Result<MotionEvent, String>,
    q_end_rad: Vec<f64>,
}

/// Plays `cycles` goals of the soak's sequence for `seed` on `arm`; one outcome per cycle.
fn play<const N: usize>(
    arm: &Arm<N>,
    client: &mut MotionClient<N>,
    seed: u64,
    cycles: usize,
    follower: Follower,
) -> Vec<Outcome> {
    let placement = Config::load(None)
        .expect("defaults")
        .client()
        .expect("the embedded [client]")
        .demonstrations;
    let dt_s = arm.params.dt_s;
    let mut q = arm.start_q_rad;
    let mut qdot = JointVector::<N>::zeros();
    let mut tick = 1_000u64;
    let mut sent: Vec<(u64, JointVector<N>)> = Vec::new();
    let mut outcomes = Vec::new();
    let max_ticks = ((arm.params.tau_s * 3.0 + 2.0) / dt_s) as usize;
    for (index, (_, goal_m)) in GoalSequence::new(seed, placement).take(cycles).enumerate() {
        client.observe(ArmView {
            tick,
            state: DaemonState::Holding,
            q_rad: q,
        });
        let command = GoalCommand {
            xyz_m: Vector3::from(goal_m),
            orientation: None,
            tau_s: None,
            retarget: false,
        };
        if let Err(reason) = client.request_goal(&command) {
            outcomes.push(Outcome {
                index,
                goal_m,
                event: Err(format!("refused: {}", reason.as_str())),
                q_end_rad: q.iter().copied().collect(),
            });
            continue;
        }
        sent.clear();
        let mut event = Err("no motion event".to_owned());
        for _ in 0..max_ticks {
            tick += 1;
            let q_d = sent
                .iter()
                .rev()
                .find(|(due, _)| *due <= tick)
                .map(|(_, q_d)| *q_d);
            if let Some(q_d) = q_d {
                follower.step(&mut q, &mut qdot, &q_d, dt_s);
            }
            let state = if q_d.is_some() {
                DaemonState::Tracking
            } else {
                DaemonState::Holding
            };
            client.observe(ArmView {
                tick,
                state,
                q_rad: q,
            });
            if let Some(e) = client.tick(|s| sent.push((s.due_tick, s.q_rad))) {
                event = Ok(e);
                break;
            }
        }
        // The daemon holds where the arm is; a lagging arm comes to rest there.
        qdot = JointVector::zeros();
        outcomes.push(Outcome {
            index,
            goal_m,
            event,
            q_end_rad: q.iter().copied().collect(),
        });
    }
    outcomes
}

fn assert_every_cycle_arrives(outcomes: &[Outcome]) {
    let failed: Vec<String> = outcomes
        .iter()
        .filter(|o| !matches!(o.event, Ok(MotionEvent::Finished { .. })))
        .map(|o| {
            format!(
                "cycle {} to {:?} m: {:?}, the arm held at {:?} rad",
                o.index, o.goal_m, o.event, o.q_end_rad
            )
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} of {} cycles did not arrive:\n{}",
        failed.len(),
        outcomes.len(),
        failed.join("\n")
    );
    for o in outcomes {
        if let Ok(MotionEvent::Finished {
            distance_to_goal_m, ..
        }) = o.event
        {
            assert!(
                distance_to_goal_m <= 2e-3,
                "cycle {}: {distance_to_goal_m} m",
                o.index
            );
        }
    }
}

/// The soak's first 80 cycles of seed 1 (the 10-minute soak reached cycle 76).
const CYCLES: usize = 80;

#[test]
fn every_soak_cycle_arrives_against_an_exact_follower() {
    let arm = common::baxter();
    let mut client = common::client(&arm);
    let outcomes = play(&arm, &mut client, 1, CYCLES, Follower::Exact);
    assert_every_cycle_arrives(&outcomes);
}

#[test]
fn every_soak_cycle_arrives_against_a_lagging_overshooting_follower() {
    let arm = common::baxter();
    let mut client = common::client(&arm);
    let follower = Follower::Lagging {
        omega_rad_s: 60.0,
        zeta: 0.5,
    };
    let outcomes = play(&arm, &mut client, 1, CYCLES, follower);
    assert_every_cycle_arrives(&outcomes);
}

/// A tracking loop leaves the arm a little past a joint limit it was streamed (the abort of a
/// motion at Baxter's w2 limit did); a motion still starts there, from the nearest
/// configuration within the limits, and streams on.
#[test]
fn a_motion_starts_from_a_hold_past_a_joint_limit() {
    let arm = common::baxter();
    let mut client = common::client(&arm);
    let w2 = 6;
    let lower_rad = arm.model.joints()[w2].lower_rad;
    let mut q = arm.start_q_rad;
    q[w2] = lower_rad - 2e-3;
    client.observe(ArmView {
        tick: 1_000,
        state: DaemonState::Holding,
        q_rad: q,
    });
    let goal = GoalCommand {
        xyz_m: Vector3::from(arm.goal_a_m),
        orientation: None,
        tau_s: None,
        retarget: false,
    };
    client.request_goal(&goal).expect("the goal is accepted");
    let mut sent: Vec<JointVector<7>> = Vec::new();
    for tick in 1_001..1_101 {
        client.observe(ArmView {
            tick,
            state: DaemonState::Tracking,
            q_rad: sent.last().copied().unwrap_or(q),
        });
        let event = client.tick(|s| sent.push(s.q_rad));
        assert!(event.is_none(), "{event:?} after {} setpoints", sent.len());
    }
    // The first setpoint is the hold moved onto the limit (a step of the overshoot), not the
    // other joints jumping to make up for a clamped w2.
    let first = sent[0];
    assert!(first[w2] >= lower_rad, "{first:?}");
    assert!((first - q).amax() <= 2e-3 + 1e-5, "{first:?}");
}
