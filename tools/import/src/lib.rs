//! Demonstrations imported from robot logs: a pose stream recorded in an MCAP file — ROS 2
//! `geometry_msgs/msg/PoseStamped` in CDR (as `ros2 bag record` writes it) or Foxglove's
//! `foxglove.PoseInFrame` in JSON or protobuf, in uncompressed, zstd or lz4 chunks — is cut at
//! pauses into [`Demo`]s of `t,x,y,z,qw,qx,qy,qz`, each starting at t = 0, which
//! `lfd_motion::demo` writes and reads as CSV.
//!
//! Nothing is repaired silently: a quaternion off unit norm, a time that does not increase, a
//! too short demonstration or an unknown schema is an error naming the file, topic, message
//! index and log time.

pub mod cdr;
pub mod foxglove;

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use lfd_motion::demo::{Demo, MIN_ROWS};
use lfd_motion::quaternion::{quaternion_from_wxyz, unwrap_signs};

/// The pose schemas this importer decodes: (schema name, schema encodings, message encoding).
pub const SUPPORTED: [(&str, &[&str], &str); 3] = [
    (
        "geometry_msgs/msg/PoseStamped",
        &["ros2msg", "ros2idl"],
        "cdr",
    ),
    ("foxglove.PoseInFrame", &["jsonschema"], "json"),
    ("foxglove.PoseInFrame", &["protobuf"], "protobuf"),
];

/// Everything that can go wrong importing demonstrations; each names the file and, where it
/// applies, the topic, message index (0-based, in file order on the topic) and log time.
#[derive(Debug, Clone, PartialEq)]
pub enum ImportError {
    /// The file could not be read.
    Io {
        /// The file.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The file's chunks are compressed with a compression MCAP does not define (only zstd and
    /// lz4 are read).
    Compression {
        /// The file.
        file: String,
        /// The compression's name as the chunk gives it, e.g. `lzma`.
        compression: String,
    },
    /// The file is not a complete MCAP file (truncated or corrupt).
    Mcap {
        /// The file.
        file: String,
        /// The MCAP reader's message.
        message: String,
    },
    /// The topic is not in the file.
    MissingTopic {
        /// The file.
        file: String,
        /// The requested topic.
        topic: String,
        /// The topics that carry messages.
        available: Vec<String>,
    },
    /// The topic's schema or encoding is not one of [`SUPPORTED`].
    UnsupportedSchema {
        /// The file.
        file: String,
        /// The topic.
        topic: String,
        /// The schema name (empty when the channel has no schema).
        schema_name: String,
        /// The schema encoding.
        schema_encoding: String,
        /// The channel's message encoding.
        message_encoding: String,
    },
    /// A message could not be decoded, or holds a value that cannot be a pose sample.
    Message {
        /// The file.
        file: String,
        /// The topic.
        topic: String,
        /// 0-based index among the topic's messages.
        index: usize,
        /// The message's log time, ns.
        log_time_ns: u64,
        /// What is wrong.
        message: String,
    },
    /// No message is left after the frame filter.
    NoMessages {
        /// The file.
        file: String,
        /// The topic.
        topic: String,
        /// The requested frame.
        frame: String,
        /// The frame ids seen on the topic.
        frames_seen: Vec<String>,
    },
    /// A demonstration has fewer than [`MIN_ROWS`] samples.
    TooShort {
        /// The file.
        file: String,
        /// The topic.
        topic: String,
        /// 1-based number of the demonstration.
        demo: usize,
        /// Index of its first message.
        first_index: usize,
        /// Its samples.
        samples: usize,
    },
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ImportError::Io { file, message } => write!(f, "{file}: {message}"),
            ImportError::Compression { file, compression } => write!(
                f,
                "{file}: its chunks are compressed with `{compression}`, which lfdctl does not \
                 read (it reads uncompressed, `zstd` and `lz4` chunks, the compressions MCAP \
                 defines): rewrite the file with one of those first (`mcap compress` or \
                 `mcap decompress` of the mcap command-line tool)"
            ),
            ImportError::Mcap { file, message } => write!(
                f,
                "{file}: not a complete MCAP file (truncated or corrupt?): {message}"
            ),
            ImportError::MissingTopic {
                file,
                topic,
                available,
            } => write!(
                f,
                "{file}: no topic `{topic}`; the file's topics: {}",
                if available.is_empty() {
                    "none (no messages)".to_string()
                } else {
                    available.join(", ")
                }
            ),
            ImportError::UnsupportedSchema {
                file,
                topic,
                schema_name,
                schema_encoding,
                message_encoding,
            } => {
                let supported: Vec<String> = SUPPORTED
                    .iter()
                    .map(|(n, se, me)| format!("{n} ({} schema, {me} messages)", se.join("/")))
                    .collect();
                write!(
                    f,
                    "{file}: topic `{topic}` has schema `{schema_name}` (encoding `{schema_encoding}`) \
                     with `{message_encoding}` messages; supported: {}",
                    supported.join(", ")
                )
            }
            ImportError::Message {
                file,
                topic,
                index,
                log_time_ns,
                message,
            } => write!(
                f,
                "{file}: topic `{topic}`, message {index} (log time {log_time_ns} ns): {message}"
            ),
            ImportError::NoMessages {
                file,
                topic,
                frame,
                frames_seen,
            } => write!(
                f,
                "{file}: topic `{topic}` has no message in frame `{frame}`; its frames: {}",
                frames_seen.join(", ")
            ),
            ImportError::TooShort {
                file,
                topic,
                demo,
                first_index,
                samples,
            } => write!(
                f,
                "{file}: topic `{topic}`: demonstration {demo} (from message {first_index}) has \
                 {samples} samples; at least {MIN_ROWS} are needed (a stray pose between pauses? \
                 try --split-gap-s or --per-file)"
            ),
        }
    }
}

impl std::error::Error for ImportError {}

/// One channel of an MCAP file as `--list` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// Topic name.
    pub topic: String,
    /// Schema name (empty without a schema).
    pub schema_name: String,
    /// Schema encoding, e.g. `ros2msg`.
    pub schema_encoding: String,
    /// Message encoding, e.g. `cdr`.
    pub message_encoding: String,
    /// Messages on the channel.
    pub message_count: u64,
}

/// Where the sample times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeSource {
    /// The message's own stamp (`header.stamp`, `timestamp`): when the pose was measured.
    Header,
    /// The MCAP log time: when the recorder received it.
    Log,
}

/// How the stream is cut into demonstrations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Split {
    /// A new demonstration wherever consecutive samples are this many seconds apart or more.
    Gap {
        /// The smallest pause that separates two demonstrations, s.
        gap_s: f64,
    },
    /// The whole stream is one demonstration.
    PerFile,
}

/// What to import.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// The pose topic.
    pub topic: String,
    /// Keep only messages whose frame id is this.
    pub frame: Option<String>,
    /// How to cut the stream.
    pub split: Split,
    /// Where the sample times come from.
    pub time: TimeSource,
}

fn read_file(path: &Path) -> Result<(String, Vec<u8>), ImportError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ImportError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    Ok((file, bytes))
}

fn messages<'a>(
    file: &'a str,
    bytes: &'a [u8],
) -> Result<impl Iterator<Item = Result<mcap::Message<'static>, ImportError>> + 'a, ImportError> {
    let mcap_err = |e: mcap::McapError| match e {
        mcap::McapError::UnsupportedCompression(compression) => ImportError::Compression {
            file: file.to_string(),
            compression,
        },
        e => ImportError::Mcap {
            file: file.to_string(),
            message: e.to_string(),
        },
    };
    let stream = mcap::MessageStream::new(bytes).map_err(mcap_err)?;
    Ok(stream.map(move |m| m.map_err(mcap_err)))
}

fn channel_info(c: &mcap::Channel) -> ChannelInfo {
    ChannelInfo {
        topic: c.topic.clone(),
        schema_name: c.schema.as_ref().map_or(String::new(), |s| s.name.clone()),
        schema_encoding: c
            .schema
            .as_ref()
            .map_or(String::new(), |s| s.encoding.clone()),
        message_encoding: c.message_encoding.clone(),
        message_count: 0,
    }
}

/// The file's channels that carry messages, in channel-id order, with their message counts
/// (read through the whole file, so a truncated file is an error here too).
pub fn list_channels(path: &Path) -> Result<Vec<ChannelInfo>, ImportError> {
    let (file, bytes) = read_file(path)?;
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    for m in messages(&file, &bytes)? {
        let m = m?;
        channels
            .entry(m.channel.id)
            .or_insert_with(|| channel_info(&m.channel))
            .message_count += 1;
    }
    Ok(channels.into_values().collect())
}

/// The decoders of [`SUPPORTED`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Decoder {
    Ros2PoseStamped,
    FoxgloveJson,
    FoxgloveProtobuf,
}

fn decoder(info: &ChannelInfo) -> Option<Decoder> {
    let pos = SUPPORTED.iter().position(|(name, schema_enc, msg_enc)| {
        info.schema_name == *name
            && schema_enc.contains(&info.schema_encoding.as_str())
            && info.message_encoding == *msg_enc
    })?;
    Some(
        [
            Decoder::Ros2PoseStamped,
            Decoder::FoxgloveJson,
            Decoder::FoxgloveProtobuf,
        ][pos],
    )
}

/// One decoded pose message.
struct Sample {
    index: usize,
    log_time_ns: u64,
    time_s: f64,
    frame_id: String,
    position_m: [f64; 3],
    orientation_wxyz: [f64; 4],
}

/// Imports the demonstrations on `options.topic` of the MCAP file at `path`, each named
/// `<file>#<topic>/<n>` and starting at t = 0, orientations sign-unwrapped.
pub fn import_demos(path: &Path, options: &ImportOptions) -> Result<Vec<Demo>, ImportError> {
    let (file, bytes) = read_file(path)?;
    let topic = options.topic.as_str();
    let mut topics: Vec<String> = Vec::new();
    let mut frames_seen: Vec<String> = Vec::new();
    let mut samples: Vec<Sample> = Vec::new();
    let mut index = 0;
    for m in messages(&file, &bytes)? {
        let m = m?;
        if m.channel.topic != topic {
            if !topics.contains(&m.channel.topic) {
                topics.push(m.channel.topic.clone());
            }
            continue;
        }
        let info = channel_info(&m.channel);
        let Some(kind) = decoder(&info) else {
            return Err(ImportError::UnsupportedSchema {
                file: file.clone(),
                topic: topic.to_string(),
                schema_name: info.schema_name,
                schema_encoding: info.schema_encoding,
                message_encoding: info.message_encoding,
            });
        };
        let bad = |message: String| ImportError::Message {
            file: file.clone(),
            topic: topic.to_string(),
            index,
            log_time_ns: m.log_time,
            message,
        };
        let (stamp_s, frame_id, position_m, orientation_wxyz) = match kind {
            Decoder::Ros2PoseStamped => {
                let p = cdr::decode_pose_stamped(&m.data).map_err(|e| bad(e.to_string()))?;
                (
                    p.stamp.seconds(),
                    p.frame_id,
                    p.position_m,
                    p.orientation_wxyz,
                )
            }
            Decoder::FoxgloveJson | Decoder::FoxgloveProtobuf => {
                let p = if kind == Decoder::FoxgloveJson {
                    foxglove::decode_pose_in_frame(&m.data)
                } else {
                    foxglove::decode_pose_in_frame_protobuf(&m.data)
                }
                .map_err(bad)?;
                (p.timestamp_s, p.frame_id, p.position_m, p.orientation_wxyz)
            }
        };
        if !frames_seen.contains(&frame_id) {
            frames_seen.push(frame_id.clone());
        }
        if options.frame.as_ref().is_none_or(|f| *f == frame_id) {
            if let Some(k) = position_m.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "position {} is {}: values must be finite",
                    ["x", "y", "z"][k],
                    position_m[k]
                )));
            }
            samples.push(Sample {
                index,
                log_time_ns: m.log_time,
                time_s: match options.time {
                    TimeSource::Header => stamp_s,
                    TimeSource::Log => m.log_time as f64 * 1e-9,
                },
                frame_id,
                position_m,
                orientation_wxyz,
            });
        }
        index += 1;
    }
    if index == 0 {
        return Err(ImportError::MissingTopic {
            file,
            topic: topic.to_string(),
            available: topics,
        });
    }
    if samples.is_empty() {
        return Err(ImportError::NoMessages {
            file,
            topic: topic.to_string(),
            frame: options.frame.clone().unwrap_or_default(),
            frames_seen,
        });
    }
    split_demos(&file, topic, &samples, options)
}

fn split_demos(
    file: &str,
    topic: &str,
    samples: &[Sample],
    options: &ImportOptions,
) -> Result<Vec<Demo>, ImportError> {
    let bad = |s: &Sample, message: String| ImportError::Message {
        file: file.to_string(),
        topic: topic.to_string(),
        index: s.index,
        log_time_ns: s.log_time_ns,
        message,
    };
    let time_name = match options.time {
        TimeSource::Header => "the message stamp",
        TimeSource::Log => "the log time",
    };
    let mut groups: Vec<&[Sample]> = Vec::new();
    let mut start = 0;
    for k in 1..samples.len() {
        let dt_s = samples[k].time_s - samples[k - 1].time_s;
        if dt_s.is_nan() || dt_s <= 0.0 {
            let (now, prev) = (&samples[k], &samples[k - 1]);
            let hint = if now.frame_id != prev.frame_id && options.frame.is_none() {
                " (poses in two frames on one topic: choose one with --frame)"
            } else {
                ""
            };
            return Err(bad(
                now,
                format!(
                    "{time_name} {:.9} s in frame `{}` does not increase (message {} in frame \
                     `{}` has {:.9} s){hint}",
                    now.time_s, now.frame_id, prev.index, prev.frame_id, prev.time_s
                ),
            ));
        }
        if let Split::Gap { gap_s } = options.split
            && dt_s >= gap_s
        {
            groups.push(&samples[start..k]);
            start = k;
        }
    }
    groups.push(&samples[start..]);
    let mut demos = Vec::with_capacity(groups.len());
    for (n, group) in groups.iter().enumerate() {
        if group.len() < MIN_ROWS {
            return Err(ImportError::TooShort {
                file: file.to_string(),
                topic: topic.to_string(),
                demo: n + 1,
                first_index: group[0].index,
                samples: group.len(),
            });
        }
        let t0_s = group[0].time_s;
        let mut orientations = Vec::with_capacity(group.len());
        for s in group.iter() {
            let q = quaternion_from_wxyz(s.orientation_wxyz)
                .map_err(|e| bad(s, format!("orientation (w, x, y, z): {e}")))?;
            orientations.push(q);
        }
        unwrap_signs(&mut orientations);
        demos.push(Demo {
            source: format!("{file}#{topic}/{}", n + 1),
            axes: vec!["x".into(), "y".into(), "z".into()],
            t_s: group.iter().map(|s| s.time_s - t0_s).collect(),
            positions: (0..3)
                .map(|a| group.iter().map(|s| s.position_m[a]).collect())
                .collect(),
            orientations: Some(orientations),
        });
    }
    Ok(demos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(index: usize, time_s: f64, wxyz: [f64; 4]) -> Sample {
        Sample {
            index,
            log_time_ns: 1_000 + index as u64,
            time_s,
            frame_id: "base".into(),
            position_m: [index as f64, 0.0, 0.0],
            orientation_wxyz: wxyz,
        }
    }

    fn options(split: Split) -> ImportOptions {
        ImportOptions {
            topic: "/pose".into(),
            frame: None,
            split,
            time: TimeSource::Header,
        }
    }

    const ID: [f64; 4] = [1.0, 0.0, 0.0, 0.0];

    #[test]
    fn splits_at_gaps_restarts_time_and_unwraps_signs() {
        let flipped = [-1.0, 0.0, 0.0, 0.0];
        let samples: Vec<Sample> = [0.0, 0.1, 0.2, 5.0, 5.1, 5.2, 5.3]
            .iter()
            .enumerate()
            .map(|(k, t)| sample(k, 100.0 + t, if k == 5 { flipped } else { ID }))
            .collect();
        let demos = split_demos(
            "f.mcap",
            "/pose",
            &samples,
            &options(Split::Gap { gap_s: 1.0 }),
        )
        .unwrap();
        assert_eq!(demos.len(), 2);
        assert_eq!(demos[0].source, "f.mcap#/pose/1");
        assert_eq!(demos[1].t_s.len(), 4);
        assert!((demos[1].t_s[3] - 0.3).abs() < 1e-9 && demos[1].t_s[0] == 0.0);
        assert_eq!(demos[1].positions[0], vec![3.0, 4.0, 5.0, 6.0]);
        assert!(
            demos[1]
                .orientations
                .as_ref()
                .unwrap()
                .iter()
                .all(|q| q.w > 0.0)
        );
        let whole = split_demos("f.mcap", "/pose", &samples, &options(Split::PerFile)).unwrap();
        assert_eq!(whole.len(), 1);
        assert!((whole[0].duration_s() - 5.3).abs() < 1e-9);
    }

    #[test]
    fn bad_samples_name_the_message() {
        let mut samples: Vec<Sample> = (0..4).map(|k| sample(k, k as f64 * 0.1, ID)).collect();
        samples[2].orientation_wxyz = [1.0, 0.1, 0.0, 0.0];
        let e = split_demos("f.mcap", "/pose", &samples, &options(Split::PerFile))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("f.mcap: topic `/pose`, message 2 (log time 1002 ns): orientation"),
            "{e}"
        );
        samples[2].orientation_wxyz = [f64::NAN, 0.0, 0.0, 0.0];
        let e = split_demos("f.mcap", "/pose", &samples, &options(Split::PerFile)).unwrap_err();
        assert!(matches!(e, ImportError::Message { index: 2, .. }), "{e}");
        samples[2].orientation_wxyz = ID;
        samples[3].time_s = samples[2].time_s;
        let e = split_demos("f.mcap", "/pose", &samples, &options(Split::PerFile))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("message 3") && e.contains("does not increase"),
            "{e}"
        );
        samples[3].time_s = 10.0;
        let e = split_demos(
            "f.mcap",
            "/pose",
            &samples,
            &options(Split::Gap { gap_s: 1.0 }),
        )
        .unwrap_err();
        assert_eq!(
            e,
            ImportError::TooShort {
                file: "f.mcap".into(),
                topic: "/pose".into(),
                demo: 2,
                first_index: 3,
                samples: 1
            }
        );
    }
}
