"""The octahedral truss for Python planners (numpy): its members, the nominal pose, FindPose
(paper Sec. III-C), FootGen's candidate foot, and the geometric constraints of Table I with
the margins of the graph's `[constraints]`. It follows the Rust robot model
(model/robot, plugins/planner) rule for rule, without gradients; node positions are k x 3
arrays, metres, world frame, z up."""

import math

import numpy as np

from . import messages as m

# FootGen scans the circle of feet at distance L from both ends of an edge from this many
# degrees above the outward horizontal down to straight below the edge, in this many steps.
SCAN_FROM_DEG, SCAN_TO_DEG, SCAN_STEPS = 75.0, -90.0, 66
# The crossing is then refined in this many rounds of this many points each.
REFINE_ROUNDS, REFINE_POINTS = 5, 32
# Points per metre at which a member's height above the terrain is sampled.
CLEARANCE_SAMPLES_PER_M = 50


class Robot:
    """The robot of a graph's `[robot]` section with the limits of its `[constraints]`."""

    def __init__(self, robot, constraints):
        named = robot.get("topology", "octahedron")
        if named != "octahedron" or robot.get("node_count", 6) != 6 or robot.get("members"):
            raise ValueError(
                "the Python robot model is the octahedron only (6 nodes, default members); "
                f"this graph's robot is {named!r}: use the Rust planners for other trusses")
        self.cfg, self.cons = robot, constraints
        self.l_nom = robot["l_nom"]
        # Node i is joined to every node but i itself and i + 3 (mod 6): 12 members.
        self.members = np.array([(i, j) for i in range(6) for j in range(i + 1, 6) if j != i + 3])
        c, mm = robot.get("member_com_fraction", 0.5), robot["member_mass"]
        self.mass = np.full(6, float(robot["node_mass"]))
        np.add.at(self.mass, self.members[:, 0], mm * (1.0 - c))
        np.add.at(self.mass, self.members[:, 1], mm * c)

    def nominal(self):
        """The regular octahedron on face (0, 1, 2), centred on the origin; top node i + 3 is
        opposite bottom node i. Edge (1, 2) faces -y."""
        r, h = self.l_nom / math.sqrt(3.0), self.l_nom * math.sqrt(2.0 / 3.0)
        deg = np.radians([90.0, 210.0, 330.0, 270.0, 30.0, 150.0])
        return np.stack([r * np.cos(deg), r * np.sin(deg), [0, 0, 0, h, h, h]], axis=1)

    def rolling_node(self, a, b, c):
        """The node that lands when the robot rolls over the edge of ground nodes a, b away
        from ground node c: their common neighbour other than c."""
        return next(n for n in range(6) if n not in (a, b, c) and n != (a + 3) % 6 and n != (b + 3) % 6)

    def find_pose(self, feet, nodes):
        """FindPose: the pose standing on `feet` (3 x 3) with ground `nodes`. The feet are put
        on a horizontal plane at their mean height, the member length deviations from L_nom
        are minimised over the free nodes (Levenberg-Marquardt), and the ground nodes are put
        back on the real feet."""
        zbar = feet[:, 2].mean()
        flat = np.column_stack([feet[:, :2], np.full(3, zbar)])
        centre, height = flat.mean(axis=0), self.l_nom * math.sqrt(2.0 / 3.0)
        p = np.zeros((6, 3))
        p[list(nodes)] = flat
        free = [i for i in range(6) if i not in nodes]
        for f in free:  # above the mirror of the ground node it is not joined to
            k = next(k for k in range(3) if nodes[k] == (f + 3) % 6)
            p[f] = 2.0 * centre - flat[k] + (0.0, 0.0, height)
        rows = [k for k, (a, b) in enumerate(self.members) if a in free or b in free]
        p = self._least_squares(p, free, self.members[rows])
        p[list(nodes)] = feet
        return p

    def _least_squares(self, p, free, members, lam=1e-3):
        def residual(q):
            return np.linalg.norm(q[members[:, 1]] - q[members[:, 0]], axis=1) - self.l_nom

        r = residual(p)
        for _ in range(100):
            d = p[members[:, 1]] - p[members[:, 0]]
            u = d / np.linalg.norm(d, axis=1)[:, None]
            j = np.zeros((len(members), 3 * len(free)))
            for row, (a, b) in enumerate(members):
                if b in free:
                    j[row, 3 * free.index(b):3 * free.index(b) + 3] = u[row]
                if a in free:
                    j[row, 3 * free.index(a):3 * free.index(a) + 3] = -u[row]
            g = j.T @ r
            if np.abs(g).max() < 1e-12:
                break
            h = j.T @ j
            step = np.linalg.solve(h + np.diag(lam * np.diag(h) + 1e-12), -g)
            trial = p.copy()
            trial[free] += step.reshape(-1, 3)
            rt = residual(trial)
            if rt @ rt < r @ r:
                done = r @ r - rt @ rt < 1e-16
                p, r, lam = trial, rt, max(lam * 0.3, 1e-9)
                if done:
                    break
            else:
                lam *= 10.0
                if lam > 1e9:
                    break
        return p

    def foot_candidate(self, ground, a, b, c, reach):
        """FootGen: the point on the terrain at distance `reach` from both feet `a` and `b`,
        on the far side of their edge from foot `c`; None when that circle misses the
        terrain on that side."""
        half = np.linalg.norm(b - a) / 2.0
        if half >= reach:
            return None
        radius, axis, mid = math.sqrt(reach * reach - half * half), (b - a) / (2.0 * half), (a + b) / 2.0
        out = np.array([b[1] - a[1], a[0] - b[0], 0.0])
        out /= np.linalg.norm(out)
        if out[:2] @ (mid - c)[:2] < 0:
            out = -out
        w = out - axis * (axis @ out)
        w /= np.linalg.norm(w)
        up = np.cross(axis, w)
        up = -up if up[2] < 0 else up
        phis = np.radians(np.linspace(SCAN_FROM_DEG, SCAN_TO_DEG, SCAN_STEPS + 1))
        points = mid + radius * (np.cos(phis)[:, None] * w + np.sin(phis)[:, None] * up)
        h = ground.height_above(points)
        if np.isnan(h[0]) or h[0] < 0:
            return None
        below = np.nonzero(np.isnan(h) | (h <= 0))[0]
        if len(below) == 0 or np.isnan(h[below[0]]):
            return None
        hi, lo = phis[below[0] - 1], phis[below[0]]
        for _ in range(REFINE_ROUNDS):  # the crossing, to 2.5 deg / 32^5 (about 1e-9 rad)
            sub = np.linspace(hi, lo, REFINE_POINTS + 1)[1:]
            h = ground.height_above(mid + radius * (np.cos(sub)[:, None] * w + np.sin(sub)[:, None] * up))
            k = int(np.argmax(np.isnan(h) | (h <= 0)))
            hi, lo = (sub[k - 1] if k else hi), sub[k]
        q = mid + radius * (math.cos(lo) * w + math.sin(lo) * up)
        z = ground.surface(q[:2])[0][0]
        return None if np.isnan(z) else np.array([q[0], q[1], z])

    def violations(self, ground, p, nodes):
        """The geometric constraints of Table I that pose `p` on ground `nodes` violates, by
        name (empty when it may stand, statics still to be asked)."""
        cons, bad = self.cons, []
        d = p[self.members[:, 1]] - p[self.members[:, 0]]
        lengths = np.linalg.norm(d, axis=1)
        if lengths.min() < cons["l_min"] or lengths.max() > cons["l_max"]:
            bad.append("length")
        if not self._angles_ok(p):
            bad.append("angle")
        if self._manipulability(p, nodes) < cons["kappa_min"]:
            bad.append("manipulability")
        if self._closest_member_pair(p) < self.cfg["member_diameter"]:
            bad.append("member_collision")
        heights = ground.height_above(p)
        free = [i for i in range(6) if i not in nodes]
        if np.isnan(heights).any() or (heights[free] < 0).any():
            bad.append("node_clearance")
        elif (np.abs(heights[list(nodes)]) > cons["contact_tolerance"]).any():
            bad.append("ground_contact")
        elif self._member_depth(ground, p) > self.cfg["member_diameter"] / 2.0:
            bad.append("member_clearance")
        if self._stability(p, nodes) < cons["stability_margin"]:
            bad.append("stability")
        return bad

    def stance_violations(self, p, ground):
        """The constraints among the ground nodes alone that pose `p` on `ground` (four feet
        down, mid-roll) violates: lengths and collisions of the members between feet, the
        angles at a foot between members to feet. No motion of the free nodes can mend them,
        so a roll that needs such a stance cannot be executed (the Rust planners' rule)."""
        ground = set(int(g) for g in ground)
        among = np.array([(a, b) for a, b in self.members if a in ground and b in ground])
        bad = []
        lengths = np.linalg.norm(p[among[:, 1]] - p[among[:, 0]], axis=1)
        if lengths.min() < self.cons["l_min"] or lengths.max() > self.cons["l_max"]:
            bad.append("length")
        if not self._angles_ok(p, ground):
            bad.append("angle")
        if self._closest_member_pair(p, among) < self.cfg["member_diameter"]:
            bad.append("member_collision")
        return bad

    def _angles_ok(self, p, nodes=range(6)):
        """True when every angle between two members at a node lies within the limits
        (only nodes, and members to nodes, of `nodes`)."""
        lo, hi = math.radians(self.cons["theta_min_deg"]), math.radians(self.cons["theta_max_deg"])
        for node in nodes:
            others = [b if a == node else a for a, b in self.members if node in (a, b)]
            others = [o for o in others if o in nodes]
            if len(others) < 2:
                continue
            u = p[others] - p[node]
            u /= np.linalg.norm(u, axis=1)[:, None]
            cos = np.clip(u @ u.T, -1.0, 1.0)[np.triu_indices(len(others), 1)]
            theta = np.arccos(cos)
            if theta.min() < lo or theta.max() > hi:
                return False
        return True

    def _manipulability(self, p, nodes):
        """Smallest singular value of dL/dx over the free nodes' coordinates."""
        d = p[self.members[:, 1]] - p[self.members[:, 0]]
        u = d / np.linalg.norm(d, axis=1)[:, None]
        r = np.zeros((len(self.members), 18))
        for row, (a, b) in enumerate(self.members):
            r[row, 3 * a:3 * a + 3], r[row, 3 * b:3 * b + 3] = -u[row], u[row]
        cols = [3 * i + k for i in range(6) if i not in nodes for k in range(3)]
        return np.linalg.svd(r[:, cols], compute_uv=False).min()

    def _closest_member_pair(self, p, members=None):
        """Smallest distance between two of `members` (default all) that share no node."""
        members = self.members if members is None else members
        best = np.inf
        for i, (a, b) in enumerate(members):
            for c, d in members[i + 1:]:
                if len({a, b, c, d}) == 4:
                    best = min(best, segment_distance(p[a], p[b], p[c], p[d]))
        return best

    def _member_depth(self, ground, p):
        """Deepest point of any member's axis below the terrain, metres (vertical, sampled;
        at least the true depth, so the check is conservative)."""
        n = max(int(self.l_nom * 2 * CLEARANCE_SAMPLES_PER_M), 2)
        s = np.linspace(0.0, 1.0, n)[None, :, None]
        pts = p[self.members[:, 0]][:, None, :] * (1 - s) + p[self.members[:, 1]][:, None, :] * s
        h = ground.height_above(pts.reshape(-1, 3))
        return np.inf if np.isnan(h).any() else float(max(-h.min(), 0.0))

    def _stability(self, p, nodes):
        """Distance of the centre of mass's ground projection inside the support triangle."""
        com = (self.mass @ p[:, :2]) / self.mass.sum()
        tri = p[list(nodes), :2]
        if cross2(tri[1] - tri[0], tri[2] - tri[0]) < 0:
            tri = tri[[0, 2, 1]]
        return min(cross2(tri[(k + 1) % 3] - tri[k], com - tri[k]) / np.linalg.norm(tri[(k + 1) % 3] - tri[k])
                   for k in range(3))

    def statics_request(self, p, nodes, normals, mu):
        """The statics question: does pose `p` stand on `nodes`, with the terrain's unit
        `normals` (3 x 3, in the order of `nodes`) and friction coefficient `mu`?"""
        req = m.StaticsRequest(mu=mu)
        for i in range(6):
            req.pose.nodes[i][:] = p[i].tolist()
        for node, n in zip(nodes, normals):
            req.ground_mask |= 1 << int(node)
            req.normals[int(node)][:] = n.tolist()
        return req


def cross2(u, v):
    return u[0] * v[1] - u[1] * v[0]


def segment_distance(a, b, c, d):
    """Distance between segments a-b and c-d (closest points, clamped to the segments)."""
    u, v, w = b - a, d - c, a - c
    uu, uv, vv, uw, vw = u @ u, u @ v, v @ v, u @ w, v @ w
    den = uu * vv - uv * uv
    s = np.clip((uv * vw - vv * uw) / den, 0.0, 1.0) if den > 1e-12 else 0.0
    t = np.clip((uv * s + vw) / vv, 0.0, 1.0)
    s = np.clip((uv * t - uw) / uu, 0.0, 1.0)
    return float(np.linalg.norm(a + s * u - c - t * v))
