//! Decoders for Foxglove's `foxglove.PoseInFrame`:
//! * in JSON (schema encoding `jsonschema`, message encoding `json`): `{"timestamp": {"sec",
//!   "nsec"}, "frame_id", "pose": {"position": {"x","y","z"}, "orientation": {"x","y","z","w"}}}`,
//!   every field required;
//! * in protobuf (schema and message encoding `protobuf`), by the field numbers of the Foxglove
//!   SDK's PoseInFrame.proto (timestamp 1 as google.protobuf.Timestamp, frame_id 2, pose 3;
//!   Pose: position 1, orientation 2; Vector3 x, y, z 1–3; Quaternion x, y, z, w 1–4), not by
//!   the schema in the file; absent fields are proto3 defaults (0, ""), unknown ones skipped.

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

/// Reads protobuf's wire format: varints, 64-bit and length-delimited fields.
struct Wire<'a> {
    bytes: &'a [u8],
    offset: usize,
}

/// A field's value as the wire carries it.
enum WireValue<'a> {
    Varint(u64),
    Fixed64([u8; 8]),
    Bytes(&'a [u8]),
    Fixed32,
}

impl<'a> Wire<'a> {
    fn varint(&mut self, what: &str) -> Result<u64, String> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let b = *self
                .bytes
                .get(self.offset)
                .ok_or_else(|| format!("{what}: message ends inside a varint"))?;
            self.offset += 1;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(format!("{what}: varint longer than 10 bytes"))
    }

    fn take(&mut self, what: &str, len: usize) -> Result<&'a [u8], String> {
        let end = self
            .offset
            .checked_add(len)
            .filter(|e| *e <= self.bytes.len())
            .ok_or_else(|| {
                format!(
                    "{what}: {len} bytes needed at offset {}, {} left",
                    self.offset,
                    self.bytes.len() - self.offset
                )
            })?;
        let b = &self.bytes[self.offset..end];
        self.offset = end;
        Ok(b)
    }

    /// The next field's number and value, `None` at the end.
    fn field(&mut self, what: &str) -> Result<Option<(u64, WireValue<'a>)>, String> {
        if self.offset == self.bytes.len() {
            return Ok(None);
        }
        let key = self.varint(what)?;
        let value = match key & 7 {
            0 => WireValue::Varint(self.varint(what)?),
            1 => WireValue::Fixed64(self.take(what, 8)?.try_into().expect("8 bytes")),
            2 => {
                let len =
                    usize::try_from(self.varint(what)?).map_err(|e| format!("{what}: {e}"))?;
                WireValue::Bytes(self.take(what, len)?)
            }
            5 => {
                self.take(what, 4)?;
                WireValue::Fixed32
            }
            t => {
                return Err(format!(
                    "{what}: field {} has wire type {t} (groups are not used)",
                    key >> 3
                ));
            }
        };
        Ok(Some((key >> 3, value)))
    }
}

/// Iterates the fields of one protobuf message, calling `f(number, value)` for each.
fn for_fields<'a>(
    bytes: &'a [u8],
    what: &str,
    mut f: impl FnMut(u64, WireValue<'a>) -> Result<(), String>,
) -> Result<(), String> {
    let mut w = Wire { bytes, offset: 0 };
    while let Some((number, value)) = w.field(what)? {
        f(number, value)?;
    }
    Ok(())
}

/// The doubles at field numbers 1..=N of a Vector3 or Quaternion message.
fn doubles<const N: usize>(bytes: &[u8], what: &str) -> Result<[f64; N], String> {
    let mut out = [0.0; N];
    for_fields(bytes, what, |n, v| {
        match (usize::try_from(n).ok().filter(|n| (1..=N).contains(n)), v) {
            (Some(n), WireValue::Fixed64(b)) => out[n - 1] = f64::from_le_bytes(b),
            (Some(n), _) => return Err(format!("{what}: field {n} is not a double")),
            (None, _) => {}
        }
        Ok(())
    })?;
    Ok(out)
}

fn sub_message<'a>(v: WireValue<'a>, what: &str) -> Result<&'a [u8], String> {
    match v {
        WireValue::Bytes(b) => Ok(b),
        _ => Err(format!("`{what}` is not a length-delimited message")),
    }
}

/// Decodes one protobuf `foxglove.PoseInFrame` message.
pub fn decode_pose_in_frame_protobuf(message: &[u8]) -> Result<PoseInFrame, String> {
    let (mut seconds, mut nanos) = (0i64, 0i64);
    let mut frame_id = String::new();
    let mut position_m = [0.0; 3];
    let mut xyzw = [0.0; 4];
    for_fields(message, "PoseInFrame", |n, v| {
        match n {
            1 => for_fields(sub_message(v, "timestamp")?, "timestamp", |n, v| {
                // int64 seconds and int32 nanos, two's complement in the varint.
                if let (1 | 2, WireValue::Varint(x)) = (n, &v) {
                    *if n == 1 { &mut seconds } else { &mut nanos } = *x as i64;
                }
                Ok(())
            })?,
            2 => {
                frame_id = String::from_utf8(sub_message(v, "frame_id")?.to_vec())
                    .map_err(|e| format!("`frame_id` is not UTF-8: {e}"))?;
            }
            3 => for_fields(sub_message(v, "pose")?, "pose", |n, v| {
                match n {
                    1 => {
                        position_m =
                            doubles::<3>(sub_message(v, "pose.position")?, "pose.position")?
                    }
                    2 => {
                        xyzw =
                            doubles::<4>(sub_message(v, "pose.orientation")?, "pose.orientation")?
                    }
                    _ => {}
                }
                Ok(())
            })?,
            _ => {}
        }
        Ok(())
    })?;
    Ok(PoseInFrame {
        timestamp_s: seconds as f64 + nanos as f64 * 1e-9,
        frame_id,
        position_m,
        orientation_wxyz: [xyzw[3], xyzw[0], xyzw[1], xyzw[2]],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_protobuf_by_the_sdk_field_numbers() {
        // Hand-encoded: timestamp {seconds: 10, nanos: 500000000}, frame_id "base",
        // pose {position {x: 0.1, y: 0.2, z: 0.3}, orientation {z: 0.6, w: 0.8}}, and an
        // unknown varint field 9 that must be skipped.
        let double = |field: u8, v: f64| {
            let mut b = vec![(field << 3) | 1];
            b.extend(v.to_le_bytes());
            b
        };
        let nested = |field: u8, body: Vec<u8>| {
            let mut b = vec![(field << 3) | 2, body.len() as u8];
            b.extend(body);
            b
        };
        let timestamp = vec![0x08, 10, 0x10, 0x80, 0xca, 0xb5, 0xee, 0x01];
        let position = [double(1, 0.1), double(2, 0.2), double(3, 0.3)].concat();
        let orientation = [double(3, 0.6), double(4, 0.8)].concat();
        let pose = [nested(1, position), nested(2, orientation)].concat();
        let message = [
            nested(1, timestamp),
            nested(2, b"base".to_vec()),
            vec![0x48, 0x07],
            nested(3, pose),
        ]
        .concat();
        let p = decode_pose_in_frame_protobuf(&message).unwrap();
        assert_eq!(p.timestamp_s, 10.5);
        assert_eq!(p.frame_id, "base");
        assert_eq!(p.position_m, [0.1, 0.2, 0.3]);
        assert_eq!(p.orientation_wxyz, [0.8, 0.0, 0.0, 0.6]);
        let e = decode_pose_in_frame_protobuf(&message[..message.len() - 3]).unwrap_err();
        assert!(e.contains("bytes needed"), "{e}");
    }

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
