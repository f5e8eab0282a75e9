#!/usr/bin/env python3
"""An independent reader of an lfd recording: PyPI's `mcap` and `mcap-protobuf-support`.

Usage: check_recording.py FILE.mcap TELEMETRY.csv

Decodes every message of every channel (protobuf with the schema the file carries, JSON with
json) and checks: joint states at >= 100 Hz whose positions equal telemetry.csv's for the same
tick, and a transform for every URDF link (from the attached URDF) in every /tf message, one
/tf message per joint-state sample. Prints one JSON line of figures; exits 1 naming the first
fact that does not hold.
"""

import csv
import json
import sys
import xml.etree.ElementTree as ET

from mcap.decoder import DecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory


class JsonDecoderFactory(DecoderFactory):
    def decoder_for(self, message_encoding, schema):
        if message_encoding != "json":
            return None
        if schema is not None and schema.encoding == "jsonschema":
            json.loads(schema.data)  # the schema itself must parse
        return lambda data: json.loads(data)


def fail(msg):
    print(f"check_recording: {msg}", file=sys.stderr)
    sys.exit(1)


def main():
    if len(sys.argv) != 3:
        fail("usage: check_recording.py FILE.mcap TELEMETRY.csv")
    path, telemetry_path = sys.argv[1], sys.argv[2]
    q_by_tick = {}
    with open(telemetry_path, newline="") as f:
        rows = csv.DictReader(f)
        q_cols = [c for c in rows.fieldnames if c.startswith("q_") and c[2:].isdigit()]
        for row in rows:
            q_by_tick[int(row["tick"])] = [float(row[c]) for c in q_cols]

    with open(path, "rb") as f:
        reader = make_reader(
            f, validate_crcs=True, decoder_factories=[ProtobufDecoderFactory(), JsonDecoderFactory()]
        )
        summary = reader.get_summary()
        if summary is None:
            fail(f"{path} has no summary section (not finalized)")
        # lfd records uncompressed chunks (README); a build that flipped mcap's default to zstd
        # would show here.
        compressions = {c.compression for c in summary.chunk_indexes}
        if compressions != {""}:
            fail(f"{path}: chunk compressions {sorted(compressions)}, expected uncompressed")
        attachments = list(reader.iter_attachments())
        urdf = [a for a in attachments if a.name == "robot.urdf"]
        if not urdf:
            fail(f"{path} has no robot.urdf attachment")
        robot = ET.fromstring(urdf[0].data)
        children = {j.find("child").get("link") for j in robot.findall("joint")}
        per_topic = {}
        tick_at = {}  # log_time -> tick, from /lfd/loop
        joint_states = []  # (log_time, positions)
        tf_children = []
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            per_topic[channel.topic] = per_topic.get(channel.topic, 0) + 1
            if channel.topic == "/lfd/loop":
                tick_at[message.log_time] = decoded["tick"]
            elif channel.topic == "/joint_states":
                joint_states.append((message.log_time, [j.position for j in decoded.joints]))
            elif channel.topic == "/tf":
                tf_children.append({t.child_frame_id for t in decoded.transforms})
        for channel in summary.channels.values():
            if per_topic.get(channel.topic, 0) == 0:
                fail(f"channel {channel.topic} has no message")

    if len(joint_states) < 2:
        fail(f"{len(joint_states)} joint states")
    span_s = (joint_states[-1][0] - joint_states[0][0]) * 1e-9
    rate_hz = (len(joint_states) - 1) / span_s
    if rate_hz < 100.0:
        fail(f"joint states at {rate_hz:.1f} Hz, below 100 Hz")
    compared = 0
    for t, q in joint_states:
        tick = tick_at.get(t)
        if tick is None:
            fail(f"joint state at {t} ns has no /lfd/loop sample of the same time")
        expected = q_by_tick.get(tick)
        if expected is None:
            continue  # telemetry.csv decimates, or the tick came after its last flush
        if len(expected) != len(q):
            fail(f"tick {tick}: {len(q)} joints recorded, {len(expected)} in telemetry.csv")
        for j, (a, b) in enumerate(zip(q, expected)):
            # telemetry.csv prints 9 decimals
            if abs(a - b) > 6e-10:
                fail(f"tick {tick} joint {j}: recorded {a!r}, telemetry.csv {b!r}")
        compared += 1
    if compared < len(joint_states) // 2:
        fail(f"only {compared} of {len(joint_states)} joint states found in telemetry.csv")
    if len(tf_children) != len(joint_states):
        fail(f"{len(tf_children)} /tf messages for {len(joint_states)} joint states")
    for k, got in enumerate(tf_children):
        missing = children - got
        if missing:
            fail(f"/tf message {k} lacks links {sorted(missing)[:5]}")
    print(
        json.dumps(
            {
                "channels": len(per_topic),
                "messages": sum(per_topic.values()),
                "joint_states": len(joint_states),
                "joint_state_rate_hz": round(rate_hz, 1),
                "positions_compared": compared,
                "links_per_transform": len(children),
            }
        )
    )


if __name__ == "__main__":
    main()
