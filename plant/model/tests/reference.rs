//! Agreement with independent rigid-body libraries: M, G, C·v, RNEA torque, the end pose and
//! the end-frame Jacobian of every robot preset against Pinocchio
//! (`tests/data/<preset>_reference.json`, written by `bash scripts/pinocchio/run.sh
//! reference`), and Baxter's left arm against `tests/data/baxter_left_arm_reference.json`.

mod common;

use std::path::PathBuf;

use common::presets::{self, for_each_preset};
use lfd_model::{ArmModel, ArmSpec};
use nalgebra::{SMatrix, SVector, Vector3};
use serde_json::Value;

const TOL: f64 = 1e-9;

fn data_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(file)
}

fn load(file: &str) -> Value {
    let path = data_path(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

fn vector<const N: usize>(v: &Value) -> SVector<f64, N> {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(a.len(), N);
    SVector::from_column_slice(&a)
}

fn mat<const R: usize, const C: usize>(v: &Value) -> SMatrix<f64, R, C> {
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), R);
    assert!(rows.iter().all(|r| r.as_array().unwrap().len() == C));
    SMatrix::from_fn(|r, c| rows[r].as_array().unwrap()[c].as_f64().unwrap())
}

/// Largest absolute difference, after asserting it is within [`TOL`].
fn assert_close<const R: usize, const C: usize>(
    what: &str,
    got: &SMatrix<f64, R, C>,
    want: &SMatrix<f64, R, C>,
) -> f64 {
    let err = (got - want).abs().max();
    assert!(
        err <= TOL,
        "{what}: max abs error {err:e}\n got {got}\n want {want}"
    );
    err
}

/// Checks the model that `<preset>_reference.json` describes (URDF, joints, end frame,
/// gravity; every other joint locked at 0) against each of its cases.
fn check<const N: usize>(preset: &str) {
    let data = load(&format!("{preset}_reference.json"));
    // The file describes itself; the shared preset table must describe the same arm.
    let table = presets::preset(preset);
    let joints = strings(&data["joints"]);
    assert_eq!(
        joints, table.joints,
        "{preset}: joints differ from the preset table"
    );
    assert_eq!(
        data["urdf"], table.urdf,
        "{preset}: URDF differs from the preset table"
    );
    assert_eq!(data["end_frame"], table.end_frame);
    let spec = ArmSpec {
        joints,
        end_frame: data["end_frame"].as_str().unwrap().to_string(),
        locked_joints: Vec::new(),
        gravity_mps2: vector::<3>(&data["gravity_mps2"]),
    };
    assert_eq!(spec.gravity_mps2, Vector3::new(0.0, 0.0, -9.81));
    let model =
        ArmModel::<N>::from_urdf_file(&presets::repo_path(data["urdf"].as_str().unwrap()), &spec)
            .unwrap_or_else(|e| panic!("{preset}: {e}"));
    // Pinocchio's universe frame is the URDF root link, the frame of our fk and Jacobian.
    assert_eq!(data["root_frame"], model.root_frame());
    let cases = data["cases"].as_array().unwrap();
    assert!(cases.len() >= 20, "{preset}: {} cases", cases.len());
    let mut worst = [0.0_f64; 6];
    for (k, case) in cases.iter().enumerate() {
        let at = |what: &str| format!("{preset} case {k}: {what}");
        let q = vector::<N>(&case["q"]);
        let v = vector::<N>(&case["v"]);
        let a = vector::<N>(&case["a"]);
        // The cases must exercise the whole range, not sit at q = 0.
        assert!(q.amax() > 0.1, "{preset}: degenerate case q = {q}");
        let cv = vector::<N>(&case["Cv"]);
        let errs = [
            assert_close(&at("M"), &model.mass_matrix(&q), &mat::<N, N>(&case["M"])),
            assert_close(&at("G"), &model.gravity(&q), &vector::<N>(&case["G"])),
            assert_close(&at("Cv"), &model.coriolis_torque(&q, &v), &cv).max(assert_close(
                &at("Cmat v"),
                &(model.coriolis_matrix(&q, &v) * v),
                &cv,
            )),
            assert_close(
                &at("tau"),
                &model.rnea(&q, &v, &a),
                &vector::<N>(&case["tau"]),
            ),
            assert_close(
                &at("fk"),
                &model.fk(&q).to_homogeneous(),
                &mat::<4, 4>(&case["fk"]),
            ),
            // Same convention, no conversion: our rows are the end-frame origin's linear
            // velocity, then the angular velocity, in root-frame axes — Pinocchio's
            // LOCAL_WORLD_ALIGNED frame Jacobian with its linear rows first.
            assert_close(
                &at("jacobian"),
                &model.jacobian(&q),
                &mat::<6, N>(&case["jacobian"]),
            ),
        ];
        let (pose, jac) = model.fk_jacobian(&q);
        assert_close(
            &at("fk_jacobian pose"),
            &pose.to_homogeneous(),
            &mat::<4, 4>(&case["fk"]),
        );
        assert_close(
            &at("fk_jacobian jacobian"),
            &jac,
            &mat::<6, N>(&case["jacobian"]),
        );
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
    }
    println!(
        "{preset}: {} cases, max abs error M {:.1e}, G {:.1e}, Cv {:.1e}, tau {:.1e}, fk {:.1e}, \
         jacobian {:.1e}",
        cases.len(),
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        worst[4],
        worst[5]
    );
}

/// One `#[test]` per preset, named after it.
mod matches_pinocchio {
    macro_rules! preset_test {
        ($name:ident, $n:literal, $preset:literal) => {
            #[test]
            fn $name() {
                super::check::<$n>($preset);
            }
        };
    }
    super::for_each_preset!(preset_test);
}

#[test]
fn baxter_left_arm_matches_reference() {
    let model = common::baxter_left();
    let data = load("baxter_left_arm_reference.json");
    let cases = data["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for case in cases {
        let q = vector::<7>(&case["q"]);
        let v = vector::<7>(&case["v"]);
        let a = vector::<7>(&case["a"]);
        assert_close("M", &model.mass_matrix(&q), &mat::<7, 7>(&case["M"]));
        assert_close("G", &model.gravity(&q), &vector::<7>(&case["G"]));
        assert_close(
            "Cv",
            &model.coriolis_torque(&q, &v),
            &vector::<7>(&case["Cv"]),
        );
        assert_close(
            "Cmat v",
            &(model.coriolis_matrix(&q, &v) * v),
            &vector::<7>(&case["Cv"]),
        );
        assert_close(
            "tau_rnea",
            &model.rnea(&q, &v, &a),
            &vector::<7>(&case["tau_rnea"]),
        );
        let fk = model.fk(&q).to_homogeneous();
        assert_close("fk", &fk, &mat::<4, 4>(&case["fk_left_gripper"]));
        let (pose, _) = model.fk_jacobian(&q);
        assert_close("fk_jacobian pose", &pose.to_homogeneous(), &fk);
    }
}
