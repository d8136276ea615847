//! The primitives of a truss: one per class of rolls that a symmetry of the nominal shape maps
//! onto each other, and MatchNode (paper Algorithm 2) as that symmetry.
//!
//! A roll is a face the truss stands on, counter-clockwise seen from above, and one of its
//! edges ([`Roll`]). Two rolls are of one class when a relabelling of the nodes maps the
//! first's face, edge and landing node onto the second's and keeps every member a member and
//! every distance of the nominal shape (a symmetry of the body). The octahedron has one class
//! (its 24 rotations carry any roll onto any other), the icosahedron one, the snub disphenoid
//! and the other deltahedra that are not face-transitive several. A class whose start or end
//! face cannot stand (the centre of mass closer than the stability margin to an edge of the
//! face, or outside it), whose four-foot stance on flat ground breaks a bound among the feet
//! alone (the triangular bipyramid rolling over an apex's edge: the lifting and the landing
//! node are joined, 3.46 m apart), or whose primitive cannot be generated, has no primitive: a
//! step of that class is refused. A truss with no primitive at all, or that cannot travel
//! with the ones it has, is refused before any search.

use glam::DVec3;
use vtt_robot::constraints::{describe, geometric_margins, touches, Margin};
use vtt_robot::{ConstraintsConfig, Robot};

use crate::primitive::{Primitive, PrimitiveError, PrimitiveParams, Roll};

/// Distance (metres) within which two distances of the nominal shape count as equal.
const SAME: f64 = 1e-6;

/// One class of rolls: its first roll and that roll's primitive, or why it has none.
#[derive(Debug, Clone, PartialEq)]
pub struct RollClass {
    /// The first roll of the class, in the robot's labels.
    pub roll: Roll,
    /// The primitive of `roll`, or why there is none.
    pub primitive: Result<Primitive, String>,
    /// Rolls of the class.
    pub members: usize,
}

/// The primitives of a truss, one per class of rolls.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitives {
    /// The classes; the first is [`Primitive::first_roll`]'s.
    pub classes: Vec<RollClass>,
    /// Seconds between frames.
    pub dt: f64,
}

impl Primitives {
    /// Every roll of `robot` sorted into classes, each class's primitive generated. `Err`
    /// naming the topology and each class's reason when no class has a primitive (the truss
    /// cannot roll within Table I without tipping).
    pub fn generate(
        robot: &Robot,
        cons: &ConstraintsConfig,
        params: &PrimitiveParams,
    ) -> Result<Self, PrimitiveError> {
        let first = Primitive::generate(robot, cons, params);
        let mut classes: Vec<RollClass> = Vec::new();
        for roll in rolls(robot) {
            if let Some(c) = classes
                .iter_mut()
                .find(|c| symmetry(robot, c.roll, roll).is_some())
            {
                c.members += 1;
                continue;
            }
            let primitive = if classes.is_empty() {
                first.clone().map_err(|e| e.0)
            } else {
                class_primitive(robot, cons, params, roll)
            };
            classes.push(RollClass {
                roll,
                primitive,
                members: 1,
            });
        }
        let why = || classes.iter().map(|c| c.describe()).collect::<Vec<_>>();
        if classes.iter().all(|c| c.primitive.is_err()) {
            return Err(PrimitiveError(format!(
                "{}: no roll keeps Table I without tipping: {}",
                robot.topology_name(),
                why().join("; ")
            )));
        }
        if !travels(robot, &classes) {
            return Err(PrimitiveError(format!(
                "{}: cannot travel: every face it can reach rolls over one edge only, so it \
                 can but rock back and forth: {}",
                robot.topology_name(),
                why().join("; ")
            )));
        }
        Ok(Self {
            classes,
            dt: params.dt,
        })
    }

    /// MatchNode for `roll`: its class's primitive and `perm`, where `perm[j]` is the robot
    /// node that plays node j of that primitive; `Err` with the reason when the class has no
    /// primitive; `None` when `roll` is no roll of the truss.
    pub fn matching(
        &self,
        robot: &Robot,
        roll: Roll,
    ) -> Option<Result<(&Primitive, Vec<usize>), String>> {
        self.classes.iter().find_map(|c| {
            let perm = symmetry(robot, c.roll, roll)?;
            Some(match &c.primitive {
                Ok(p) => Ok((p, perm)),
                Err(why) => Err(c.describe_with(why)),
            })
        })
    }
}

impl RollClass {
    /// One line: the roll and its frames, or why it has none.
    pub fn describe(&self) -> String {
        match &self.primitive {
            Ok(p) => format!("{}: {} frames", roll_text(self.roll), p.frames.len()),
            Err(why) => self.describe_with(why),
        }
    }

    fn describe_with(&self, why: &str) -> String {
        format!("{}: {why}", roll_text(self.roll))
    }
}

/// "from face (c, a, b) over edge (a, b)".
fn roll_text(r: Roll) -> String {
    let [c, a, b] = r.start;
    format!("from face ({c}, {a}, {b}) over edge ({a}, {b})")
}

/// The primitive of a roll that is not the first, or why it has none.
fn class_primitive(
    robot: &Robot,
    cons: &ConstraintsConfig,
    params: &PrimitiveParams,
    roll: Roll,
) -> Result<Primitive, String> {
    for (what, face) in [("start", roll.start), ("end", roll.end())] {
        let margin = robot.face_margin(&robot.standing_on(face), face);
        if margin < cons.stability_margin {
            return Err(format!(
                "the {what} face {face:?} leaves the centre of mass {margin:.3} m from its \
                 nearest edge (stability margin {} m)",
                cons.stability_margin
            ));
        }
    }
    let x = robot.standing_on(roll.start);
    stance_holds(robot, cons, roll, &x)?;
    Primitive::generate_roll(robot, cons, params, roll, x).map_err(|e| e.0)
}

/// The four-foot stance of `roll` on flat ground (the transient phase: the nominal pose `x` on
/// the start face, the front node landed on the mirror image of c across the edge): `Err`
/// naming the Table I bounds it breaks that no free node can change (a member between two of
/// the four feet too long, an angle among them), which no motion of the free nodes mends.
/// The planner's stance rule makes the same test on the terrain.
fn stance_holds(
    robot: &Robot,
    cons: &ConstraintsConfig,
    roll: Roll,
    x: &[DVec3],
) -> Result<(), String> {
    let [c, a, b] = roll.start;
    let mut stance = x.to_vec();
    stance[roll.front] = x[a] + x[b] - x[c];
    let four = roll.four();
    let free: Vec<usize> = (0..robot.n()).filter(|i| !four.contains(i)).collect();
    let stuck: Vec<Margin> = geometric_margins(robot, cons, &stance, &four, None)
        .into_iter()
        .filter(|m| m.violated() && !touches(m, &free, robot.n()))
        .collect();
    match stuck.is_empty() {
        true => Ok(()),
        false => Err(format!(
            "with node {} landed at L_nom from the edge, the four feet break {}",
            roll.front,
            describe(&stuck)
        )),
    }
}

/// True when the truss can travel: from the rest face, some roll with a primitive leads to a
/// face from which another roll with a primitive, over a different edge, goes on (a truss
/// whose every face rolls over one edge only can but rock back and forth).
fn travels(robot: &Robot, classes: &[RollClass]) -> bool {
    let rollable = |r: Roll| {
        classes
            .iter()
            .any(|c| c.primitive.is_ok() && symmetry(robot, c.roll, r).is_some())
    };
    let all: Vec<Roll> = rolls(robot).into_iter().filter(|&r| rollable(r)).collect();
    let key = |f: [usize; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let edge = |r: &Roll| (r.start[1].min(r.start[2]), r.start[1].max(r.start[2]));
    let mut queue = vec![(key(robot.rest_face()), None)];
    let mut seen = queue.clone();
    while let Some((face, entered)) = queue.pop() {
        for r in all.iter().filter(|r| key(r.start) == face) {
            if Some(edge(r)) == entered {
                continue;
            }
            if entered.is_some() {
                return true;
            }
            let next = (key(r.end()), Some(edge(r)));
            if !seen.contains(&next) {
                seen.push(next);
                queue.push(next);
            }
        }
    }
    false
}

/// Every roll of `robot`: each face counter-clockwise in its standing pose, over each of its
/// edges, the rest face first and starting with [`Primitive::first_roll`].
pub fn rolls(robot: &Robot) -> Vec<Roll> {
    let rest = robot.rest_face();
    let mut faces = vec![rest];
    for &f in &robot.topology.faces {
        let mut sorted = rest;
        sorted.sort_unstable();
        if f != sorted {
            faces.push(counter_clockwise(robot, f));
        }
    }
    let mut out = Vec::new();
    for f in faces {
        for k in 0..3 {
            let start = [f[k], f[(k + 1) % 3], f[(k + 2) % 3]];
            if let Some(front) = robot.topology.across(start[1], start[2], start[0]) {
                out.push(Roll { start, front });
            }
        }
    }
    out
}

/// `face` ordered counter-clockwise seen from above when the nominal shape stands on it.
fn counter_clockwise(robot: &Robot, [a, b, c]: [usize; 3]) -> [usize; 3] {
    let p = robot.standing_on([a, b, c]);
    if (p[b] - p[a]).truncate().perp_dot((p[c] - p[a]).truncate()) >= 0.0 {
        [a, b, c]
    } else {
        [a, c, b]
    }
}

/// The symmetry of the nominal shape carrying roll `from` onto roll `to`, as `perm[j]` =
/// the image of node j; `None` when there is none.
pub fn symmetry(robot: &Robot, from: Roll, to: Roll) -> Option<Vec<usize>> {
    let shape = robot.shape();
    let mut perm = vec![usize::MAX; robot.n()];
    for (v, u) in from.four().into_iter().zip(to.four()) {
        if perm[v] != usize::MAX || perm.contains(&u) || !keeps_distances(robot, shape, &perm, v, u)
        {
            return None;
        }
        perm[v] = u;
    }
    extend(robot, shape, &mut perm).then_some(perm)
}

/// Completes `perm` (unassigned: `usize::MAX`) node by node, backtracking, keeping every
/// distance of `shape` between assigned nodes; false when no completion exists.
fn extend(robot: &Robot, shape: &[DVec3], perm: &mut [usize]) -> bool {
    let Some(v) = perm.iter().position(|&p| p == usize::MAX) else {
        return true;
    };
    for u in 0..robot.n() {
        if perm.contains(&u) || !keeps_distances(robot, shape, perm, v, u) {
            continue;
        }
        perm[v] = u;
        if extend(robot, shape, perm) {
            return true;
        }
        perm[v] = usize::MAX;
    }
    false
}

/// True when mapping `v` to `u` keeps its distance to every assigned node, and whether it is
/// joined to it by a member.
fn keeps_distances(robot: &Robot, shape: &[DVec3], perm: &[usize], v: usize, u: usize) -> bool {
    let t = &robot.topology;
    (0..perm.len()).filter(|&w| perm[w] != usize::MAX).all(|w| {
        let joined = t.member_between(v, w).is_some() == t.member_between(u, perm[w]).is_some();
        let d = shape[v].distance(shape[w]) - shape[u].distance(shape[perm[w]]);
        joined && d.abs() < SAME
    })
}
