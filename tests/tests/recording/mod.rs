//! Reading an lfd recording back: with the `mcap` crate (every schema and message decoded,
//! protobuf against the Foxglove types, JSON with serde_json) and with PyPI's `mcap` and
//! `mcap-protobuf-support` (tests/python/check_recording.py).

#![allow(dead_code, reason = "each test file uses the part it needs")]

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;
use std::process::Command;

use foxglove::messages::{FrameTransforms, JointStates, Log, PosesInFrame, SceneUpdate};
use prost::Message as _;

/// What a recording holds.
#[derive(Debug, Default)]
pub struct Recording {
    /// Messages per topic.
    pub per_topic: BTreeMap<String, u64>,
    /// `/joint_states`: (log time ns, positions).
    pub joint_states: Vec<(u64, Vec<f64>)>,
    /// `/lfd/loop`: log time ns → tick.
    pub tick_at: HashMap<u64, u64>,
    /// `/tf`: the child frames of each message.
    pub tf_children: Vec<BTreeSet<String>>,
    /// `/lfd/log` lines.
    pub log: Vec<String>,
    /// Every URDF link that is a joint's child (from the robot.urdf attachment).
    pub urdf_children: BTreeSet<String>,
}

/// The `child link="…"` names of `urdf`'s joints.
fn urdf_children(urdf: &str) -> BTreeSet<String> {
    urdf.split("<child")
        .skip(1)
        .filter_map(|s| {
            let s = &s[s.find("link=\"")? + 6..];
            Some(s[..s.find('"')?].to_owned())
        })
        .collect()
}

/// Checks that a protobuf schema is a FileDescriptorSet defining `name`.
fn check_protobuf_schema(name: &str, data: &[u8]) {
    let set = prost_types::FileDescriptorSet::decode(data)
        .unwrap_or_else(|e| panic!("schema {name}: not a FileDescriptorSet: {e}"));
    let defined = set.file.iter().any(|f| {
        f.message_type
            .iter()
            .any(|m| format!("{}.{}", f.package(), m.name()) == name)
    });
    assert!(
        defined,
        "schema {name} is not defined in its descriptor set"
    );
}

/// Decodes messages from `messages` (a linear pass: also a file cut short).
fn decode<'a>(
    rec: &mut Recording,
    messages: impl Iterator<Item = mcap::McapResult<mcap::Message<'a>>>,
    tolerate_truncation: bool,
) {
    let mut schemas_checked = BTreeSet::new();
    for m in messages {
        let m = match m {
            Ok(m) => m,
            Err(e) if tolerate_truncation => {
                eprintln!("linear read stopped at: {e}");
                break;
            }
            Err(e) => panic!("reading the recording: {e}"),
        };
        let topic = m.channel.topic.as_str();
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        if schemas_checked.insert(topic.to_owned()) {
            match schema.encoding.as_str() {
                "protobuf" => check_protobuf_schema(&schema.name, &schema.data),
                "jsonschema" => {
                    let _: serde_json::Value = serde_json::from_slice(&schema.data)
                        .unwrap_or_else(|e| panic!("{topic}: JSON schema: {e}"));
                }
                other => panic!("{topic}: unexpected schema encoding {other}"),
            }
        }
        *rec.per_topic.entry(topic.to_owned()).or_default() += 1;
        let data: &[u8] = &m.data;
        let bad = |e: &dyn std::fmt::Display| -> ! { panic!("{topic}: message: {e}") };
        match topic {
            "/joint_states" => {
                let js = JointStates::decode(data).unwrap_or_else(|e| bad(&e));
                let q = js.joints.iter().map(|j| j.position.unwrap()).collect();
                rec.joint_states.push((m.log_time, q));
            }
            "/joint_states/reference" | "/joint_states/setpoint" => {
                JointStates::decode(data).unwrap_or_else(|e| bad(&e));
            }
            "/tf" => {
                let tf = FrameTransforms::decode(data).unwrap_or_else(|e| bad(&e));
                rec.tf_children.push(
                    tf.transforms
                        .into_iter()
                        .map(|t| t.child_frame_id)
                        .collect(),
                );
            }
            "/arm/skeleton" | "/scene" => {
                SceneUpdate::decode(data).unwrap_or_else(|e| bad(&e));
            }
            "/end_frame/path" => {
                PosesInFrame::decode(data).unwrap_or_else(|e| bad(&e));
            }
            "/lfd/log" => {
                rec.log
                    .push(Log::decode(data).unwrap_or_else(|e| bad(&e)).message);
            }
            "/lfd/loop" | "/lfd/status" | "/robot_description" => {
                let v: serde_json::Value = serde_json::from_slice(data).unwrap_or_else(|e| bad(&e));
                if topic == "/lfd/loop" {
                    rec.tick_at.insert(m.log_time, v["tick"].as_u64().unwrap());
                }
                if topic == "/robot_description" {
                    rec.urdf_children = urdf_children(v["data"].as_str().unwrap());
                }
            }
            other => panic!("unexpected topic {other}"),
        }
    }
}

/// A finalized recording: summary and URDF attachment present, every message decoded.
pub fn read_finalized(path: &Path) -> Recording {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let summary = mcap::Summary::read(&bytes)
        .expect("summary readable")
        .expect("the file has a summary: finalized");
    let urdf = summary
        .attachment_indexes
        .iter()
        .find(|a| a.name == "robot.urdf")
        .expect("robot.urdf attachment");
    let urdf = mcap::read::attachment(&bytes, urdf).expect("attachment readable");
    let mut rec = Recording {
        urdf_children: urdf_children(std::str::from_utf8(&urdf.data).expect("UTF-8 URDF")),
        ..Recording::default()
    };
    let from_attachment = rec.urdf_children.clone();
    let stream = mcap::MessageStream::new(&bytes).expect("message stream");
    decode(&mut rec, stream, false);
    assert_eq!(
        rec.urdf_children, from_attachment,
        "/robot_description is the attached URDF"
    );
    for (id, ch) in &summary.channels {
        assert!(
            rec.per_topic.get(&ch.topic).copied().unwrap_or(0) > 0,
            "channel {id} ({}) has no message",
            ch.topic
        );
    }
    rec
}

/// A recording cut short (SIGKILL): read linearly up to where it ends.
pub fn read_truncated(path: &Path) -> Recording {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut rec = Recording::default();
    let stream = mcap::MessageStream::new(&bytes).expect("the file starts with an MCAP header");
    decode(&mut rec, stream, true);
    rec
}

/// The facts of the Done-when: joint states at ≥ 100 Hz whose positions equal
/// telemetry.csv's at the same tick, and every link's transform in every sample.
pub fn check_against_telemetry(rec: &Recording, telemetry: &lfd_stack::Telemetry) {
    let n = rec.joint_states.len();
    assert!(n >= 2, "{n} joint states");
    let span_s = (rec.joint_states[n - 1].0 - rec.joint_states[0].0) as f64 * 1e-9;
    let rate_hz = (n - 1) as f64 / span_s;
    assert!(rate_hz >= 100.0, "joint states at {rate_hz:.1} Hz");
    let tick_col = telemetry.column("tick").unwrap();
    let q_cols = telemetry.joint_columns("q").unwrap();
    let mut q_by_tick = HashMap::new();
    for row in telemetry.rows() {
        let q: Vec<f64> = q_cols.iter().map(|&c| row.f64(c).unwrap()).collect();
        q_by_tick.insert(row.u64(tick_col).unwrap(), q);
    }
    let mut compared = 0;
    for (t, q) in &rec.joint_states {
        let tick = rec.tick_at[t];
        let Some(expected) = q_by_tick.get(&tick) else {
            continue;
        };
        assert_eq!(q.len(), expected.len(), "tick {tick}");
        for (j, (a, b)) in q.iter().zip(expected).enumerate() {
            // telemetry.csv prints 9 decimals.
            assert!((a - b).abs() <= 6e-10, "tick {tick} joint {j}: {a} vs {b}");
        }
        compared += 1;
    }
    assert!(
        compared * 2 >= n,
        "only {compared} of {n} joint states in telemetry.csv"
    );
    check_transforms(rec);
    eprintln!(
        "recording: {n} joint states at {rate_hz:.1} Hz, {compared} compared with telemetry.csv, \
         {} links per transform message, topics {:?}",
        rec.urdf_children.len(),
        rec.per_topic
    );
}

/// One `/tf` message per joint state, each with every URDF link.
pub fn check_transforms(rec: &Recording) {
    assert!(!rec.urdf_children.is_empty(), "no URDF links known");
    let n = rec.joint_states.len();
    // A linear read of a cut file may end between the two messages of one sample.
    assert!(
        rec.tf_children.len().abs_diff(n) <= 1,
        "{} /tf messages for {n} joint states",
        rec.tf_children.len()
    );
    for (k, children) in rec.tf_children.iter().enumerate() {
        let missing: Vec<_> = rec.urdf_children.difference(children).collect();
        assert!(missing.is_empty(), "/tf message {k} lacks {missing:?}");
    }
}

/// Runs the independent Python reader; panics naming the install command if python3 or its
/// packages are missing.
pub fn check_with_python(mcap_path: &Path, telemetry_csv: &Path) {
    lfd_e2e::PYTHON_MCAP.require();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/check_recording.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(mcap_path)
        .arg(telemetry_csv)
        .output()
        .expect("running check_recording.py");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the Python reader refused {}:\n{stdout}\n{stderr}",
        mcap_path.display()
    );
    eprintln!("python reader: {}", stdout.trim());
}
