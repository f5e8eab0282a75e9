//! The design on every arm the project ships: Baxter's left arm, the Franka Panda and the UR5.
//! Each design validates, takes its limits from the URDF, stays inside the stability band of
//! the e2 loop, and finds each joint's gravity load below its effort limit.

mod common;

use lfd_control::design::E2_BANDWIDTH_PER_S;
use lfd_control::{BarrierLyapunov, ControllerParams, effective_inertia, gravity_envelope};
use lfd_model::ArmModel;
use nalgebra::{DMatrix, SMatrix, SVector};

/// What the design of `model` at `neutral` must satisfy, with the arm's name for messages.
fn check_design<const N: usize>(name: &str, model: &ArmModel<N>, neutral: &[f64; N]) {
    let p = ControllerParams::design(model, neutral).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(p.validate(), Ok(()), "{name}");
    assert!(BarrierLyapunov::new(p).is_ok(), "{name}");
    let joints = model.joints();
    for j in 0..N {
        assert_eq!(
            p.effort_limit_nm[j], joints[j].effort_nm,
            "{name} joint {j}"
        );
        assert_eq!(
            p.cmac.position_rad[j].low, joints[j].lower_rad,
            "{name} joint {j}"
        );
        assert_eq!(
            p.cmac.position_rad[j].high, joints[j].upper_rad,
            "{name} joint {j}"
        );
        assert_eq!(
            p.cmac.velocity_rad_s[j].high, joints[j].velocity_rad_s,
            "{name} joint {j}"
        );
    }
    // The e2 loop's fastest mode at the neutral pose, 1/s: below half the explicit-Euler
    // limit 2/Δt at 1 kHz, as on Baxter (520/s).
    let mass = model.mass_matrix(&SVector::from(*neutral));
    let inertia = effective_inertia(&mass).expect(name);
    let d_half = SMatrix::<f64, N, N>::from_diagonal(&SVector::from(inertia.map(f64::sqrt)));
    let similar = d_half * mass.try_inverse().unwrap() * d_half;
    // Dynamic size: nalgebra's eigen-solver needs a typenum dimension for static ones.
    let fastest = DMatrix::from_column_slice(N, N, similar.as_slice())
        .symmetric_eigenvalues()
        .max()
        * E2_BANDWIDTH_PER_S;
    assert!(fastest < 1000.0, "{name}: fastest e2 mode {fastest}/s");
    // The envelope is at least the load at the neutral pose, and every sampled pose lies in
    // the limits, within half a turn of neutral.
    let env = gravity_envelope(model, neutral).unwrap();
    let at_neutral = model.gravity(&SVector::from(*neutral));
    for j in 0..N {
        assert!(env.load_nm[j] >= at_neutral[j].abs(), "{name} joint {j}");
        assert!(env.load_nm[j] <= joints[j].effort_nm, "{name} joint {j}");
        for (k, q) in env.pose_rad[j].iter().enumerate() {
            assert!(
                *q >= joints[k].lower_rad
                    && *q <= joints[k].upper_rad
                    && (q - neutral[k]).abs() <= std::f64::consts::PI,
                "{name}: joint {j}'s pose leaves joint {k}'s range: {q}"
            );
        }
    }
}

#[test]
fn baxter_left_design_succeeds() {
    check_design(
        "baxter",
        &common::baxter_left_model(),
        &common::baxter_neutral_rad(),
    );
}

#[test]
fn panda_design_succeeds() {
    check_design(
        "panda",
        &common::panda_model(),
        &common::panda_neutral_rad(),
    );
}

#[test]
fn ur5_design_succeeds() {
    check_design("ur5", &common::ur5_model(), &common::ur5_neutral_rad());
}

/// The UR5's joints turn ±2π: its envelope samples only one turn around neutral, and its
/// shoulder lift, stretched horizontally, carries the largest load of the arm.
#[test]
fn ur5_envelope_samples_one_turn_and_peaks_at_the_shoulder_lift() {
    let model = common::ur5_model();
    let env = gravity_envelope(&model, &common::ur5_neutral_rad()).unwrap();
    let heaviest = (0..6)
        .max_by(|&a, &b| env.load_nm[a].total_cmp(&env.load_nm[b]))
        .unwrap();
    assert_eq!(
        model.joints()[heaviest].name,
        "shoulder_lift_joint",
        "{env:?}"
    );
    // The base yaw carries no gravity load at any pose.
    assert!(env.load_nm[0] < 1e-9, "{env:?}");
}
