//! A decoder for Foxglove's `foxglove.PoseInFrame` in JSON (schema encoding `jsonschema`,
//! message encoding `json`): `{"timestamp": {"sec", "nsec"}, "frame_id", "pose": {"position":
//! {"x","y","z"}, "orientation": {"x","y","z","w"}}}`, every field required.

use serde_json::Value;

/// A decoded `foxglove.PoseInFrame`.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseInFrame {
    /// `timestamp` in seconds.
    pub timestamp_s: f64,
    /// `frame_id`.
    pub frame_id: String,
    /// `pose.position` in metres.
    pub position_m: [f64; 3],
    /// `pose.orientation` as w, x, y, z.
    pub orientation_wxyz: [f64; 4],
}

fn field<'a>(v: &'a Value, path: &str, key: &str) -> Result<&'a Value, String> {
    v.get(key)
        .ok_or_else(|| format!("`{path}{key}` is missing"))
}

fn number(v: &Value, path: &str, key: &str) -> Result<f64, String> {
    let f = field(v, path, key)?;
    f.as_f64()
        .ok_or_else(|| format!("`{path}{key}` is {f}, not a number"))
}

/// Decodes one JSON `foxglove.PoseInFrame` message.
pub fn decode_pose_in_frame(message: &[u8]) -> Result<PoseInFrame, String> {
    let v: Value = serde_json::from_slice(message).map_err(|e| format!("not JSON: {e}"))?;
    let ts = field(&v, "", "timestamp")?;
    let sec = number(ts, "timestamp.", "sec")?;
    let nsec = number(ts, "timestamp.", "nsec")?;
    let frame = field(&v, "", "frame_id")?;
    let frame_id = frame
        .as_str()
        .ok_or_else(|| format!("`frame_id` is {frame}, not a string"))?
        .to_string();
    let pose = field(&v, "", "pose")?;
    let p = field(pose, "pose.", "position")?;
    let o = field(pose, "pose.", "orientation")?;
    let pp = "pose.position.";
    let op = "pose.orientation.";
    Ok(PoseInFrame {
        timestamp_s: sec + nsec * 1e-9,
        frame_id,
        position_m: [
            number(p, pp, "x")?,
            number(p, pp, "y")?,
            number(p, pp, "z")?,
        ],
        orientation_wxyz: [
            number(o, op, "w")?,
            number(o, op, "x")?,
            number(o, op, "y")?,
            number(o, op, "z")?,
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_and_names_missing_or_wrong_fields() {
        let m = br#"{"timestamp":{"sec":10,"nsec":500000000},"frame_id":"base",
            "pose":{"position":{"x":0.1,"y":0.2,"z":0.3},
                    "orientation":{"x":0,"y":0,"z":0.6,"w":0.8}}}"#;
        let p = decode_pose_in_frame(m).unwrap();
        assert_eq!(p.timestamp_s, 10.5);
        assert_eq!(p.frame_id, "base");
        assert_eq!(p.position_m, [0.1, 0.2, 0.3]);
        assert_eq!(p.orientation_wxyz, [0.8, 0.0, 0.0, 0.6]);
        let no_w = String::from_utf8_lossy(m).replace(",\"w\":0.8", "");
        assert_eq!(
            decode_pose_in_frame(no_w.as_bytes()).unwrap_err(),
            "`pose.orientation.w` is missing"
        );
        let text = String::from_utf8_lossy(m).replace("0.2", "\"0.2\"");
        assert_eq!(
            decode_pose_in_frame(text.as_bytes()).unwrap_err(),
            "`pose.position.y` is \"0.2\", not a number"
        );
        assert!(
            decode_pose_in_frame(b"{")
                .unwrap_err()
                .starts_with("not JSON")
        );
    }
}
