//! `vtt verify DIR [--graph G]`: an independent judge of a written plan.
//!
//! Reads `DIR/plan.json`, `DIR/lengths.csv` and `DIR/terrain.obj` and judges them by the
//! limits and robot of the graph it is given, or the paper's Table I ([`judge`]), never by the
//! limits the plan records: those may only be as tight or tighter. Checks that the trajectory
//! is the sequence's ([`chain`]): frame 0 in S_0's pose, each polygon stood on in order,
//! consecutive polygons sharing an edge, the last frame on the last polygon with the goal
//! inside. Every frame against every constraint of Table I and the stability margin (the
//! robot model's margins; statics re-solved by eq. (4) as written, the full program, with the
//! exact friction cone), the member forces it re-derives compared with the plan's
//! `member_forces`; ground nodes stay fixed while in contact, no node moves more than
//! `max_frame_step` between frames, and the lengths written (plan.json, lengths.csv: one row
//! per frame) are those of the node positions. With a graph, `terrain.obj` must be the
//! graph's terrain rebuilt.

pub mod chain;
pub mod judge;

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, DVec3};
use vtt_mpt::plan_file::{PlanFile, PlanFrame};
use vtt_robot::constraints::{force_margins, geometric_margins, StaticsOracle};
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_statics::{Formulation, FrictionModel, StaticsSolver};
use vtt_terrain::TerrainQuery;

pub use judge::Judge;

/// Largest accepted difference between a member force in the plan and the judge's, as a
/// fraction of (1 N + the robot's weight): both are minimum-norm solutions of the same
/// program, equal to the solvers' tolerance.
pub const FORCE_TOLERANCE: f64 = 1e-4;

/// Counts of violations by kind.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VerifyReport {
    /// Frames checked.
    pub frames: usize,
    /// Violations by kind (only kinds that occurred).
    pub violations: BTreeMap<String, usize>,
    /// The first violations found: (kind, frame, margin value or 0).
    pub examples: Vec<(String, usize, f64)>,
    /// Plan-level findings, one line each (a loosened limit, a broken chain).
    pub findings: Vec<String>,
    /// Largest |plan member force - judge's| over all frames, newtons.
    pub worst_force_difference: f64,
}

/// How many violations are kept as examples.
const EXAMPLES: usize = 20;

impl VerifyReport {
    /// Total violations.
    pub fn total(&self) -> usize {
        self.violations.values().sum()
    }

    fn add(&mut self, kind: &str) {
        self.add_at(kind, usize::MAX, 0.0);
    }

    fn finding(&mut self, kind: &str, line: String) {
        self.add(kind);
        self.findings.push(line);
    }

    fn add_at(&mut self, kind: &str, frame: usize, value: f64) {
        *self.violations.entry(kind.to_string()).or_insert(0) += 1;
        if self.examples.len() < EXAMPLES {
            self.examples.push((kind.to_string(), frame, value));
        }
    }
}

fn contains(feet: &[[f64; 3]], q: DVec2) -> bool {
    if feet.len() != 3 {
        return false;
    }
    let p: Vec<DVec2> = feet.iter().map(|f| DVec2::new(f[0], f[1])).collect();
    let orient = (p[1] - p[0]).perp_dot(p[2] - p[0]).signum();
    (0..3).all(|k| orient * (p[(k + 1) % 3] - p[k]).perp_dot(q - p[k]) >= -1e-9)
}

/// Judges the plan in `dir` by `judge`. `Err` when the files cannot be read at all.
pub fn verify(dir: &Path, judge: &Judge) -> Result<VerifyReport, String> {
    let plan = PlanFile::read(&dir.join("plan.json"))?;
    let obj = dir.join("terrain.obj");
    let mesh = vtt_terrain::load::load(&obj, 1.0, 1.0).map_err(|e| e.to_string())?;
    let mut r = VerifyReport {
        frames: plan.trajectory.frames.len(),
        ..Default::default()
    };
    if let Some(rebuilt) = &judge.terrain {
        if !judge::same_mesh(&mesh, rebuilt) {
            r.finding(
                "terrain_differs",
                format!("{} is not the terrain of {}", obj.display(), judge.source),
            );
        }
    }
    let terrain = TerrainQuery::new(mesh).map_err(|e| e.to_string())?;
    let robot = Robot::new(&judge.robot)?;
    let cons = &judge.cons;
    for line in judge::loosened(&plan.constraints, cons) {
        r.finding("limit_loosened", line);
    }
    for line in judge::robot_differences(&plan.robot.config(), &judge.robot) {
        r.finding("robot_differs", line);
    }
    for (kind, line) in chain::check(&plan.sequence, &plan.trajectory.frames) {
        r.finding(kind, line);
    }
    let statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone)
        .with_formulation(Formulation::Full);

    match (plan.sequence.first(), plan.sequence.last()) {
        (Some(first), Some(last)) => {
            if !contains(&first.feet, DVec2::from_array(plan.start)) {
                r.add("start_not_in_first_polygon");
            }
            if !contains(&last.feet, DVec2::from_array(plan.goal)) {
                r.add("goal_not_in_last_polygon");
            }
        }
        _ => r.add("empty_sequence"),
    }
    if plan.trajectory.frames.is_empty() {
        r.add("empty_trajectory");
    }

    let csv = std::fs::read_to_string(dir.join("lengths.csv")).unwrap_or_default();
    let csv_rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect())
        .collect();
    if csv_rows.len() != plan.trajectory.frames.len() {
        r.add("lengths_csv_mismatch");
    }

    let frames = &plan.trajectory.frames;
    let each = |statics: &mut StaticsSolver, k: usize| {
        let row = csv_rows.get(k).map(Vec::as_slice);
        frame_findings(&robot, cons, &terrain, statics, &frames[k], row)
    };
    // Frames are independent: judged in parallel, one solver per thread, merged in order.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = frames.len().div_ceil(threads).max(1);
    let per_frame: Vec<FrameFindings> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..frames.len())
            .step_by(chunk)
            .map(|from| {
                let mut statics = statics.clone();
                let each = &each;
                scope.spawn(move || {
                    (from..(from + chunk).min(frames.len()))
                        .map(|k| each(&mut statics, k))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("a verify worker panicked"))
            .collect()
    });
    for (k, found) in per_frame.into_iter().enumerate() {
        for (kind, value) in found.violations {
            r.add_at(&kind, k, value);
        }
        r.worst_force_difference = r.worst_force_difference.max(found.worst_force);
    }
    continuity(&robot, cons, frames, &mut r);
    Ok(r)
}

/// What one frame violates on its own: (kind, margin or 0), and its worst member force
/// difference, newtons.
#[derive(Default)]
struct FrameFindings {
    violations: Vec<(String, f64)>,
    worst_force: f64,
}

/// Every check of one frame that needs no other frame: the constraints, statics and member
/// forces, the lengths written in plan.json and in its `lengths.csv` row.
fn frame_findings(
    robot: &Robot,
    cons: &ConstraintsConfig,
    terrain: &TerrainQuery,
    statics: &mut StaticsSolver,
    f: &PlanFrame,
    csv_row: Option<&[f64]>,
) -> FrameFindings {
    let n = robot.n();
    let mut out = FrameFindings::default();
    let mut add = |kind: &str, value: f64| out.violations.push((kind.to_string(), value));
    let Some(nodes) = well_formed(f, n) else {
        add("malformed_frame", 0.0);
        return out;
    };
    for m in geometric_margins(robot, cons, &nodes, &f.ground_nodes, Some(terrain)) {
        if m.violated() {
            add(m.kind.name(), m.value);
        }
    }
    match terrain
        .normals_under(&nodes, &f.ground_nodes)
        .map(|nr| statics.forces(&nodes, &f.ground_nodes, &nr))
    {
        Some(Ok(state)) => {
            for m in force_margins(cons, n, &state) {
                if m.violated() {
                    add(m.kind.name(), m.value);
                }
            }
            let worst = force_difference(&f.member_forces, state.member_forces.as_deref());
            if worst > FORCE_TOLERANCE * (1.0 + robot.weight()) {
                add("member_force_mismatch", worst);
            }
            out.worst_force = worst;
        }
        Some(Err(_)) => add("statics_refused", 0.0),
        None => add("ground_node_off_terrain", 0.0),
    }
    let lengths = robot.lengths(&nodes);
    let matches = |ls: &[f64]| {
        ls.len() == lengths.len() && ls.iter().zip(&lengths).all(|(a, b)| (a - b).abs() < 1e-6)
    };
    if !matches(&f.lengths) {
        add("lengths_mismatch", 0.0);
    }
    if let Some(row) = csv_row {
        if row.len() != lengths.len() + 1 || !matches(&row[1..]) || (row[0] - f.t).abs() > 1e-9 {
            add("lengths_csv_mismatch", 0.0);
        }
    }
    out
}

/// The frame's node positions when it is well formed: `n` finite nodes, ground nodes among
/// them.
fn well_formed(f: &PlanFrame, n: usize) -> Option<Vec<DVec3>> {
    let nodes: Vec<DVec3> = f.nodes.iter().map(|&p| DVec3::from_array(p)).collect();
    (nodes.len() == n
        && nodes.iter().all(|p| p.is_finite())
        && !f.ground_nodes.is_empty()
        && f.ground_nodes.iter().all(|&g| g < n))
    .then_some(nodes)
}

/// Checks between consecutive well-formed frames: no node moves more than `max_frame_step`,
/// and a ground node in contact in both does not move.
fn continuity(robot: &Robot, cons: &ConstraintsConfig, frames: &[PlanFrame], r: &mut VerifyReport) {
    let mut prev: Option<(Vec<DVec3>, &[usize])> = None;
    for (k, f) in frames.iter().enumerate() {
        let Some(nodes) = well_formed(f, robot.n()) else {
            prev = None;
            continue;
        };
        if let Some((pn, pg)) = &prev {
            let step = nodes
                .iter()
                .zip(pn)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f64::max);
            if step > cons.max_frame_step {
                r.add_at("frame_step", k, cons.max_frame_step - step);
            }
            if f.ground_nodes
                .iter()
                .any(|g| pg.contains(g) && nodes[*g].distance(pn[*g]) > 1e-9)
            {
                r.add_at("ground_node_moved", k, 0.0);
            }
        }
        prev = Some((nodes, &f.ground_nodes));
    }
}

/// Largest difference between the plan's member forces and the judge's, newtons; infinite
/// when one has forces and the other none, or they differ in count.
fn force_difference(plan: &[f64], judge: Option<&[f64]>) -> f64 {
    match judge {
        Some(j) if j.len() == plan.len() => {
            plan.iter()
                .zip(j)
                .map(|(a, b)| (a - b).abs())
                .fold(
                    0.0,
                    |w, d| if d.is_nan() { f64::INFINITY } else { w.max(d) },
                )
        }
        None if plan.is_empty() => 0.0,
        _ => f64::INFINITY,
    }
}
