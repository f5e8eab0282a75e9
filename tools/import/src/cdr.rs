//! A decoder for ROS 2 `geometry_msgs/msg/PoseStamped` in CDR (XCDR1, the encoding
//! `ros2 bag record` stores): a 4-byte encapsulation header selects little or big endian, and
//! every primitive is aligned to its size relative to the payload start (after the header).

use std::fmt;

/// `header.stamp` of a ROS 2 message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stamp {
    /// Whole seconds (`builtin_interfaces/Time.sec`).
    pub sec: i32,
    /// Nanoseconds within the second (`nanosec`).
    pub nanosec: u32,
}

impl Stamp {
    /// The stamp in seconds.
    pub fn seconds(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

/// A decoded `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseStamped {
    /// `header.stamp`.
    pub stamp: Stamp,
    /// `header.frame_id`.
    pub frame_id: String,
    /// `pose.position` x, y, z in metres.
    pub position_m: [f64; 3],
    /// `pose.orientation` as w, x, y, z (CDR stores x, y, z, w).
    pub orientation_wxyz: [f64; 4],
}

/// Why a CDR payload could not be decoded.
#[derive(Debug, Clone, PartialEq)]
pub enum CdrError {
    /// The payload ends before `field` (`needed` bytes at payload offset `offset`).
    Truncated {
        /// The field being read.
        field: &'static str,
        /// Offset from the payload start (after the 4-byte header).
        offset: usize,
        /// Bytes the field needs.
        needed: usize,
        /// Bytes left.
        available: usize,
    },
    /// The encapsulation identifier is not plain CDR (0x0000 big endian, 0x0001 little endian).
    Encapsulation([u8; 2]),
    /// `header.frame_id` is not a NUL-terminated UTF-8 string.
    FrameId(String),
}

impl fmt::Display for CdrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CdrError::Truncated {
                field,
                offset,
                needed,
                available,
            } => write!(
                f,
                "CDR payload ends in {field}: {needed} bytes needed at offset {offset}, \
                 {available} left"
            ),
            CdrError::Encapsulation(id) => write!(
                f,
                "encapsulation 0x{:02x}{:02x} is not plain CDR (0x0000 big endian or 0x0001 \
                 little endian, as ROS 2 writes)",
                id[0], id[1]
            ),
            CdrError::FrameId(m) => write!(f, "header.frame_id: {m}"),
        }
    }
}

impl std::error::Error for CdrError {}

/// Reads primitives from a CDR payload, aligned relative to its start.
struct Reader<'a> {
    payload: &'a [u8],
    offset: usize,
    little_endian: bool,
}

impl<'a> Reader<'a> {
    fn take(
        &mut self,
        field: &'static str,
        align: usize,
        len: usize,
    ) -> Result<&'a [u8], CdrError> {
        let start = self.offset.next_multiple_of(align);
        let available = self.payload.len().saturating_sub(start);
        if available < len {
            return Err(CdrError::Truncated {
                field,
                offset: start,
                needed: len,
                available,
            });
        }
        self.offset = start + len;
        Ok(&self.payload[start..start + len])
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, CdrError> {
        let b: [u8; 4] = self.take(field, 4, 4)?.try_into().expect("4 bytes");
        Ok(if self.little_endian {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn f64(&mut self, field: &'static str) -> Result<f64, CdrError> {
        let b: [u8; 8] = self.take(field, 8, 8)?.try_into().expect("8 bytes");
        Ok(if self.little_endian {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    /// A CDR string: u32 length including the terminating NUL, then the bytes.
    fn string(&mut self, field: &'static str) -> Result<String, CdrError> {
        let len = self.u32(field)? as usize;
        if len == 0 {
            return Err(CdrError::FrameId(
                "length 0: a CDR string counts its terminating NUL".into(),
            ));
        }
        let bytes = self.take(field, 1, len)?;
        let (text, nul) = bytes.split_at(len - 1);
        if nul != [0] {
            return Err(CdrError::FrameId(format!(
                "not NUL-terminated (last byte 0x{:02x})",
                nul[0]
            )));
        }
        String::from_utf8(text.to_vec()).map_err(|e| CdrError::FrameId(format!("not UTF-8: {e}")))
    }
}

/// Decodes one serialized `geometry_msgs/msg/PoseStamped` (encapsulation header included).
/// Bytes after the message (CDR pads to 4 or 8) are ignored.
pub fn decode_pose_stamped(message: &[u8]) -> Result<PoseStamped, CdrError> {
    if message.len() < 4 {
        return Err(CdrError::Truncated {
            field: "the encapsulation header",
            offset: 0,
            needed: 4,
            available: message.len(),
        });
    }
    let little_endian = match [message[0], message[1]] {
        [0x00, 0x00] => false,
        [0x00, 0x01] => true,
        id => return Err(CdrError::Encapsulation(id)),
    };
    let mut r = Reader {
        payload: &message[4..],
        offset: 0,
        little_endian,
    };
    // The sec field is an int32: the same four bytes as the u32 read.
    let sec = r.u32("header.stamp.sec")? as i32;
    let nanosec = r.u32("header.stamp.nanosec")?;
    let frame_id = r.string("header.frame_id")?;
    let position_m = [
        r.f64("pose.position.x")?,
        r.f64("pose.position.y")?,
        r.f64("pose.position.z")?,
    ];
    let [x, y, z, w] = [
        r.f64("pose.orientation.x")?,
        r.f64("pose.orientation.y")?,
        r.f64("pose.orientation.z")?,
        r.f64("pose.orientation.w")?,
    ];
    Ok(PoseStamped {
        stamp: Stamp { sec, nanosec },
        frame_id,
        position_m,
        orientation_wxyz: [w, x, y, z],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PoseStamped serialized by hand, byte by byte, as XCDR1 lays it out.
    fn encode(little_endian: bool, frame_id: &str, values: [f64; 7]) -> Vec<u8> {
        let mut out = vec![0x00, u8::from(little_endian), 0x00, 0x00];
        let u32b = |v: u32| {
            if little_endian {
                v.to_le_bytes()
            } else {
                v.to_be_bytes()
            }
        };
        out.extend(u32b(1_700_000_000));
        out.extend(u32b(250_000_000));
        out.extend(u32b(frame_id.len() as u32 + 1));
        out.extend(frame_id.as_bytes());
        out.push(0);
        while (out.len() - 4) % 8 != 0 {
            out.push(0);
        }
        for v in values {
            out.extend(if little_endian {
                v.to_le_bytes()
            } else {
                v.to_be_bytes()
            });
        }
        out
    }

    #[test]
    fn decodes_both_byte_orders_with_alignment_after_the_string() {
        // Frame ids of 0..=8 characters put the doubles after 0 to 7 padding bytes.
        for frame in [
            "", "a", "ab", "abc", "base", "world", "base_l", "panda_0", "odometry",
        ] {
            for le in [true, false] {
                let m = encode(le, frame, [0.1, -0.2, 0.3, 0.0, 0.0, 0.6, 0.8]);
                let p = decode_pose_stamped(&m).unwrap();
                assert_eq!(p.frame_id, frame);
                assert_eq!(
                    p.stamp,
                    Stamp {
                        sec: 1_700_000_000,
                        nanosec: 250_000_000
                    }
                );
                assert_eq!(p.position_m, [0.1, -0.2, 0.3]);
                assert_eq!(p.orientation_wxyz, [0.8, 0.0, 0.0, 0.6]);
            }
        }
    }

    #[test]
    fn refuses_truncation_other_encapsulations_and_bad_strings() {
        let m = encode(true, "base", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        for cut in [0, 3, 7, 12, 20, m.len() - 1] {
            let e = decode_pose_stamped(&m[..cut]).unwrap_err();
            assert!(matches!(e, CdrError::Truncated { .. }), "{cut}: {e}");
        }
        let e = decode_pose_stamped(&m[..m.len() - 1])
            .unwrap_err()
            .to_string();
        assert!(e.contains("pose.orientation.w"), "{e}");
        let mut pl = m.clone();
        pl[1] = 0x03;
        let e = decode_pose_stamped(&pl).unwrap_err().to_string();
        assert!(e.contains("0x0003"), "{e}");
        let mut no_nul = m.clone();
        no_nul[20] = b'!'; // the NUL after "base" (4 header + 8 stamp + 4 length + 4 bytes)
        assert!(matches!(
            decode_pose_stamped(&no_nul),
            Err(CdrError::FrameId(_))
        ));
        let mut huge = m.clone();
        huge[12..16].copy_from_slice(&1000u32.to_le_bytes());
        let e = decode_pose_stamped(&huge).unwrap_err().to_string();
        assert!(
            e.contains("header.frame_id") && e.contains("1000 bytes"),
            "{e}"
        );
        let mut zero = m;
        zero[12..16].copy_from_slice(&0u32.to_le_bytes());
        assert!(matches!(
            decode_pose_stamped(&zero),
            Err(CdrError::FrameId(_))
        ));
    }
}
