#!/usr/bin/env python3
"""Writes MCAP files of tracked end-frame poses with PyPI's `mcap`, `mcap-ros2-support`,
`mcap-protobuf-support` and `foxglove-schemas-protobuf` (independent of lfd's code), for the
import test of `lfdctl demos import`.

Three pick-and-place demonstrations (minimum-jerk carry with a lift, gripper down with a wrist
turn of 60 degrees about the vertical) at 100 Hz, separated by 2 s pauses without messages, on
/tracker/pose in frame `base`; every pose is also published in frame `camera` at the same stamp
(so only --frame base gives increasing times), and a few messages go to /diagnostics_pose.
The second demonstration prints its quaternions with the other sign from its middle on, as
trackers do. Log times are the stamps plus 2 ms (the recorder receives later).

usage: write_pose_mcap.py OUT.mcap MODE [DEMOS.json]
  MODE ros2          geometry_msgs/msg/PoseStamped in CDR, uncompressed chunks
  MODE ros2-zstd     the same in zstd-compressed chunks (the MCAP writers' default, ros2 bag's too)
  MODE ros2-lz4      the same in lz4-compressed chunks
  MODE foxglove-json foxglove.PoseInFrame in JSON
  MODE foxglove-protobuf foxglove.PoseInFrame in protobuf (the Foxglove SDK's compiled schema)
  MODE ros1          a ROS 1 geometry_msgs/PoseStamped channel (an encoding lfd does not import)
DEMOS.json, if given, receives the poses written in frame `base` (t from 0 per demonstration).
"""

import json
import math
import sys

from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

POSE_STAMPED_MSGDEF = """std_msgs/Header header
geometry_msgs/Pose pose
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Pose
Point position
Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
"""

START_S = 1_700_000_000.0
RATE_HZ = 100.0
PAUSE_S = 2.0
LOG_DELAY_NS = 2_000_000


def minimum_jerk(u):
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def demonstrations():
    """(duration, start, goal, lift) of each demonstration: similar, not identical."""
    return [
        (2.0, (0.60, 0.30, 0.20), (0.70, -0.10, 0.10), 0.10),
        (2.3, (0.61, 0.31, 0.21), (0.71, -0.09, 0.11), 0.12),
        (1.8, (0.59, 0.29, 0.19), (0.69, -0.11, 0.09), 0.09),
    ]


def poses():
    """Yields (demo number, stamp in s, t in the demonstration, position, quaternion w,x,y,z)."""
    t0 = START_S
    for n, (duration, start, goal, lift) in enumerate(demonstrations()):
        count = int(round(duration * RATE_HZ)) + 1
        for k in range(count):
            t = k / RATE_HZ
            u = minimum_jerk(t / duration)
            p = [a + (b - a) * u for a, b in zip(start, goal)]
            p[2] += lift * math.sin(math.pi * u)
            yaw = math.radians(60.0) * u
            # Gripper down (half turn about x), then the wrist turn about the vertical.
            q = [0.0, math.cos(yaw / 2), math.sin(yaw / 2), 0.0]
            if n == 1 and k > count // 2:
                q = [-c for c in q]
            yield n, t0 + t, t, p, q
        t0 += duration + PAUSE_S


def stamp(t_s):
    sec = int(math.floor(t_s))
    return sec, int(round((t_s - sec) * 1e9))


def write_ros2(path, compression):
    from mcap_ros2.writer import Writer

    with open(path, "wb") as f:
        # 16 KiB chunks: a demonstration spans several, so each decoder meets chunk boundaries.
        writer = Writer(f, chunk_size=16 << 10, compression=compression)
        schema = writer.register_msgdef("geometry_msgs/msg/PoseStamped", POSE_STAMPED_MSGDEF)
        for i, (_, t, _, p, q) in enumerate(poses()):
            sec, nanosec = stamp(t)
            for frame in ("base", "camera"):
                msg = {
                    "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": frame},
                    "pose": {
                        "position": {"x": p[0], "y": p[1], "z": p[2]},
                        "orientation": {"w": q[0], "x": q[1], "y": q[2], "z": q[3]},
                    },
                }
                log_ns = sec * 1_000_000_000 + nanosec + LOG_DELAY_NS
                writer.write_message("/tracker/pose", schema, msg, log_time=log_ns, publish_time=log_ns)
            if i % 50 == 0:
                writer.write_message(
                    "/diagnostics_pose", schema, msg, log_time=log_ns, publish_time=log_ns
                )
        writer.finish()


def write_raw(path, schema_name, schema_encoding, schema_data, message_encoding, encode):
    with open(path, "wb") as f:
        writer = McapWriter(f, compression=CompressionType.NONE)
        writer.start(profile="", library="write_pose_mcap.py")
        schema_id = writer.register_schema(schema_name, schema_encoding, schema_data)
        channel = writer.register_channel("/tracker/pose", message_encoding, schema_id)
        for _, t, _, p, q in poses():
            sec, nanosec = stamp(t)
            for frame in ("base", "camera"):
                log_ns = sec * 1_000_000_000 + nanosec + LOG_DELAY_NS
                writer.add_message(channel, log_ns, encode(sec, nanosec, frame, p, q), log_ns)
        writer.finish()


def foxglove_json(sec, nanosec, frame, p, q):
    return json.dumps(
        {
            "timestamp": {"sec": sec, "nsec": nanosec},
            "frame_id": frame,
            "pose": {
                "position": {"x": p[0], "y": p[1], "z": p[2]},
                "orientation": {"x": q[1], "y": q[2], "z": q[3], "w": q[0]},
            },
        }
    ).encode()


def write_foxglove_protobuf(path):
    from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
    from mcap_protobuf.writer import Writer

    with open(path, "wb") as f:
        writer = Writer(f, compression=CompressionType.NONE)
        for _, t, _, p, q in poses():
            sec, nanosec = stamp(t)
            for frame in ("base", "camera"):
                msg = PoseInFrame()
                msg.timestamp.seconds = sec
                msg.timestamp.nanos = nanosec
                msg.frame_id = frame
                msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = p
                o = msg.pose.orientation
                o.w, o.x, o.y, o.z = q
                log_ns = sec * 1_000_000_000 + nanosec + LOG_DELAY_NS
                writer.write_message("/tracker/pose", msg, log_time=log_ns, publish_time=log_ns)
        writer.finish()


ROS1_MSGDEF = b"Header header\ngeometry_msgs/Pose pose\n"


def ros1(sec, nanosec, frame, p, q):
    """ROS 1 serialization: seq, stamp, frame_id with a 4-byte length and no NUL, 7 doubles."""
    import struct

    name = frame.encode()
    return (
        struct.pack("<III", 0, sec, nanosec)
        + struct.pack("<I", len(name))
        + name
        + struct.pack("<7d", *p, q[1], q[2], q[3], q[0])
    )


# foxglove.PoseInFrame's JSON schema (the Foxglove SDK's schemas/jsonschema/PoseInFrame.json,
# trimmed to the fields' types).
FOXGLOVE_SCHEMA = json.dumps(
    {
        "title": "foxglove.PoseInFrame",
        "type": "object",
        "properties": {
            "timestamp": {
                "type": "object",
                "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
            },
            "frame_id": {"type": "string"},
            "pose": {"type": "object"},
        },
    }
).encode()


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    path, mode = sys.argv[1], sys.argv[2]
    if mode == "ros2":
        write_ros2(path, CompressionType.NONE)
    elif mode == "ros2-zstd":
        write_ros2(path, CompressionType.ZSTD)
    elif mode == "ros2-lz4":
        write_ros2(path, CompressionType.LZ4)
    elif mode == "foxglove-json":
        write_raw(path, "foxglove.PoseInFrame", "jsonschema", FOXGLOVE_SCHEMA, "json", foxglove_json)
    elif mode == "foxglove-protobuf":
        write_foxglove_protobuf(path)
    elif mode == "ros1":
        write_raw(path, "geometry_msgs/PoseStamped", "ros1msg", ROS1_MSGDEF, "ros1", ros1)
    else:
        sys.exit(f"unknown MODE {mode!r}\n{__doc__}")
    if len(sys.argv) == 4:
        demos = {}
        for n, _, t, p, q in poses():
            demos.setdefault(n, []).append([t, *p, *q])
        with open(sys.argv[3], "w") as f:
            json.dump([demos[n] for n in sorted(demos)], f)


if __name__ == "__main__":
    main()
