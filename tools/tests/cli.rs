//! `lfdctl` as users run it: `model dynamics` on the UR5 preset (6 joints), the errors for a
//! wrong number of values and an unknown robot, `sim track` on every preset, and `learn` on the
//! shipped real demonstrations (training and leave-one-out errors, `--components auto`).

use std::process::{Command, Output};

use serde_json::Value;

fn lfdctl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lfdctl"))
        .args(args)
        .output()
        .expect("lfdctl runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{:?}: {}", o.status, stderr(o));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

/// The rows and columns of a JSON matrix.
fn shape(m: &Value) -> (usize, usize) {
    let rows = m.as_array().expect("rows");
    let cols = rows[0].as_array().expect("columns").len();
    assert!(rows.iter().all(|r| r.as_array().unwrap().len() == cols));
    (rows.len(), cols)
}

const UR5_Q: &str = "0.1,-1.2,1.3,-1.4,-1.5,0.2";

#[test]
fn model_dynamics_on_ur5_gives_6x6_terms() {
    let out = json(&lfdctl(&[
        "model", "dynamics", "--robot", "ur5", "--q", UR5_Q, "--json",
    ]));
    assert_eq!(shape(&out["M"]), (6, 6));
    assert_eq!(shape(&out["jacobian"]), (6, 6));
    assert_eq!(shape(&out["fk"]), (4, 4));
    for key in ["G", "Cv", "tau"] {
        assert_eq!(out[key].as_array().unwrap().len(), 6, "{key}");
    }
    // Zero velocity and acceleration: τ is gravity alone, C·v is zero.
    for i in 0..6 {
        let (tau, g) = (
            out["tau"][i].as_f64().unwrap(),
            out["G"][i].as_f64().unwrap(),
        );
        assert!((tau - g).abs() < 1e-12, "joint {i}: tau {tau}, G {g}");
        assert!(out["Cv"][i].as_f64().unwrap().abs() < 1e-12);
    }
    // M is symmetric.
    let m = &out["M"];
    for i in 0..6 {
        for j in 0..6 {
            let (a, b) = (m[i][j].as_f64().unwrap(), m[j][i].as_f64().unwrap());
            assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "M[{i}][{j}]");
        }
    }
    // The flag works before the subcommand too (it is global).
    let before = json(&lfdctl(&[
        "--robot", "ur5", "model", "dynamics", "--q", UR5_Q, "--json",
    ]));
    assert_eq!(before, out);
}

#[test]
fn seven_values_for_ur5_exit_2_naming_the_count() {
    let o = lfdctl(&[
        "model",
        "dynamics",
        "--robot",
        "ur5",
        "--q",
        "0,0,0,0,0,0,0",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--q") && e.contains("expects 6") && e.contains("got 7"),
        "{e}"
    );
    assert!(e.contains("shoulder_pan_joint"), "{e}");
    assert!(o.stdout.is_empty());
}

#[test]
fn an_unknown_robot_exits_2_naming_the_presets() {
    let o = lfdctl(&["model", "dynamics", "--robot", "kuka", "--q", "0", "--json"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("kuka"), "{e}");
    for preset in lfd_config::PRESETS {
        assert!(e.contains(preset.name), "{e}");
    }
}

#[test]
fn model_info_lists_each_presets_joints() {
    for preset in lfd_config::PRESETS {
        let out = json(&lfdctl(&[
            "model",
            "info",
            "--robot",
            preset.name,
            "--json",
        ]));
        let config = lfd_config::Config::load_for(None, Some(preset.name)).unwrap();
        let names: Vec<&str> = out["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j["name"].as_str().unwrap())
            .collect();
        assert_eq!(names, config.robot.joints, "{}", preset.name);
    }
}

/// A short all-joints run on every preset: each joint reported, no fault, the core tracking
/// every setpoint. (The full 40 s figures are lfd-experiment's tests.)
#[test]
fn sim_track_all_joints_runs_on_every_preset() {
    for preset in lfd_config::PRESETS {
        let out = json(&lfdctl(&[
            "sim",
            "track",
            "--robot",
            preset.name,
            "--experiment",
            "all-joints",
            "--duration-s",
            "12",
            "--json",
        ]));
        let config = lfd_config::Config::load_for(None, Some(preset.name)).unwrap();
        let n = config.robot.joint_count();
        assert_eq!(out["joint_count"], n, "{}", preset.name);
        let joints = out["joints"].as_object().unwrap();
        assert_eq!(joints.len(), n, "{}", preset.name);
        for (name, j) in joints {
            let e = j["max_abs_error_rad_last_10s"].as_f64().unwrap();
            assert!(e <= 0.02, "{} {name}: {e} rad", preset.name);
        }
        assert_eq!(out["faults"], 0, "{}", preset.name);
        assert_eq!(out["constraint_violations"], 0, "{}", preset.name);
        assert_eq!(out["core"]["setpoints_rejected"], 0, "{}", preset.name);
    }
}

#[test]
fn paper_joints_where_it_does_not_fit_exits_2() {
    let o = lfdctl(&[
        "sim",
        "track",
        "--robot",
        "panda",
        "--experiment",
        "paper-joints",
        "--duration-s",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("panda_joint6") && e.contains("all-joints"),
        "{e}"
    );
}

/// A shipped set of real demonstrations (config/demos/lasa).
fn lasa(shape: &str) -> String {
    format!(
        "{}/../config/demos/lasa/{shape}",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn learn_compare_reports_training_and_leave_one_out_errors_on_real_demonstrations() {
    let dir = lasa("Angle");
    let out = json(&lfdctl(&["learn", "--demos", &dir, "--compare", "--json"]));
    let rows = out["rows"].as_array().expect("rows");
    let names: Vec<String> = rows
        .iter()
        .map(|r| format!("{}({})", r["method"].as_str().unwrap(), r["components"]))
        .collect();
    assert_eq!(names, ["gmm(2)", "fgmm(2)", "gmm(3)", "fgmm(2)"]);
    for r in rows {
        for key in ["mse", "loo_mse"] {
            let axes = r[key].as_object().unwrap_or_else(|| panic!("{key} in {r}"));
            assert_eq!(axes.keys().collect::<Vec<_>>(), ["x", "y"], "{key} in {r}");
            for v in axes.values() {
                let v = v.as_f64().unwrap();
                assert!(v.is_finite() && v > 0.0, "{key} in {r}");
            }
        }
        // Held-out demonstrations are reproduced worse than the ones the model was fitted to.
        let sum = |key: &str| -> f64 {
            r[key]
                .as_object()
                .unwrap()
                .values()
                .map(|v| v.as_f64().unwrap())
                .sum()
        };
        assert!(sum("loo_mse") > sum("mse"), "{r}");
    }
    assert_eq!(rows[1]["regression"], "conditional");
    assert_eq!(rows[3]["regression"], "axis");
}

#[test]
fn learn_components_auto_says_what_it_chose_and_why() {
    let dir = lasa("NShape");
    let out = json(&lfdctl(&[
        "learn",
        "--demos",
        &dir,
        "--components",
        "auto",
        "--max-components",
        "4",
        "--json",
    ]));
    let sel = &out["components_selected"];
    let candidates = sel["candidates"].as_array().expect("candidates");
    assert_eq!(candidates.len(), 4);
    let k = sel["components"].as_u64().unwrap();
    assert_eq!(out["components"].as_u64(), Some(k));
    // The rule: the fewest components within one standard error of the lowest error.
    let lowest = candidates
        .iter()
        .min_by(|a, b| {
            a["loo_mse_sum"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["loo_mse_sum"].as_f64().unwrap())
        })
        .unwrap();
    let bar = lowest["loo_mse_sum"].as_f64().unwrap() + lowest["standard_error"].as_f64().unwrap();
    let first = candidates
        .iter()
        .find(|c| c["loo_mse_sum"].as_f64().unwrap() <= bar)
        .unwrap();
    assert_eq!(first["components"].as_u64(), Some(k), "{sel}");
    let text = lfdctl(&["learn", "--demos", &dir, "--components", "auto"]);
    assert!(text.status.success(), "{}", stderr(&text));
    assert!(
        String::from_utf8_lossy(&text.stdout).contains(&format!("components: {k}, the fewest")),
        "{}",
        String::from_utf8_lossy(&text.stdout)
    );
}

#[test]
fn learn_refuses_bad_component_counts_and_a_single_demonstration_has_no_leave_one_out() {
    for bad in ["0", "65", "two"] {
        let o = lfdctl(&["learn", "--components", bad]);
        assert!(!o.status.success());
        assert!(
            stderr(&o).contains("expected an integer in 1..=64 or `auto`"),
            "{bad}: {}",
            stderr(&o)
        );
    }
    let one = std::env::temp_dir().join(format!("lfd-learn-one-{}", std::process::id()));
    std::fs::create_dir_all(&one).unwrap();
    std::fs::copy(
        format!("{}/demo_1.csv", lasa("Worm")),
        one.join("demo_1.csv"),
    )
    .unwrap();
    let out = json(&lfdctl(&[
        "learn",
        "--demos",
        one.to_str().unwrap(),
        "--json",
    ]));
    assert!(out["loo_mse"].is_null(), "{out}");
    assert!(out["mse"]["x"].as_f64().unwrap() > 0.0);
    let o = lfdctl(&[
        "learn",
        "--demos",
        one.to_str().unwrap(),
        "--components",
        "auto",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("at least 2 demonstrations"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&one);
}
