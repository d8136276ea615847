//! `vtt verify --executed DIR`: judges what the executor did (`executed.json`,
//! `executed.csv`) frame by frame on the terrain version in force when each frame ran (the
//! mesh files the run wrote: `terrain.obj`, `terrain-v2.obj`, ...), with the same checks as a
//! plan's frames, and the continuity of the whole run across its sequence switches. A step
//! started while a newer terrain version was known than the one its frames were checked
//! against is a finding (a step already rolling when the map changed may finish).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use vtt_mpt::plan_file::PlanFrame;
use vtt_robot::Robot;
use vtt_statics::{Formulation, FrictionModel, StaticsSolver};

use super::geometry::{Model, Surface};
use super::{continuity, Frames, Judge, VerifyReport};

/// One frame of `executed.json`: the plan frame and the terrain versions.
#[derive(Debug, Clone, Deserialize)]
struct ExecutedFrame {
    #[serde(flatten)]
    frame: PlanFrame,
    /// The terrain version its step was checked against.
    terrain_version: u32,
    /// The newest version known when it ran.
    terrain_in_force: u32,
}

/// A terrain version and its mesh file.
#[derive(Debug, Clone, Deserialize)]
struct Version {
    version: u32,
    mesh: String,
}

/// `executed.json`, the parts judged.
#[derive(Debug, Clone, Deserialize)]
struct Executed {
    frames: Vec<ExecutedFrame>,
    terrain_versions: Vec<Version>,
}

/// Judges the execution recorded in `dir` by `judge`. `Err` when the files cannot be read.
pub fn verify_executed(dir: &Path, judge: &Judge) -> Result<VerifyReport, String> {
    let path = dir.join("executed.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let run: Executed =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let robot = Robot::new(&judge.robot)?;
    let model = Model::new(&judge.robot, robot.topology.members.clone());
    let cones = StaticsSolver::new(robot.clone(), judge.cons.clone(), FrictionModel::Cone)
        .with_formulation(Formulation::Full)
        .with_closed_form(false);
    let mut r = VerifyReport {
        frames: run.frames.len(),
        ..Default::default()
    };
    let rows = executed_rows(dir);
    if rows.len() != run.frames.len() {
        r.add("executed_csv_mismatch");
    }
    let mut by_version: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
    for (k, f) in run.frames.iter().enumerate() {
        by_version.entry(f.terrain_in_force).or_default().push(k);
    }
    for (version, ks) in by_version {
        let surface = surface_of(dir, &run.terrain_versions, version)?;
        let frames: Vec<PlanFrame> = ks.iter().map(|&k| run.frames[k].frame.clone()).collect();
        let csv: Vec<Vec<f64>> = ks
            .iter()
            .map(|&k| rows.get(k).cloned().unwrap_or_default())
            .collect();
        let judged = Frames {
            model: &model,
            cons: &judge.cons,
            surface: &surface,
        };
        for (i, found) in judged.all(&cones, &frames, &csv) {
            for (kind, value) in found.violations {
                r.add_at(&kind, ks[i], value);
            }
            r.worst_force_difference = r.worst_force_difference.max(found.worst_force);
        }
    }
    let frames: Vec<PlanFrame> = run.frames.iter().map(|f| f.frame.clone()).collect();
    continuity(model.nodes, &judge.cons, &frames, &mut r);
    stale_starts(&run.frames, &mut r);
    Ok(r)
}

/// The surface of terrain version `version`, from the mesh file the run recorded for it.
fn surface_of(dir: &Path, versions: &[Version], version: u32) -> Result<Surface, String> {
    let v = (versions.iter().find(|v| v.version == version))
        .ok_or_else(|| format!("executed.json names no mesh for terrain version {version}"))?;
    let file = dir.join(&v.mesh);
    let mesh = vtt_terrain::load::load(&file, &vtt_terrain::load::MapOptions::default())
        .map_err(|e| format!("{}: {e}", file.display()))?;
    Surface::new(&mesh)
}

/// A step whose first frame ran while a newer terrain than its frames' was known.
fn stale_starts(frames: &[ExecutedFrame], r: &mut VerifyReport) {
    let mut prev_step = None;
    for (k, f) in frames.iter().enumerate() {
        let step = f.frame.step;
        if prev_step != Some(step) && f.terrain_version < f.terrain_in_force {
            r.add_at("step_started_on_old_terrain", k, 0.0);
        }
        prev_step = Some(step);
    }
}

/// The rows of `executed.csv` in `dir` as `lengths.csv` rows (t, L1..Lm: the step column
/// left out), header left out; none when it cannot be read.
fn executed_rows(dir: &Path) -> Vec<Vec<f64>> {
    let csv = std::fs::read_to_string(dir.join("executed.csv")).unwrap_or_default();
    csv.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|v| v.parse().ok()).collect();
            v.iter().take(1).chain(v.iter().skip(2)).copied().collect()
        })
        .collect()
}
