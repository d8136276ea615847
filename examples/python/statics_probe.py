#!/usr/bin/env python3
"""A vtt node in Python that asks the graph's statics server whether the robot stands in its
nominal pose on flat ground (resting on a face, docs: ../shared/REFERENCE.md), then times a
burst of the same question, and writes the answer and the round-trip times to
statics-probe-python.json in the out dir."""

import json
import math
import os
import statistics
import sys
import time

try:
    import vtt_node
except ImportError:  # run from the repository without installing the SDK
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../runtime/python"))
    import vtt_node
from vtt_node import Node, StaticsClient, messages as m

DESCRIPTOR = {
    "name": "statics-probe-python",
    "kind": "probe",
    "summary": "asks the statics server about the nominal pose and times round trips (Python)",
    "lifetime": "task",
    "inputs": [{"name": "statics", "message": "vtt::StaticsRequest", "pattern": "request-response",
                "doc": "statics requests answered with vtt::StaticsResponse"}],
    "outputs": [],
    "params": [{"name": "burst", "ty": "int", "default": 1000, "min": 0, "max": 1000000,
                "doc": "repeated requests timed"}],
}


# The octahedron's nodes and members; the wire carries up to 12 and 30 (m.MAX_NODES,
# m.MAX_MEMBERS), the rest unused.
NODES, MEMBERS = 6, 12


def nominal_request(l_nom, mu):
    """The octahedron of member length `l_nom` (m) resting on face 0-1-2 on flat ground."""
    r, h = l_nom / math.sqrt(3), l_nom * math.sqrt(2 / 3)
    bottom = [(0.0, r, 0.0), (-l_nom / 2, -r / 2, 0.0), (l_nom / 2, -r / 2, 0.0)]
    top = [(-x, -y, h) for x, y, _ in bottom]  # node i+3 opposite node i
    req = m.StaticsRequest(ground_mask=0b111, mu=mu)
    for i, p in enumerate(bottom + top):
        req.pose.nodes[i][:] = p
    for i in range(3):
        req.normals[i][:] = (0.0, 0.0, 1.0)
    return req


def probe(node):
    client = StaticsClient(node)
    req = nominal_request(node.section("robot")["l_nom"], node.section("constraints")["mu"])
    answer = client.ask(req)
    times_us, solve_us = [], []
    for _ in range(node.params["burst"]):
        t0 = time.perf_counter_ns()
        solve_us.append(client.ask(req).solve_time_s * 1e6)
        times_us.append((time.perf_counter_ns() - t0) / 1000)
    times_us.sort()
    result = {
        "status": answer.status,
        "reactions": [list(r) for r in answer.reactions[:NODES]],
        "member_forces": list(answer.member_forces[:MEMBERS]),
        "residual": answer.residual,
        "round_trip_us": {"n": len(times_us)} | ({
            "median": statistics.median(times_us),
            "p99": times_us[int(0.99 * (len(times_us) - 1))],
            "solve_median": statistics.median(solve_us),
        } if times_us else {}),
    }
    with open(os.path.join(node.spec["out_dir"], "statics-probe-python.json"), "w") as f:
        json.dump(result, f)
    node.log(f"statics-probe-python: status {answer.status}, round trip median "
             f"{result['round_trip_us'].get('median', 0):.1f} us over {len(times_us)}")


if __name__ == "__main__":
    Node(DESCRIPTOR).run(probe)
