#!/usr/bin/env python3
"""A vtt planner in Python: greedy best-first search over support polygons (paper Sec. III-C),
numpy for the geometry and the graph's statics server for statics. From the open polygon
nearest the goal it rolls over each edge onto FootGen's foot at L_nom (then at other reaches),
refuses a roll whose four-foot stance breaks a constraint among the feet, fits the pose with
FindPose, checks Table I's geometric constraints here and statics on the server, and keeps
every polygon that stands; it stops at the first polygon containing the goal. Needs the SDK (pip install runtime/python), iceoryx2 and numpy."""

import heapq
import json
import os
import sys
import time

try:
    import vtt_node
except ImportError:  # run from the repository without installing the SDK
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../runtime/python"))
    import vtt_node
from vtt_node import Node, StaticsClient, messages as m

try:  # `--describe` (vtt check) needs no numpy
    import numpy as np
    from vtt_node.ground import EXCLUDED_STEEP, Ground
    from vtt_node.robot import Robot, cross2
except ImportError as e:
    np, NO_NUMPY = None, e

TOPIC, RR = "publish-subscribe", "request-response"
DESCRIPTOR = {
    "name": "planner-greedy-python",
    "kind": "planner",
    "summary": "greedy best-first search over support polygons (Python, numpy)",
    "lifetime": "task",
    "inputs": [
        {"name": "vertices", "message": "vtt::TerrainVertex", "pattern": TOPIC, "doc": "terrain vertices"},
        {"name": "triangles", "message": "vtt::TerrainTriangle", "pattern": TOPIC, "doc": "terrain triangles"},
        {"name": "statics", "message": "vtt::StaticsRequest", "pattern": RR, "doc": "statics questions"},
    ],
    "outputs": [
        {"name": "tree", "message": "vtt::SupportPolygon", "pattern": TOPIC, "doc": "every polygon added"},
        {"name": "sequence", "message": "vtt::SupportPolygon", "pattern": TOPIC, "doc": "the sequence S"},
    ],
    "params": [
        {"name": "max_iterations", "ty": "int", "default": 5000, "min": 1, "max": 10000000,
         "doc": "polygons expanded before giving up"},
        {"name": "duplicate_radius", "ty": "float", "default": 0.25, "min": 0.001, "max": 2.0,
         "doc": "polygons with centroids closer than this to one in the tree are not added, m"},
        {"name": "friction_limit", "ty": "float", "default": 0.9, "min": 0.05, "max": 1.0,
         "doc": "largest friction ratio |f|/(mu N) a polygon's pose may use"},
        {"name": "reach_step", "ty": "float", "default": 0.25, "min": 0.01, "max": 2.0,
         "doc": "spacing of the FootGen reaches tried after L_nom, m"},
        {"name": "reach_count", "ty": "int", "default": 2, "min": 0, "max": 10,
         "doc": "reaches tried on each side of L_nom (inside [l_min, l_max])"},
    ],
}


class Search:
    """The tree, the statics client and the checks of one plan."""

    def __init__(self, node, ground, robot):
        self.node, self.ground, self.robot = node, ground, robot
        self.params, self.mu = node.params, node.section("constraints")["mu"]
        self.statics = StaticsClient(node)
        self.tree, self.calls = [], 0
        self.tree_out = node.output("tree", m.SupportPolygon)
        step, count, l_nom = self.params["reach_step"], self.params["reach_count"], robot.l_nom
        cons = node.section("constraints")
        offsets = [0.0] + [s * k * step for k in range(1, count + 1) for s in (-1, 1)]
        self.reaches = [l_nom + d for d in offsets if cons["l_min"] <= l_nom + d <= cons["l_max"]]

    def duplicate(self, feet):
        """True when a polygon of the tree has its centroid within `duplicate_radius`."""
        if not self.tree:
            return False
        centroids = np.array([q["centroid"] for q in self.tree])
        nearest = np.linalg.norm(centroids - feet.mean(axis=0)[:2], axis=1).min()
        return nearest < self.params["duplicate_radius"]

    def roll_blocked(self, p, node, foot):
        """True when rolling from `p` onto `foot` passes a four-foot stance that violates a
        constraint among the feet alone (a pivot angle, a member between feet), which MPT,
        moving only the free nodes, cannot revise."""
        stance = p["pose"].copy()
        stance[node] = foot
        return bool(self.robot.stance_violations(stance, list(p["nodes"]) + [node]))

    def stands(self, feet, nodes):
        """The pose on `feet` (ground `nodes`) when it passes every constraint, else None."""
        _, normals, cls = self.ground.surface(feet[:, :2])
        if (cls < 0).any() or (cls == EXCLUDED_STEEP).any():
            return None
        pose = self.robot.find_pose(feet, nodes)
        if self.robot.violations(self.ground, pose, nodes):
            return None
        self.calls += 1
        answer = self.statics.ask(self.robot.statics_request(pose, nodes, normals, self.mu))
        feasible = answer.status == 0 and answer.max_friction_ratio <= self.params["friction_limit"]
        return pose if feasible else None

    def add(self, feet, nodes, pose, parent):
        """Adds a polygon to the tree and publishes it on `tree`."""
        p = {"id": len(self.tree), "parent": parent, "feet": feet, "nodes": nodes, "pose": pose,
             "centroid": feet.mean(axis=0)[:2]}
        self.tree.append(p)
        self.tree_out.send(wire(p))
        return p

    def start(self, start, goal):
        """The nominal bottom face around `start` with edge (1, 2) toward the goal, else the
        first other heading (15 degree steps, nearest first) whose polygon stands."""
        toward = np.arctan2(goal[1] - start[1], goal[0] - start[0])
        for k in range(24):
            turn = toward + np.radians(15.0 * ((k + 1) // 2) * (-1) ** k) - np.radians(270.0)
            rot = np.array([[np.cos(turn), np.sin(turn)], [-np.sin(turn), np.cos(turn)]])
            xy = self.robot.nominal()[:3, :2] @ rot + start
            z = self.ground.surface(xy)[0]
            if np.isnan(z).any():
                continue
            feet, nodes = ccw(np.column_stack([xy, z]), (0, 1, 2))
            if (pose := self.stands(feet, nodes)) is not None:
                return self.add(feet, nodes, pose, None)
        raise RuntimeError(f"no start polygon stands around {start.tolist()}")

    def successors(self, p):
        """For each edge of `p`, the first reach whose polygon, one roll away, stands and is
        new: (feet, nodes, pose)."""
        for k in range(3):
            i, j, o = k, (k + 1) % 3, (k + 2) % 3
            a, b, c = p["feet"][i], p["feet"][j], p["feet"][o]
            node = self.robot.rolling_node(p["nodes"][i], p["nodes"][j], p["nodes"][o])
            for reach in self.reaches:
                foot = self.robot.foot_candidate(self.ground, a, b, c, reach)
                if foot is None:
                    continue
                feet, nodes = ccw(np.array([a, b, foot]), (p["nodes"][i], p["nodes"][j], node))
                if self.duplicate(feet) or self.roll_blocked(p, node, foot):
                    continue
                if (pose := self.stands(feet, nodes)) is not None:
                    yield feet, nodes, pose
                    break


def ccw(feet, nodes):
    """Feet and their nodes ordered counter-clockwise seen from above."""
    if cross2(feet[1] - feet[0], feet[2] - feet[0]) >= 0:
        return feet, tuple(nodes)
    return feet[[0, 2, 1]], (nodes[0], nodes[2], nodes[1])


def contains(feet, q):
    return all(cross2(feet[(k + 1) % 3, :2] - feet[k, :2], q - feet[k, :2]) >= -1e-12
               for k in range(3))


def wire(p, place=None):
    """The `SupportPolygon` message of polygon `p`; `place` = (index in S, length of S, tree
    size, planner seconds) for the polygons of S."""
    msg = m.SupportPolygon(schema_version=m.SCHEMA_VERSION, id=p["id"],
                           parent_id=m.NO_ID if p["parent"] is None else p["parent"])
    for k in range(3):
        msg.feet[k][:] = p["feet"][k].tolist()
        msg.node_ids[k] = p["nodes"][k]
    for i in range(6):
        msg.pose.nodes[i][:] = p["pose"][i].tolist()
    if place is not None:
        msg.in_sequence = 1
        msg.sequence_index, msg.sequence_len, msg.tree_size, msg.planner_s = place
        # One sequence, no replanning: a step MPT refuses ends the launch (replans = 0).
        msg.sequence_version, msg.replans = 1, 0
    return msg


def plan(node):
    if np is None:
        raise RuntimeError(f"{NO_NUMPY} (pip install numpy)")
    robot = Robot(node.section("robot"), node.section("constraints"))
    ground = Ground(node.receive_mesh())
    search = Search(node, ground, robot)
    seq_out = node.output("sequence", m.SupportPolygon)
    start, goal = np.array(node.section("plan")["start"]), np.array(node.section("plan")["goal"])
    t0 = time.monotonic()
    search.start(start, goal)
    frontier, iterations, last = [(0.0, 0)], 0, None
    while frontier and last is None:
        if iterations >= node.params["max_iterations"]:
            raise RuntimeError(f"budget: {iterations} iterations without reaching the goal")
        if node.stop_requested():
            raise vtt_node.StopRequested()
        _, pid = heapq.heappop(frontier)
        iterations += 1
        p = search.tree[pid]
        if contains(p["feet"], goal):
            last = p
            break
        for feet, nodes, pose in search.successors(p):
            q = search.add(feet, nodes, pose, p["id"])
            heapq.heappush(frontier, (np.linalg.norm(q["centroid"] - goal), q["id"]))
    if last is None:
        raise RuntimeError(f"exhausted: every polygon reachable from the start was tried ({len(search.tree)})")
    seconds = time.monotonic() - t0
    sequence = [last]
    while sequence[-1]["parent"] is not None:
        sequence.append(search.tree[sequence[-1]["parent"]])
    sequence.reverse()
    for i, p in enumerate(sequence):
        seq_out.send(wire(p, (i, len(sequence), len(search.tree), seconds)))
    node.log(f"planner-greedy-python: sequence of {len(sequence)} polygons, tree of "
             f"{len(search.tree)}, {iterations} iterations, {search.calls} statics calls, {seconds:.3f} s; "
             "it does not replan: a step MPT refuses ends the launch")
    doc = {
        "planner": node.spec["plugin"], "planner_s": seconds, "tree_size": len(search.tree),
        "iterations": iterations, "statics_calls": search.calls, "statics_round_trips": search.calls,
        "sequence": [{"id": p["id"], "feet": p["feet"].tolist(), "ground_nodes": list(p["nodes"]),
                      "pose": p["pose"].tolist()} for p in sequence],
    }
    with open(os.path.join(node.spec["out_dir"], "sequence.json"), "w") as f:
        json.dump(doc, f, indent=2)


if __name__ == "__main__":
    Node(DESCRIPTOR).run(plan)
