//! Solver properties on every robot preset (lfd-testkit's `presets`):
//! FK(IK(pose)) round trips from the mid-range seed, warm starts from a nearby seed, joint
//! limits, unreachable and non-finite targets, determinism, position-only mode, the posture
//! bias and the streaming derivatives against finite differences. Each property is one
//! generic function `f::<N>(preset)`, run as one `#[test]` per preset (`f::panda`, ...).

use lfd_testkit::presets;

use lfd_ik::{IkError, IkParams, IkSolver, SplitMix64, StopReason};
use lfd_model::ArmModel;
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

/// A module per generic property `f::<N>(preset)` with one `#[test]` per preset.
macro_rules! test_each_preset {
    ($($f:ident),+ $(,)?) => {$(
        mod $f {
            macro_rules! preset_test {
                ($id:ident, $n:literal, $name:literal) => {
                    #[test]
                    fn $id() {
                        super::$f::<$n>($name);
                    }
                };
            }
            crate::presets::for_each_preset!(preset_test);
        }
    )+};
}

test_each_preset!(
    fk_of_ik_round_trips_random_reachable_poses_within_limits,
    warm_start_from_a_nearby_seed_converges_in_few_iterations_on_the_same_branch,
    a_target_three_metres_away_is_unreachable_with_its_residual,
    non_finite_targets_and_seeds_are_refused_by_name,
    bad_parameters_are_rejected_at_construction,
    solves_are_deterministic_for_a_seed_and_repeat_after_reset,
    position_only_mode_ignores_orientation,
    streaming_derivatives_reproduce_the_task_motion_of_a_smooth_trajectory,
    streamed_setpoints_are_mutually_consistent_along_a_cartesian_path,
    posture_bias_pulls_the_self_motion_toward_the_rest_posture,
    near_singularities_the_streaming_velocity_is_damped_and_bounded,
);

fn model<const N: usize>(preset: &str) -> ArmModel<N> {
    presets::preset(preset).model()
}

/// Cold-start parameters without the wall-clock budget, so a loaded test machine cannot
/// make the outcome depend on timing.
fn untimed<const N: usize>(p: IkParams<N>) -> IkParams<N> {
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

fn within_limits<const N: usize>(ik: &IkSolver<N>, q: &SVector<f64, N>) -> bool {
    (0..N).all(|i| ik.lower_rad()[i] <= q[i] && q[i] <= ik.upper_rad()[i])
}

/// Smallest singular value of the Jacobian (from the 6×6 `J Jᵀ`, which needs no bounds on
/// `N`): keeps warm-start tests away from singularities, where a 1 mm step needs a large
/// joint motion.
fn sigma_min<const N: usize>(m: &ArmModel<N>, q: &SVector<f64, N>) -> f64 {
    let j = m.jacobian(q);
    (j * j.transpose())
        .symmetric_eigenvalues()
        .min()
        .max(0.0)
        .sqrt()
}

/// The manipulability `√det(Jw Jwᵀ)` of the orientation-weighted Jacobian, the measure the
/// streaming derivatives' damping is keyed to.
fn manipulability<const N: usize>(ik: &IkSolver<N>, q: &SVector<f64, N>) -> f64 {
    let mut jw = ik.model().jacobian(q);
    jw.fixed_rows_mut::<3>(3)
        .scale_mut(ik.params().orientation_weight_m_per_rad);
    (jw * jw.transpose()).determinant().max(0.0).sqrt()
}

/// Whether every joint of `q` is at least `margin_rad` inside its limits.
fn inside_by<const N: usize>(ik: &IkSolver<N>, q: &SVector<f64, N>, margin_rad: f64) -> bool {
    (0..N).all(|i| ik.lower_rad()[i] + margin_rad <= q[i] && q[i] <= ik.upper_rad()[i] - margin_rad)
}

fn fk_of_ik_round_trips_random_reachable_poses_within_limits<const N: usize>(preset: &str) {
    let m = model::<N>(preset);
    let mut ik = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    let mut rng = SplitMix64::new(11);
    let seed = ik.mid_range_rad();
    for k in 0..400 {
        let target = m.fk(&ik.random_configuration(&mut rng));
        let s = ik
            .solve(&target, &seed)
            .unwrap_or_else(|e| panic!("{preset} pose {k}: {e}"));
        assert!(
            within_limits(&ik, &s.q_rad),
            "{preset} pose {k}: {:?}",
            s.q_rad
        );
        let (dp, dr) = pose_errors(&m.fk(&s.q_rad), &target);
        assert!(
            dp <= 1e-5 && dr <= 1e-5,
            "{preset} pose {k}: {dp:e} m, {dr:e} rad"
        );
        assert!((dp - s.position_error_m).abs() < 1e-12);
        assert!(s.position_error_m <= 1e-5 && s.orientation_error_rad <= 1e-5);
    }
}

fn warm_start_from_a_nearby_seed_converges_in_few_iterations_on_the_same_branch<const N: usize>(
    preset: &str,
) {
    let m = model::<N>(preset);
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
        assert!(s.iterations <= 6, "{preset}: {} iterations", s.iterations);
        assert!(s.position_error_m <= 1e-9 && s.orientation_error_rad <= 1e-9);
        // 1 mm of task motion moves the joints by about 1 mm / σ, not to another branch.
        assert!(
            (s.q_rad - q0).norm() < 0.05,
            "{preset}: jumped {}",
            (s.q_rad - q0).norm()
        );
    }
}

fn a_target_three_metres_away_is_unreachable_with_its_residual<const N: usize>(preset: &str) {
    let m = model::<N>(preset);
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
            // No preset reaches farther than 1.5 m from its root frame's origin (Baxter:
            // about 1.2 m from its shoulder at (0.06, 0.26, 0.4); Panda 0.86 m, UR5 0.85 m
            // from theirs), and the target is 3.05 m from it.
            assert!(position_error_m > 1.5, "{preset}: {position_error_m}");
            assert_eq!(restarts, 20);
            assert_eq!(stopped_by, StopReason::AttemptsExhausted);
        }
        other => panic!("{preset}: expected Unreachable, got {other:?}"),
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
        other => panic!("{preset}: expected a time-budget stop, got {other:?}"),
    }
}

fn non_finite_targets_and_seeds_are_refused_by_name<const N: usize>(preset: &str) {
    let mut ik = IkSolver::new(model::<N>(preset), IkParams::cold_start()).unwrap();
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

fn bad_parameters_are_rejected_at_construction<const N: usize>(preset: &str) {
    let m = model::<N>(preset);
    let lower_rad = m.joints()[3].lower_rad;
    let mut q_rest = IkSolver::new(m.clone(), IkParams::cold_start())
        .unwrap()
        .mid_range_rad();
    q_rest[3] = lower_rad - 1.0;
    let e = IkSolver::new(
        m,
        IkParams {
            q_rest_rad: Some(q_rest),
            ..IkParams::cold_start()
        },
    )
    .unwrap_err();
    assert_eq!((e.field, e.joint), ("q_rest_rad", Some(3)));
    let text = e.to_string();
    assert!(
        text.contains(&format!("q_rest_rad[3] = {}", lower_rad - 1.0)),
        "{text}"
    );
}

fn solves_are_deterministic_for_a_seed_and_repeat_after_reset<const N: usize>(preset: &str) {
    let m = model::<N>(preset);
    let mut rng = SplitMix64::new(13);
    let mut a = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    let mut b = IkSolver::new(m.clone(), untimed(IkParams::cold_start())).unwrap();
    // A seed at a joint limit far from the target forces restarts.
    let seed = *a.lower_rad();
    let targets: Vec<_> = (0..30)
        .map(|_| m.fk(&a.random_configuration(&mut rng)))
        .collect();
    let first: Vec<_> = targets.iter().map(|t| a.solve(t, &seed).unwrap()).collect();
    assert!(
        first.iter().any(|s| s.restarts > 0),
        "{preset}: no solve needed a restart, so the restart PRNG went untested"
    );
    for (t, s) in targets.iter().zip(&first) {
        assert_eq!(b.solve(t, &seed).unwrap(), *s);
    }
    a.reset_rng();
    for (t, s) in targets.iter().zip(&first) {
        assert_eq!(a.solve(t, &seed).unwrap(), *s);
    }
}

fn position_only_mode_ignores_orientation<const N: usize>(preset: &str) {
    let m = model::<N>(preset);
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
        assert!(dp <= 1e-5, "{preset}: {dp}");
    }
}

/// A smooth joint trajectory `q0 + amp · sin(w t)` per joint.
struct Trajectory<const N: usize> {
    q0: SVector<f64, N>,
    amp_rad: f64,
    w_rad_s: SVector<f64, N>,
}

impl<const N: usize> Trajectory<N> {
    /// Amplitude of every joint's oscillation, rad.
    const AMP_RAD: f64 = 0.2;

    /// A trajectory around a random configuration of `ik`'s arm that stays
    /// `AMP_RAD` inside the limits and whose samples `t = 0.37 k` (k < 20) are all far from
    /// singularities (manipulability ≥ 5× the streaming damping threshold, σ_min ≥ 0.05).
    fn well_conditioned(ik: &IkSolver<N>, rng: &mut SplitMix64) -> Self {
        let w_rad_s = SVector::from_fn(|i, _| 0.7 + 0.15 * i as f64);
        for _ in 0..10_000 {
            let q0 = ik.random_configuration(rng);
            let traj = Self {
                q0,
                amp_rad: Self::AMP_RAD,
                w_rad_s,
            };
            if !inside_by(ik, &q0, 2.0 * Self::AMP_RAD) {
                continue;
            }
            let ok = (0..20).all(|k| {
                let q = traj.at(0.37 * k as f64).0;
                manipulability(ik, &q) >= 5.0 * ik.params().singular_manipulability
                    && sigma_min(ik.model(), &q) >= 0.05
            });
            if ok {
                return traj;
            }
        }
        panic!("no well-conditioned trajectory in 10 000 random configurations");
    }

    /// (q, q̇, q̈) at time `t`.
    fn at(&self, t: f64) -> (SVector<f64, N>, SVector<f64, N>, SVector<f64, N>) {
        let (a, w) = (self.amp_rad, &self.w_rad_s);
        let q = SVector::from_fn(|i, _| self.q0[i] + a * (w[i] * t).sin());
        let qd = SVector::from_fn(|i, _| a * w[i] * (w[i] * t).cos());
        let qdd = SVector::from_fn(|i, _| -a * w[i] * w[i] * (w[i] * t).sin());
        (q, qd, qdd)
    }
}

/// End-frame twist and its derivative from central differences of FK along the trajectory.
fn task_derivatives<const N: usize>(
    m: &ArmModel<N>,
    traj: &Trajectory<N>,
    t: f64,
    h: f64,
) -> (Vector6<f64>, Vector6<f64>) {
    let x = |t: f64| m.fk(&traj.at(t).0);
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

fn streaming_derivatives_reproduce_the_task_motion_of_a_smooth_trajectory<const N: usize>(
    preset: &str,
) {
    let m = model::<N>(preset);
    let ik = IkSolver::new(m.clone(), IkParams::streaming()).unwrap();
    let traj = Trajectory::well_conditioned(&ik, &mut SplitMix64::new(16));
    for k in 0..20 {
        let t = 0.37 * k as f64;
        let (q, qd_true, _) = traj.at(t);
        let (xd, xdd) = task_derivatives(&m, &traj, t, 1e-4);
        // The finite-difference twist matches the model's J q̇ (checks the test itself).
        assert!((m.jacobian(&q) * qd_true - xd).norm() < 1e-6);
        let qd = ik.joint_velocity(&q, &xd);
        let jac = m.jacobian(&q);
        assert!(
            (jac * qd - xd).norm() < 1e-9 * (1.0 + xd.norm()),
            "{preset} t={t}"
        );
        let qdd = ik.joint_acceleration(&q, &qd, &xdd);
        let xdd_back = jac * qdd + m.jdot_qdot(&q, &qd);
        assert!(
            (xdd_back - xdd).norm() < 1e-5 * (1.0 + xdd.norm()),
            "{preset} t={t}: {}",
            (xdd_back - xdd).norm()
        );
    }
}

fn streamed_setpoints_are_mutually_consistent_along_a_cartesian_path<const N: usize>(preset: &str) {
    // A 1 kHz stream of warm-started solves along a 5 cm circle at a fixed orientation,
    // starting at a well-conditioned configuration: finite differences of q_d must match
    // q̇_d, and those of q̇_d must match q̈_d.
    let m = model::<N>(preset);
    let mut ik = IkSolver::new(m.clone(), IkParams::streaming()).unwrap();
    let start = Trajectory::well_conditioned(&ik, &mut SplitMix64::new(17)).q0;
    let pose0 = m.fk(&start);
    let (radius_m, omega_rad_s) = (0.05, 2.0);
    // The circle passes through the start pose at t = 0.
    let centre = pose0.translation.vector - Vector3::new(radius_m, 0.0, 0.0);
    let path = |t: f64| {
        let (s, c) = (omega_rad_s * t).sin_cos();
        let (r, w) = (radius_m, omega_rad_s);
        let x = centre + Vector3::new(r * c, r * s, 0.0);
        let v = Vector3::new(-r * w * s, r * w * c, 0.0);
        let a = Vector3::new(-r * w * w * c, -r * w * w * s, 0.0);
        (
            x,
            Vector6::new(v.x, v.y, v.z, 0.0, 0.0, 0.0),
            Vector6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0),
        )
    };
    let mut q = start;
    let dt = 1e-3;
    let mut qs = Vec::new();
    let mut qds = Vec::new();
    let mut qdds = Vec::new();
    for k in 0..=1500 {
        let (x, xd, xdd) = path(k as f64 * dt);
        q = ik
            .solve_warm(
                &Isometry3::from_parts(Translation3::from(x), pose0.rotation),
                &q,
            )
            .unwrap_or_else(|e| panic!("{preset} tick {k}: {e}"))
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
        "{preset}: q̇_d differs from dq_d/dt by {worst_v} rad/s"
    );
    assert!(
        worst_a < 1e-2,
        "{preset}: q̈_d differs from dq̇_d/dt by {worst_a} rad/s²"
    );
}

fn posture_bias_pulls_the_self_motion_toward_the_rest_posture<const N: usize>(preset: &str) {
    // Going back and forth along a segment: on a 7-joint arm the bias makes the self-motion
    // (a 1-D null space) drift toward q_rest; without it, the arm ends about where it began. Only the
    // null-space part of q − q_rest can shrink; the rest is fixed by the task. A 6-joint
    // arm has no self-motion: the bias must not move it off the task's own solution.
    let m = model::<N>(preset);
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
        // Two full periods, so the last target is the start pose again and only the
        // null-space part of q − q_rest can differ from the start.
        for k in 0..=4000 {
            let s = (k as f64 * std::f64::consts::TAU / 2000.0).sin() * 0.1;
            let x = x0 + Vector3::new(0.0, s, 0.0);
            q = ik
                .solve_warm(&Isometry3::from_parts(Translation3::from(x), rot), &q)
                .unwrap_or_else(|e| panic!("{preset} tick {k}: {e}"))
                .q_rad;
        }
        (before, (q - ik.q_rest_rad()).norm(), q)
    };
    let (before, biased, q_biased) = run(3.0);
    let (_, unbiased, q_unbiased) = run(0.0);
    if N > 6 {
        // Both runs end on the start pose; the biased one must end at least 10 % closer to
        // q_rest than both the start and the unbiased run (Baxter 26 %, Panda 16 % closer
        // than the start when written; the unbiased runs end within 0.5 % of it).
        assert!(
            biased < 0.9 * before.min(unbiased),
            "{preset}: biased {biased} vs start {before}, unbiased {unbiased}"
        );
    } else {
        let moved = (q_biased - q_unbiased).norm();
        assert!(
            moved < 1e-6,
            "{preset}: the bias moved a 6-joint arm by {moved} rad"
        );
    }
}

fn near_singularities_the_streaming_velocity_is_damped_and_bounded<const N: usize>(preset: &str) {
    // Configurations whose manipulability √det(Jw Jwᵀ) is below the damping threshold get
    // the Nakamura–Hanafusa damping λ = λ_s (1 − w/w₀): ‖q̇‖ ≤ ‖ẋ_w‖ / (2λ), and the task
    // error is still reduced (‖J q̇ − ẋ‖ < ‖ẋ‖).
    let m = model::<N>(preset);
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
        assert!(
            tries < 100_000,
            "{preset}: no near-singular configuration found"
        );
        let q = ik.random_configuration(&mut rng);
        let w = manipulability(&ik, &q);
        if w >= 0.5 * params.singular_manipulability {
            continue;
        }
        found += 1;
        let mut jw = m.jacobian(&q);
        jw.fixed_rows_mut::<3>(3).scale_mut(w_o);
        let xd = Vector6::new(0.2, -0.1, 0.15, 0.3, -0.2, 0.1);
        let xd_w = Vector6::new(xd[0], xd[1], xd[2], w_o * xd[3], w_o * xd[4], w_o * xd[5]);
        let qd = ik.joint_velocity(&q, &xd);
        assert!(qd.iter().all(|v| v.is_finite()));
        let lambda = params.singular_damping_m * (1.0 - w / params.singular_manipulability);
        assert!(
            qd.norm() <= xd_w.norm() / (2.0 * lambda) * (1.0 + 1e-9),
            "{preset}: ‖q̇‖ = {}",
            qd.norm()
        );
        let residual = (jw * qd - xd_w).norm();
        assert!(residual < xd_w.norm(), "{preset}: {residual}");
    }
}
