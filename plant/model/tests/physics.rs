//! Physical invariants of the Baxter model over random configurations: M symmetric positive
//! definite, Ṁ − 2C skew-symmetric (eq. 23), energy conservation in free motion, forward ↔
//! inverse dynamics, Jacobian and J̇q̇ against finite differences, G = ∂V/∂q.

mod common;

use common::{Sample, SplitMix64, baxter_left};
use lfd_model::ArmModel;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

type V7 = SVector<f64, 7>;

fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).abs().max() / (1.0 + b.abs().max())
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(1);
    for _ in 0..500 {
        let q = rng.config(&model);
        let m = model.mass_matrix(&q);
        assert!(
            (m - m.transpose()).abs().max() < 1e-14,
            "M not symmetric at {q}"
        );
        let eig = m.symmetric_eigenvalues();
        // The smallest eigenvalue (the wrist's) is about 0.0035 kg·m² over the joint range.
        assert!(eig.min() > 1e-3, "min eigenvalue {} at {q}", eig.min());
    }
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(2);
    let h = 1e-6;
    for _ in 0..100 {
        let q = rng.config(&model);
        let v: V7 = rng.vector(2.0);
        // Ṁ along the motion by central differences.
        let mdot = (model.mass_matrix(&(q + v * h)) - model.mass_matrix(&(q - v * h))) / (2.0 * h);
        let c = model.coriolis_matrix(&q, &v);
        let n = mdot - c * 2.0;
        let asym = (n + n.transpose()).abs().max();
        assert!(
            asym < 1e-7 * (1.0 + mdot.abs().max()),
            "N + Nᵀ = {asym:e} at {q}"
        );
        // The same C reproduces the RNEA Coriolis torque.
        assert!(rel_err(&(c * v), &model.coriolis_torque(&q, &v)) < 1e-12);
    }
}

#[test]
fn coriolis_matrix_vanishes_at_rest_and_is_linear_in_v() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(3);
    let q = rng.config(&model);
    assert_eq!(model.coriolis_matrix(&q, &V7::zeros()).abs().max(), 0.0);
    let v1: V7 = rng.vector(1.0);
    let v2: V7 = rng.vector(1.0);
    let sum = model.coriolis_matrix(&q, &(v1 + v2 * 3.0));
    let parts = model.coriolis_matrix(&q, &v1) + model.coriolis_matrix(&q, &v2) * 3.0;
    assert!(rel_err(&sum, &parts) < 1e-12);
}

#[test]
fn forward_and_inverse_dynamics_round_trip() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(4);
    for _ in 0..200 {
        let q = rng.config(&model);
        let v: V7 = rng.vector(1.5);
        let a: V7 = rng.vector(5.0);
        let tau = model.rnea(&q, &v, &a);
        let composed =
            model.mass_matrix(&q) * a + model.coriolis_torque(&q, &v) + model.gravity(&q);
        assert!(rel_err(&tau, &composed) < 1e-12, "RNEA != M a + C v + G");
        let a_back = model.forward_dynamics(&q, &v, &tau);
        assert!(rel_err(&a_back, &a) < 1e-9, "FD(ID(a)) = {a_back} != {a}");
        let ext: V7 = rng.vector(3.0);
        let a_ext = model.forward_dynamics_ext(&q, &v, &(tau - ext), &ext);
        assert!(rel_err(&a_ext, &a) < 1e-9);
        assert!(
            rel_err(
                &model.bias_torque(&q, &v),
                &(tau - model.mass_matrix(&q) * a)
            ) < 1e-11
        );
    }
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(5);
    let h = 1e-6;
    for _ in 0..50 {
        let q = rng.config(&model);
        let g = model.gravity(&q);
        let fd = V7::from_fn(|i, _| {
            let mut e = V7::zeros();
            e[i] = h;
            (model.potential_energy(&(q + e)) - model.potential_energy(&(q - e))) / (2.0 * h)
        });
        assert!((g - fd).abs().max() < 1e-6, "G {g} vs dV/dq {fd}");
    }
}

/// One classical RK4 step of free motion (τ = 0) in state (q, v).
fn rk4(model: &ArmModel<7>, q: &V7, v: &V7, dt: f64) -> (V7, V7) {
    let zero = V7::zeros();
    let f = |q: &V7, v: &V7| (*v, model.forward_dynamics(q, v, &zero));
    let (k1q, k1v) = f(q, v);
    let (k2q, k2v) = f(&(q + k1q * (dt / 2.0)), &(v + k1v * (dt / 2.0)));
    let (k3q, k3v) = f(&(q + k2q * (dt / 2.0)), &(v + k2v * (dt / 2.0)));
    let (k4q, k4v) = f(&(q + k3q * dt), &(v + k3v * dt));
    (
        q + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0),
        v + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (dt / 6.0),
    )
}

#[test]
fn energy_is_conserved_in_free_motion() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(6);
    let mut q = rng.config(&model);
    let mut v: V7 = rng.vector(1.0);
    let energy = |q: &V7, v: &V7| model.kinetic_energy(q, v) + model.potential_energy(q);
    let e0 = energy(&q, &v);
    let dt = 1e-4;
    let mut max_kinetic = model.kinetic_energy(&q, &v);
    let mut max_drift: f64 = 0.0;
    for _ in 0..10_000 {
        (q, v) = rk4(&model, &q, &v, dt);
        max_kinetic = max_kinetic.max(model.kinetic_energy(&q, &v));
        max_drift = max_drift.max((energy(&q, &v) - e0).abs());
    }
    // The arm falls and swings for 1 s: kinetic energy is the scale of what could drift.
    assert!(
        max_kinetic > 1.0,
        "the test should move the arm (max T = {max_kinetic})"
    );
    assert!(
        max_drift / max_kinetic < 1e-8,
        "relative energy drift {:e}",
        max_drift / max_kinetic
    );
}

/// Rotation vector of a small rotation `r` from its skew part (acos-based logs lose
/// precision at tiny angles): sin θ · axis = vee((R − Rᵀ)/2), error O(θ³).
fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5
}

#[test]
fn jacobian_matches_finite_differences_of_fk() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(7);
    let h = 1e-6;
    for _ in 0..50 {
        let q = rng.config(&model);
        let (pose, jac) = model.fk_jacobian(&q);
        assert!(rel_err(&jac, &model.jacobian(&q)) == 0.0);
        assert!(rel_err(&pose.to_homogeneous(), &model.fk(&q).to_homogeneous()) < 1e-14);
        for i in 0..7 {
            let mut e = V7::zeros();
            e[i] = h;
            let plus = model.fk(&(q + e));
            let minus = model.fk(&(q - e));
            let lin = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
            let rel =
                plus.rotation.to_rotation_matrix() * minus.rotation.to_rotation_matrix().inverse();
            let ang = log_so3(rel.matrix()) / (2.0 * h);
            let col = Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z);
            assert!(
                (jac.column(i) - col).abs().max() < 1e-7,
                "column {i}: {} vs {col}",
                jac.column(i)
            );
        }
    }
}

#[test]
fn jdot_qdot_matches_finite_differences() {
    let model = baxter_left();
    let mut rng = SplitMix64::new(8);
    let h = 1e-6;
    for _ in 0..50 {
        let q = rng.config(&model);
        let v: V7 = rng.vector(2.0);
        // d/dt (J q̇) at q̈ = 0.
        let fd = (model.jacobian(&(q + v * h)) * v - model.jacobian(&(q - v * h)) * v) / (2.0 * h);
        let jd = model.jdot_qdot(&q, &v);
        assert!(
            (jd - fd).abs().max() < 1e-6 * (1.0 + fd.abs().max()),
            "{jd} vs {fd}"
        );
    }
}

#[test]
fn point_payload_adds_its_gravity_through_the_jacobian() {
    let base = baxter_left();
    let mut loaded = base.clone();
    let mass = 2.5;
    loaded
        .add_payload(mass, Vector3::zeros(), Matrix3::zeros())
        .unwrap();
    assert!((loaded.total_moving_mass_kg() - base.total_moving_mass_kg() - mass).abs() < 1e-12);
    assert!((loaded.body_mass_kg(6) - base.body_mass_kg(6) - mass).abs() < 1e-12);
    let mut rng = SplitMix64::new(9);
    for _ in 0..20 {
        let q = rng.config(&base);
        let jac = base.jacobian(&q);
        let weight = base.gravity_mps2() * mass;
        // τ_G,extra = −J_linᵀ m g (a point mass at the end-frame origin).
        let expected = -(jac.fixed_rows::<3>(0).transpose() * weight);
        let got = loaded.gravity(&q) - base.gravity(&q);
        assert!((got - expected).abs().max() < 1e-10, "{got} vs {expected}");
    }
}

#[test]
fn mass_scaling_and_com_offset_change_the_dynamics_consistently() {
    let base = baxter_left();
    let mut rng = SplitMix64::new(10);
    let q = rng.config(&base);
    // Scaling every body by k scales M, C and G by k.
    let mut scaled = base.clone();
    for i in 0..7 {
        scaled.scale_body_mass(i, 1.3).unwrap();
    }
    let v: V7 = rng.vector(1.0);
    let a: V7 = rng.vector(1.0);
    assert!(rel_err(&scaled.rnea(&q, &v, &a), &(base.rnea(&q, &v, &a) * 1.3)) < 1e-12);
    assert!(
        (scaled.body_inertia_about_com(3) - base.body_inertia_about_com(3) * 1.3)
            .abs()
            .max()
            < 1e-12
    );
    // A COM offset moves the COM and keeps the inertia about it; offsetting back restores.
    let mut moved = base.clone();
    let off = Vector3::new(0.01, -0.02, 0.005);
    moved.offset_body_com(2, off).unwrap();
    assert!((moved.body_com_m(2) - base.body_com_m(2) - off).norm() < 1e-12);
    assert!(
        (moved.body_inertia_about_com(2) - base.body_inertia_about_com(2))
            .abs()
            .max()
            < 1e-12
    );
    assert!(rel_err(&moved.gravity(&q), &base.gravity(&q)) > 1e-4);
    moved.offset_body_com(2, -off).unwrap();
    assert!(rel_err(&moved.mass_matrix(&q), &base.mass_matrix(&q)) < 1e-12);
}

#[test]
fn mutations_reject_bad_values() {
    let mut model = baxter_left();
    let before = model.clone();
    assert!(
        model
            .add_payload(-1.0, Vector3::zeros(), Matrix3::zeros())
            .is_err()
    );
    assert!(
        model
            .add_payload(f64::NAN, Vector3::zeros(), Matrix3::zeros())
            .is_err()
    );
    assert!(
        model
            .add_payload(1.0, Vector3::new(f64::INFINITY, 0.0, 0.0), Matrix3::zeros())
            .is_err()
    );
    assert!(
        model
            .add_payload(1.0, Vector3::zeros(), Matrix3::from_diagonal_element(-0.1))
            .is_err()
    );
    // Triangle inequality: Izz > Ixx + Iyy is not a rigid body.
    assert!(
        model
            .add_payload(
                1.0,
                Vector3::zeros(),
                Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.05))
            )
            .is_err()
    );
    assert!(model.scale_body_mass(7, 1.0).is_err());
    assert!(model.scale_body_mass(0, 0.0).is_err());
    assert!(model.scale_body_mass(0, -2.0).is_err());
    assert!(
        model
            .offset_body_com(0, Vector3::new(0.0, f64::NAN, 0.0))
            .is_err()
    );
    assert!(model.offset_body_com(9, Vector3::zeros()).is_err());
    assert_eq!(
        model, before,
        "rejected mutations must leave the model unchanged"
    );
    let msg = model.scale_body_mass(0, -2.0).unwrap_err().to_string();
    assert!(
        msg.contains("scale_body_mass.factor") && msg.contains("-2"),
        "{msg}"
    );
}

#[test]
fn baxter_model_facts() {
    let model = baxter_left();
    let j = model.joints();
    let names: Vec<&str> = j.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"
        ]
    );
    assert_eq!(j[1].lower_rad, -2.147);
    assert_eq!(j[1].upper_rad, 1.047);
    assert_eq!(j[0].effort_nm, 50.0);
    assert_eq!(j[6].velocity_rad_s, 4.0);
    assert_eq!(j[3].damping_nms_per_rad, 0.7);
    assert_eq!(model.root_frame(), "base");
    assert_eq!(model.end_frame(), "left_gripper");
    // Link masses from the URDF: 5.70044 + 3.22698 + 4.31272 + 2.07206 + 2.24665 + 1.60979
    // + wrist 0.35093, hand 0.19125, gripper base 0.3, fingers 2·(0.02+0.01), dummies 1e-4 each.
    assert!((model.body_mass_kg(0) - 5.70044).abs() < 1e-12);
    let last = 0.35093 + 0.19125 + 0.3 + 0.06;
    assert!(
        (model.body_mass_kg(6) - last).abs() < 1e-3,
        "{}",
        model.body_mass_kg(6)
    );
    assert!(
        model
            .body_links(6)
            .iter()
            .any(|l| l == "l_gripper_l_finger_tip")
    );
    // Gravity on s1 peaks at about 56.6 N·m over the joint range (arm stretched horizontally).
    let mut rng = SplitMix64::new(11);
    let peak = (0..20_000)
        .map(|_| model.gravity(&rng.config(&model))[1].abs())
        .fold(0.0, f64::max);
    assert!((50.0..=58.0).contains(&peak), "peak |G_s1| = {peak}");
}

#[test]
fn right_arm_mirrors_left_arm() {
    let left = baxter_left();
    let right: ArmModel<7> = common::presets::preset("baxter-right").model();
    assert!((left.total_moving_mass_kg() - right.total_moving_mass_kg()).abs() < 1e-9);
    let q = V7::from_column_slice(&[0.0, -0.5, 0.0, 1.0, 0.0, 0.5, 0.0]);
    assert!(rel_err(&left.mass_matrix(&q), &right.mass_matrix(&q)) < 1e-2);
    let (pl, pr) = (
        left.fk(&q).translation.vector,
        right.fk(&q).translation.vector,
    );
    assert!(
        (pl.x - pr.x).abs() < 1e-3 && (pl.y + pr.y).abs() < 1e-3,
        "{pl} vs {pr}"
    );
}
