//! The daemon's status as JSON and as text: the one rendering `lfdctl status`/`stats` print,
//! locally and through a gateway (which publishes [`status_json`] and the remote `lfdctl`
//! prints it with [`status_text`], so both outputs are the same function's).

use lfd_ipc::{
    ArmMismatch, DaemonStatus, FaultReason, HISTOGRAM_NAMES, LatencySummary, SetpointRejectReason,
};
use serde_json::Value;

/// One latency summary of the status message as JSON (ns). Not lfd-rt's
/// `LatencySummary::to_json`: the wire summary carries no mean, and `lfdctl status --json`
/// keeps the keys it always had.
pub fn summary_json(s: &LatencySummary) -> Value {
    serde_json::json!({
        "count": s.count, "p50": s.p50_ns, "p90": s.p90_ns, "p99": s.p99_ns,
        "p999": s.p999_ns, "p9999": s.p9999_ns, "max": s.max_ns,
    })
}

/// An [`ArmMismatch`] code as its name (`none`, `joint-count`, `joint-names`, or `unknown`).
pub fn mismatch_str(code: u32) -> &'static str {
    ArmMismatch::try_from(code).map_or("unknown", |m| m.as_str())
}

/// The arm fields of a status: the daemon's joint count, how the last refused plant and
/// client differed from its arm, and how many of their messages it refused.
pub fn arm_json(s: &DaemonStatus) -> Value {
    serde_json::json!({
        "joint_count": s.joint_count,
        "plant_mismatch": mismatch_str(s.plant_mismatch),
        "client_mismatch": mismatch_str(s.client_mismatch),
        "plant_states_refused": s.plant_states_refused,
        "setpoints_refused_arm": s.setpoints_refused_arm,
    })
}

/// The whole status as `lfdctl status --json` prints it.
pub fn status_json(s: &DaemonStatus) -> Value {
    let state = s.state().map_or("unknown", |x| x.as_str());
    let fault = s
        .fault()
        .ok()
        .filter(|f| *f != FaultReason::None)
        .map(|f| f.as_str());
    let reject = s
        .last_setpoint_reject()
        .ok()
        .filter(|r| *r != SetpointRejectReason::None)
        .map(|r| r.as_str());
    let mut hist = serde_json::Map::new();
    for (name, h) in s.histograms() {
        hist.insert(name.to_owned(), summary_json(h));
    }
    let mut v = serde_json::json!({
        "state": state,
        "fault": fault,
        "ticks": s.ticks,
        "uptime_s": s.uptime_ns as f64 * 1e-9,
        "deadline_misses": s.deadline_misses,
        "overruns": s.overruns,
        "setpoints_received": s.setpoints_received,
        "setpoints_rejected": s.setpoints_rejected,
        "last_setpoint_reject": reject,
        "faults": s.faults,
        "histograms": hist,
    });
    merge(&mut v, arm_json(s));
    v
}

/// `lfdctl stats --json`: the timing part of a [`status_json`] value.
pub fn stats_json(status: &Value) -> Value {
    let keys = [
        "ticks",
        "deadline_misses",
        "overruns",
        "histograms",
        "joint_count",
        "plant_mismatch",
        "client_mismatch",
        "plant_states_refused",
        "setpoints_refused_arm",
    ];
    let mut out = serde_json::Map::new();
    for k in keys {
        out.insert(k.to_owned(), status[k].clone());
    }
    Value::Object(out)
}

/// Adds `extra`'s keys to the object `v`.
fn merge(v: &mut Value, extra: Value) {
    if let (Some(v), Value::Object(extra)) = (v.as_object_mut(), extra) {
        v.extend(extra);
    }
}

fn us(ns: &Value) -> String {
    format!("{:.1} µs", ns.as_f64().unwrap_or(f64::NAN) / 1000.0)
}

/// The text `lfdctl status` prints for a [`status_json`] value (histograms in
/// [`HISTOGRAM_NAMES`] order; a missing field prints as `?`).
pub fn status_text(v: &Value) -> String {
    let s = |k: &str| match &v[k] {
        Value::String(s) => s.clone(),
        Value::Null => "none".to_owned(),
        other => other.to_string(),
    };
    let n = |k: &str| v[k].as_u64().map_or("?".to_owned(), |n| n.to_string());
    let mut out = format!(
        "state {}  fault {}  ticks {}  uptime {:.1} s  deadline misses {}  overruns {}\n",
        s("state"),
        s("fault"),
        n("ticks"),
        v["uptime_s"].as_f64().unwrap_or(f64::NAN),
        n("deadline_misses"),
        n("overruns")
    );
    out += &format!(
        "setpoints received {}  rejected {}  faults {}\n",
        n("setpoints_received"),
        n("setpoints_rejected"),
        n("faults")
    );
    out += &format!(
        "arm {} joints  plant mismatch {} ({} states refused)  client mismatch {} ({} setpoints refused)\n",
        n("joint_count"),
        s("plant_mismatch"),
        n("plant_states_refused"),
        s("client_mismatch"),
        n("setpoints_refused_arm")
    );
    for name in HISTOGRAM_NAMES {
        let h = &v["histograms"][name];
        if h.is_null() {
            continue;
        }
        out += &format!(
            "  {name:<16} p50 {:>10}  p99 {:>10}  p99.9 {:>10}  max {:>10}  (n = {})\n",
            us(&h["p50"]),
            us(&h["p99"]),
            us(&h["p999"]),
            us(&h["max"]),
            h["count"].as_u64().unwrap_or(0)
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_json_names_the_arm_fields() {
        let s = DaemonStatus {
            joint_count: 6,
            plant_mismatch: ArmMismatch::JointCount.code(),
            client_mismatch: ArmMismatch::JointNames.code(),
            plant_states_refused: 12,
            setpoints_refused_arm: 3,
            ..DaemonStatus::default()
        };
        let v = status_json(&s);
        assert_eq!(v["joint_count"], 6);
        assert_eq!(v["plant_mismatch"], "joint-count");
        assert_eq!(v["client_mismatch"], "joint-names");
        assert_eq!(v["plant_states_refused"], 12);
        assert_eq!(v["setpoints_refused_arm"], 3);
        assert_eq!(v["state"], "waiting_for_plant");
        assert_eq!(mismatch_str(9), "unknown");
    }

    #[test]
    fn text_renders_every_line_from_the_json() {
        let s = DaemonStatus {
            joint_count: 7,
            ticks: 1234,
            deadline_misses: 2,
            ..DaemonStatus::default()
        };
        let t = status_text(&status_json(&s));
        assert!(
            t.starts_with("state waiting_for_plant  fault none  ticks 1234"),
            "{t}"
        );
        assert!(t.contains("deadline misses 2"), "{t}");
        assert!(t.contains("arm 7 joints"), "{t}");
        assert_eq!(t.lines().count(), 3 + HISTOGRAM_NAMES.len(), "{t}");
        let stats = stats_json(&status_json(&s));
        assert_eq!(stats["ticks"], 1234);
        assert!(stats.get("state").is_none());
    }
}
