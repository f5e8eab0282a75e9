//! The Foxglove layout written beside a recording: the 3D panel (URDF from
//! `/robot_description`, link frames from `/tf`, skeleton, path, goals and obstacles), plots
//! of joint tracking, e1, torque, CMAC compensation and weight norms, loop timing, and the log.

use serde_json::{Value, json};

fn plot(title: &str, paths: Vec<String>) -> Value {
    json!({
        "title": title,
        "paths": paths.into_iter().map(|p| json!({"value": p, "enabled": true})).collect::<Vec<_>>(),
        "showLegend": true,
        "xAxisVal": "timestamp",
    })
}

/// The layout for an arm of `joints` joints whose root frame is `root_frame`.
pub fn layout(joints: usize, root_frame: &str) -> Value {
    let per_joint = |field: &str| -> Vec<String> {
        (0..joints)
            .map(|j| format!("/lfd/loop.{field}[{j}]"))
            .collect()
    };
    let tracking: Vec<String> = (0..joints)
        .flat_map(|j| {
            [
                format!("/joint_states.joints[{j}].position"),
                format!("/joint_states/reference.joints[{j}].position"),
            ]
        })
        .collect();
    json!({
        "configById": {
            "3D!arm": {
                "followTf": root_frame,
                "scene": {},
                "transforms": {},
                "topics": {
                    "/arm/skeleton": {"visible": true},
                    "/end_frame/path": {"visible": true},
                    "/scene": {"visible": true},
                },
                "layers": {
                    "urdf": {
                        "layerId": "foxglove.Urdf",
                        "label": "URDF",
                        "sourceType": "topic",
                        "topic": "/robot_description",
                        "visible": true,
                    },
                    "grid": {"layerId": "foxglove.Grid", "visible": true},
                },
            },
            "Plot!tracking": plot("q and q_d (rad)", tracking),
            "Plot!e1": plot("e1 (rad)", per_joint("e1_rad")),
            "Plot!tau": plot("torque (N·m)", per_joint("tau_nm")),
            "Plot!cmac": plot("CMAC compensation (N·m)", per_joint("compensation_nm")),
            "Plot!weights": plot("CMAC weight norms", per_joint("weight_norms")),
            "Plot!timing": plot("loop timing (µs)", vec![
                "/lfd/loop.wake_error_us".into(),
                "/lfd/loop.compute_us".into(),
                "/lfd/loop.plant_rtt_us".into(),
            ]),
            "RosOut!log": {"searchTerms": [], "minLogLevel": 1},
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row",
            "first": "3D!arm",
            "second": {
                "direction": "column",
                "first": {
                    "direction": "row",
                    "first": "Plot!tracking",
                    "second": "Plot!e1",
                },
                "second": {
                    "direction": "column",
                    "first": {
                        "direction": "row",
                        "first": "Plot!tau",
                        "second": "Plot!cmac",
                    },
                    "second": {
                        "direction": "row",
                        "first": {"direction": "row", "first": "Plot!weights", "second": "Plot!timing"},
                        "second": "RosOut!log",
                    },
                },
            },
            "splitPercentage": 45,
        },
    })
}
