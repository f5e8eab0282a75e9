//! Physics invariants of the plant: dissipation, saturation, stops, brakes, determinism.

mod common;

use common::{Sample, SplitMix64, baxter_left, baxter_left_no_gravity, v};
use lfd_sim::{JointVector, N_JOINTS, Plant, PlantParams, SimError, StepError};

const DT_S: f64 = 1e-3;

fn no_disturbance(mut p: PlantParams) -> PlantParams {
    p.disturbance.amplitude_nm = [0.0; N_JOINTS];
    p
}

#[test]
fn energy_decreases_with_damping_and_friction() {
    // No gravity, no command, no disturbance: dE/dt = −q̇ᵀ D q̇ − q̇ᵀ F_c tanh(q̇/ε) ≤ 0.
    let nominal = baxter_left_no_gravity();
    let mut plant = Plant::new(&nominal, &no_disturbance(PlantParams::default())).unwrap();
    let q0 = *plant.q();
    plant
        .set_state(&q0, &v([0.4, -0.3, 0.5, 0.3, -0.8, 0.6, 1.0]))
        .unwrap();
    let e0 = plant.mechanical_energy_j();
    let mut last = e0;
    for _ in 0..1500 {
        plant.step(&JointVector::zeros(), DT_S).unwrap();
        let e = plant.mechanical_energy_j();
        assert!(e <= last + 1e-12, "energy rose from {last} to {e}");
        last = e;
    }
    assert!(!plant.flags().at_position_limit);
    assert!(
        last < 0.5 * e0,
        "damping removed too little: {e0} -> {last}"
    );
}

#[test]
fn energy_is_nearly_conserved_without_damping() {
    // The ideal plant without gravity conserves kinetic energy; the integrator's drift over
    // 1 s of fast motion stays below 1 %.
    let nominal = baxter_left_no_gravity();
    let mut plant = Plant::new(&nominal, &PlantParams::ideal()).unwrap();
    let q0 = *plant.q();
    plant
        .set_state(&q0, &v([0.3, -0.2, 0.4, 0.2, -0.5, 0.4, 0.8]))
        .unwrap();
    let e0 = plant.mechanical_energy_j();
    for _ in 0..1000 {
        plant.step(&JointVector::zeros(), DT_S).unwrap();
    }
    assert!(!plant.flags().at_position_limit);
    let e1 = plant.mechanical_energy_j();
    assert!(((e1 - e0) / e0).abs() < 0.01, "{e0} -> {e1}");
}

#[test]
fn applied_torque_saturates_at_the_effort_limits() {
    let mut plant = Plant::new(&baxter_left(), &PlantParams::default()).unwrap();
    let limits = *plant.effort_limits_nm();
    assert_eq!(limits[1], 100.0, "s1 effort override");
    assert_eq!(limits[0], 50.0, "s0 from the URDF");
    assert_eq!(limits[6], 15.0, "w2 from the URDF");
    plant.step(&JointVector::repeat(1000.0), DT_S).unwrap();
    assert_eq!(*plant.applied_torque_nm(), v(limits));
    assert!(plant.flags().torque_saturated);
    plant.step(&JointVector::repeat(-1000.0), DT_S).unwrap();
    assert_eq!(*plant.applied_torque_nm(), -v(limits));
    plant.step(&JointVector::repeat(1.0), DT_S).unwrap();
    assert_eq!(*plant.applied_torque_nm(), JointVector::repeat(1.0));
    assert!(!plant.flags().torque_saturated);
}

#[test]
fn position_stops_hold_against_full_effort() {
    let nominal = baxter_left();
    let params = no_disturbance(PlantParams::default());
    let mut plant = Plant::new(&nominal, &params).unwrap();
    let upper_w1 = nominal.joints()[5].upper_rad;
    let lower_e1 = nominal.joints()[3].lower_rad;
    let k = params.stop_stiffness_nm_per_rad;
    let mut worst_w1 = 0.0f64;
    let mut worst_e1 = 0.0f64;
    let mut tau = JointVector::zeros();
    for _ in 0..3000 {
        // Gravity compensation keeps the other joints near rest; w1 is driven up and e1
        // down at their full effort (clipped to 15 and 50 N·m).
        tau = plant.true_model().gravity(plant.q());
        tau[5] = 1000.0;
        tau[3] = -1000.0;
        plant.step(&tau, DT_S).unwrap();
        worst_w1 = worst_w1.max(plant.q()[5] - upper_w1);
        worst_e1 = worst_e1.max(lower_e1 - plant.q()[3]);
    }
    // The joints hit the stops at speed (w1 reaches ~10 rad/s with nothing but damping
    // to limit it); the dynamic overshoot stays within a few degrees.
    assert!(
        worst_w1 < 0.05 && worst_e1 < 0.05,
        "overshoot {worst_w1} {worst_e1}"
    );
    // At rest the spring carries the clipped effort minus gravity (coupling aside).
    let g = plant.true_model().gravity(plant.q());
    let q = *plant.q();
    assert!(plant.flags().at_position_limit);
    let static_w1 = (15.0 - g[5]).abs() / k;
    let static_e1 = (50.0 + g[3]).abs() / k;
    assert!(
        q[5] > upper_w1 && q[5] - upper_w1 < 1.5 * static_w1 + 1e-4,
        "w1 {}",
        q[5] - upper_w1
    );
    assert!(
        q[3] < lower_e1 && lower_e1 - q[3] < 1.5 * static_e1 + 1e-4,
        "e1 {}",
        lower_e1 - q[3]
    );
    assert!(plant.qdot()[5].abs() < 1e-3 && plant.qdot()[3].abs() < 1e-3);
    assert!(plant.applied_torque_nm()[5] == 15.0 && tau[5] == 1000.0);
}

#[test]
fn stops_push_back_out_and_never_pull() {
    let nominal = baxter_left_no_gravity();
    let mut plant = Plant::new(&nominal, &PlantParams::ideal()).unwrap();
    let upper = nominal.joints()[0].upper_rad;
    let mut q = *plant.q();
    q[0] = upper + 0.01;
    plant.set_state(&q, &JointVector::zeros()).unwrap();
    assert!(plant.flags().at_position_limit);
    let mut min_qdot = 0.0f64;
    for _ in 0..500 {
        plant.step(&JointVector::zeros(), DT_S).unwrap();
        min_qdot = min_qdot.min(plant.qdot()[0]);
        if plant.q()[0] <= upper {
            // Once out of the stop nothing pulls the joint back in.
            assert!(plant.qdot()[0] <= 0.0);
        }
    }
    assert!(plant.q()[0] < upper, "pushed out of the stop");
    assert!(!plant.flags().at_position_limit);
    assert!(min_qdot < 0.0);
}

#[test]
fn brakes_hold_the_position_exactly() {
    let mut plant = Plant::new(&baxter_left(), &PlantParams::default()).unwrap();
    let mut rng = SplitMix64::new(3);
    for _ in 0..50 {
        plant.step(&rng.torque(5.0), DT_S).unwrap();
    }
    assert!(plant.qdot().norm() > 0.0);
    plant.set_brake(true);
    let held = *plant.q();
    let t0 = plant.sim_time_ns();
    for _ in 0..1000 {
        plant.step(&rng.torque(50.0), DT_S).unwrap();
        assert_eq!(*plant.q(), held);
        assert_eq!(*plant.qdot(), JointVector::zeros());
        assert_eq!(*plant.applied_torque_nm(), JointVector::zeros());
        assert!(plant.flags().braking);
    }
    assert_eq!(
        plant.sim_time_ns(),
        t0 + 1_000_000_000,
        "time advances while braked"
    );
    // Released without torque, gravity moves the arm again.
    plant.set_brake(false);
    for _ in 0..100 {
        plant.step(&JointVector::zeros(), DT_S).unwrap();
    }
    assert!((plant.q() - held).norm() > 1e-3);
}

#[test]
fn gravity_compensation_with_the_true_model_holds_and_the_nominal_one_does_not() {
    let nominal = baxter_left();
    let params = PlantParams {
        coulomb_friction_nm: [0.0; N_JOINTS],
        ..no_disturbance(PlantParams::default())
    };
    let mut exact = Plant::new(&nominal, &params).unwrap();
    let mut naive = Plant::new(&nominal, &params).unwrap();
    let q0 = *exact.q();
    for _ in 0..1000 {
        let tau = exact.true_model().gravity(exact.q());
        exact.step(&tau, DT_S).unwrap();
        let tau = nominal.gravity(naive.q());
        naive.step(&tau, DT_S).unwrap();
    }
    let exact_drift = (exact.q() - q0).amax();
    let naive_drift = (naive.q() - q0).amax();
    assert!(
        exact_drift < 1e-4,
        "true-model compensation drifted {exact_drift}"
    );
    // The payload and mass errors are what the controller must learn: they move the arm.
    assert!(
        naive_drift > 0.05,
        "nominal compensation drifted only {naive_drift}"
    );
}

#[test]
fn runs_are_bit_identical() {
    let nominal = baxter_left();
    let params = PlantParams::default();
    let run = || {
        let mut plant = Plant::new(&nominal, &params).unwrap();
        let mut rng = SplitMix64::new(11);
        let mut trace = Vec::new();
        for k in 0..2000 {
            let tau = plant.true_model().gravity(plant.q()) + rng.torque(3.0);
            plant.step(&tau, DT_S).unwrap();
            if k == 1000 {
                plant.set_brake(true);
            }
            if k == 1200 {
                plant.set_brake(false);
            }
            trace.extend(
                plant
                    .q()
                    .iter()
                    .chain(plant.qdot().iter())
                    .map(|x| x.to_bits()),
            );
        }
        trace
    };
    assert_eq!(run(), run());
}

#[test]
fn bad_steps_are_refused_and_leave_the_state_alone() {
    let mut plant = Plant::new(&baxter_left(), &PlantParams::default()).unwrap();
    plant.step(&JointVector::repeat(1.0), DT_S).unwrap();
    let (q, qdot, t) = (*plant.q(), *plant.qdot(), plant.sim_time_ns());
    let mut tau = JointVector::zeros();
    tau[4] = f64::NAN;
    assert_eq!(
        plant.step(&tau, DT_S),
        Err(StepError::NonFiniteTorque { joint: 4 })
    );
    for dt in [0.0, -1e-3, f64::INFINITY, 1.0] {
        assert!(matches!(
            plant.step(&JointVector::zeros(), dt),
            Err(StepError::InvalidDt { .. })
        ));
    }
    assert_eq!(
        (*plant.q(), *plant.qdot(), plant.sim_time_ns()),
        (q, qdot, t)
    );
}

#[test]
fn construction_errors_name_the_input() {
    let nominal = baxter_left();
    let mut params = PlantParams::default();
    params.initial_q_rad[3] = -1.0; // e1's lower limit is -0.05
    let err = Plant::new(&nominal, &params).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::OutsideLimits {
                field: "plant.initial_q_rad",
                joint: 3,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("plant.initial_q_rad[3]"), "{err}");

    let mut params = PlantParams::default();
    params.mass_scale[2] = 3.0;
    let err = Plant::new(&nominal, &params).unwrap_err();
    assert!(err.to_string().contains("plant.mass_scale[2]"), "{err}");

    let mut plant = Plant::new(&nominal, &PlantParams::default()).unwrap();
    let mut bad = *plant.q();
    bad[0] = 5.0;
    assert!(plant.reset(&bad).is_err());
}

#[test]
fn disturbance_is_bounded_and_acts() {
    let params = PlantParams::default();
    let mut plant = Plant::new(&baxter_left(), &params).unwrap();
    let mut peak = JointVector::zeros();
    for _ in 0..3000 {
        let tau = plant.true_model().gravity(plant.q());
        plant.step(&tau, DT_S).unwrap();
        let d = plant.disturbance_torque_nm();
        for i in 0..N_JOINTS {
            assert!(d[i].abs() <= params.disturbance.amplitude_nm[i] + 1e-12);
            peak[i] = peak[i].max(d[i].abs());
        }
    }
    assert!(peak.iter().all(|&p| p > 0.0));
}

#[test]
fn sub_steps_converge_to_the_fine_solution() {
    // Same torques (gravity of the nominal model + a swing), different sub-step counts: the
    // error against a 64-sub-step reference after 1 s shrinks as sub-steps are added.
    let nominal = baxter_left();
    let run = |substeps: u32| {
        let params = PlantParams {
            substeps,
            ..no_disturbance(PlantParams::default())
        };
        let mut plant = Plant::new(&nominal, &params).unwrap();
        for k in 0..1000 {
            let t = k as f64 * DT_S;
            let mut tau = nominal.gravity(plant.q());
            for i in 0..N_JOINTS {
                tau[i] += 2.0 * (6.0 * t + i as f64).sin();
            }
            plant.step(&tau, DT_S).unwrap();
        }
        *plant.q()
    };
    let reference = run(64);
    let err: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&n| (run(n) - reference).amax())
        .collect();
    eprintln!("max |q - q_ref| after 1 s for 1, 2, 4, 8 sub-steps: {err:?}");
    assert!(
        err[0] > err[1] && err[1] > err[2] && err[2] > err[3],
        "{err:?}"
    );
    assert!(err[1] < 1e-3, "2 sub-steps: {err:?}");
}

#[test]
fn prepared_steps_are_bit_identical_to_plain_ones() {
    let nominal = baxter_left();
    let mut plain = Plant::new(&nominal, &PlantParams::default()).unwrap();
    let mut prepared = plain.clone();
    let mut rng = SplitMix64::new(21);
    for k in 0..500 {
        let tau = nominal.gravity(plain.q()) + rng.torque(4.0);
        if k % 3 != 0 {
            prepared.prepare(DT_S);
            assert!(prepared.is_prepared_for(DT_S) && !prepared.is_prepared_for(2.0 * DT_S));
        }
        if k == 7 {
            // A prepare for another step length is ignored, not misapplied.
            prepared.prepare(2.0 * DT_S);
        }
        plain.step(&tau, DT_S).unwrap();
        prepared.step(&tau, DT_S).unwrap();
        let bits = |p: &Plant| -> Vec<u64> {
            p.q()
                .iter()
                .chain(p.qdot().iter())
                .map(|x| x.to_bits())
                .collect()
        };
        assert_eq!(bits(&plain), bits(&prepared), "step {k}");
    }
}
