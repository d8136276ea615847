//! `vtt verify DIR`: an independent re-check of a written plan from node positions alone.
//!
//! Reads `DIR/plan.json` and `DIR/terrain.obj` and checks every trajectory frame against
//! every constraint of Table I and the stability margin (the robot model's margins, statics
//! re-solved in-process with the exact friction cone), plus: ground nodes stay fixed while in
//! contact and lie on the terrain, no node or member below the terrain, the first support
//! polygon holds the start and the last the goal, no node moves more than `max_frame_step`
//! between frames, and the lengths written (in plan.json and lengths.csv) are those of the
//! node positions.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, DVec3};
use vtt_mpt::plan_file::PlanFile;
use vtt_robot::constraints::{force_margins, geometric_margins, StaticsOracle};
use vtt_robot::Robot;
use vtt_statics::{FrictionModel, StaticsSolver};
use vtt_terrain::TerrainQuery;

/// Counts of violations by kind.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VerifyReport {
    /// Frames checked.
    pub frames: usize,
    /// Violations by kind (only kinds that occurred).
    pub violations: BTreeMap<String, usize>,
    /// The first violations found: (kind, frame, margin value or 0).
    pub examples: Vec<(String, usize, f64)>,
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

/// Re-checks the plan in `dir`. `Err` when the files cannot be read at all.
pub fn verify(dir: &Path) -> Result<VerifyReport, String> {
    let plan = PlanFile::read(&dir.join("plan.json"))?;
    let mesh =
        vtt_terrain::load::load(&dir.join("terrain.obj"), 1.0, 1.0).map_err(|e| e.to_string())?;
    let terrain = TerrainQuery::new(mesh).map_err(|e| e.to_string())?;
    let robot = Robot::new(&plan.robot.config())?;
    let cons = &plan.constraints;
    let n = robot.n();
    let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let mut r = VerifyReport {
        frames: plan.trajectory.frames.len(),
        ..Default::default()
    };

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

    let mut prev: Option<(Vec<DVec3>, Vec<usize>)> = None;
    for (k, f) in plan.trajectory.frames.iter().enumerate() {
        let nodes: Vec<DVec3> = f.nodes.iter().map(|&p| DVec3::from_array(p)).collect();
        let well_formed = nodes.len() == n
            && nodes.iter().all(|p| p.is_finite())
            && !f.ground_nodes.is_empty()
            && f.ground_nodes.iter().all(|&g| g < n);
        if !well_formed {
            r.add("malformed_frame");
            prev = None;
            continue;
        }
        for m in geometric_margins(&robot, cons, &nodes, &f.ground_nodes, Some(&terrain)) {
            if m.violated() {
                r.add_at(m.kind.name(), k, m.value);
            }
        }
        match terrain
            .normals_under(&nodes, &f.ground_nodes)
            .map(|nr| statics.forces(&nodes, &f.ground_nodes, &nr))
        {
            Some(Ok(state)) => {
                for m in force_margins(cons, n, &state) {
                    if m.violated() {
                        r.add_at(m.kind.name(), k, m.value);
                    }
                }
            }
            Some(Err(_)) => r.add("statics_refused"),
            None => r.add("ground_node_off_terrain"),
        }
        let lengths = robot.lengths(&nodes);
        let matches = |ls: &[f64]| {
            ls.len() == lengths.len() && ls.iter().zip(&lengths).all(|(a, b)| (a - b).abs() < 1e-6)
        };
        if !matches(&f.lengths) {
            r.add("lengths_mismatch");
        }
        if let Some(row) = csv_rows.get(k) {
            if row.len() != lengths.len() + 1 || !matches(&row[1..]) || (row[0] - f.t).abs() > 1e-9
            {
                r.add("lengths_csv_mismatch");
            }
        }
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
        prev = Some((nodes, f.ground_nodes.clone()));
    }
    Ok(r)
}
