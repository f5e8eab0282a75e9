//! URDF handling: an analytic planar two-link arm (lfd-testkit's `planar_two_link`, with a
//! fixed base offset, a merged fixed link and a locked joint) and every construction error.

mod common;

use lfd_model::{ArmModel, ArmSpec, ModelError};
use nalgebra::{Vector2, Vector3};

use lfd_testkit::urdf::planar_two_link::{
    G, I1, I2, L1, L2, LC1, LC2, LOCK_RAD, M1, M2, TOOL, spec as two_link_spec,
    urdf as two_link_urdf,
};

fn baxter_left_spec() -> ArmSpec {
    common::presets::preset("baxter-left").spec()
}

fn two_link() -> ArmModel<2> {
    ArmModel::<2>::from_urdf_str(
        &two_link_urdf(&M2.to_string()),
        &two_link_spec(),
        "two_link.urdf",
    )
    .unwrap()
}

#[test]
fn planar_two_link_matches_closed_form() {
    let model = two_link();
    assert_eq!(model.joints()[0].damping_nms_per_rad, 0.5);
    assert_eq!(model.joints()[0].friction_nm, 0.1);
    assert_eq!(model.joints()[1].lower_rad, f64::NEG_INFINITY);
    assert_eq!(model.joints()[1].axis, Vector3::new(0.0, 0.0, 1.0));
    assert_eq!(model.body_mass_kg(1), M2);
    assert_eq!(model.total_moving_mass_kg(), M1 + M2);
    let mut rng = common::SplitMix64::new(21);
    for _ in 0..50 {
        let q = Vector2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let v = Vector2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
        let a = Vector2::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let m11 = M1 * LC1 * LC1 + I1 + M2 * (L1 * L1 + LC2 * LC2 + 2.0 * L1 * LC2 * c2) + I2;
        let m12 = M2 * (LC2 * LC2 + L1 * LC2 * c2) + I2;
        let m22 = M2 * LC2 * LC2 + I2;
        let m = model.mass_matrix(&q);
        let want_m = nalgebra::Matrix2::new(m11, m12, m12, m22);
        assert!((m - want_m).abs().max() < 1e-12, "M {m} vs {want_m}");
        let hh = M2 * L1 * LC2 * s2;
        let want_cv = Vector2::new(-hh * (2.0 * v[0] * v[1] + v[1] * v[1]), hh * v[0] * v[0]);
        assert!((model.coriolis_torque(&q, &v) - want_cv).abs().max() < 1e-12);
        let c12 = (q[0] + q[1]).cos();
        let want_g = Vector2::new(
            (M1 * LC1 + M2 * L1) * G * q[0].cos() + M2 * LC2 * G * c12,
            M2 * LC2 * G * c12,
        );
        assert!((model.gravity(&q) - want_g).abs().max() < 1e-12);
        let tau = model.rnea(&q, &v, &a);
        assert!((tau - (want_m * a + want_cv + want_g)).abs().max() < 1e-12);
        // End frame: base offset + two links + the tool behind the locked wrist.
        let th = q[0] + q[1];
        let p = Vector3::new(
            0.1 + L1 * q[0].cos() + L2 * th.cos() + TOOL * (th + LOCK_RAD).cos(),
            0.2 + L1 * q[0].sin() + L2 * th.sin() + TOOL * (th + LOCK_RAD).sin(),
            0.3,
        );
        let pose = model.fk(&q);
        assert!((pose.translation.vector - p).norm() < 1e-12);
        let want_rot = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), th + LOCK_RAD);
        assert!(pose.rotation.angle_to(&want_rot) < 1e-9);
        let jac = model.jacobian(&q);
        assert_eq!(jac[(5, 0)], 1.0);
        assert!((jac[(0, 1)] + (p.y - 0.2 - L1 * q[0].sin())).abs() < 1e-12);
    }
}

fn err_of<const N: usize>(xml: &str, spec: &ArmSpec) -> ModelError {
    ArmModel::<N>::from_urdf_str(xml, spec, "test.urdf").unwrap_err()
}

#[test]
fn missing_file_names_the_path() {
    let path = std::path::Path::new("/nonexistent/robot.urdf");
    let err = ArmModel::<7>::from_urdf_file(path, &baxter_left_spec()).unwrap_err();
    assert!(matches!(err, ModelError::FileUnreadable { .. }), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/robot.urdf"), "{err}");
}

#[test]
fn bad_xml_is_reported_with_the_source() {
    let err = err_of::<2>("<robot name=\"x\"><link name=", &two_link_spec());
    assert!(matches!(err, ModelError::BadXml { .. }), "{err:?}");
    assert!(err.to_string().starts_with("test.urdf: "), "{err}");
}

#[test]
fn unknown_joint_and_frame() {
    let xml = two_link_urdf("1.5");
    let mut spec = two_link_spec();
    spec.joints[1] = "elbow".into();
    let err = err_of::<2>(&xml, &spec);
    assert_eq!(
        err,
        ModelError::UnknownJoint {
            source_name: "test.urdf".into(),
            joint: "elbow".into()
        }
    );
    assert!(err.to_string().contains("'elbow'"));
    let mut spec = two_link_spec();
    spec.end_frame = "gripper".into();
    let err = err_of::<2>(&xml, &spec);
    assert!(
        matches!(&err, ModelError::UnknownFrame { frame, .. } if frame == "gripper"),
        "{err:?}"
    );
    let mut spec = two_link_spec();
    spec.locked_joints.push(("nope".into(), 0.0));
    assert!(matches!(
        err_of::<2>(&xml, &spec),
        ModelError::UnknownJoint { .. }
    ));
}

#[test]
fn non_serial_chains_are_rejected() {
    let xml = std::fs::read_to_string(common::urdf_path()).unwrap();
    // Left-arm joints but the right gripper as end frame.
    let mut spec = baxter_left_spec();
    spec.end_frame = "right_gripper".into();
    let err = err_of::<7>(&xml, &spec);
    assert!(matches!(err, ModelError::NotSerialChain { .. }), "{err:?}");
    assert!(
        err.to_string().contains("left_s0") && err.to_string().contains("right_gripper"),
        "{err}"
    );
    // Wrong order.
    let mut spec = baxter_left_spec();
    spec.joints.swap(2, 3);
    let err = err_of::<7>(&xml, &spec);
    assert!(matches!(err, ModelError::NotSerialChain { .. }), "{err:?}");
    // A joint listed twice.
    let mut spec = baxter_left_spec();
    spec.joints[6] = "left_w1".into();
    assert!(matches!(
        err_of::<7>(&xml, &spec),
        ModelError::NotSerialChain { .. }
    ));
    // End frame before the last joint.
    let mut spec = baxter_left_spec();
    spec.end_frame = "left_upper_elbow".into();
    assert!(matches!(
        err_of::<7>(&xml, &spec),
        ModelError::NotSerialChain { .. }
    ));
    // Count mismatch with N.
    let mut spec = baxter_left_spec();
    spec.joints.pop();
    assert!(matches!(
        err_of::<7>(&xml, &spec),
        ModelError::JointCountMismatch {
            expected: 7,
            found: 6,
            ..
        }
    ));
    // Moving a fixed joint.
    let mut spec = two_link_spec();
    spec.joints[1] = "mass_fix".into();
    spec.end_frame = "link2_mass".into();
    let err = err_of::<2>(&two_link_urdf("1.5"), &spec);
    assert!(
        matches!(&err, ModelError::UnsupportedJointType { joint, .. } if joint == "mass_fix"),
        "{err:?}"
    );
}

#[test]
fn malformed_trees_and_inertias_are_rejected() {
    let spec = two_link_spec();
    let err = err_of::<2>(&two_link_urdf("-1.5"), &spec);
    assert!(
        matches!(&err, ModelError::InvalidInertia { link, .. } if link == "link2_mass"),
        "{err:?}"
    );
    assert!(err.to_string().contains("-1.5"), "{err}");
    // A second root.
    let xml = two_link_urdf("1.5").replace(
        "<link name=\"tool\"/>",
        "<link name=\"tool\"/><link name=\"stray\"/>",
    );
    assert!(matches!(
        err_of::<2>(&xml, &spec),
        ModelError::MalformedTree { .. }
    ));
    // A joint naming a missing link.
    let xml = two_link_urdf("1.5").replace("<child link=\"tool\"/>", "<child link=\"toool\"/>");
    assert!(matches!(
        err_of::<2>(&xml, &spec),
        ModelError::MalformedTree { .. }
    ));
    // A zero axis on a moving joint.
    let xml = two_link_urdf("1.5").replace("<axis xyz=\"0 0 2\"/>", "<axis xyz=\"0 0 0\"/>");
    assert!(matches!(
        err_of::<2>(&xml, &spec),
        ModelError::InvalidJoint { .. }
    ));
    // Locking a moving joint is a contradiction.
    let mut spec = two_link_spec();
    spec.locked_joints.push(("j1".into(), 0.2));
    assert!(matches!(
        err_of::<2>(&two_link_urdf("1.5"), &spec),
        ModelError::InvalidParameter { .. }
    ));
    // A massless tip makes M singular.
    let xml = two_link_urdf("0").replace(&format!("\"{I2}\""), "\"0\"");
    let err = err_of::<2>(&xml, &two_link_spec());
    assert!(matches!(err, ModelError::InvalidInertia { .. }), "{err:?}");
    assert!(err.to_string().contains("positive definite"), "{err}");
}

#[test]
fn link_poses_follow_the_joints_analytically() {
    let arm = two_link();
    let (q1, q2) = (0.4, -0.9);
    let mut poses = Vec::new();
    arm.link_poses(&Vector2::new(q1, q2), &mut poses);
    let names: Vec<&str> = arm.links().iter().map(|l| l.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "world",
            "pedestal",
            "link1",
            "link2",
            "link2_mass",
            "wrist",
            "tool"
        ]
    );
    let at = |name: &str| poses[names.iter().position(|n| *n == name).unwrap()];
    let base = Vector3::new(0.1, 0.2, 0.3);
    let close = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() < 1e-12;
    assert!(close(at("world").translation.vector, Vector3::zeros()));
    assert!(close(at("pedestal").translation.vector, base));
    assert!(close(at("link1").translation.vector, base));
    let elbow = base + Vector3::new(L1 * q1.cos(), L1 * q1.sin(), 0.0);
    assert!(close(at("link2").translation.vector, elbow));
    let wrist = elbow + Vector3::new(L2 * (q1 + q2).cos(), L2 * (q1 + q2).sin(), 0.0);
    assert!(close(at("wrist").translation.vector, wrist));
    // The end frame's pose is the tool link's, as fk computes it.
    let fk = arm.fk(&Vector2::new(q1, q2));
    assert!(close(at("tool").translation.vector, fk.translation.vector));
    assert!(at("tool").rotation.angle_to(&fk.rotation) < 1e-12);
    let parents: Vec<Option<&str>> = arm.links().iter().map(|l| l.parent.as_deref()).collect();
    assert_eq!(parents[0], None);
    assert_eq!(parents[3], Some("link1"));
    assert_eq!(arm.links()[1].body, None);
    assert_eq!(arm.links()[6].body, Some(1));
}
