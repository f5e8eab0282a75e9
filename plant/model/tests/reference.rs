//! Agreement with an independent rigid-body library on Baxter's left arm
//! (`tests/data/baxter_left_arm_reference.json`): M, G, C·v, RNEA torque and the end pose.

use std::path::PathBuf;

use lfd_model::{ArmSpec, BaxterArm};
use nalgebra::{SMatrix, SVector};

const TOL: f64 = 1e-9;

fn urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf")
}

fn vec7(v: &serde_json::Value) -> SVector<f64, 7> {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    SVector::from_column_slice(&a)
}

fn mat<const R: usize, const C: usize>(v: &serde_json::Value) -> SMatrix<f64, R, C> {
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), R);
    SMatrix::from_fn(|r, c| rows[r].as_array().unwrap()[c].as_f64().unwrap())
}

fn assert_close<const R: usize, const C: usize>(
    what: &str,
    got: &SMatrix<f64, R, C>,
    want: &SMatrix<f64, R, C>,
) {
    let err = (got - want).abs().max();
    assert!(
        err <= TOL,
        "{what}: max abs error {err:e}\n got {got}\n want {want}"
    );
}

#[test]
fn baxter_left_arm_matches_reference() {
    let model = BaxterArm::from_urdf_file(&urdf_path(), &ArmSpec::baxter_left()).unwrap();
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/baxter_left_arm_reference.json"),
    )
    .unwrap();
    let data: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = data["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for case in cases {
        let q = vec7(&case["q"]);
        let v = vec7(&case["v"]);
        let a = vec7(&case["a"]);
        assert_close("M", &model.mass_matrix(&q), &mat::<7, 7>(&case["M"]));
        assert_close("G", &model.gravity(&q), &vec7(&case["G"]));
        assert_close("Cv", &model.coriolis_torque(&q, &v), &vec7(&case["Cv"]));
        assert_close(
            "Cmat v",
            &(model.coriolis_matrix(&q, &v) * v),
            &vec7(&case["Cv"]),
        );
        assert_close(
            "tau_rnea",
            &model.rnea(&q, &v, &a),
            &vec7(&case["tau_rnea"]),
        );
        let fk = model.fk(&q).to_homogeneous();
        assert_close("fk", &fk, &mat::<4, 4>(&case["fk_left_gripper"]));
        let (pose, _) = model.fk_jacobian(&q);
        assert_close("fk_jacobian pose", &pose.to_homogeneous(), &fk);
    }
}
