//! What both planners share: the start polygon, FootGen over a polygon's edges, and
//! MakePolygon + FindPose + ConsViolation for one new foot.

use std::collections::HashMap;
use std::time::Instant;

use glam::{DVec2, DVec3};
use vtt_robot::constraints::StaticsOracle;
use vtt_schemas::TriangleClass;

use crate::polygon::{ccw, find_pose, foot_candidate, rolling_node, start_feet};
use crate::validity::describe;
use crate::{PlanError, Polygon, Validity};

/// A foot FootGen found for one edge of one polygon.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Polygon it grows from.
    pub parent: u32,
    /// Edge of the parent it rolls over.
    pub edge: usize,
    /// The foot at L_nom from both edge feet.
    pub foot: DVec3,
    /// The node that lands on it.
    pub node: usize,
    /// Failed attempts so far.
    pub attempts: u32,
}

/// Why one expansion produced no polygon (counted, not fatal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rejection {
    /// The foot is off the terrain or on excluded ground.
    Ground,
    /// A polygon of the tree already stands (nearly) there.
    Duplicate,
    /// The nominal pose violates a constraint.
    Constraint,
}

/// The search state both planners build on.
pub struct Expander<'a> {
    /// Validity checking.
    pub validity: Validity<'a>,
    /// Statics.
    pub statics: &'a mut dyn StaticsOracle,
    /// Statics questions asked (one per geometrically valid pose).
    pub statics_calls: u64,
    /// Polygons whose centroids lie closer than this to an existing one are duplicates, m.
    pub duplicate_radius: f64,
    cells: HashMap<(i64, i64), Vec<DVec3>>,
    started: Instant,
}

impl<'a> Expander<'a> {
    /// A new search state.
    pub fn new(
        validity: Validity<'a>,
        statics: &'a mut dyn StaticsOracle,
        duplicate_radius: f64,
    ) -> Self {
        Self {
            validity,
            statics,
            statics_calls: 0,
            duplicate_radius: duplicate_radius.max(1e-6),
            cells: HashMap::new(),
            started: Instant::now(),
        }
    }

    /// Seconds since the search started.
    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    fn cell(&self, p: DVec3) -> (i64, i64) {
        let r = self.duplicate_radius;
        ((p.x / r).floor() as i64, (p.y / r).floor() as i64)
    }

    fn is_duplicate(&self, c: DVec3) -> bool {
        let (i, j) = self.cell(c);
        (-1..=1).any(|di| {
            (-1..=1).any(|dj| {
                self.cells.get(&(i + di, j + dj)).is_some_and(|v| {
                    v.iter()
                        .any(|q| q.truncate().distance(c.truncate()) < self.duplicate_radius)
                })
            })
        })
    }

    /// Records an added polygon for duplicate detection.
    pub fn record(&mut self, p: &Polygon) {
        let c = p.centroid();
        let key = self.cell(c);
        self.cells.entry(key).or_default().push(c);
    }

    /// Checks the goal and builds the start polygon: the nominal pose around `start`.
    pub fn start(&mut self, start: DVec2, goal: DVec2) -> Result<Polygon, PlanError> {
        let t = self.validity.terrain;
        match t.surface_at(goal.x, goal.y) {
            None => return Err(PlanError::GoalOutside(goal.to_array())),
            Some(s) if s.class == TriangleClass::ExcludedSteep => {
                return Err(PlanError::GoalExcluded(goal.to_array()))
            }
            _ => {}
        }
        let robot = self.validity.robot;
        let (feet, nodes) =
            start_feet(robot, t, start, goal).ok_or(PlanError::StartOutside(start.to_array()))?;
        let pose = find_pose(robot, &feet, &nodes);
        let (v, asked) = self.validity.violations(&pose, &nodes, self.statics)?;
        self.statics_calls += asked as u64;
        if !v.is_empty() {
            return Err(PlanError::StartInfeasible(describe(&v)));
        }
        let p = Polygon {
            id: 0,
            parent: None,
            feet,
            nodes,
            parent_edge: None,
            pose,
        };
        self.record(&p);
        Ok(p)
    }

    /// FootGen: the candidate feet of every edge of `p` except the one toward its parent.
    pub fn candidates(&self, p: &Polygon) -> Vec<Candidate> {
        let l = self.validity.robot.config.l_nom;
        (0..3)
            .filter(|&k| Some(k) != p.parent_edge)
            .filter_map(|k| {
                let (a, b, c) = (k, (k + 1) % 3, (k + 2) % 3);
                let node = rolling_node(self.validity.robot, p.nodes[a], p.nodes[b], p.nodes[c])?;
                let foot =
                    foot_candidate(self.validity.terrain, p.feet[a], p.feet[b], p.feet[c], l)?;
                Some(Candidate {
                    parent: p.id,
                    edge: k,
                    foot,
                    node,
                    attempts: 0,
                })
            })
            .collect()
    }

    /// `foot` moved `margin` metres toward `target` in the ground plane and put back on the
    /// terrain; `None` off the terrain or on excluded ground.
    pub fn distort(&self, foot: DVec3, target: DVec2, margin: f64) -> Option<DVec3> {
        let d = target - foot.truncate();
        let len = d.length();
        let q = if len > 1e-12 {
            foot.truncate() + d * (margin.min(len) / len)
        } else {
            foot.truncate()
        };
        let s = self.validity.terrain.surface_at(q.x, q.y)?;
        s.class.is_standable().then(|| DVec3::from_array(s.p))
    }

    /// MakePolygon + FindPose + ConsViolation: the polygon with id `id` rolling from `parent`
    /// over `edge` onto `foot` (node `node`), or why not.
    pub fn make(
        &mut self,
        parent: &Polygon,
        edge: usize,
        foot: DVec3,
        node: usize,
        id: u32,
    ) -> Result<Result<Polygon, Rejection>, PlanError> {
        let t = self.validity.terrain;
        match t.surface_at(foot.x, foot.y) {
            Some(s) if s.class.is_standable() => {}
            _ => return Ok(Err(Rejection::Ground)),
        }
        let (a, b) = (edge, (edge + 1) % 3);
        let (feet, nodes) = ccw(
            [parent.feet[a], parent.feet[b], foot],
            [parent.nodes[a], parent.nodes[b], node],
        );
        let centroid = (feet[0] + feet[1] + feet[2]) / 3.0;
        if self.is_duplicate(centroid) {
            return Ok(Err(Rejection::Duplicate));
        }
        let pose = find_pose(self.validity.robot, &feet, &nodes);
        let (v, asked) = self.validity.violations(&pose, &nodes, self.statics)?;
        self.statics_calls += asked as u64;
        if !v.is_empty() {
            return Ok(Err(Rejection::Constraint));
        }
        let parent_edge = (0..3).find(|&k| {
            let e = [nodes[k], nodes[(k + 1) % 3]];
            e.contains(&parent.nodes[a]) && e.contains(&parent.nodes[b])
        });
        Ok(Ok(Polygon {
            id,
            parent: Some(parent.id),
            feet,
            nodes,
            parent_edge,
            pose,
        }))
    }
}

/// ExtractSequence: ids from the root to `last`.
pub fn extract_sequence(tree: &[Polygon], last: u32) -> Vec<u32> {
    let mut seq = vec![last];
    let mut cur = last;
    while let Some(p) = tree[cur as usize].parent {
        seq.push(p);
        cur = p;
    }
    seq.reverse();
    seq
}
