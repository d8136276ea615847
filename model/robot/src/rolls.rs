//! The rolls of a truss, their classes under the symmetries of the nominal shape, and whether
//! the truss can roll within Table I at all: the verdict the planner and MPT both give before
//! any search.
//!
//! A roll is a face the truss stands on, counter-clockwise seen from above, and one of its
//! edges ([`Roll`]). Two rolls are of one class when a relabelling of the nodes maps the
//! first's face, edge and landing node onto the second's and keeps every member a member and
//! every distance of the nominal shape (a symmetry of the body). The octahedron has one class
//! (its 24 rotations carry any roll onto any other), the icosahedron one, the deltahedra that
//! are not face-transitive several. A roll cannot be made ([`can_roll`]) when its start or end
//! face cannot stand (the centre of mass closer than the stability margin to an edge of the
//! face, or outside it), when no node is free to hold the centre of mass while the front node
//! lands (the tetrahedron), or when its four-foot stance on flat ground breaks a bound among
//! the feet alone (the triangular bipyramid rolling over an apex's edge: the lifting and the
//! landing node are joined, 3.46 m apart).

use std::fmt;

use glam::DVec3;

use crate::constraints::{describe, geometric_margins, touches, Margin};
use crate::{ConstraintsConfig, Robot};

/// Distance (metres) within which two distances of the nominal shape count as equal.
const SAME: f64 = 1e-6;

/// A roll: standing on face `start` = [c, a, b] (counter-clockwise seen from above), over
/// edge (a, b), onto face (a, `front`, b).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Roll {
    /// Ground nodes at the start, counter-clockwise: [c, a, b].
    pub start: [usize; 3],
    /// The node that lands.
    pub front: usize,
}

impl Roll {
    /// The roll the nominal pose starts: [`Robot::nominal_pose`] on its rest face (c, a, b)
    /// over edge (a, b); for the octahedron (0, 1, 2) over (1, 2), node 3 landing.
    pub fn first(robot: &Robot) -> Option<Roll> {
        let [c, a, b] = robot.rest_face();
        let front = robot.topology.across(a, b, c)?;
        Some(Roll {
            start: [c, a, b],
            front,
        })
    }

    /// Ground nodes at the end, counter-clockwise: [a, front, b].
    pub fn end(&self) -> [usize; 3] {
        [self.start[1], self.front, self.start[2]]
    }

    /// The four ground nodes of the transient phase: [c, a, b, front].
    pub fn four(&self) -> [usize; 4] {
        let [c, a, b] = self.start;
        [c, a, b, self.front]
    }

    /// The edge rolled over, its lower node first.
    fn edge(&self) -> (usize, usize) {
        let [_, a, b] = self.start;
        (a.min(b), a.max(b))
    }
}

impl fmt::Display for Roll {
    /// "from face (c, a, b) over edge (a, b)".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [c, a, b] = self.start;
        write!(f, "from face ({c}, {a}, {b}) over edge ({a}, {b})")
    }
}

/// Every roll of `robot`: each face counter-clockwise in its standing pose, over each of its
/// edges, the rest face first and starting with [`Roll::first`].
pub fn rolls(robot: &Robot) -> Vec<Roll> {
    let rest = robot.rest_face();
    let mut faces = vec![rest];
    for &f in &robot.topology.faces {
        if f != sorted(rest) {
            faces.push(robot.counter_clockwise(f));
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

/// Every roll of `robot` sorted into classes: each class's first roll and its number of rolls,
/// the class of [`Roll::first`] first.
pub fn classes(robot: &Robot) -> Vec<(Roll, usize)> {
    let mut out: Vec<(Roll, usize)> = Vec::new();
    for roll in rolls(robot) {
        match out
            .iter_mut()
            .find(|(r, _)| symmetry(robot, *r, roll).is_some())
        {
            Some((_, members)) => *members += 1,
            None => out.push((roll, 1)),
        }
    }
    out
}

/// `Err` with the reason when `roll` cannot be made whatever the free nodes do: a face that
/// cannot stand, no free node to hold the centre of mass, or a bound broken among the four
/// feet on flat ground.
pub fn can_roll(robot: &Robot, cons: &ConstraintsConfig, roll: Roll) -> Result<(), String> {
    for (what, face) in [("start", roll.start), ("end", roll.end())] {
        let margin = robot.nominal_margin(face);
        if margin < cons.stability_margin {
            return Err(format!(
                "the {what} face {face:?} leaves the centre of mass {margin:.3} m from its \
                 nearest edge (stability margin {} m)",
                cons.stability_margin
            ));
        }
    }
    if robot.n() <= 4 {
        return Err(format!(
            "while node {} lands no free node is left to hold the centre of mass",
            roll.front
        ));
    }
    stance_holds(robot, cons, roll)
}

/// The four-foot stance of `roll` on flat ground (the transient phase: the nominal shape on
/// the start face, the front node landed on the mirror image of c across the edge): `Err`
/// naming the Table I bounds it breaks among the four feet, which no motion of the free nodes
/// mends. The planner's stance rule makes the same test on the terrain.
fn stance_holds(robot: &Robot, cons: &ConstraintsConfig, roll: Roll) -> Result<(), String> {
    let [c, a, b] = roll.start;
    let mut stance = robot.standing_on(roll.start);
    stance[roll.front] = stance[a] + stance[b] - stance[c];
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

/// `Some(reason)` when `robot` cannot travel within `cons` whatever the ground: no class of
/// rolls can be made, or the ones that can lead but back and forth over one edge. The reason
/// names the topology and each class.
pub fn refusal(robot: &Robot, cons: &ConstraintsConfig) -> Option<String> {
    let verdicts: Vec<(Roll, Result<(), String>)> = classes(robot)
        .into_iter()
        .map(|(r, _)| (r, can_roll(robot, cons, r)))
        .collect();
    let why = || {
        let each = verdicts.iter().map(|(r, v)| match v {
            Ok(()) => format!("{r}: can be made"),
            Err(e) => format!("{r}: {e}"),
        });
        each.collect::<Vec<_>>().join("; ")
    };
    let rollable =
        |x: Roll| (verdicts.iter()).any(|(r, v)| v.is_ok() && symmetry(robot, *r, x).is_some());
    if verdicts.iter().all(|(_, v)| v.is_err()) {
        return Some(no_roll(robot, &why()));
    }
    (!travels(robot, rollable)).then(|| cannot_travel(robot, &why()))
}

/// The reason of a truss none of whose rolls can be made; `each` names every class's.
pub fn no_roll(robot: &Robot, each: &str) -> String {
    let name = robot.topology_name();
    format!("{name}: no roll keeps Table I without tipping: {each}")
}

/// The reason of a truss that can but rock; `each` names every class's verdict.
pub fn cannot_travel(robot: &Robot, each: &str) -> String {
    format!(
        "{}: cannot travel: every face it can reach rolls over one edge only, so it can but \
         rock back and forth: {each}",
        robot.topology_name()
    )
}

/// True when the truss can travel with the rolls `rollable` accepts: from the rest face, one
/// of them leads to a face from which another, over a different edge, goes on.
pub fn travels(robot: &Robot, rollable: impl Fn(Roll) -> bool) -> bool {
    let all: Vec<Roll> = rolls(robot).into_iter().filter(|&r| rollable(r)).collect();
    let mut queue = vec![(sorted(robot.rest_face()), None)];
    let mut seen = queue.clone();
    while let Some((face, entered)) = queue.pop() {
        for r in all.iter().filter(|r| sorted(r.start) == face) {
            if Some(r.edge()) == entered {
                continue;
            }
            if entered.is_some() {
                return true;
            }
            let next = (sorted(r.end()), Some(r.edge()));
            if !seen.contains(&next) {
                seen.push(next);
                queue.push(next);
            }
        }
    }
    false
}

fn sorted(mut f: [usize; 3]) -> [usize; 3] {
    f.sort_unstable();
    f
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
