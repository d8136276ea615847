"""A vtt recording (`vtt launch G --record`) read with the mcap package: messages per channel,
then trajectory frames decoded by the offsets in each schema. Usage: read_recording.py FILE"""
import json, struct, sys
from collections import Counter
from mcap.reader import make_reader

counts, frames = Counter(), []
with open(sys.argv[1], "rb") as f:
    for schema, channel, message in make_reader(f).iter_messages():
        counts[channel.topic] += 1
        if schema.name == "vtt::TrajectoryFrame":
            order = "<" if channel.metadata["byte_order"] == "little" else ">"
            field = {x["name"]: x["offset"] for x in json.loads(schema.data)["fields"]}
            (t,) = struct.unpack_from(order + "d", message.data, field["t"])
            node0 = struct.unpack_from(order + "3d", message.data, field["pose"])
            frames.append((t, node0))
for topic, n in sorted(counts.items()):
    print(f"{topic} {n}")
for t, (x, y, z) in frames[:: max(1, len(frames) // 4)]:
    print(f"t={t:.3f} s node0=({x:.6f}, {y:.6f}, {z:.6f}) m")
