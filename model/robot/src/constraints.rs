//! The constraint set f_con(x) of paper Table I, each constraint a signed margin (>= 0 when
//! satisfied, in the unit the kind names) with its gradient in the node vector x of eq. (1).
//!
//! Geometric margins are computed here with analytic gradients ([`geometric_margins`]); the
//! force margins come from a statics solution ([`force_margins`]) and their gradients from
//! finite differences of the statics ([`numeric_gradient`]), since the min-norm cone program
//! has no closed-form derivative.
//!
//! Manipulability: the paper names a lower limit (kappa = 0.2) but not the measure. We use the
//! smallest singular value of R restricted to the controlled (non-ground) nodes' columns,
//! sigma_min(R_free). It is zero exactly when the controlled nodes have a motion that no
//! member length senses (a singular, uncontrollable configuration where member forces blow
//! up), it is dimensionless and independent of L_nom (rows of R are unit vectors), and at the
//! nominal pose on flat ground it is 0.437, leaving the 0.2 limit a wide margin. The inverse
//! condition number (0.241 there) would leave almost none.
//!
//! Ground clearance: free nodes must be above the terrain; ground nodes within
//! `contact_tolerance` of it; a member's axis may dip at most its radius below the surface
//! (a member resting on a bump is in contact, not in collision). A member's clearance is the
//! signed distance of its whole axis segment from the surface ([`Ground::segment_clearance`]:
//! exact closest points against the terrain mesh when it is clear, the deepest point when it
//! dips), its gradient the contact normal.

use glam::{DVec2, DVec3};
use nalgebra::DVector;

use crate::kinematics::xi;
use crate::{ConstraintsConfig, Robot};

/// Kind of a constraint margin, with the unit of its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// L - l_min, metres (index: member).
    LengthMin,
    /// l_max - L, metres (index: member).
    LengthMax,
    /// theta - theta_min, radians (index: angle pair).
    AngleMin,
    /// theta_max - theta, radians (index: angle pair).
    AngleMax,
    /// sigma_min(R_free) - kappa_min, dimensionless.
    Manipulability,
    /// Distance between two members that share no node minus the member diameter, metres
    /// (index: member pair).
    MemberCollision,
    /// Height of a free node above the terrain, metres (index: node).
    NodeClearance,
    /// contact_tolerance - |height| of a ground node, metres (index: node).
    GroundContact,
    /// Signed distance of a member's axis from the terrain plus its radius, metres (index:
    /// member).
    MemberClearance,
    /// Distance from the centre of mass's ground projection into the support polygon past one
    /// edge, minus the stability margin, metres (index: edge).
    Stability,
    /// f_tens - axial force, newtons (index: member).
    MemberTension,
    /// f_comp + axial force, newtons (index: member).
    MemberCompression,
    /// 1 - largest friction ratio ||f|| / (mu N), dimensionless (plus
    /// [`FRICTION_RATIO_TOLERANCE`]).
    Friction,
    /// Statics has no solution at all (value -1).
    StaticsInfeasible,
}

impl Kind {
    /// Snake-case name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Kind::LengthMin => "length_min",
            Kind::LengthMax => "length_max",
            Kind::AngleMin => "angle_min",
            Kind::AngleMax => "angle_max",
            Kind::Manipulability => "manipulability",
            Kind::MemberCollision => "member_collision",
            Kind::NodeClearance => "node_clearance",
            Kind::GroundContact => "ground_contact",
            Kind::MemberClearance => "member_clearance",
            Kind::Stability => "stability",
            Kind::MemberTension => "member_tension",
            Kind::MemberCompression => "member_compression",
            Kind::Friction => "friction",
            Kind::StaticsInfeasible => "statics_infeasible",
        }
    }
}

/// One constraint's margin and its gradient in x (eq. 1 order; zeros where not computed).
#[derive(Debug, Clone, PartialEq)]
pub struct Margin {
    /// What it constrains.
    pub kind: Kind,
    /// Which member, node, pair or edge (see [`Kind`]).
    pub index: usize,
    /// The margin, >= 0 when satisfied.
    pub value: f64,
    /// d value / dx.
    pub grad: DVector<f64>,
}

impl Margin {
    /// True when the constraint is violated.
    pub fn violated(&self) -> bool {
        self.value < 0.0
    }
}

/// The terrain as the constraints see it.
pub trait Ground {
    /// The top surface under (x, y): height z in metres and unit normal (pointing up);
    /// `None` outside the terrain.
    fn surface(&self, x: f64, y: f64) -> Option<(f64, DVec3)>;

    /// Signed clearance of the segment `a`-`b` from the surface: its distance when it is
    /// clear, minus the depth of its deepest point when it dips below. `None` when part of
    /// it is outside the terrain. The default takes the vertical height (exact gradient on any
    /// smooth surface, the distance itself on level ground) at [`CLEARANCE_SAMPLES`] points
    /// and refines the lowest by golden-section search; the terrain mesh overrides it with
    /// the true distance.
    fn segment_clearance(&self, a: DVec3, b: DVec3) -> Option<Clearance> {
        let at = |s: f64| {
            let q = a.lerp(b, s);
            let (z, n) = self.surface(q.x, q.y)?;
            let nz = n.z.max(1e-6);
            Some((q.z - z, DVec3::new(n.x / nz, n.y / nz, 1.0)))
        };
        let k = CLEARANCE_SAMPLES - 1;
        let mut best = (f64::INFINITY, DVec3::Z, 0.0);
        for i in 0..=k {
            let s = i as f64 / k as f64;
            let (d, n) = at(s)?;
            if d < best.0 {
                best = (d, n, s);
            }
        }
        let step = 1.0 / k as f64;
        let depth = |s: f64| at(s).map_or(f64::INFINITY, |v| v.0);
        let s = golden_min(&depth, best.2 - step, best.2 + step, 1e-6);
        let (d, n) = at(s)?;
        let (distance, normal, s) = if d < best.0 { (d, n, s) } else { best };
        Some(Clearance {
            distance,
            normal,
            s,
        })
    }

    /// [`Self::segment_clearance`] for a caller that already has the surface under each end
    /// (as [`Self::surface`] gives it: height and normal), so that a pose's members do not
    /// ask again for the surface under its nodes. The default does not use them.
    fn segment_clearance_over(
        &self,
        a: DVec3,
        b: DVec3,
        _under: [(f64, DVec3); 2],
    ) -> Option<Clearance> {
        self.segment_clearance(a, b)
    }
}

/// How far a segment is from the terrain surface ([`Ground::segment_clearance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Signed distance, metres: > 0 clear, < 0 the depth of the deepest point below.
    pub distance: f64,
    /// d distance / d (the segment point at `s`): where the distance is exact, the unit
    /// contact normal.
    pub normal: DVec3,
    /// Where along the segment it is measured, 0 at `a`, 1 at `b`.
    pub s: f64,
}

/// Samples of the default [`Ground::segment_clearance`].
pub const CLEARANCE_SAMPLES: usize = 17;

/// The minimiser of `f` over [lo, hi] (clamped to [0, 1]) by golden-section search, to `tol`.
pub fn golden_min(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, tol: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (lo.max(0.0), hi.min(1.0));
    let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    while hi - lo > tol {
        if f1 < f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - g * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + g * (hi - lo);
            f2 = f(x2);
        }
    }
    0.5 * (lo + hi)
}

struct Acc<'a> {
    n: usize,
    out: &'a mut Vec<Margin>,
}

impl Acc<'_> {
    fn push(&mut self, kind: Kind, index: usize, value: f64, terms: &[(usize, DVec3)]) {
        let mut grad = DVector::zeros(3 * self.n);
        for &(node, g) in terms {
            for k in 0..3 {
                grad[xi(self.n, node, k)] += g[k];
            }
        }
        self.out.push(Margin {
            kind,
            index,
            value,
            grad,
        });
    }
}

/// Every geometric constraint of pose `p` standing on the nodes `ground`, with analytic
/// gradients. Terrain clearance needs `terrain`; without it those margins are left out.
pub fn geometric_margins(
    robot: &Robot,
    cons: &ConstraintsConfig,
    p: &[DVec3],
    ground: &[usize],
    terrain: Option<&dyn Ground>,
) -> Vec<Margin> {
    let mut out = Vec::new();
    let mut acc = Acc {
        n: robot.n(),
        out: &mut out,
    };
    lengths(robot, cons, p, &mut acc);
    angles(robot, cons, p, &mut acc);
    manipulability(robot, cons, p, ground, &mut acc);
    member_collisions(robot, p, &mut acc);
    if let Some(t) = terrain {
        clearances(robot, cons, p, ground, t, &mut acc);
    }
    stability(robot, cons, p, ground, &mut acc);
    out
}

/// l_min and l_max of every member.
fn lengths(robot: &Robot, cons: &ConstraintsConfig, p: &[DVec3], acc: &mut Acc) {
    for (m, &[a, b]) in robot.topology.members.iter().enumerate() {
        let d = p[b] - p[a];
        let l = d.length();
        let u = d / l;
        acc.push(Kind::LengthMin, m, l - cons.l_min, &[(a, -u), (b, u)]);
        acc.push(Kind::LengthMax, m, cons.l_max - l, &[(a, u), (b, -u)]);
    }
}

/// theta_min and theta_max of every pair of members at a node.
fn angles(robot: &Robot, cons: &ConstraintsConfig, p: &[DVec3], acc: &mut Acc) {
    let (tmin, tmax) = (
        cons.theta_min_deg.to_radians(),
        cons.theta_max_deg.to_radians(),
    );
    let mut pair = 0;
    for node in 0..robot.n() {
        let at = robot.topology.members_at(node);
        for i in 0..at.len() {
            for j in i + 1..at.len() {
                let (oa, ob) = (at[i].1, at[j].1);
                let (va, vb) = (p[oa] - p[node], p[ob] - p[node]);
                let (la, lb) = (va.length(), vb.length());
                let (ua, ub) = (va / la, vb / lb);
                let c = ua.dot(ub).clamp(-1.0, 1.0);
                let theta = c.acos();
                let s = (1.0 - c * c).sqrt().max(1e-12);
                // d theta / d va = -(ub - c ua) / (la s), likewise for vb.
                let ga = -(ub - ua * c) / (la * s);
                let gb = -(ua - ub * c) / (lb * s);
                let terms = [(oa, ga), (ob, gb), (node, -(ga + gb))];
                acc.push(Kind::AngleMin, pair, theta - tmin, &terms);
                let neg: Vec<(usize, DVec3)> = terms.iter().map(|&(k, g)| (k, -g)).collect();
                acc.push(Kind::AngleMax, pair, tmax - theta, &neg);
                pair += 1;
            }
        }
    }
}

/// Distance minus the member diameter of every pair of members that share no node.
fn member_collisions(robot: &Robot, p: &[DVec3], acc: &mut Acc) {
    let members = &robot.topology.members;
    let mut pair = 0;
    for (i, &[a, b]) in members.iter().enumerate() {
        for &[c, d] in &members[i + 1..] {
            if a == c || a == d || b == c || b == d {
                continue;
            }
            let (s, t) = closest_params(p[a], p[b], p[c], p[d]);
            let (q1, q2) = (p[a].lerp(p[b], s), p[c].lerp(p[d], t));
            let dist = q1.distance(q2);
            let nrm = if dist > 1e-12 {
                (q1 - q2) / dist
            } else {
                DVec3::Z
            };
            acc.push(
                Kind::MemberCollision,
                pair,
                dist - robot.config.member_diameter,
                &[
                    (a, nrm * (1.0 - s)),
                    (b, nrm * s),
                    (c, -nrm * (1.0 - t)),
                    (d, -nrm * t),
                ],
            );
            pair += 1;
        }
    }
}

/// Node clearance, ground contact and member clearance over terrain `t`.
fn clearances(
    robot: &Robot,
    cons: &ConstraintsConfig,
    p: &[DVec3],
    ground: &[usize],
    t: &dyn Ground,
    acc: &mut Acc,
) {
    let under: Vec<Option<(f64, DVec3)>> = p.iter().map(|q| t.surface(q.x, q.y)).collect();
    for node in 0..robot.n() {
        let Some((h, g)) = under[node].map(|s| height(s, p[node])) else {
            acc.push(Kind::NodeClearance, node, -1.0, &[]);
            continue;
        };
        if ground.contains(&node) {
            let sg = if h >= 0.0 { -1.0 } else { 1.0 };
            acc.push(
                Kind::GroundContact,
                node,
                cons.contact_tolerance - h.abs(),
                &[(node, g * sg)],
            );
        } else {
            acc.push(Kind::NodeClearance, node, h, &[(node, g)]);
        }
    }
    let radius = robot.config.member_diameter / 2.0;
    for (m, &[a, b]) in robot.topology.members.iter().enumerate() {
        let clearance = match (under[a], under[b]) {
            (Some(ua), Some(ub)) => t.segment_clearance_over(p[a], p[b], [ua, ub]),
            _ => None,
        };
        match clearance {
            Some(c) => acc.push(
                Kind::MemberClearance,
                m,
                c.distance + radius,
                &[(a, c.normal * (1.0 - c.s)), (b, c.normal * c.s)],
            ),
            None => acc.push(Kind::MemberClearance, m, -1.0, &[]),
        }
    }
}

/// Height of `q` above `surface` (the terrain's height and normal under it) and its
/// gradient in q.
fn height((z, nrm): (f64, DVec3), q: DVec3) -> (f64, DVec3) {
    let nz = nrm.z.max(1e-6);
    (q.z - z, DVec3::new(nrm.x / nz, nrm.y / nz, 1.0))
}

fn manipulability(
    robot: &Robot,
    cons: &ConstraintsConfig,
    p: &[DVec3],
    ground: &[usize],
    acc: &mut Acc,
) {
    let n = robot.n();
    let free: Vec<usize> = (0..n).filter(|i| !ground.contains(i)).collect();
    if free.is_empty() {
        return;
    }
    let rf = robot.ik_jacobian_free(p, ground);
    let svd = rf.clone().svd(true, true);
    let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        return;
    };
    let (k, sigma) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (i, &s)| if s < b.1 { (i, s) } else { b },
            );
    let nf = free.len();
    // Component of the right singular vector at node `i` (zero for ground nodes).
    let v_of = |i: usize| -> DVec3 {
        match free.iter().position(|&f| f == i) {
            Some(c) => DVec3::new(vt[(k, c)], vt[(k, nf + c)], vt[(k, 2 * nf + c)]),
            None => DVec3::ZERO,
        }
    };
    // sigma = u_k^T R v_k; row m of R v is u_m . (v_b - v_a).
    let mut terms = Vec::new();
    for (m, &[a, b]) in robot.topology.members.iter().enumerate() {
        let d = p[b] - p[a];
        let l = d.length();
        let um = d / l;
        let w = v_of(b) - v_of(a);
        let g = (w - um * um.dot(w)) / l * u[(m, k)];
        terms.push((b, g));
        terms.push((a, -g));
    }
    acc.push(Kind::Manipulability, 0, sigma - cons.kappa_min, &terms);
}

fn stability(
    robot: &Robot,
    cons: &ConstraintsConfig,
    p: &[DVec3],
    ground: &[usize],
    acc: &mut Acc,
) {
    let hull = convex_hull(p, ground);
    if hull.len() < 3 {
        return;
    }
    let c = robot.com(p).truncate();
    let total: f64 = (0..robot.n()).map(|i| robot.lumped_mass(i)).sum();
    for e in 0..hull.len() {
        let (ia, ib) = (hull[e], hull[(e + 1) % hull.len()]);
        let (a, b) = (p[ia].truncate(), p[ib].truncate());
        let (ed, w) = (b - a, c - a);
        let len = ed.length();
        let cross = ed.perp_dot(w);
        let d = cross / len;
        let dd_dw = DVec2::new(-ed.y, ed.x) / len;
        let dd_de = DVec2::new(w.y, -w.x) / len - ed * (cross / (len * len * len));
        let lift = |g: DVec2| DVec3::new(g.x, g.y, 0.0);
        let mut terms = vec![(ia, lift(-dd_dw - dd_de)), (ib, lift(dd_de))];
        for i in 0..robot.n() {
            terms.push((i, lift(dd_dw * (robot.lumped_mass(i) / total))));
        }
        acc.push(Kind::Stability, e, d - cons.stability_margin, &terms);
    }
}

/// Signed distance, metres, from the ground projection of the centre of mass to the nearest
/// edge of the support polygon (the convex hull of the ground nodes' projections): positive
/// inside. `None` with fewer than three ground nodes. The stability constraint asks for at
/// least `stability_margin`.
pub fn stability_distance(robot: &Robot, p: &[DVec3], ground: &[usize]) -> Option<f64> {
    let hull = convex_hull(p, ground);
    if hull.len() < 3 {
        return None;
    }
    let c = robot.com(p).truncate();
    (0..hull.len())
        .map(|e| {
            let (a, b) = (
                p[hull[e]].truncate(),
                p[hull[(e + 1) % hull.len()]].truncate(),
            );
            (b - a).perp_dot(c - a) / (b - a).length()
        })
        .reduce(f64::min)
}

/// Ground nodes on the convex hull of their ground projections, counter-clockwise.
pub fn convex_hull(p: &[DVec3], nodes: &[usize]) -> Vec<usize> {
    let mut pts: Vec<usize> = nodes.to_vec();
    pts.sort_by(|&a, &b| {
        (p[a].x, p[a].y)
            .partial_cmp(&(p[b].x, p[b].y))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: usize, a: usize, b: usize| {
        (p[a].truncate() - p[o].truncate()).perp_dot(p[b].truncate() - p[o].truncate())
    };
    let mut hull: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &usize>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Parameters (s, t) in [0, 1] of the closest points of segments a-b and c-d.
pub fn closest_params(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> (f64, f64) {
    let (d1, d2, r) = (b - a, d - c, a - c);
    let (aa, ee, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let cc = d1.dot(r);
    let bb = d1.dot(d2);
    let denom = aa * ee - bb * bb;
    let mut s = if denom > 1e-14 {
        ((bb * f - cc * ee) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (bb * s + f) / ee;
    if t < 0.0 {
        t = 0.0;
        s = (-cc / aa).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((bb - cc) / aa).clamp(0.0, 1.0);
    }
    (s, t)
}

/// A statics result as the force constraints need it.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceState {
    /// Member axial forces, newtons, tension positive; `None` when statics found no solution.
    pub member_forces: Option<Vec<f64>>,
    /// Largest friction ratio ||f|| / (mu N) over the contacts.
    pub max_friction_ratio: f64,
}

/// One statics question: a pose (metres, world frame), its ground nodes, the unit terrain
/// normals under them and the friction coefficient.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticsQuery {
    /// Node positions, metres.
    pub pose: Vec<DVec3>,
    /// Ground nodes.
    pub ground: Vec<usize>,
    /// Unit normal under each ground node, in `ground`'s order.
    pub normals: Vec<DVec3>,
    /// Friction coefficient.
    pub mu: f64,
}

/// Something that answers statics questions: the in-process solver, or a client of the
/// statics plugin.
pub trait StaticsOracle {
    /// Member forces and friction use of `pose` standing on `ground`, with the unit terrain
    /// normals under the ground nodes. `Err` when no answer could be had (transport, bad
    /// input), which is not the same as an infeasible pose.
    fn forces(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
    ) -> Result<ForceState, String> {
        let mu = self.mu();
        self.forces_with_mu(pose, ground, normals, mu)
    }

    /// The friction coefficient [`Self::forces`] uses.
    fn mu(&self) -> f64;

    /// As [`Self::forces`] with another friction coefficient (to measure how far from
    /// standing an infeasible pose is).
    fn forces_with_mu(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
        mu: f64,
    ) -> Result<ForceState, String>;

    /// The answers to `queries`, in order. A remote oracle asks them in batches (a few round
    /// trips instead of one per pose); this default asks one by one.
    fn forces_many(&mut self, queries: &[StaticsQuery]) -> Result<Vec<ForceState>, String> {
        queries
            .iter()
            .map(|q| self.forces_with_mu(&q.pose, &q.ground, &q.normals, q.mu))
            .collect()
    }

    /// [`Self::forces_many`], running `meanwhile` while the answers are being computed: a
    /// remote oracle sends the questions first, so the caller's own work overlaps the
    /// server's; this default runs it first.
    fn forces_many_while(
        &mut self,
        queries: &[StaticsQuery],
        meanwhile: &mut dyn FnMut(),
    ) -> Result<Vec<ForceState>, String> {
        meanwhile();
        self.forces_many(queries)
    }
}

/// Relative accuracy of a friction ratio from the interior-point statics solution: a solved
/// (feasible) problem may report a contact on its cone at 1 + this; that is the cone's
/// boundary, not slipping.
pub const FRICTION_RATIO_TOLERANCE: f64 = 1e-6;

/// Member force and friction margins of a statics result (gradients zero: see
/// [`numeric_gradient`]).
pub fn force_margins(cons: &ConstraintsConfig, n: usize, state: &ForceState) -> Vec<Margin> {
    let zero = || DVector::zeros(3 * n);
    let Some(forces) = &state.member_forces else {
        return vec![Margin {
            kind: Kind::StaticsInfeasible,
            index: 0,
            value: -1.0,
            grad: zero(),
        }];
    };
    let mut out = Vec::with_capacity(2 * forces.len() + 1);
    for (m, &f) in forces.iter().enumerate() {
        out.push(Margin {
            kind: Kind::MemberTension,
            index: m,
            value: cons.f_tens - f,
            grad: zero(),
        });
        out.push(Margin {
            kind: Kind::MemberCompression,
            index: m,
            value: cons.f_comp + f,
            grad: zero(),
        });
    }
    out.push(Margin {
        kind: Kind::Friction,
        index: 0,
        value: 1.0 + FRICTION_RATIO_TOLERANCE - state.max_friction_ratio,
        grad: zero(),
    });
    out
}

/// Central finite-difference gradient of `f` at x over the coordinates `mask` selects
/// (step `h` metres); the other entries are zero.
pub fn numeric_gradient(
    x: &DVector<f64>,
    h: f64,
    mask: impl Fn(usize) -> bool,
    mut f: impl FnMut(&DVector<f64>) -> f64,
) -> DVector<f64> {
    let mut g = DVector::zeros(x.len());
    for i in (0..x.len()).filter(|&i| mask(i)) {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[i] += h;
        xm[i] -= h;
        g[i] = (f(&xp) - f(&xm)) / (2.0 * h);
    }
    g
}

/// True when `m`'s gradient has a component on one of the `free` nodes (of `n`): moving them
/// changes it.
pub fn touches(m: &Margin, free: &[usize], n: usize) -> bool {
    free.iter()
        .any(|&f| (0..3).any(|k| m.grad[xi(n, f, k)].abs() > 1e-12))
}

/// "kind #index by value" for each violation, worst first.
pub fn describe(violations: &[Margin]) -> String {
    let mut v: Vec<&Margin> = violations.iter().collect();
    v.sort_by(|a, b| {
        a.value
            .partial_cmp(&b.value)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    v.iter()
        .take(5)
        .map(|m| format!("{} #{} by {:.3}", m.kind.name(), m.index, -m.value))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{from_x, to_x};
    use crate::RobotConfig;

    /// z = 0.1 x + 0.05 y + 0.02 sin(y): smooth, so gradients are exact.
    struct Wavy;
    impl Ground for Wavy {
        fn surface(&self, x: f64, y: f64) -> Option<(f64, DVec3)> {
            let z = 0.1 * x + 0.05 * y + 0.02 * y.sin();
            let n = DVec3::new(-0.1, -(0.05 + 0.02 * y.cos()), 1.0).normalize();
            Some((z, n))
        }
    }

    fn setup() -> (Robot, ConstraintsConfig, Vec<DVec3>) {
        let r = Robot::new(&RobotConfig::default()).unwrap();
        let mut p = r.nominal_pose();
        for (i, q) in p.iter_mut().enumerate() {
            *q += DVec3::new(
                0.05 * i as f64,
                -0.04 * (i % 3) as f64,
                0.3 + 0.03 * (i % 2) as f64,
            );
        }
        (r, ConstraintsConfig::default(), p)
    }

    #[test]
    fn nominal_pose_is_feasible_with_margin() {
        let r = Robot::new(&RobotConfig::default()).unwrap();
        let p = r.nominal_pose();
        let c = ConstraintsConfig::default();
        let m = geometric_margins(&r, &c, &p, &[0, 1, 2], None);
        assert!(
            m.iter().all(|m| m.value > 0.0),
            "{:?}",
            m.iter().find(|m| m.value <= 0.0)
        );
        let man = m.iter().find(|m| m.kind == Kind::Manipulability).unwrap();
        assert!((man.value - (0.437 - 0.2)).abs() < 1e-3);
        // Centre of mass over the centre of the face: inradius minus margin on each edge.
        let st: Vec<_> = m.iter().filter(|m| m.kind == Kind::Stability).collect();
        assert_eq!(st.len(), 3);
        for s in st {
            assert!((s.value - (0.57735 - 0.1)).abs() < 1e-4);
        }
        let d = stability_distance(&r, &p, &[0, 1, 2]).unwrap();
        assert!((d - 0.57735).abs() < 1e-4, "{d}");
        assert_eq!(stability_distance(&r, &p, &[0, 1]), None);
        // 60 and 90 degree angles only.
        for a in m.iter().filter(|m| m.kind == Kind::AngleMin) {
            let deg = (a.value + 25f64.to_radians()).to_degrees();
            assert!(
                (deg - 60.0).abs() < 1e-9 || (deg - 90.0).abs() < 1e-9,
                "{deg}"
            );
        }
    }

    #[test]
    fn every_gradient_matches_finite_differences() {
        let (r, c, p) = setup();
        let ground = [0usize, 1, 2];
        let base = geometric_margins(&r, &c, &p, &ground, Some(&Wavy));
        let x = to_x(&p);
        let h = 1e-6;
        for (i, m) in base.iter().enumerate() {
            let num = numeric_gradient(
                &x,
                h,
                |_| true,
                |xx| geometric_margins(&r, &c, &from_x(xx), &ground, Some(&Wavy))[i].value,
            );
            let err = (&m.grad - &num).amax();
            // |h| is not differentiable at 0, and the min singular value nor at a repeated one;
            // this pose avoids both.
            assert!(
                err < 1e-5,
                "{:?} {}: analytic vs numeric differ by {err}",
                m.kind,
                m.index
            );
        }
        let kinds: std::collections::BTreeSet<_> = base.iter().map(|m| m.kind).collect();
        for k in [
            Kind::LengthMin,
            Kind::AngleMax,
            Kind::Manipulability,
            Kind::MemberCollision,
            Kind::NodeClearance,
            Kind::GroundContact,
            Kind::MemberClearance,
            Kind::Stability,
        ] {
            assert!(kinds.contains(&k), "{k:?} not exercised");
        }
    }

    #[test]
    fn violations_are_caught() {
        let r = Robot::new(&RobotConfig::default()).unwrap();
        let c = ConstraintsConfig::default();
        let mut p = r.nominal_pose();
        // Stretch node 4 far out: members too long, angles too open, centre of mass shifts.
        p[4] += DVec3::new(2.0, 2.0, 0.0);
        let m = geometric_margins(&r, &c, &p, &[0, 1, 2], None);
        assert!(m.iter().any(|m| m.kind == Kind::LengthMax && m.violated()));
        // Two crossing members collide.
        let q = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.5, -0.5, 0.02),
            DVec3::new(0.5, 0.5, 0.02),
        ];
        let (s, t) = closest_params(q[0], q[1], q[2], q[3]);
        assert!((s - 0.5).abs() < 1e-12 && (t - 0.5).abs() < 1e-12);
        // A node below the terrain and a ground node off it.
        let mut p = r.nominal_pose();
        p[3].z = -0.1;
        p[0].z = 0.02;
        struct Flat;
        impl Ground for Flat {
            fn surface(&self, _: f64, _: f64) -> Option<(f64, DVec3)> {
                Some((0.0, DVec3::Z))
            }
        }
        let m = geometric_margins(&r, &c, &p, &[0, 1, 2], Some(&Flat));
        assert!(m
            .iter()
            .any(|m| m.kind == Kind::NodeClearance && m.index == 3 && m.violated()));
        assert!(m
            .iter()
            .any(|m| m.kind == Kind::GroundContact && m.index == 0 && m.violated()));
    }

    #[test]
    fn force_margins_follow_the_limits() {
        let c = ConstraintsConfig::default();
        let s = ForceState {
            member_forces: Some(vec![150.0, -250.0]),
            max_friction_ratio: 1.2,
        };
        let m = force_margins(&c, 6, &s);
        assert!(m
            .iter()
            .any(|m| m.kind == Kind::MemberTension && m.index == 0 && m.value == -50.0));
        assert!(m
            .iter()
            .any(|m| m.kind == Kind::MemberCompression && m.index == 1 && m.value == -50.0));
        assert!(m.iter().any(|m| m.kind == Kind::Friction
            && (m.value - (FRICTION_RATIO_TOLERANCE - 0.2)).abs() < 1e-12));
    }
}
