#!/usr/bin/env python3
"""A vtt node in Python that listens to a plan being made: it counts the planner's tree and
sequence and MPT's trajectory frames, and when the last frame arrives logs what it heard and
writes it to listener-python.json in the out dir. Needs the SDK (pip install runtime/python,
or run from the repository) and iceoryx2 (pip install iceoryx2==0.10.0)."""

import json
import os
import sys

try:
    import vtt_node
except ImportError:  # run from the repository without installing the SDK
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../runtime/python"))
    import vtt_node
from vtt_node import Node, messages as m

TOPIC = "publish-subscribe"
DESCRIPTOR = {
    "name": "listener-python",
    "kind": "listener",
    "summary": "counts the tree, the sequence and the trajectory of a plan (Python)",
    "lifetime": "task",
    "inputs": [
        {"name": "tree", "message": "vtt::SupportPolygon", "pattern": TOPIC, "doc": "the planner's tree"},
        {"name": "sequence", "message": "vtt::SupportPolygon", "pattern": TOPIC, "doc": "the sequence S"},
        {"name": "trajectory", "message": "vtt::TrajectoryFrame", "pattern": TOPIC, "doc": "MPT's frames"},
    ],
    "outputs": [],
    "params": [],
}


def listen(node):
    ports = {p: node.input(p, m.TrajectoryFrame if p == "trajectory" else m.SupportPolygon)
             for p in ("tree", "sequence", "trajectory")}
    heard = {p: 0 for p in ports}
    last_t = None
    while last_t is None:
        if node.stop_requested():
            raise vtt_node.StopRequested()
        for port, reader in ports.items():
            while (msg := reader.receive()) is not None:
                heard[port] += 1
                if port == "trajectory" and msg.last:
                    last_t = msg.t
        ports["trajectory"].wait(0.05)
    heard["last_t"] = last_t
    node.log(f"listener-python: {heard['tree']} polygons, {heard['sequence']} in the sequence, "
             f"{heard['trajectory']} frames, the last at t = {last_t:.2f} s")
    with open(os.path.join(node.spec["out_dir"], "listener-python.json"), "w") as f:
        json.dump(heard, f)


if __name__ == "__main__":
    Node(DESCRIPTOR).run(listen)
