//! Solver properties on Baxter's left arm: FK(IK(pose)) round trips, joint limits, warm
//! starts, unreachable and non-finite targets, and the streaming derivatives against
//! finite differences.

use std::path::Path;

use lfd_ik::{IkError, IkParams, IkSolver, SplitMix64, StopReason};
use lfd_model::{ArmSpec, BaxterArm};
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../config/robots/baxter/baxter.urdf"
);

type Q = SVector<f64, 7>;

fn model() -> BaxterArm {
    BaxterArm::from_urdf_file(Path::new(URDF), &ArmSpec::baxter_left()).expect("Baxter URDF loads")
}

/// Cold-start parameters without the wall-clock budget, so a loaded test machine cannot
/// make the outcome depend on timing.
fn untimed(p: IkParams) -> IkParams {
    IkParams {
        time_budget_s: f64::INFINITY,
        ..p
    }
}

fn pose_errors(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = (a.rotation * b.rotation.inverse()).angle();
    (dp, dr)
}

fn within_limits(ik: &IkSolver, q: &Q) -> bool {
    (0..7).all(|i| ik.lower_rad()[i] <= q[i] && q[i] <= ik.upper_rad()[i])
}

/// Smallest singular value of the Jacobian: keeps warm-start tests away from the
/// straight-elbow singularity, where a 1 mm step needs a large joint motion.
fn sigma_min(m: &BaxterArm, q: &Q) -> f64 {
    m.jacobian(q).svd(false, false).singular_values.min()
}

#[test]
fn fk_of_ik_round_trips_random_reachable_poses_within_limits() {
    let m = model();
    let mut ik = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    let mut rng = SplitMix64::new(11);
    let seed = ik.mid_range_rad();
    for k in 0..400 {
        let target = m.fk(&ik.random_configuration(&mut rng));
        let s = ik
            .solve(&target, &seed)
            .unwrap_or_else(|e| panic!("pose {k}: {e}"));
        assert!(within_limits(&ik, &s.q_rad), "pose {k}: {:?}", s.q_rad);
        let (dp, dr) = pose_errors(&m.fk(&s.q_rad), &target);
        assert!(dp <= 1e-5 && dr <= 1e-5, "pose {k}: {dp:e} m, {dr:e} rad");
        assert!((dp - s.position_error_m).abs() < 1e-12);
        assert!(s.position_error_m <= 1e-5 && s.orientation_error_rad <= 1e-5);
    }
}

#[test]
fn warm_start_from_a_nearby_seed_converges_in_few_iterations_on_the_same_branch() {
    let m = model();
    let mut ik = IkSolver::new(m.clone(), IkParams::streaming()).unwrap();
    let mut rng = SplitMix64::new(12);
    let mut tested = 0;
    while tested < 200 {
        let q0 = ik.random_configuration(&mut rng);
        if sigma_min(&m, &q0) < 0.05 {
            continue;
        }
        tested += 1;
        let pose = m.fk(&q0);
        let dir = lfd_ik::unit_vector(&mut rng);
        let target = Isometry3::from_parts(
            Translation3::from(pose.translation.vector + dir * 1e-3),
            pose.rotation,
        );
        let s = ik.solve_warm(&target, &q0).unwrap();
        assert_eq!(s.restarts, 0);
        assert!(s.iterations <= 6, "{} iterations", s.iterations);
        assert!(s.position_error_m <= 1e-9 && s.orientation_error_rad <= 1e-9);
        // 1 mm of task motion moves the joints by about 1 mm / σ, not to another branch.
        assert!(
            (s.q_rad - q0).norm() < 0.05,
            "jumped {}",
            (s.q_rad - q0).norm()
        );
    }
}

#[test]
fn a_target_three_metres_away_is_unreachable_with_its_residual() {
    let m = model();
    let mut ik = IkSolver::new(
        m.clone(),
        untimed(IkParams {
            max_restarts: 20,
            ..IkParams::cold_start()
        }),
    )
    .unwrap();
    let target = Isometry3::from_parts(
        Translation3::new(3.0, 0.5, 0.2),
        UnitQuaternion::from_euler_angles(-std::f64::consts::PI, 0.0, 0.0),
    );
    let seed = ik.mid_range_rad();
    let err = ik.solve(&target, &seed).unwrap_err();
    match err {
        IkError::Unreachable {
            position_error_m,
            restarts,
            stopped_by,
            ..
        } => {
            // Baxter's arm reaches about 1.2 m from its shoulder at (0.06, 0.26, 0.4).
            assert!(position_error_m > 1.5, "{position_error_m}");
            assert_eq!(restarts, 20);
            assert_eq!(stopped_by, StopReason::AttemptsExhausted);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("unreachable") && text.contains(" m "),
        "{text}"
    );
    assert!(!ik.reachable_with(&target, &seed));
    // The same goal with a tiny time budget stops on the budget.
    let mut timed = IkSolver::new(
        m,
        IkParams {
            time_budget_s: 1e-4,
            ..IkParams::cold_start()
        },
    )
    .unwrap();
    match timed.solve(&target, &seed) {
        Err(IkError::Unreachable { stopped_by, .. }) => {
            assert_eq!(stopped_by, StopReason::TimeBudget)
        }
        other => panic!("expected a time-budget stop, got {other:?}"),
    }
}

#[test]
fn non_finite_targets_and_seeds_are_refused_by_name() {
    let mut ik = IkSolver::new(model(), IkParams::cold_start()).unwrap();
    let seed = ik.mid_range_rad();
    let bad = Isometry3::from_parts(
        Translation3::new(0.5, f64::NAN, 0.2),
        UnitQuaternion::identity(),
    );
    let e = ik.solve(&bad, &seed).unwrap_err();
    assert_eq!(
        e,
        IkError::NonFiniteTarget {
            part: "translation"
        }
    );
    assert!(e.to_string().contains("translation"));
    let rot =
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::INFINITY, 0.0, 0.0, 0.0));
    let bad = Isometry3::from_parts(Translation3::new(0.5, 0.2, 0.2), rot);
    assert_eq!(
        ik.solve(&bad, &seed).unwrap_err(),
        IkError::NonFiniteTarget { part: "rotation" }
    );
    let good = ik.model().fk(&seed);
    let mut s = seed;
    s[2] = f64::NEG_INFINITY;
    let e = ik.solve(&good, &s).unwrap_err();
    assert!(
        matches!(e, IkError::NonFiniteSeed { joint: 2, .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("joint 2"), "{e}");
}

#[test]
fn bad_parameters_are_rejected_at_construction() {
    let mut q_rest = Q::zeros();
    q_rest[3] = -1.0; // e1's lower limit is −0.05 rad
    let e = IkSolver::new(
        model(),
        IkParams {
            q_rest_rad: Some(q_rest),
            ..IkParams::cold_start()
        },
    )
    .unwrap_err();
    assert_eq!((e.field, e.joint), ("q_rest_rad", Some(3)));
    assert!(e.to_string().contains("q_rest_rad[3] = -1"), "{e}");
}

#[test]
fn solves_are_deterministic_for_a_seed_and_repeat_after_reset() {
    let m = model();
    let mut rng = SplitMix64::new(13);
    let mut a = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    let mut b = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    // A seed at a joint limit far from the target forces restarts.
    let seed = *a.lower_rad();
    let targets: Vec<_> = (0..30)
        .map(|_| m.fk(&a.random_configuration(&mut rng)))
        .collect();
    let first: Vec<_> = targets.iter().map(|t| a.solve(t, &seed).unwrap()).collect();
    for (t, s) in targets.iter().zip(&first) {
        assert_eq!(b.solve(t, &seed).unwrap(), *s);
    }
    a.reset_rng();
    for (t, s) in targets.iter().zip(&first) {
        assert_eq!(a.solve(t, &seed).unwrap(), *s);
    }
}

#[test]
fn position_only_mode_ignores_orientation() {
    let m = model();
    let mut ik = IkSolver::new(
        m.clone(),
        untimed(IkParams {
            orientation_weight_m_per_rad: 0.0,
            ..IkParams::cold_start()
        }),
    )
    .unwrap();
    let mut rng = SplitMix64::new(14);
    for _ in 0..50 {
        let p = m.fk(&ik.random_configuration(&mut rng)).translation;
        // An orientation the arm cannot have at that point does not matter.
        let target = Isometry3::from_parts(p, UnitQuaternion::from_euler_angles(0.3, 2.0, -1.0));
        let s = ik.solve(&target, &ik.mid_range_rad()).unwrap();
        let (dp, _) = pose_errors(&m.fk(&s.q_rad), &target);
        assert!(dp <= 1e-5, "{dp}");
    }
}

/// A smooth joint trajectory well inside the limits and away from singularities.
fn trajectory(t: f64) -> (Q, Q, Q) {
    let q0 = Q::from_column_slice(&[0.2, -0.6, 0.1, 1.3, -0.2, 0.9, 0.3]);
    let amp = Q::from_column_slice(&[0.3, 0.2, 0.25, 0.3, 0.4, 0.3, 0.5]);
    let w = Q::from_column_slice(&[1.1, 0.7, 1.3, 0.9, 1.7, 1.2, 0.8]);
    let q = SVector::from_fn(|i, _| q0[i] + amp[i] * (w[i] * t).sin());
    let qd = SVector::from_fn(|i, _| amp[i] * w[i] * (w[i] * t).cos());
    let qdd = SVector::from_fn(|i, _| -amp[i] * w[i] * w[i] * (w[i] * t).sin());
    (q, qd, qdd)
}

/// End-frame twist and its derivative from central differences of FK along the trajectory.
fn task_derivatives(m: &BaxterArm, t: f64, h: f64) -> (Vector6<f64>, Vector6<f64>) {
    let x = |t: f64| m.fk(&trajectory(t).0);
    let twist = |a: &Isometry3<f64>, b: &Isometry3<f64>, dt: f64| {
        let v = (b.translation.vector - a.translation.vector) / dt;
        let w = (b.rotation * a.rotation.inverse()).scaled_axis() / dt;
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    };
    let xd = twist(&x(t - h), &x(t + h), 2.0 * h);
    let xd_plus = twist(&x(t), &x(t + 2.0 * h), 2.0 * h);
    let xd_minus = twist(&x(t - 2.0 * h), &x(t), 2.0 * h);
    (xd, (xd_plus - xd_minus) / (2.0 * h))
}

#[test]
fn streaming_derivatives_reproduce_the_task_motion_of_a_smooth_trajectory() {
    let m = model();
    let ik = IkSolver::new(m.clone(), IkParams::streaming()).unwrap();
    for k in 0..20 {
        let t = 0.37 * k as f64;
        let (q, qd_true, _) = trajectory(t);
        let (xd, xdd) = task_derivatives(&m, t, 1e-4);
        // The finite-difference twist matches the model's J q̇ (checks the test itself).
        assert!((m.jacobian(&q) * qd_true - xd).norm() < 1e-6);
        let qd = ik.joint_velocity(&q, &xd);
        let jac = m.jacobian(&q);
        assert!((jac * qd - xd).norm() < 1e-9 * (1.0 + xd.norm()), "t={t}");
        let qdd = ik.joint_acceleration(&q, &qd, &xdd);
        let xdd_back = jac * qdd + m.jdot_qdot(&q, &qd);
        assert!(
            (xdd_back - xdd).norm() < 1e-5 * (1.0 + xdd.norm()),
            "t={t}: {}",
            (xdd_back - xdd).norm()
        );
    }
}

#[test]
fn streamed_setpoints_are_mutually_consistent_along_a_cartesian_path() {
    // A 1 kHz stream of warm-started solves along a circle with the gripper pointing down:
    // finite differences of q_d must match q̇_d, and those of q̇_d must match q̈_d.
    let m = model();
    let mut ik = IkSolver::new(m.clone(), IkParams::streaming()).unwrap();
    let down = UnitQuaternion::from_euler_angles(-std::f64::consts::PI, 0.0, 0.0);
    let centre = Vector3::new(0.7, 0.3, 0.1);
    let (radius, omega) = (0.1, 2.0);
    let path = |t: f64| {
        let (s, c) = (omega * t).sin_cos();
        let x = centre + Vector3::new(radius * c, radius * s, 0.0);
        let v = Vector3::new(-radius * omega * s, radius * omega * c, 0.0);
        let a = Vector3::new(
            -radius * omega * omega * c,
            -radius * omega * omega * s,
            0.0,
        );
        (
            x,
            Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0),
            Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0),
        )
    };
    let mut cold = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    let (x0, _, _) = path(0.0);
    let mut q = cold
        .solve(
            &Isometry3::from_parts(Translation3::from(x0), down),
            &cold.mid_range_rad(),
        )
        .unwrap()
        .q_rad;
    let dt = 1e-3;
    let mut qs = Vec::new();
    let mut qds = Vec::new();
    let mut qdds = Vec::new();
    for k in 0..=1500 {
        let (x, xd, xdd) = path(k as f64 * dt);
        q = ik
            .solve_warm(&Isometry3::from_parts(Translation3::from(x), down), &q)
            .unwrap_or_else(|e| panic!("tick {k}: {e}"))
            .q_rad;
        let qd = ik.joint_velocity(&q, &xd);
        qs.push(q);
        qds.push(qd);
        qdds.push(ik.joint_acceleration(&q, &qd, &xdd));
    }
    let mut worst_v: f64 = 0.0;
    let mut worst_a: f64 = 0.0;
    for k in 1..qs.len() - 1 {
        let v_fd = (qs[k + 1] - qs[k - 1]) / (2.0 * dt);
        let a_fd = (qds[k + 1] - qds[k - 1]) / (2.0 * dt);
        worst_v = worst_v.max((v_fd - qds[k]).amax());
        worst_a = worst_a.max((a_fd - qdds[k]).amax());
    }
    // Central differences at 1 ms are accurate to ~dt²·q⃛ ≈ 1e-6 here.
    assert!(
        worst_v < 1e-3,
        "q̇_d differs from dq_d/dt by {worst_v} rad/s"
    );
    assert!(
        worst_a < 1e-2,
        "q̈_d differs from dq̇_d/dt by {worst_a} rad/s²"
    );
}

#[test]
fn posture_bias_pulls_the_self_motion_toward_the_rest_posture() {
    // Going back and forth along a segment: with the bias the self-motion (a 1-D null
    // space) drifts toward q_rest; without it, the arm ends farther away. Only the
    // null-space part of q − q_rest can shrink; the rest is fixed by the task.
    let m = model();
    let run = |gain: f64| {
        let mut ik = IkSolver::new(
            m.clone(),
            IkParams {
                posture_gain_per_m: gain,
                ..IkParams::streaming()
            },
        )
        .unwrap();
        // Start far from the rest posture on the same task pose.
        let mut start = ik.mid_range_rad();
        start[2] += 1.2;
        start[4] -= 1.0;
        let pose0 = m.fk(&start);
        let (x0, rot) = (pose0.translation.vector, pose0.rotation);
        let mut q = start;
        let before = (q - ik.q_rest_rad()).norm();
        for k in 0..4000 {
            let s = (k as f64 * 2e-3).sin() * 0.1;
            let x = x0 + Vector3::new(0.0, s, 0.0);
            q = ik
                .solve_warm(&Isometry3::from_parts(Translation3::from(x), rot), &q)
                .unwrap()
                .q_rad;
        }
        (before, (q - ik.q_rest_rad()).norm())
    };
    let (before, biased) = run(3.0);
    let (_, unbiased) = run(0.0);
    assert!(biased < 0.95 * before, "biased {biased} vs start {before}");
    assert!(
        biased < 0.8 * unbiased,
        "biased {biased} vs unbiased {unbiased}"
    );
}

#[test]
fn near_singularities_the_streaming_velocity_is_damped_and_bounded() {
    // Configurations whose manipulability √det(Jw Jwᵀ) is below the damping threshold get
    // the Nakamura–Hanafusa damping λ = λ_s (1 − w/w₀): ‖q̇‖ ≤ ‖ẋ_w‖ / (2λ), and the task
    // error is still reduced (‖J q̇ − ẋ‖ < ‖ẋ‖).
    let m = model();
    let params = IkParams {
        posture_gain_per_m: 0.0,
        ..IkParams::streaming()
    };
    let ik = IkSolver::new(m.clone(), params).unwrap();
    let w_o = params.orientation_weight_m_per_rad;
    let mut rng = SplitMix64::new(15);
    let mut found = 0;
    let mut tries = 0;
    while found < 10 {
        tries += 1;
        assert!(tries < 100_000, "no near-singular configuration found");
        let q = ik.random_configuration(&mut rng);
        let mut jw = m.jacobian(&q);
        jw.fixed_rows_mut::<3>(3).scale_mut(w_o);
        let w = (jw * jw.transpose()).determinant().max(0.0).sqrt();
        if w >= 0.5 * params.singular_manipulability {
            continue;
        }
        found += 1;
        let xd = Vector6::new(0.2, -0.1, 0.15, 0.3, -0.2, 0.1);
        let xd_w = Vector6::new(xd[0], xd[1], xd[2], w_o * xd[3], w_o * xd[4], w_o * xd[5]);
        let qd = ik.joint_velocity(&q, &xd);
        assert!(qd.iter().all(|v| v.is_finite()));
        let lambda = params.singular_damping_m * (1.0 - w / params.singular_manipulability);
        assert!(
            qd.norm() <= xd_w.norm() / (2.0 * lambda) * (1.0 + 1e-9),
            "‖q̇‖ = {}",
            qd.norm()
        );
        let residual = (jw * qd - xd_w).norm();
        assert!(residual < xd_w.norm(), "{residual}");
    }
}
