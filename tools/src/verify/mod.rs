//! `vtt verify DIR [--graph G]`: an independent judge of a written plan.
//!
//! Reads `DIR/plan.json`, `DIR/lengths.csv` and `DIR/terrain.obj` and judges them by the
//! limits and robot of the graph it is given, or the paper's Table I ([`judge`]), never by the
//! limits the plan records: those may only be as tight or tighter. Checks that the trajectory
//! is the sequence's ([`chain`]): frame 0 in S_0's pose, each polygon stood on in order,
//! consecutive polygons sharing an edge, the last frame on the last polygon with the goal
//! inside. Every frame against every constraint of Table I and the stability margin with
//! the judge's own code ([`geometry`], [`statics`]: eq. (4) as written, the full program, its
//! least-norm solution where no friction cone binds and Clarabel with the exact cone where one
//! does: can the frame stand at all), and the plan's `member_forces` as a witness (in
//! equilibrium with reactions inside the exact friction cones, within the force limits: any
//! valid answer passes, whichever statics plugin gave it); ground nodes
//! stay fixed while in contact, no node moves more than `max_frame_step` between frames, and
//! the lengths written (plan.json, lengths.csv: one row per frame) are those of the node
//! positions. With a graph, `terrain.obj` must be the graph's terrain rebuilt. With
//! `--executed`, the same checks judge what the executor did ([`executed`]).

pub mod chain;
pub mod executed;
pub mod geometry;
pub mod judge;
pub mod statics;

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, DVec3};
use vtt_mpt::plan_file::{PlanFile, PlanFrame};
use vtt_robot::constraints::FRICTION_RATIO_TOLERANCE;
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_statics::{Formulation, FrictionModel, StaticsSolver};

use geometry::{Model, Surface};

pub use executed::verify_executed;
pub use judge::Judge;

/// Largest force imbalance accepted at a free node with the plan's member forces, newtons, as a
/// fraction of (1 N + the robot's weight): a hundred times the statics plugins' own residual
/// limit, for solvers other than ours.
pub const EQUILIBRIUM_TOLERANCE: f64 = 1e-4;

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
    /// Largest |plan member force - judge's least-norm optimum| over all frames, newtons:
    /// information (another plugin's valid answer differs), not a violation.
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
    let mesh = vtt_terrain::load::load(&obj, &vtt_terrain::load::MapOptions::default())
        .map_err(|e| e.to_string())?;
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
    let surface = Surface::new(&mesh)?;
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
    let model = Model::new(&judge.robot, robot.topology.members.clone());
    // The judge always runs the cone solver on eq. 4 as written, never the planners' fast path.
    let cones = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone)
        .with_formulation(Formulation::Full)
        .with_closed_form(false);

    ends(&plan, &mut r);
    let csv_rows = lengths_rows(dir);
    if csv_rows.len() != plan.trajectory.frames.len() {
        r.add("lengths_csv_mismatch");
    }
    let frames = &plan.trajectory.frames;
    let judge_frames = Frames {
        model: &model,
        cons,
        surface: &surface,
    };
    let mut per_frame = judge_frames.all(&cones, frames, &csv_rows);
    per_frame.sort_unstable_by_key(|(k, _)| *k);
    for (k, found) in per_frame {
        for (kind, value) in found.violations {
            r.add_at(&kind, k, value);
        }
        r.worst_force_difference = r.worst_force_difference.max(found.worst_force);
    }
    continuity(model.nodes, cons, frames, &mut r);
    Ok(r)
}

/// The plan's ends: the start in the first polygon, the goal in the last, frames present.
fn ends(plan: &PlanFile, r: &mut VerifyReport) {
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
}

/// The rows of `lengths.csv` in `dir` (none when it cannot be read), header left out.
fn lengths_rows(dir: &Path) -> Vec<Vec<f64>> {
    let csv = std::fs::read_to_string(dir.join("lengths.csv")).unwrap_or_default();
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect())
        .collect()
}

impl Frames<'_> {
    /// The findings of every frame, in order, with the `lengths.csv` row of each. Frames are
    /// independent: judged in parallel, one copy of `cones` per thread, frame k on worker
    /// k mod threads so that runs of costly frames are shared.
    fn all(
        &self,
        cones: &StaticsSolver,
        frames: &[PlanFrame],
        csv_rows: &[Vec<f64>],
    ) -> Vec<(usize, FrameFindings)> {
        let each = |cones: &mut StaticsSolver, k: usize| {
            let row = csv_rows.get(k).map(Vec::as_slice);
            self.findings(cones, &frames[k], row)
        };
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = threads.min(frames.len()).max(1);
        std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|w| {
                    let mut cones = cones.clone();
                    let each = &each;
                    scope.spawn(move || {
                        (w..frames.len())
                            .step_by(threads)
                            .map(|k| (k, each(&mut cones, k)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            workers
                .into_iter()
                .flat_map(|w| w.join().expect("a verify worker panicked"))
                .collect()
        })
    }
}

/// What one frame violates on its own: (kind, margin or 0), and its worst member force
/// difference, newtons.
#[derive(Default)]
struct FrameFindings {
    violations: Vec<(String, f64)>,
    worst_force: f64,
}

/// What the judge needs for every frame: the robot, the limits and the terrain (the cone
/// program for frames where a friction cone binds is each worker's own).
struct Frames<'a> {
    model: &'a Model,
    cons: &'a ConstraintsConfig,
    surface: &'a Surface,
}

impl Frames<'_> {
    /// Every check of one frame that needs no other frame: the geometry, statics and member
    /// forces, the lengths written in plan.json and in its `lengths.csv` row.
    fn findings(
        &self,
        cones: &mut StaticsSolver,
        f: &PlanFrame,
        csv_row: Option<&[f64]>,
    ) -> FrameFindings {
        let mut out = FrameFindings::default();
        let Some(nodes) = well_formed(f, self.model.nodes) else {
            out.violations.push(("malformed_frame".into(), 0.0));
            return out;
        };
        let geometric =
            geometry::violations(self.model, self.cons, self.surface, &nodes, &f.ground_nodes);
        out.violations
            .extend(geometric.into_iter().map(|(k, m)| (k.to_string(), m)));
        self.forces(cones, &nodes, f, &mut out);
        let lengths: Vec<f64> = self
            .model
            .members
            .iter()
            .map(|&[i, j]| nodes[i].distance(nodes[j]))
            .collect();
        let matches = |ls: &[f64]| {
            ls.len() == lengths.len() && ls.iter().zip(&lengths).all(|(a, b)| (a - b).abs() < 1e-6)
        };
        if !matches(&f.lengths) {
            out.violations.push(("lengths_mismatch".into(), 0.0));
        }
        if let Some(row) = csv_row {
            if row.len() != lengths.len() + 1 || !matches(&row[1..]) || (row[0] - f.t).abs() > 1e-9
            {
                out.violations.push(("lengths_csv_mismatch".into(), 0.0));
            }
        }
        out
    }

    /// Statics of the frame by eq. (4), two questions. Can the frame stand at all: the judge's
    /// own solve (the least-norm equilibrium, or where a friction cone binds, the cone
    /// program). Are the plan's member forces a valid answer: in equilibrium with reactions
    /// inside the exact cones and within the force limits ([`Frames::witness`]). The plan's
    /// forces compared with the judge's optimum are information only.
    fn forces(
        &self,
        cones: &mut StaticsSolver,
        nodes: &[DVec3],
        f: &PlanFrame,
        out: &mut FrameFindings,
    ) {
        let judged = statics::solve(
            self.model,
            self.surface,
            self.cons.mu,
            cones,
            nodes,
            &f.ground_nodes,
        );
        let judged_friction = judged == Err("friction");
        match judged {
            Ok((forces, _)) => out.worst_force = force_difference(&f.member_forces, &forces),
            Err(kind) => out.violations.push((kind.to_string(), -1.0)),
        }
        self.witness(nodes, f, !judged_friction, out);
    }

    /// The plan's member forces as a witness: one per member, within `f_tens` / `f_comp`, the
    /// free nodes in balance within [`EQUILIBRIUM_TOLERANCE`], the reactions they need inside
    /// the exact friction cones (checked when `friction` is true: the judge's own solve has
    /// not already found the frame's friction infeasible).
    fn witness(&self, nodes: &[DVec3], f: &PlanFrame, friction: bool, out: &mut FrameFindings) {
        let mut add = |kind: &str, value: f64| out.violations.push((kind.to_string(), value));
        let tolerance = EQUILIBRIUM_TOLERANCE * (1.0 + self.model.weight());
        let Some(w) = statics::witness(self.model, nodes, &f.ground_nodes, &f.member_forces) else {
            add("member_force_equilibrium", f64::NEG_INFINITY);
            return;
        };
        if w.residual > tolerance {
            add("member_force_equilibrium", tolerance - w.residual);
        }
        for &force in &f.member_forces {
            if force > self.cons.f_tens {
                add("member_tension", self.cons.f_tens - force);
            }
            if -force > self.cons.f_comp {
                add("member_compression", self.cons.f_comp + force);
            }
        }
        let Some(choices) = statics::normal_choices(self.surface, nodes, &f.ground_nodes) else {
            return; // ground_node_off_terrain, found by the judge's own solve
        };
        let ratios = statics::best_friction_ratios(&w.reactions, &choices, self.cons.mu);
        let worst_ratio = ratios.iter().copied().fold(0.0, f64::max);
        if friction && (worst_ratio > 1.0 + FRICTION_RATIO_TOLERANCE || worst_ratio.is_nan()) {
            add("friction", 1.0 - worst_ratio);
        }
    }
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
fn continuity(n: usize, cons: &ConstraintsConfig, frames: &[PlanFrame], r: &mut VerifyReport) {
    let mut prev: Option<(Vec<DVec3>, &[usize])> = None;
    for (k, f) in frames.iter().enumerate() {
        let Some(nodes) = well_formed(f, n) else {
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
/// when they differ in count or one is NaN.
fn force_difference(plan: &[f64], judge: &[f64]) -> f64 {
    if plan.len() != judge.len() {
        return f64::INFINITY;
    }
    plan.iter()
        .zip(judge)
        .map(|(a, b)| (a - b).abs())
        .fold(
            0.0,
            |w, d| if d.is_nan() { f64::INFINITY } else { w.max(d) },
        )
}
