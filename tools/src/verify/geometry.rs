//! The judge's geometry: every geometric limit of Table I and the stability margin computed
//! here from the node positions alone, with parry3d for the terrain and segment distances.
//! Nothing of the planners' constraint code is used, so a bug there cannot hide itself.
//! Metres and radians; world frame, z up. Each finding is (kind, margin), the margin < 0.
//!
//! Kinds (the names the robot model's margins use, so both implementations can be compared):
//! `length_min`, `length_max`, `angle_min`, `angle_max` (between two members at a node),
//! `manipulability` (smallest singular value of dL/dx over the free nodes), `member_collision`
//! (axes of members that share no node closer than a diameter), `node_clearance` (a free node
//! under the surface), `ground_contact` (a ground node farther than `contact_tolerance` from
//! it, vertically), `member_clearance` (a member's axis more than its radius under the surface,
//! depth measured to the nearest surface point), `stability` (the centre of mass's ground
//! projection less than `stability_margin` inside the support polygon).

use glam::{DVec2, DVec3};
use nalgebra::DMatrix;
use parry3d::bounding_volume::Aabb;
use parry3d::math::{Pose, Vector};
use parry3d::query::{self, PointQuery, Ray, RayCast};
use parry3d::shape::{Segment, TriMesh};
use vtt_robot::{ConstraintsConfig, RobotConfig};
use vtt_terrain::TerrainMesh;

/// The robot as the judge needs it: members, masses, member diameter.
#[derive(Debug, Clone)]
pub struct Model {
    /// Members as node pairs.
    pub members: Vec<[usize; 2]>,
    /// Nodes.
    pub nodes: usize,
    /// Mass of a node, kg.
    pub node_mass: f64,
    /// Mass of a member, kg.
    pub member_mass: f64,
    /// Where a member's centre of mass is, as a fraction of its length from its first node.
    pub com_fraction: f64,
    /// Member diameter, metres.
    pub diameter: f64,
    /// Gravity, m/s^2.
    pub gravity: f64,
}

impl Model {
    /// The model of `c` with the member list `members`.
    pub fn new(c: &RobotConfig, members: Vec<[usize; 2]>) -> Self {
        let nodes = members.iter().flatten().max().map_or(0, |&m| m + 1);
        Self {
            members,
            nodes,
            node_mass: c.node_mass,
            member_mass: c.member_mass,
            com_fraction: c.member_com_fraction,
            diameter: c.member_diameter,
            gravity: c.gravity,
        }
    }

    /// Total weight, newtons.
    pub fn weight(&self) -> f64 {
        self.mass() * self.gravity
    }

    /// Total mass, kg.
    fn mass(&self) -> f64 {
        self.nodes as f64 * self.node_mass + self.members.len() as f64 * self.member_mass
    }

    /// Centre of mass, each member's mass at its own centre of mass.
    pub fn com(&self, p: &[DVec3]) -> DVec3 {
        let nodes: DVec3 = p.iter().sum::<DVec3>() * self.node_mass;
        let members: DVec3 = self
            .members
            .iter()
            .map(|&[i, j]| p[i].lerp(p[j], self.com_fraction) * self.member_mass)
            .sum();
        (nodes + members) / self.mass()
    }
}

/// The terrain surface: parry3d's mesh of the written terrain.
pub struct Surface {
    mesh: TriMesh,
    top: f64,
    depth: f64,
}

fn v(p: DVec3) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

impl Surface {
    /// The surface of `m`; `Err` when parry3d refuses the mesh.
    pub fn new(m: &TerrainMesh) -> Result<Self, String> {
        let verts = m
            .vertices
            .iter()
            .map(|q| Vector::new(q[0], q[1], q[2]))
            .collect();
        let mesh =
            TriMesh::new(verts, m.triangles.clone()).map_err(|e| format!("terrain mesh: {e:?}"))?;
        let (lo, hi) = m.bounds();
        Ok(Self {
            mesh,
            top: hi[2] + 1.0,
            depth: hi[2] - lo[2] + 2.0,
        })
    }

    /// The highest surface point over (x, y) and its unit normal (up); `None` outside.
    pub fn top(&self, x: f64, y: f64) -> Option<(f64, DVec3)> {
        let ray = Ray::new(Vector::new(x, y, self.top), Vector::new(0.0, 0.0, -1.0));
        let hit = self
            .mesh
            .cast_local_ray_and_get_normal(&ray, self.depth, true)?;
        let n = DVec3::new(hit.normal.x, hit.normal.y, hit.normal.z);
        Some((
            self.top - hit.time_of_impact,
            if n.z < 0.0 { -n } else { n },
        ))
    }

    /// The unit normals (up) of every triangle of the top surface through (x, y): one inside a
    /// triangle, two or more on an edge or a vertex, where a point foot touches each face and
    /// may take its reaction in the cone of any of them. Empty outside the terrain.
    pub fn top_normals(&self, x: f64, y: f64) -> Vec<DVec3> {
        let Some((z, first)) = self.top(x, y) else {
            return Vec::new();
        };
        const ON: f64 = 1e-9;
        let lo = Vector::new(x - ON, y - ON, z - ON);
        let hi = Vector::new(x + ON, y + ON, z + ON);
        let aabb = Aabb::new(lo, hi);
        let mut out = vec![first];
        for t in self.mesh.bvh().intersect_aabb(&aabb) {
            let tri = self.mesh.triangle(t);
            let Some(n) = tri.normal() else { continue };
            let n = DVec3::new(n.x, n.y, n.z);
            let n = if n.z < 0.0 { -n } else { n };
            let p = Vector::new(x, y, z);
            let touches = tri.distance_to_local_point(p, true) <= ON;
            if touches && n.z > 1e-12 && out.iter().all(|m| m.distance(n) > 1e-12) {
                out.push(n);
            }
        }
        out
    }

    /// How far `q` is under the surface (to the nearest surface point), metres; 0 when it is
    /// on or above it. `None` outside the terrain.
    fn depth(&self, q: DVec3) -> Option<f64> {
        let (z, _) = self.top(q.x, q.y)?;
        if q.z >= z {
            return Some(0.0);
        }
        let nearest = self.mesh.project_local_point(v(q), false).point;
        Some(q.distance(DVec3::new(nearest.x, nearest.y, nearest.z)))
    }

    /// How deep segment `a`-`b` goes under the surface, metres (0 when it is clear), at
    /// least the true depth and the true depth whenever that exceeds `limit`; `None` when a
    /// point it samples is outside the terrain (the caller checks that both ends are on it). The greatest vertical depth is exact (each
    /// triangle under the segment is a plane, so the depth over it is linear and greatest at
    /// an end of the piece over it), and the depth to the nearest surface point is never more.
    /// Beyond `limit` the true depth is sampled every `limit / 2` and the deepest sample
    /// refined by golden-section search between its neighbours.
    pub fn segment_depth(&self, a: DVec3, b: DVec3, limit: f64) -> Option<f64> {
        let vertical = self.vertical_depth(a, b);
        if vertical <= limit {
            return Some(vertical.max(0.0));
        }
        let samples = ((2.0 * a.distance(b) / limit).ceil() as usize).max(1);
        let at = |s: f64| self.depth(a.lerp(b, s.clamp(0.0, 1.0)));
        let mut deepest = (0.0, 0.0);
        for k in 0..=samples {
            let s = k as f64 / samples as f64;
            let d = at(s)?;
            if d > deepest.0 {
                deepest = (d, s);
            }
        }
        let h = 1.0 / samples as f64;
        let neg = |s: f64| -at(s).unwrap_or(0.0);
        let s = vtt_robot::constraints::golden_min(&neg, deepest.1 - h, deepest.1 + h, 1e-6);
        Some(deepest.0.max(-neg(s)))
    }

    /// The greatest height of the surface over segment `a`-`b` above the segment, metres
    /// (negative when the segment is clear of every triangle under it).
    fn vertical_depth(&self, a: DVec3, b: DVec3) -> f64 {
        let (lo, hi) = (a.min(b), a.max(b));
        let column = Aabb::new(
            Vector::new(lo.x, lo.y, self.top - self.depth),
            Vector::new(hi.x, hi.y, self.top),
        );
        let mut deepest = f64::NEG_INFINITY;
        for t in self.mesh.bvh().intersect_aabb(&column) {
            let tri = self.mesh.triangle(t);
            let c = [tri.a, tri.b, tri.c].map(|q| DVec3::new(q.x, q.y, q.z));
            let Some((s0, s1)) = span_over(&c, a.truncate(), b.truncate()) else {
                continue;
            };
            for s in [s0, s1] {
                let q = a.lerp(b, s);
                if let Some(z) = plane_height(&c, q.truncate()) {
                    deepest = deepest.max(z - q.z);
                }
            }
        }
        deepest
    }
}

/// The segment parameters where the (x, y) path `a`-`b` enters and leaves triangle `c`'s
/// (x, y) projection (both ends of the piece over it); `None` when it misses it or the
/// triangle stands vertical.
fn span_over(c: &[DVec3; 3], a: DVec2, b: DVec2) -> Option<(f64, f64)> {
    let p = c.map(|q| q.truncate());
    let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
    if area.abs() < 1e-12 {
        return None;
    }
    let (mut s0, mut s1) = (0.0f64, 1.0f64);
    let d = b - a;
    for k in 0..3 {
        // Inside edge k: area.signum() * (e x (x - p_k)) >= 0, linear in s.
        let e = p[(k + 1) % 3] - p[k];
        let f0 = area.signum() * e.perp_dot(a - p[k]);
        let df = area.signum() * e.perp_dot(d);
        if df.abs() < 1e-15 {
            if f0 < 0.0 {
                return None;
            }
        } else if df > 0.0 {
            s0 = s0.max(-f0 / df);
        } else {
            s1 = s1.min(-f0 / df);
        }
    }
    (s0 <= s1).then_some((s0, s1))
}

/// Height of triangle `c`'s plane over (x, y); `None` for a vertical triangle.
fn plane_height(c: &[DVec3; 3], q: DVec2) -> Option<f64> {
    let n = (c[1] - c[0]).cross(c[2] - c[0]);
    (n.z.abs() > 1e-12).then(|| c[0].z - (n.x * (q.x - c[0].x) + n.y * (q.y - c[0].y)) / n.z)
}

/// Every geometric limit that frame `p` standing on `ground` violates: (kind, margin < 0).
pub fn violations(
    model: &Model,
    cons: &ConstraintsConfig,
    surface: &Surface,
    p: &[DVec3],
    ground: &[usize],
) -> Vec<(&'static str, f64)> {
    let mut all = margins(model, cons, surface, p, ground);
    all.retain(|(_, m)| *m < 0.0 || m.is_nan());
    all
}

/// The margin of every geometric limit of frame `p` standing on `ground`, (kind, margin):
/// negative when violated. A member's clearance margin is its radius less the depth of
/// [`Surface::segment_depth`], so at most the radius.
pub fn margins(
    model: &Model,
    cons: &ConstraintsConfig,
    surface: &Surface,
    p: &[DVec3],
    ground: &[usize],
) -> Vec<(&'static str, f64)> {
    let mut out = Vec::new();
    let mut check = |kind: &'static str, margin: f64| out.push((kind, margin));
    for &[i, j] in &model.members {
        let l = p[i].distance(p[j]);
        check("length_min", l - cons.l_min);
        check("length_max", cons.l_max - l);
    }
    for theta in member_angles(model, p) {
        check("angle_min", theta - cons.theta_min_deg.to_radians());
        check("angle_max", cons.theta_max_deg.to_radians() - theta);
    }
    if let Some(sigma) = manipulability(model, p, ground) {
        check("manipulability", sigma - cons.kappa_min);
    }
    for (x, y) in apart_pairs(model) {
        check(
            "member_collision",
            segment_distance(model, p, x, y) - model.diameter,
        );
    }
    // The surface height under each node, found once.
    let tops: Vec<Option<f64>> = p
        .iter()
        .map(|q| surface.top(q.x, q.y).map(|t| t.0))
        .collect();
    for (node, (q, top)) in p.iter().zip(&tops).enumerate() {
        match (top, ground.contains(&node)) {
            (None, _) => check("node_clearance", -1.0),
            (Some(z), true) => check("ground_contact", cons.contact_tolerance - (q.z - z).abs()),
            (Some(z), false) => check("node_clearance", q.z - z),
        }
    }
    let radius = model.diameter / 2.0;
    for &[i, j] in &model.members {
        let on_terrain = tops[i].is_some() && tops[j].is_some();
        match on_terrain
            .then(|| surface.segment_depth(p[i], p[j], radius))
            .flatten()
        {
            Some(depth) => check("member_clearance", radius - depth),
            None => check("member_clearance", -1.0),
        }
    }
    if let Some(d) = support_distance(model.com(p).truncate(), p, ground) {
        check("stability", d - cons.stability_margin);
    }
    out
}

/// The angle between every two members that meet at a node, radians.
fn member_angles(model: &Model, p: &[DVec3]) -> Vec<f64> {
    let mut out = Vec::new();
    for (x, &[a, b]) in model.members.iter().enumerate() {
        for &[c, d] in &model.members[x + 1..] {
            let shared = [a, b].into_iter().find(|n| *n == c || *n == d);
            let Some(node) = shared else { continue };
            let far = |e: [usize; 2]| if e[0] == node { e[1] } else { e[0] };
            let (u, w) = (p[far([a, b])] - p[node], p[far([c, d])] - p[node]);
            out.push(u.angle_between(w));
        }
    }
    out
}

/// The smallest singular value of dL/dx restricted to the free nodes' coordinates; `None`
/// when every node is on the ground.
fn manipulability(model: &Model, p: &[DVec3], ground: &[usize]) -> Option<f64> {
    let free: Vec<usize> = (0..p.len()).filter(|n| !ground.contains(n)).collect();
    if free.is_empty() {
        return None;
    }
    let mut r = DMatrix::zeros(model.members.len(), 3 * free.len());
    for (m, &[i, j]) in model.members.iter().enumerate() {
        let u = (p[j] - p[i]).normalize();
        for (node, sign) in [(i, -1.0), (j, 1.0)] {
            if let Some(c) = free.iter().position(|&f| f == node) {
                for k in 0..3 {
                    r[(m, 3 * c + k)] = sign * u[k];
                }
            }
        }
    }
    r.singular_values().iter().copied().reduce(f64::min)
}

/// Pairs of members that share no node.
fn apart_pairs(model: &Model) -> Vec<(usize, usize)> {
    let ms = &model.members;
    let mut out = Vec::new();
    for x in 0..ms.len() {
        for y in x + 1..ms.len() {
            if !ms[x].iter().any(|n| ms[y].contains(n)) {
                out.push((x, y));
            }
        }
    }
    out
}

/// Distance between the axes of members `x` and `y` (parry3d), metres; NaN when parry3d
/// cannot tell.
fn segment_distance(model: &Model, p: &[DVec3], x: usize, y: usize) -> f64 {
    let axis = |m: usize| {
        let [i, j] = model.members[m];
        Segment::new(v(p[i]), v(p[j]))
    };
    let id = Pose::identity();
    query::distance(&id, &axis(x), &id, &axis(y)).map_or(f64::NAN, |d| d.distance)
}

/// Signed distance of `c` into the convex hull of the ground nodes' (x, y), metres: the
/// least distance to a hull edge, positive inside. An edge of the hull is a pair of ground
/// nodes with every other ground node on one side of their line. `None` below 3 nodes.
fn support_distance(c: DVec2, p: &[DVec3], ground: &[usize]) -> Option<f64> {
    if ground.len() < 3 {
        return None;
    }
    let xy: Vec<DVec2> = ground.iter().map(|&g| p[g].truncate()).collect();
    let mut best: Option<f64> = None;
    for i in 0..xy.len() {
        for j in i + 1..xy.len() {
            let e = xy[j] - xy[i];
            let side = |q: DVec2| e.perp_dot(q - xy[i]);
            let others: Vec<f64> = (0..xy.len())
                .filter(|&k| k != i && k != j)
                .map(|k| side(xy[k]))
                .collect();
            let inward = if others.iter().all(|&s| s >= 0.0) {
                1.0
            } else if others.iter().all(|&s| s <= 0.0) {
                -1.0
            } else {
                continue;
            };
            let d = inward * side(c) / e.length();
            best = Some(best.map_or(d, |b: f64| b.min(d)));
        }
    }
    best
}
