//! The paper's controller experiment (section IV-C) on the simulated clock, with the plant's
//! unknown dynamics at their defaults (payload, friction, mass/COM errors, disturbance).

use std::sync::OnceLock;

use lfd_control::{BAXTER_LEFT_NOMINAL_INERTIA_KGM2, ControllerParams};
use lfd_experiment::{Experiment, NEUTRAL_POSE_RAD, TrackingConfig, TrackingReport, run_tracking};
use lfd_model::BaxterArm;
use lfd_sim::PlantParams;
use nalgebra::SVector;

/// The arm lfdd controls with its embedded default configuration (URDF plus its effort
/// overrides).
fn model() -> &'static BaxterArm {
    static MODEL: OnceLock<BaxterArm> = OnceLock::new();
    MODEL.get_or_init(|| {
        let config = lfd_config::Config::default();
        config.robot.load_model(&config.source).unwrap()
    })
}

/// The experiment on the loop core lfdd builds from its embedded default configuration.
fn tracking_config(experiment: Experiment, learning: bool) -> TrackingConfig {
    let mut core = lfd_config::Config::default()
        .core_params(model())
        .expect("the embedded defaults are valid");
    core.controller.learning = learning;
    TrackingConfig::new(experiment, core)
}

fn run(experiment: Experiment, learning: bool) -> TrackingReport {
    let config = tracking_config(experiment, learning);
    // The unknown dynamics really are on: the defaults of the plant, nothing weakened.
    assert_eq!(
        config.plant.payload_mass_kg,
        PlantParams::default().payload_mass_kg
    );
    assert_eq!(config.plant.disturbance, PlantParams::default().disturbance);
    assert_eq!(
        config.plant.coulomb_friction_nm,
        PlantParams::default().coulomb_friction_nm
    );
    assert_eq!(config.plant.mass_scale, PlantParams::default().mass_scale);
    run_tracking(model(), &config).unwrap()
}

fn paper(learning: bool) -> &'static TrackingReport {
    static ON: OnceLock<TrackingReport> = OnceLock::new();
    static OFF: OnceLock<TrackingReport> = OnceLock::new();
    let cell = if learning { &ON } else { &OFF };
    cell.get_or_init(|| run(Experiment::PaperJoints, learning))
}

const W0: usize = 4;
const W1: usize = 5;

#[test]
fn paper_joints_with_learning_meets_paper_and_goal() {
    let r = paper(true);
    for j in [W0, W1] {
        let e = r.joints[j].max_abs_error_rad_last_10s;
        assert!(e <= 0.035, "{}: {e} rad > paper's 0.035", r.joints[j].name);
        assert!(e <= 0.01, "{}: {e} rad > goal 0.01", r.joints[j].name);
    }
    assert_eq!(r.constraint_violations, 0);
    assert_eq!(r.faults, 0, "first fault {:?}", r.first_fault);
    let converged = r.weights_converged_s.unwrap();
    assert!(
        converged <= 18.0,
        "weights converged at {converged} s > paper's 18 s"
    );
    assert!(
        converged <= 10.0,
        "weights converged at {converged} s > goal 10 s"
    );
    // The network did learn something substantial (gravity on s1 alone is ~50 N·m).
    let last = r.series.compensation_nm.last().unwrap();
    assert!(last[1].abs() > 30.0, "s1 compensation {} N·m", last[1]);
}

#[test]
fn paper_joints_without_learning_is_at_least_3x_worse() {
    let (on, off) = (paper(true), paper(false));
    assert_eq!(off.weights_converged_s, None);
    assert!(
        off.series
            .compensation_nm
            .iter()
            .all(|c| c.iter().all(|&x| x == 0.0))
    );
    assert_eq!(off.constraint_violations, 0);
    for j in [W0, W1] {
        let (a, b) = (
            on.joints[j].max_abs_error_rad_last_10s,
            off.joints[j].max_abs_error_rad_last_10s,
        );
        assert!(
            b >= 3.0 * a,
            "{}: without learning {b} rad, with {a} rad",
            on.joints[j].name
        );
    }
}

#[test]
fn all_joints_track_within_0_02_rad() {
    let r = run(Experiment::AllJoints, true);
    for j in &r.joints {
        assert!(
            j.max_abs_error_rad_last_10s <= 0.02,
            "{}: {} rad",
            j.name,
            j.max_abs_error_rad_last_10s
        );
    }
    assert_eq!(r.constraint_violations, 0);
    assert_eq!(r.faults, 0, "first fault {:?}", r.first_fault);
}

#[test]
fn series_are_decimated_and_consistent() {
    let r = paper(true);
    let n = r.series.t_s.len();
    assert_eq!(n, 4000); // 40 s every 10 ms
    assert_eq!(r.series.weight_column_norms.len(), n);
    for i in (0..n).step_by(97) {
        for j in 0..7 {
            let e = r.series.q_rad[i][j] - r.series.q_d_rad[i][j];
            assert!((e - r.series.e1_rad[i][j]).abs() < 1e-12);
        }
    }
    // Weights start at zero (the paper's initialization).
    assert_eq!(r.series.weight_column_norms[0], [0.0; 7]);
    assert_eq!(r.series.q_rad[0], NEUTRAL_POSE_RAD);
}

/// The controller's built-in Baxter gains are scaled by effective inertias 1/(M⁻¹)_jj at the
/// neutral pose: check the constants against the model they came from.
#[test]
fn nominal_inertias_match_the_model() {
    let q = SVector::<f64, 7>::from(NEUTRAL_POSE_RAD);
    let effective = lfd_control::effective_inertia(&model().mass_matrix(&q)).unwrap();
    for j in 0..7 {
        let eff = effective[j];
        let c = BAXTER_LEFT_NOMINAL_INERTIA_KGM2[j];
        assert!(
            (eff - c).abs() <= 0.01 * eff,
            "joint {j}: model {eff}, constant {c}"
        );
    }
    // And the controller's joint limits are the model's (s1 effort per Rethink, 100 N·m).
    let limits = lfd_control::BAXTER_LEFT_LIMITS;
    for (j, info) in model().joints().iter().enumerate() {
        assert!((limits[j].lower_rad - info.lower_rad).abs() < 1e-9);
        assert!((limits[j].upper_rad - info.upper_rad).abs() < 1e-9);
        assert_eq!(limits[j].velocity_rad_s, info.velocity_rad_s);
        if j != 1 {
            assert_eq!(limits[j].effort_nm, info.effort_nm);
        }
    }
    assert_eq!(ControllerParams::baxter_left().effort_limit_nm[1], 100.0);
}

/// The result must not hinge on one disturbance realization: on other seeds the tracked joints
/// still meet the goal, and the columns of the tracked joints and of the gravity-loaded s1/e1
/// converge within the goal. (The columns of the joints that hold still with little gravity —
/// s0, e0, w2 — are driven mostly by the unlearnable disturbance and stiction; on some seeds
/// they keep creeping by more than 5 % of their small norms until late in the run, see
/// `column_converged_s`.)
#[test]
fn paper_joints_robust_to_the_disturbance_realization() {
    for seed in 1..=4u64 {
        let mut config = tracking_config(Experiment::PaperJoints, true);
        config.plant.disturbance.seed = seed;
        let r = run_tracking(model(), &config).unwrap();
        for j in [W0, W1] {
            let e = r.joints[j].max_abs_error_rad_last_10s;
            assert!(e <= 0.01, "seed {seed} {}: {e} rad", r.joints[j].name);
        }
        assert_eq!(r.constraint_violations, 0, "seed {seed}");
        let columns = r.column_converged_s.unwrap();
        for j in [1, 3, W0, W1] {
            assert!(
                columns[j] <= 10.0,
                "seed {seed} column {j}: {} s",
                columns[j]
            );
        }
    }
}

/// The run goes through lfdd's loop core: it waits for the plant, holds, tracks every setpoint
/// (none rejected, none missing) and ends holding the last one, as the daemon would.
#[test]
fn the_loop_core_runs_the_experiment_as_lfdd_would() {
    let r = paper(true);
    assert_eq!(r.safe_stops, 0, "{:?}", r.first_safe_stop);
    assert_eq!(r.final_state, lfd_loop::DaemonState::Holding);
    assert_eq!(r.core.setpoints_rejected.iter().sum::<u64>(), 0);
    assert_eq!(r.core.setpoints_accepted, 40_000);
    assert_eq!(r.core.setpoint_underruns, 0);
    assert_eq!(r.core.plant_late, 0);
    // Entering Holding when the plant is seen, and again when the motion's final setpoint
    // is taken.
    assert_eq!(r.core.hold_entries, 2);
}

/// A bound the arm cannot stay inside trips the core's safety: SafeStop with the BLF reason,
/// the plant braked from then on (the arm stops where it was, far from the trajectory).
#[test]
fn a_broken_constraint_stops_the_arm_through_the_core() {
    let mut config = tracking_config(Experiment::PaperJoints, true);
    config.duration_s = 3.0;
    // w0 follows the ramp onto 1.0 + 0.5 sin(·) rad: 1 mrad of room is broken at once.
    config.core.controller.k_b_rad[W0] = 1e-3;
    config.core.setpoint_limits.max_jump_rad[W0] = 1e-3;
    let r = run_tracking(model(), &config).unwrap();
    assert_eq!(r.safe_stops, 1);
    let (t, reason) = r.first_safe_stop.unwrap();
    assert_eq!(reason, lfd_loop::FaultReason::BlfBoundReached);
    assert!(t < 1.0, "stopped at {t} s");
    assert_eq!(r.final_state, lfd_loop::DaemonState::SafeStop);
    // Setpoints offered after the stop are refused, not tracked.
    assert!(r.core.setpoints_rejected.iter().sum::<u64>() > 1000);
    let last = r.series.q_rad.len() - 1;
    let moved = (r.series.q_rad[last][W0] - r.series.q_rad[last - 50][W0]).abs();
    assert!(moved < 1e-9, "braked arm moved {moved} rad");
}
