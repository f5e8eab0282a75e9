//! `lfdctl` as users run it: `model dynamics` on the UR5 preset (6 joints), the errors for a
//! wrong number of values and an unknown robot, `sim track` on every preset, and `learn` on the
//! shipped real demonstrations (held-out and Table II errors, `--components auto`, `--method
//! auto`), and
//! `rollout` of a model learned from the shipped oriented pick-and-place demonstrations.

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
    // The flag works before the subcommand too, as it always did.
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
fn learn_compare_reports_heldout_and_table_ii_errors_on_real_demonstrations() {
    let dir = lasa("Angle");
    let out = json(&lfdctl(&["learn", "--demos", &dir, "--compare", "--json"]));
    let rows = out["rows"].as_array().expect("rows");
    let names: Vec<String> = rows
        .iter()
        .map(|r| format!("{}({})", r["method"].as_str().unwrap(), r["components"]))
        .collect();
    // Table II's rows, then the default learning (LSM), the one --out saves.
    assert_eq!(names, ["gmm(2)", "fgmm(2)", "gmm(3)", "fgmm(2)", "lsm(0)"]);
    assert_eq!(out["primary"], 4);
    for r in rows {
        let axes = r["mse"].as_object().unwrap_or_else(|| panic!("mse in {r}"));
        assert_eq!(axes.keys().collect::<Vec<_>>(), ["x", "y"], "{r}");
        assert!(axes.values().all(|v| v.as_f64().unwrap() > 0.0), "{r}");
        assert!(r["mse_is"].as_str().unwrap().contains("Table II"));
        // The headline: each of the 7 demonstrations held out; 2-D, so no angle.
        let h = num(r, "heldout_rms_m");
        assert!(h.is_finite() && h > 0.0, "{r}");
        assert!(r["heldout_rot_rms_rad"].is_null(), "{r}");
        let per_demo = r["heldout_per_demo"].as_array().unwrap();
        assert_eq!(per_demo.len(), 7);
        let pooled = (per_demo
            .iter()
            .map(|e| num(e, "rms_m").powi(2))
            .sum::<f64>()
            / 7.0)
            .sqrt();
        assert!((pooled - h).abs() < 1e-12 * h, "{r}");
    }
    assert_eq!(rows[1]["regression"], "conditional");
    assert_eq!(rows[3]["regression"], "axis");
    // On this real set the default generalizes better than GMM(2).
    assert!(num(&rows[4], "heldout_rms_m") < num(&rows[0], "heldout_rms_m"));
    // The default says which DMP form and resampling it chose, and among what; the mixtures
    // run the paper's form.
    let t = &rows[4]["tuning"];
    let candidates = t["candidates"].as_array().unwrap_or_else(|| panic!("{t}"));
    assert_eq!(candidates.len(), 2, "{t}");
    let lambda = num(&rows[4], "start_goal_term");
    assert!(
        (0.0..=1.0).contains(&lambda) && num(t, "start_goal_term") == lambda,
        "{t}"
    );
    assert!(
        candidates
            .iter()
            .any(|c| num(c, "start_goal_term") == lambda)
    );
    for r in &rows[..4] {
        assert!(
            r["tuning"].is_null() && num(r, "start_goal_term") == 1.0,
            "{r}"
        );
    }
}

/// The candidate with the lowest score, and the `selected` block's choice.
fn lowest_score(out: &Value) -> (Value, Value) {
    let sel = &out["selected"];
    let lowest = sel["candidates"]
        .as_array()
        .expect("candidates")
        .iter()
        .filter(|c| c["score"].is_f64())
        .min_by(|a, b| num(a, "score").total_cmp(&num(b, "score")))
        .unwrap()
        .clone();
    (lowest, sel.clone())
}

#[test]
fn learn_components_auto_and_method_auto_say_what_they_chose_and_why() {
    let dir = lasa("NShape");
    let out = json(&lfdctl(&[
        "learn",
        "--demos",
        &dir,
        "--method",
        "gmm",
        "--components",
        "auto",
        "--max-components",
        "4",
        "--json",
    ]));
    let (lowest, sel) = lowest_score(&out);
    assert_eq!(sel["candidates"].as_array().unwrap().len(), 4);
    assert_eq!(sel["components"], lowest["components"], "{sel}");
    assert_eq!(out["components"], lowest["components"]);
    assert_eq!(out["heldout_rms_m"], lowest["heldout_rms_m"]);
    // --method auto: LSM, then GMM and FGMM of 1..=3 components.
    let out = json(&lfdctl(&[
        "learn",
        "--demos",
        &dir,
        "--method",
        "auto",
        "--components",
        "auto",
        "--max-components",
        "3",
        "--json",
    ]));
    let (lowest, sel) = lowest_score(&out);
    assert_eq!(sel["candidates"].as_array().unwrap().len(), 7);
    assert_eq!(
        (&sel["method"], &sel["components"]),
        (&lowest["method"], &lowest["components"])
    );
    assert_eq!(out["method"], lowest["method"]);
    let text = lfdctl(&[
        "learn",
        "--demos",
        &dir,
        "--method",
        "gmm",
        "--components",
        "auto",
    ]);
    assert!(text.status.success(), "{}", stderr(&text));
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(stdout.contains("the lowest held-out score"), "{stdout}");
}

#[test]
fn learn_refuses_bad_component_counts_and_a_single_demonstration_has_no_heldout_error() {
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
    assert!(out["heldout_rms_m"].is_null(), "{out}");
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

/// A model learned by `lfdctl learn` from config/demos/pick-and-place-oriented, in `dir`.
fn oriented_model(dir: &std::path::Path) -> String {
    std::fs::create_dir_all(dir).unwrap();
    let model = dir.join("model.toml");
    let demos = format!(
        "{}/../config/demos/pick-and-place-oriented",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = json(&lfdctl(&[
        "learn",
        "--demos",
        &demos,
        "--out",
        model.to_str().unwrap(),
        "--json",
    ]));
    let rms = out["orientation_rms_rad"]
        .as_f64()
        .expect("orientation learned");
    println!(
        "learned from the oriented set: orientation RMS {rms:.4} rad, mse {}",
        out["mse"]
    );
    model.to_str().unwrap().to_owned()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

#[test]
fn rollout_reaches_a_new_pose_at_twice_tau_and_writes_csv_and_plot() {
    let dir = std::env::temp_dir().join(format!("lfd-rollout-goal-{}", std::process::id()));
    let model = oriented_model(&dir);
    let (csv, svg) = (dir.join("r.csv"), dir.join("r.svg"));
    let out = json(&lfdctl(&[
        "rollout",
        "--model",
        &model,
        "--goal",
        "0.76,0.2,0.14",
        "--goal-rpy",
        "-3.0,0.15,1.1",
        "--tau",
        "2",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--json",
    ]));
    println!("rollout to a new pose, tau 2 s: {out}");
    assert!(num(&out, "final_position_error_m") <= 1e-3);
    assert!(num(&out, "final_orientation_error_rad") <= 1e-3);
    assert!(out["min_obstacle_clearance_m"].is_null());
    assert_eq!(out["settled"], true);
    assert_eq!(num(&out, "tau_s"), 2.0);
    // τ_s = 2 s, not the demonstrated 4.3 s: it cannot settle before 1.5 τ_s.
    assert!(num(&out, "duration_s") >= 3.0);
    let n = out["samples"].as_u64().unwrap() as usize;
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,x,y,z,qw,qx,qy,qz");
    assert_eq!(lines.len(), n + 1);
    let last: Vec<f64> = lines[n].split(',').map(|c| c.parse().unwrap()).collect();
    assert_eq!(last.len(), 8);
    assert!((last[0] - num(&out, "duration_s")).abs() < 1e-9);
    for (v, g) in last[1..4].iter().zip([0.76, 0.2, 0.14]) {
        assert!((v - g).abs() < 1e-3, "{last:?}");
    }
    let qn: f64 = last[4..].iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!((qn - 1.0).abs() < 1e-5);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rollout_runs_at_the_demonstrated_duration_from_a_new_start() {
    let dir = std::env::temp_dir().join(format!("lfd-rollout-start-{}", std::process::id()));
    let model = oriented_model(&dir);
    let text = std::fs::read_to_string(&model).unwrap();
    let out = json(&lfdctl(&[
        "rollout",
        "--model",
        &model,
        "--start",
        "0.62,0.3,0.2",
        "--start-rpy",
        "3.0,0.1,0.4",
        "--json",
    ]));
    println!("rollout from a new start: {out}");
    // The oriented set's five demonstrations last 4.1–4.6 s: so does the motion.
    let tau = num(&out, "tau_s");
    assert!((4.1..4.6).contains(&tau), "{tau}");
    assert!(text.contains(&format!("duration_s = {tau}")), "{text}");
    assert_eq!(out["tau_s_from"], "the demonstrations' mean duration");
    assert_eq!(out["start_m"], serde_json::json!([0.62, 0.3, 0.2]));
    let q = nalgebra::UnitQuaternion::from_euler_angles(3.0, 0.1, 0.4);
    let w = out["start_wxyz"].as_array().unwrap();
    let got = nalgebra::Quaternion::new(
        w[0].as_f64().unwrap(),
        w[1].as_f64().unwrap(),
        w[2].as_f64().unwrap(),
        w[3].as_f64().unwrap(),
    );
    assert!(got.dot(q.quaternion()).abs() > 1.0 - 1e-12, "{got} vs {q}");
    assert_eq!(out["settled"], true);
    assert!(num(&out, "final_position_error_m") <= 1e-3);
    // A file without [timing] (format 3, which had no start-goal term nor [tuning] either) is
    // read and runs at 1 s, saying so.
    let mut skipping = false;
    let old: String = text
        .lines()
        .filter(|l| {
            if l.starts_with('[') {
                skipping = ["[timing]", "[tuning]", "[[tuning."]
                    .iter()
                    .any(|t| l.starts_with(t));
            }
            !skipping && !l.starts_with("start_goal_term = ")
        })
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .replace("format_version = 5", "format_version = 3");
    let old_path = dir.join("old.toml");
    std::fs::write(&old_path, old).unwrap();
    let o = lfdctl(&["rollout", "--model", old_path.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("τ_s defaults to 1 s"), "{}", stderr(&o));
    let out: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(num(&out, "tau_s"), 1.0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rollout_goes_around_a_5_cm_obstacle_on_the_path() {
    let dir = std::env::temp_dir().join(format!("lfd-rollout-obst-{}", std::process::id()));
    let model = oriented_model(&dir);
    let csv = dir.join("free.csv");
    let free = json(&lfdctl(&[
        "rollout",
        "--model",
        &model,
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]));
    let rows: Vec<[f64; 3]> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            [v[1], v[2], v[3]]
        })
        .collect();
    let dist = |a: &[f64; 3], b: &[f64; 3]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (start, goal) = (rows[0], *rows.last().unwrap());
    // The obstacle is centred on the free path where it is farthest from start and goal.
    let centre = *rows
        .iter()
        .max_by(|a, b| {
            let d = |p: &[f64; 3]| dist(p, &start).min(dist(p, &goal));
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let obstacle = format!("{},{},{},0.05", centre[0], centre[1], centre[2]);
    let out = json(&lfdctl(&[
        "rollout",
        "--model",
        &model,
        "--obstacle",
        &obstacle,
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]));
    println!("free: {free}\nwith obstacle {obstacle}: {out}");
    let clearance = num(&out, "min_obstacle_clearance_m");
    assert!(clearance >= 0.0, "{clearance}");
    let closest = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            dist(&[v[1], v[2], v[3]], &centre)
        })
        .fold(f64::INFINITY, f64::min);
    println!("closest sample {closest:.4} m from the centre (radius 0.05 m)");
    assert!(closest >= 0.05, "{closest}");
    assert!(num(&out, "final_position_error_m") <= 1e-3);
    assert!(num(&out, "final_orientation_error_rad") <= 1e-3);
    // A goal inside the obstacle is refused, naming the flags and the obstacle.
    let goal = format!("{},{},{}", centre[0], centre[1], centre[2] + 0.01);
    let o = lfdctl(&[
        "rollout",
        "--model",
        &model,
        "--obstacle",
        &obstacle,
        "--goal",
        &goal,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--goal / --obstacle") && stderr(&o).contains("unreachable"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rollout_refuses_bad_values_naming_the_flag() {
    let dir = std::env::temp_dir().join(format!("lfd-rollout-bad-{}", std::process::id()));
    let model = oriented_model(&dir);
    for (args, expected) in [
        (vec!["--goal", "1,2"], "--goal"),
        (vec!["--goal", "1,x,2"], "`x`"),
        (vec!["--tau", "-1"], "--tau"),
        (vec!["--goal-quat", "1,0.2,0,0"], "--goal-quat"),
        (
            vec!["--goal-quat", "1,0,0,0", "--goal-rpy", "0,0,0"],
            "cannot be used with",
        ),
        (vec!["--obstacle", "1,1,1,-0.1"], "--obstacle"),
        (vec!["--dt", "5"], "--dt"),
        (vec!["--start", "nan,0.2,0.1"], "--start"),
        (vec!["--start", "0.7,inf,0.1"], "`inf`"),
        (
            vec!["--start", "5,0.2,0.1"],
            "--start 5,0.2,0.1: outside the workspace",
        ),
        (
            vec!["--goal", "0.7,0.2,-4"],
            "--goal 0.7,0.2,-4: outside the workspace",
        ),
        (vec!["--start-quat", "1,0,0.3,0"], "--start-quat"),
        (
            vec!["--start-quat", "1,0,0,0", "--start-rpy", "0,0,0"],
            "cannot be used with",
        ),
    ] {
        let mut all = vec!["rollout", "--model", &model];
        all.extend(&args);
        let o = lfdctl(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
    }
    let o = lfdctl(&["rollout", "--model", "/nonexistent/model.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--model /nonexistent/model.toml"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
