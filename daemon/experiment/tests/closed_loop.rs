//! The paper's controller experiment (section IV-C) on the simulated clock, with the plant's
//! unknown dynamics of the robot preset (payload, friction, mass/COM errors, disturbance):
//! Baxter's Fig. 11 figures, and the all-joints experiment on every preset.

use std::sync::OnceLock;

use lfd_config::{Config, PRESETS, for_joint_count};
use lfd_experiment::{Experiment, JointReport, TrackingConfig, TrackingReport, run_tracking};
use lfd_loop::CoreSection;
use lfd_model::ArmModel;
use lfd_model::RobotSection;
use lfd_sim::PlantParams;
use lfd_sim::PlantSection;
use nalgebra::SVector;

/// The configuration lfdd runs with no file and no `--robot`: the baxter-left preset.
fn config() -> &'static Config {
    static CONFIG: OnceLock<Config> = OnceLock::new();
    CONFIG.get_or_init(Config::default)
}

/// The arm lfdd controls with its embedded default configuration (URDF plus its effort
/// overrides).
fn model() -> &'static ArmModel<7> {
    static MODEL: OnceLock<ArmModel<7>> = OnceLock::new();
    MODEL.get_or_init(|| config().robot.load_model(&config().source).unwrap())
}

/// Baxter's neutral pose, as the preset gives it.
fn neutral() -> [f64; 7] {
    config()
        .robot
        .neutral_for(model(), &config().source)
        .unwrap()
}

/// The experiment on the loop core and plant lfdd and lfd-plant build from the embedded
/// default configuration.
fn tracking_config(experiment: Experiment, learning: bool) -> TrackingConfig<7> {
    let mut core = config()
        .core_params(model())
        .expect("the embedded defaults are valid");
    core.controller.learning = learning;
    let plant = config().plant_params(model()).expect("valid plant");
    TrackingConfig::new(experiment, core, plant)
}

/// The unknown dynamics really are on: nothing weakened.
fn assert_unknown_dynamics_on<const N: usize>(p: &PlantParams<N>) {
    assert!(p.payload_mass_kg > 0.0);
    assert!(p.disturbance.amplitude_nm.iter().all(|&a| a > 0.0));
    assert!(p.coulomb_friction_nm.iter().all(|&f| f > 0.0));
    assert!(p.mass_scale.iter().any(|&m| m != 1.0));
}

fn run(experiment: Experiment, learning: bool) -> TrackingReport<7> {
    let config = tracking_config(experiment, learning);
    assert_unknown_dynamics_on(&config.plant);
    // Baxter's preset keeps the plant of the paper's experiments.
    assert_eq!(config.plant.payload_mass_kg, 0.5);
    assert_eq!(
        config.plant.coulomb_friction_nm,
        [1.0, 1.0, 1.0, 1.0, 0.3, 0.3, 0.3]
    );
    assert_eq!(
        config.plant.disturbance.amplitude_nm,
        [0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2]
    );
    run_tracking(model(), &config).unwrap()
}

fn paper(learning: bool) -> &'static TrackingReport<7> {
    static ON: OnceLock<TrackingReport<7>> = OnceLock::new();
    static OFF: OnceLock<TrackingReport<7>> = OnceLock::new();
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

/// The all-joints figures of one arm.
struct Figures {
    joints: Vec<JointReport>,
    constraint_violations: u64,
    faults: u64,
    safe_stops: u64,
    first_fault: String,
}

/// The all-joints experiment (every joint's sinusoid sized from its limits around the
/// neutral pose) on the `N`-joint arm of `config`, with the preset's plant.
fn all_joints<const N: usize>(config: &Config) -> Result<Figures, String> {
    let model = config
        .robot
        .load_model::<N>(&config.source)
        .map_err(|e| e.to_string())?;
    let core = config.core_params(&model).map_err(|e| e.to_string())?;
    let plant = config.plant_params(&model).map_err(|e| e.to_string())?;
    assert_unknown_dynamics_on(&plant);
    let tracking = TrackingConfig::new(Experiment::AllJoints, core, plant);
    let r = run_tracking(&model, &tracking).map_err(|e| e.to_string())?;
    Ok(Figures {
        joints: r.joints,
        constraint_violations: r.constraint_violations,
        faults: r.faults,
        safe_stops: r.safe_stops,
        first_fault: format!("{:?}", r.first_fault),
    })
}

#[test]
fn all_joints_track_within_0_02_rad_on_every_preset() {
    let mut failures = Vec::new();
    for preset in &PRESETS {
        let config = Config::load_for(None, Some(preset.name)).unwrap();
        let n = config.robot.joint_count();
        let f = for_joint_count!(n, all_joints(&config), format!("{n} joints")).unwrap();
        let worst = f
            .joints
            .iter()
            .max_by(|a, b| {
                a.max_abs_error_rad_last_10s
                    .total_cmp(&b.max_abs_error_rad_last_10s)
            })
            .unwrap();
        // The figures of every preset, for the record (`--nocapture`).
        eprintln!(
            "{}: worst joint {} max |e1| last 10 s {:.5} rad; violations {}, faults {}",
            preset.name,
            worst.name,
            worst.max_abs_error_rad_last_10s,
            f.constraint_violations,
            f.faults
        );
        for j in &f.joints {
            eprintln!(
                "  {:<20} {:.5} rad (RMS last 10 s {:.5})",
                j.name, j.max_abs_error_rad_last_10s, j.rms_error_rad_last_10s
            );
            if j.max_abs_error_rad_last_10s > 0.02 {
                failures.push(format!(
                    "{} {}: {} rad",
                    preset.name, j.name, j.max_abs_error_rad_last_10s
                ));
            }
        }
        if f.constraint_violations != 0 || f.faults != 0 || f.safe_stops != 0 {
            failures.push(format!(
                "{}: {} violations, {} faults (first {}), {} safe stops",
                preset.name, f.constraint_violations, f.faults, f.first_fault, f.safe_stops
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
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
    assert_eq!(r.series.q_rad[0], neutral());
}

/// The controller's gains are designed from the model: scaled by the effective inertias
/// 1/(M⁻¹)_jj at the neutral pose, with the model's limits (s1's effort per Rethink, 100 N·m,
/// through the preset's override).
#[test]
fn controller_is_designed_from_the_model() {
    let q = SVector::<f64, 7>::from(neutral());
    let effective = lfd_control::effective_inertia(&model().mass_matrix(&q)).unwrap();
    let core = tracking_config(Experiment::PaperJoints, true).core;
    let c = &core.controller;
    for (j, info) in model().joints().iter().enumerate() {
        let k_s = effective[j] * lfd_control::design::K_S_ACCEL_RAD_S2;
        assert!((c.k_s[j] - k_s).abs() <= 1e-9 * k_s, "joint {j}");
        assert_eq!(c.effort_limit_nm[j], info.effort_nm);
        assert_eq!(core.setpoint_limits.lower_rad[j], info.lower_rad);
        assert_eq!(core.setpoint_limits.upper_rad[j], info.upper_rad);
    }
    assert_eq!(c.effort_limit_nm[1], 100.0);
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
