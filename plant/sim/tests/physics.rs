//! Physics invariants of the plant: dissipation, saturation, stops, brakes, determinism —
//! each a generic test run on every arm of `common` (Baxter, UR5, Panda, a synthetic
//! three-joint arm) — and what is specific to one arm: Baxter's derived defaults, a
//! one-joint pendulum's period, a URDF without usable effort limits.

mod common;

use common::{Arm, Sample, SplitMix64, THREE_JOINT_URDF, baxter, three_joint_spec};
use lfd_model::ArmModel;
use lfd_sim::{JointVector, Plant, PlantParams, SimError, StepError};

const DT_S: f64 = 1e-3;

on_every_arm!(
    energy_decreases_with_damping_and_friction,
    energy_is_nearly_conserved_without_damping,
    applied_torque_saturates_at_the_model_effort_limits,
    position_stops_hold_against_full_effort,
    stops_push_back_out_and_never_pull,
    brakes_hold_the_position_exactly,
    gravity_compensation_with_the_true_model_holds_and_the_nominal_one_does_not,
    the_payload_and_mass_errors_land_on_the_bodies,
    runs_are_bit_identical,
    bad_steps_are_refused_and_leave_the_state_alone,
    construction_errors_name_the_input,
    disturbance_is_bounded_and_acts,
    sub_steps_converge_to_the_fine_solution,
    prepared_steps_are_bit_identical_to_plain_ones,
);

fn energy_decreases_with_damping_and_friction<const N: usize>(arm: &Arm<N>) {
    // No gravity, no command, no disturbance: dE/dt = −q̇ᵀ D q̇ − q̇ᵀ F_c tanh(q̇/ε) ≤ 0.
    let mut plant = Plant::new(&arm.nominal_no_gravity, &arm.no_disturbance()).unwrap();
    let q0 = *plant.q();
    plant.set_state(&q0, &arm.swing_rad_s(0.3)).unwrap();
    let e0 = plant.mechanical_energy_j();
    let mut last = e0;
    for _ in 0..1500 {
        plant.step(&JointVector::<N>::zeros(), DT_S).unwrap();
        let e = plant.mechanical_energy_j();
        assert!(
            e <= last + 1e-12,
            "{}: energy rose from {last} to {e}",
            arm.name
        );
        last = e;
    }
    assert!(!plant.flags().at_position_limit, "{}", arm.name);
    assert!(
        last < 0.5 * e0,
        "{}: damping removed too little: {e0} -> {last}",
        arm.name
    );
}

fn energy_is_nearly_conserved_without_damping<const N: usize>(arm: &Arm<N>) {
    // The ideal plant without gravity conserves kinetic energy; the integrator's drift over
    // 1 s of fast motion stays below 1 %.
    let mut plant = Plant::new(&arm.nominal_no_gravity, &arm.ideal()).unwrap();
    let q0 = *plant.q();
    plant.set_state(&q0, &arm.swing_rad_s(0.3)).unwrap();
    let e0 = plant.mechanical_energy_j();
    for _ in 0..1000 {
        plant.step(&JointVector::<N>::zeros(), DT_S).unwrap();
    }
    assert!(!plant.flags().at_position_limit, "{}", arm.name);
    let e1 = plant.mechanical_energy_j();
    assert!(((e1 - e0) / e0).abs() < 0.01, "{}: {e0} -> {e1}", arm.name);
}

fn applied_torque_saturates_at_the_model_effort_limits<const N: usize>(arm: &Arm<N>) {
    // The limits are the model's, overrides included: halve the last joint's.
    let mut nominal = arm.nominal.clone();
    let last = &nominal.joints()[N - 1];
    let (name, halved_nm) = (last.name.clone(), 0.5 * last.effort_nm);
    nominal.set_effort_limit(&name, halved_nm).unwrap();
    let mut plant = Plant::new(&nominal, &arm.params).unwrap();
    let limits = JointVector::from(*plant.effort_limits_nm());
    assert_eq!(limits[N - 1], halved_nm);
    for i in 0..N - 1 {
        assert_eq!(limits[i], arm.nominal.joints()[i].effort_nm, "{}", arm.name);
    }
    plant.step(&JointVector::<N>::repeat(1e5), DT_S).unwrap();
    assert_eq!(*plant.applied_torque_nm(), limits);
    assert!(plant.flags().torque_saturated);
    plant.step(&JointVector::<N>::repeat(-1e5), DT_S).unwrap();
    assert_eq!(*plant.applied_torque_nm(), -limits);
    plant.step(&JointVector::<N>::repeat(1.0), DT_S).unwrap();
    assert_eq!(*plant.applied_torque_nm(), JointVector::<N>::repeat(1.0));
    assert!(!plant.flags().torque_saturated);
}

fn position_stops_hold_against_full_effort<const N: usize>(arm: &Arm<N>) {
    // The last limited joint is driven up into its upper stop and the first one down into
    // its lower stop, at full effort from 0.3 rad inside; the others are held by gravity
    // compensation with the true model.
    let limited = arm.limited_joints();
    let (up, down) = (*limited.last().unwrap(), limited[0]);
    assert_ne!(up, down, "{}: two limited joints needed", arm.name);
    let joints = arm.nominal.joints();
    let (upper, lower) = (joints[up].upper_rad, joints[down].lower_rad);
    let (effort_up, effort_down) = (joints[up].effort_nm, joints[down].effort_nm);
    let params = arm.no_disturbance();
    let k = params.stop_stiffness_nm_per_rad;
    let mut plant = Plant::new(&arm.nominal, &params).unwrap();
    let mut q = *plant.q();
    q[up] = upper - 0.3;
    q[down] = lower + 0.3;
    plant.set_state(&q, &JointVector::<N>::zeros()).unwrap();
    let g0 = plant.true_model().gravity(&q);

    let (mut worst_up, mut worst_down) = (0.0f64, 0.0f64);
    let mut tau = JointVector::<N>::zeros();
    for _ in 0..3000 {
        tau = plant.true_model().gravity(plant.q());
        tau[up] = 1e5;
        tau[down] = -1e5;
        plant.step(&tau, DT_S).unwrap();
        worst_up = worst_up.max(plant.q()[up] - upper);
        worst_down = worst_down.max(lower - plant.q()[down]);
    }
    // Energy bound of the overshoot x: the work τ·(0.3 + x) of the push τ (at most the
    // effort plus gravity's magnitude at the start) at most fills the spring, k·x²/2; the
    // stop's damping and the friction only lower it.
    let overshoot_bound =
        |push_nm: f64| (push_nm + (push_nm * push_nm + 0.6 * k * push_nm).sqrt()) / k;
    let bound_up = overshoot_bound(effort_up + g0[up].abs());
    let bound_down = overshoot_bound(effort_down + g0[down].abs());
    assert!(
        worst_up < bound_up && worst_down < bound_down,
        "{}: overshoot {worst_up} (bound {bound_up}), {worst_down} (bound {bound_down})",
        arm.name
    );
    // At rest the spring carries the clipped effort minus gravity (coupling aside).
    let g = plant.true_model().gravity(plant.q());
    let q = *plant.q();
    assert!(plant.flags().at_position_limit);
    let static_up = (effort_up - g[up]).abs() / k;
    let static_down = (effort_down + g[down]).abs() / k;
    assert!(
        q[up] > upper && q[up] - upper < 1.5 * static_up + 1e-4,
        "{}: up {} vs static {static_up}",
        arm.name,
        q[up] - upper
    );
    assert!(
        q[down] < lower && lower - q[down] < 1.5 * static_down + 1e-4,
        "{}: down {} vs static {static_down}",
        arm.name,
        lower - q[down]
    );
    assert!(
        plant.qdot()[up].abs() < 1e-3 && plant.qdot()[down].abs() < 1e-3,
        "{}: {}",
        arm.name,
        plant.qdot()
    );
    assert!(plant.applied_torque_nm()[up] == effort_up && tau[up] == 1e5);
}

fn stops_push_back_out_and_never_pull<const N: usize>(arm: &Arm<N>) {
    let j = arm.limited_joints()[0];
    let mut plant = Plant::new(&arm.nominal_no_gravity, &arm.ideal()).unwrap();
    let upper = arm.nominal.joints()[j].upper_rad;
    let mut q = *plant.q();
    q[j] = upper + 0.01;
    plant.set_state(&q, &JointVector::<N>::zeros()).unwrap();
    assert!(plant.flags().at_position_limit);
    let mut min_qdot = 0.0f64;
    for _ in 0..500 {
        plant.step(&JointVector::<N>::zeros(), DT_S).unwrap();
        min_qdot = min_qdot.min(plant.qdot()[j]);
        if plant.q()[j] <= upper {
            // Once out of the stop nothing pulls the joint back in.
            assert!(plant.qdot()[j] <= 0.0, "{}", arm.name);
        }
    }
    assert!(plant.q()[j] < upper, "{}: pushed out of the stop", arm.name);
    assert!(!plant.flags().at_position_limit);
    assert!(min_qdot < 0.0);
}

fn brakes_hold_the_position_exactly<const N: usize>(arm: &Arm<N>) {
    let mut plant = Plant::new(&arm.nominal, &arm.params).unwrap();
    let effort = arm.effort_nm();
    let mut rng = SplitMix64::new(3);
    for _ in 0..50 {
        let tau = plant.true_model().gravity(plant.q()) + rng.torque(&effort, 0.01);
        plant.step(&tau, DT_S).unwrap();
    }
    assert!(plant.qdot().norm() > 0.0);
    plant.set_brake(true);
    let held = *plant.q();
    let t0 = plant.sim_time_ns();
    for _ in 0..1000 {
        plant.step(&rng.torque(&effort, 1.0), DT_S).unwrap();
        assert_eq!(*plant.q(), held);
        assert_eq!(*plant.qdot(), JointVector::<N>::zeros());
        assert_eq!(*plant.applied_torque_nm(), JointVector::<N>::zeros());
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
        plant.step(&JointVector::<N>::zeros(), DT_S).unwrap();
    }
    assert!((plant.q() - held).norm() > 1e-3, "{}", arm.name);
}

fn gravity_compensation_with_the_true_model_holds_and_the_nominal_one_does_not<const N: usize>(
    arm: &Arm<N>,
) {
    let params = PlantParams {
        coulomb_friction_nm: [0.0; N],
        ..arm.no_disturbance()
    };
    let mut exact = Plant::new(&arm.nominal, &params).unwrap();
    let mut naive = Plant::new(&arm.nominal, &params).unwrap();
    let q0 = *exact.q();
    for _ in 0..1000 {
        let tau = exact.true_model().gravity(exact.q());
        exact.step(&tau, DT_S).unwrap();
        let tau = arm.nominal.gravity(naive.q());
        naive.step(&tau, DT_S).unwrap();
    }
    let exact_drift = (exact.q() - q0).amax();
    let naive_drift = (naive.q() - q0).amax();
    assert!(
        exact_drift < 1e-4,
        "{}: true-model compensation drifted {exact_drift}",
        arm.name
    );
    // The payload and mass errors are what the controller must learn: they move the arm.
    assert!(
        naive_drift > 0.05,
        "{}: nominal compensation drifted only {naive_drift}",
        arm.name
    );
}

fn the_payload_and_mass_errors_land_on_the_bodies<const N: usize>(arm: &Arm<N>) {
    let params = &arm.params;
    assert!(params.payload_mass_kg > 0.0);
    let plant = Plant::new(&arm.nominal, params).unwrap();
    let truth = plant.true_model();
    for i in 0..N {
        let payload_kg = if i == N - 1 {
            params.payload_mass_kg
        } else {
            0.0
        };
        let expected_kg = arm.nominal.body_mass_kg(i) * params.mass_scale[i] + payload_kg;
        assert!(
            (truth.body_mass_kg(i) - expected_kg).abs() < 1e-12,
            "{}: body {i}: {} kg, expected {expected_kg}",
            arm.name,
            truth.body_mass_kg(i)
        );
    }
}

fn runs_are_bit_identical<const N: usize>(arm: &Arm<N>) {
    let effort = arm.effort_nm();
    let run = || {
        let mut plant = Plant::new(&arm.nominal, &arm.params).unwrap();
        let mut rng = SplitMix64::new(11);
        let mut trace = Vec::new();
        for k in 0..2000 {
            let tau = plant.true_model().gravity(plant.q()) + rng.torque(&effort, 0.05);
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

fn bad_steps_are_refused_and_leave_the_state_alone<const N: usize>(arm: &Arm<N>) {
    let mut plant = Plant::new(&arm.nominal, &arm.params).unwrap();
    plant.step(&JointVector::<N>::repeat(1.0), DT_S).unwrap();
    let (q, qdot, t) = (*plant.q(), *plant.qdot(), plant.sim_time_ns());
    let mut tau = JointVector::<N>::zeros();
    tau[N - 1] = f64::NAN;
    assert_eq!(
        plant.step(&tau, DT_S),
        Err(StepError::NonFiniteTorque { joint: N - 1 })
    );
    for dt in [0.0, -1e-3, f64::INFINITY, 1.0] {
        assert!(matches!(
            plant.step(&JointVector::<N>::zeros(), dt),
            Err(StepError::InvalidDt { .. })
        ));
    }
    assert_eq!(
        (*plant.q(), *plant.qdot(), plant.sim_time_ns()),
        (q, qdot, t)
    );
}

fn construction_errors_name_the_input<const N: usize>(arm: &Arm<N>) {
    let j = arm.limited_joints()[0];
    let lower = arm.nominal.joints()[j].lower_rad;
    let mut params = arm.params;
    params.initial_q_rad[j] = lower - 0.5;
    let err = Plant::new(&arm.nominal, &params).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::OutsideLimits {
                field: "plant.initial_q_rad",
                joint,
                ..
            } if joint == j
        ),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains(&format!("plant.initial_q_rad[{j}]")),
        "{err}"
    );

    let mut params = arm.params;
    params.mass_scale[N - 1] = 3.0;
    let err = Plant::new(&arm.nominal, &params).unwrap_err();
    assert!(
        err.to_string()
            .contains(&format!("plant.mass_scale[{}]", N - 1)),
        "{err}"
    );

    let mut plant = Plant::new(&arm.nominal, &arm.params).unwrap();
    let mut bad = *plant.q();
    bad[j] = arm.nominal.joints()[j].upper_rad + 0.5;
    assert!(plant.reset(&bad).is_err());
}

fn disturbance_is_bounded_and_acts<const N: usize>(arm: &Arm<N>) {
    let params = arm.params;
    let mut plant = Plant::new(&arm.nominal, &params).unwrap();
    let mut peak = JointVector::<N>::zeros();
    for _ in 0..3000 {
        let tau = plant.true_model().gravity(plant.q());
        plant.step(&tau, DT_S).unwrap();
        let d = plant.disturbance_torque_nm();
        for i in 0..N {
            assert!(d[i].abs() <= params.disturbance.amplitude_nm[i] + 1e-12);
            peak[i] = peak[i].max(d[i].abs());
        }
    }
    assert!(peak.iter().all(|&p| p > 0.0), "{}: {peak}", arm.name);
}

fn sub_steps_converge_to_the_fine_solution<const N: usize>(arm: &Arm<N>) {
    // Same torques (gravity of the nominal model + a swing of 4 % of each effort limit),
    // different sub-step counts: the error against a 64-sub-step reference after 1 s shrinks
    // as sub-steps are added.
    let effort = arm.effort_nm();
    let run = |substeps: u32| {
        let params = PlantParams {
            substeps,
            ..arm.no_disturbance()
        };
        let mut plant = Plant::new(&arm.nominal, &params).unwrap();
        for k in 0..1000 {
            let t = k as f64 * DT_S;
            let mut tau = arm.nominal.gravity(plant.q());
            for i in 0..N {
                tau[i] += 0.04 * effort[i] * (6.0 * t + i as f64).sin();
            }
            plant.step(&tau, DT_S).unwrap();
        }
        *plant.q()
    };
    let q0 = JointVector::from(arm.params.initial_q_rad);
    let reference = run(64);
    let travel_rad = (reference - q0).amax();
    let err: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&n| (run(n) - reference).amax())
        .collect();
    eprintln!(
        "{}: max |q - q_ref| after 1 s for 1, 2, 4, 8 sub-steps: {err:?} (travel {travel_rad} rad)",
        arm.name
    );
    // First order: each doubling of the sub-steps at least nearly halves the error.
    for w in err.windows(2) {
        assert!(w[1] < 0.6 * w[0], "{}: {err:?}", arm.name);
    }
    // The default 2 sub-steps stay within 1 % of the distance the joints travel.
    assert!(
        err[1] < 0.01 * travel_rad,
        "{}: 2 sub-steps: {err:?}, travel {travel_rad} rad",
        arm.name
    );
}

fn prepared_steps_are_bit_identical_to_plain_ones<const N: usize>(arm: &Arm<N>) {
    let effort = arm.effort_nm();
    let mut plain = Plant::new(&arm.nominal, &arm.params).unwrap();
    let mut prepared = plain.clone();
    let mut rng = SplitMix64::new(21);
    let bits = |p: &Plant<N>| -> Vec<u64> {
        p.q()
            .iter()
            .chain(p.qdot().iter())
            .map(|x| x.to_bits())
            .collect()
    };
    for k in 0..500 {
        let tau = arm.nominal.gravity(plain.q()) + rng.torque(&effort, 0.05);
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
        assert_eq!(bits(&plain), bits(&prepared), "{}: step {k}", arm.name);
    }
}

#[test]
fn baxter_defaults_derived_from_its_urdf_keep_the_tuned_values() {
    // The paper's experiments are tuned on these: Coulomb 1.0 / 0.3 N·m and the disturbance
    // bound 0.5 N·m on the shoulder and elbow as before; the wrist's extra viscous friction
    // (0.03, was 0.05 N·m·s/rad) and disturbance bound (0.15, was 0.2 N·m) follow the
    // derivation.
    let arm = baxter();
    let p = &arm.params;
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    let big_small = |big: f64, small: f64| [big, big, big, big, small, small, small];
    assert!(close(&p.coulomb_friction_nm, &big_small(1.0, 0.3)), "{p:?}");
    assert!(
        close(&p.viscous_friction_nms_per_rad, &big_small(0.1, 0.03)),
        "{p:?}"
    );
    assert!(
        close(&p.disturbance.amplitude_nm, &big_small(0.5, 0.15)),
        "{p:?}"
    );
    let plant = Plant::new(&arm.nominal, p).unwrap();
    // URDF damping 0.7 N·m·s/rad on every joint plus the extra viscous friction.
    assert!(close(plant.damping_nms_per_rad(), &big_small(0.8, 0.73)));
    // s1 at the fixture's override, the rest from the URDF.
    assert_eq!(
        *plant.effort_limits_nm(),
        [50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0]
    );
}

#[test]
fn a_one_joint_pendulum_swings_at_its_natural_period() {
    // lfd-testkit's pendulum, a 1 kg point-like bob 0.5 m below a y-axis pivot (inertia
    // 0.01 kg·m² about its centre): T = 2π·sqrt(I_pivot / (m g l)), I_pivot = 0.01 + 1·0.5²,
    // times 1 + θ₀²/16 for the amplitude θ₀ = 0.05 rad.
    let nominal = ArmModel::<1>::from_urdf_str(
        lfd_testkit::urdf::PENDULUM,
        &lfd_testkit::urdf::pendulum_spec(),
        "pendulum.urdf",
    )
    .unwrap();
    let theta0_rad = 0.05;
    let params = PlantParams {
        initial_q_rad: [theta0_rad],
        ..PlantParams::ideal(&nominal)
    };
    let mut plant = Plant::new(&nominal, &params).unwrap();
    let i_pivot: f64 = 0.01 + 0.25;
    let period_s = 2.0
        * std::f64::consts::PI
        * (i_pivot / (9.81 * 0.5)).sqrt()
        * (1.0 + theta0_rad * theta0_rad / 16.0);
    // Downward zero crossings, interpolated within the step.
    let mut crossings_s = Vec::new();
    let mut previous = plant.q()[0];
    while crossings_s.len() < 6 {
        plant.step(&JointVector::<1>::zeros(), DT_S).unwrap();
        let now = plant.q()[0];
        if previous > 0.0 && now <= 0.0 {
            let fraction = previous / (previous - now);
            crossings_s.push(plant.sim_time_s() - DT_S * (1.0 - fraction));
        }
        previous = now;
        assert!(plant.sim_time_s() < 20.0, "no swing");
    }
    let measured_s = (crossings_s[5] - crossings_s[0]) / 5.0;
    assert!(
        ((measured_s - period_s) / period_s).abs() < 1e-3,
        "period {measured_s} s, expected {period_s} s"
    );
}

#[test]
fn a_joint_without_a_usable_effort_limit_is_refused_by_name() {
    let urdf = THREE_JOINT_URDF.replace(r#"<limit effort="10""#, r#"<limit effort="0""#);
    let nominal = ArmModel::<3>::from_urdf_str(&urdf, &three_joint_spec(), "no_effort").unwrap();
    let err = Plant::new(&nominal, &PlantParams::for_arm(&nominal)).unwrap_err();
    assert_eq!(
        err,
        SimError::EffortLimit {
            joint: 2,
            name: "elbow".into(),
            effort_nm: 0.0
        }
    );
    assert!(err.to_string().contains("elbow"), "{err}");
}
