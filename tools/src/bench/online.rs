//! `vtt bench --online N`: for every planned case, N more launches of its graph with a
//! simulated robot (`executor-sim`) and one box dropped on the path ahead of it, each with its
//! own seeded place and time; per change the replan latency, what the robot did, and
//! `vtt verify --executed` of it on the map in force.

use std::path::Path;

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use vtt::check::CheckedGraph;
use vtt::launch::{launch, LaunchOptions};
use vtt_mpt::plan_file::{PlanFile, PlanFrame};
use vtt_schemas::config::{ChangeKind, TerrainChange};

use super::{shard, Interrupted};

/// Footprint of the dropped box [x, y], metres: wider than a support polygon's edge.
pub const BOX_SIZE_M: [f64; 2] = [2.0, 2.0];
/// Height of the dropped box, metres: more than a foot may step up.
pub const BOX_HEIGHT_M: f64 = 0.8;
/// Node id of the executor added to a case's graph.
const EXECUTOR: &str = "robot";

/// What `--online` asks of each planned case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OnlineOptions {
    /// Changes per case, one launch each.
    pub changes: usize,
    /// The executor's `speed` (times real time).
    pub speed: f64,
}

/// The online launches of one case.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OnlineRun {
    /// The executor's `speed`.
    pub speed: f64,
    /// Median duration of one rolling step of the case's plan at real time, seconds.
    #[serde(deserialize_with = "shard::nan::f64")]
    pub step_s: f64,
    /// One entry per change.
    pub changes: Vec<OnlineChange>,
}

/// One launch with one change.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct OnlineChange {
    /// The box, as the graph's `[[terrain.change]]` gave it.
    pub change: TerrainChange,
    /// `executed.json`'s status (`arrived`, `stopped`), or `failed` when it was not written.
    pub status: String,
    /// Sequence switches the robot made.
    pub switches: usize,
    /// Wall seconds from the executor learning of the new map to it holding the next step
    /// checked on it (`executed.json`); NaN when no step was checked on it.
    #[serde(deserialize_with = "shard::nan::f64")]
    pub latency_s: f64,
    /// Violations `vtt verify --executed` found.
    pub violations: usize,
    /// True when `vtt verify --executed` judged the record (false: none was written, or it
    /// could not be read; `error` says why).
    #[serde(default)]
    pub judged: bool,
    /// Wall time of the launch, seconds.
    #[serde(deserialize_with = "shard::nan::f64")]
    pub wall_s: f64,
    /// Why the launch failed or the robot stopped, if it did.
    pub error: Option<String>,
}

/// The `k`-th change of a case: a box centred where the planned robot stands at a seeded
/// time in the middle of the trajectory, dropped at a seeded earlier robot time, so it lies
/// on the path ahead when it comes.
pub fn pick(frames: &[PlanFrame], seed: u64, k: usize) -> Option<TerrainChange> {
    if frames.len() < 2 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(1_000_003) ^ k as u64 ^ 0x0b0c5);
    let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let at = ((0.3 + 0.5 * unit()) * (frames.len() - 1) as f64) as usize;
    let f = &frames[at];
    let n = f.ground_nodes.len().max(1) as f64;
    let centre = (f.ground_nodes.iter()).fold([0.0, 0.0], |c, &i| {
        [c[0] + f.nodes[i][0] / n, c[1] + f.nodes[i][1] / n]
    });
    Some(TerrainChange {
        at_s: (0.1 + 0.5 * unit()) * f.t,
        kind: ChangeKind::Box,
        center: centre,
        size: BOX_SIZE_M,
        height: BOX_HEIGHT_M,
    })
}

/// Median duration of one rolling step of a trajectory, seconds of robot time.
pub fn step_seconds(frames: &[PlanFrame]) -> f64 {
    let steps = frames.last().map_or(0, |f| f.step + 1);
    let durations = (0..steps).filter_map(|s| {
        let mut t = frames.iter().filter(|f| f.step == s).map(|f| f.t);
        let first = t.next()?;
        Some(t.next_back().unwrap_or(first) - first)
    });
    super::stats::median_p90(durations).0
}

/// The N changes of a case whose graph is `cg` (checked, no viewer) and whose plan is `plan`;
/// outputs go to `out/online-<k>`. `Err` only when a launch was interrupted.
pub fn run(
    cg: &CheckedGraph,
    plan: &PlanFile,
    seed: u64,
    opts: OnlineOptions,
    out: &Path,
) -> Result<OnlineRun, Interrupted> {
    let mut changes = Vec::new();
    for k in 0..opts.changes {
        let Some(change) = pick(&plan.trajectory.frames, seed, k) else {
            break;
        };
        let dir = out.join(format!("online-{}", k + 1));
        changes.push(one(cg, change, opts.speed, &dir)?);
    }
    Ok(OnlineRun {
        speed: opts.speed,
        step_s: step_seconds(&plan.trajectory.frames),
        changes,
    })
}

/// `cg` with the executor at `speed` and `change`, checked again.
fn with_change(
    cg: &CheckedGraph,
    change: &TerrainChange,
    speed: f64,
) -> Result<CheckedGraph, String> {
    let mut g = cg.graph.clone();
    let mut params = toml::Table::new();
    params.insert("speed".into(), toml::Value::Float(speed));
    let text = format!("id = \"{EXECUTOR}\"\nplugin = \"executor-sim\"");
    let mut node: vtt::graph::NodeEntry = toml::from_str(&text).map_err(|e| e.to_string())?;
    node.params = params;
    g.file.node.push(node);
    g.file.terrain.change = vec![change.clone()];
    super::checked(g)
}

/// One launch with one change, judged.
fn one(
    cg: &CheckedGraph,
    change: TerrainChange,
    speed: f64,
    dir: &Path,
) -> Result<OnlineChange, Interrupted> {
    let mut c = OnlineChange {
        change,
        status: "failed".into(),
        switches: 0,
        latency_s: f64::NAN,
        violations: 0,
        judged: false,
        wall_s: f64::NAN,
        error: None,
    };
    let _ = std::fs::remove_dir_all(dir);
    let report = with_change(cg, &c.change, speed).and_then(|g| {
        let opts = LaunchOptions {
            out_dir: dir.to_path_buf(),
            echo: false,
            record: false,
            replay: None,
            host: None,
        };
        launch(&g, &opts).map_err(|e| e.to_string())
    });
    match report {
        Err(e) => c.error = Some(e),
        Ok(r)
            if r.error
                .as_deref()
                .is_some_and(|e| e.starts_with("interrupted")) =>
        {
            return Err(Interrupted)
        }
        Ok(r) => {
            c.wall_s = r.wall_s;
            c.error = r.error;
            judge(&mut c, cg, dir);
        }
    }
    Ok(c)
}

/// What `executed.json` in `dir` says, and the judge's count of its violations.
fn judge(c: &mut OnlineChange, cg: &CheckedGraph, dir: &Path) {
    let path = dir.join("executed.json");
    let read = (std::fs::read_to_string(&path).map_err(|e| e.to_string()))
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).map_err(|e| e.to_string()));
    let run = match read {
        Ok(run) => run,
        Err(e) => {
            c.error.get_or_insert(format!("{}: {e}", path.display()));
            return;
        }
    };
    c.status = run["status"].as_str().unwrap_or("failed").to_string();
    c.switches = run["switches"].as_array().map_or(0, Vec::len);
    let new = &run["terrain_versions"][1];
    if let (Some(known), Some(held)) = (
        new["known_at_wall_s"].as_f64(),
        new["checked_step_at_wall_s"].as_f64(),
    ) {
        c.latency_s = held - known;
    }
    let judged = crate::verify::Judge::from_graph(&cg.graph)
        .and_then(|j| crate::verify::verify_executed(dir, &j));
    match judged {
        Ok(v) => (c.violations, c.judged) = (v.total(), true),
        Err(e) => c.error = Some(e),
    }
}

/// The online table: per environment, what the robot did after the changes, how many runs
/// the judge passed, and the replan latency against the duration of one rolling step.
pub fn table(cases: &[super::CaseResult], envs: &[String]) -> String {
    let mut s = String::from(
        "Online     | changes | arrived | stopped | failed | verified | switches | latency median  p90 (s) | step at real time (s)\n",
    );
    for e in envs {
        let runs: Vec<&OnlineRun> = (cases.iter().filter(|c| &c.env == e))
            .filter_map(|c| c.online.as_ref())
            .collect();
        let all: Vec<&OnlineChange> = runs.iter().flat_map(|r| &r.changes).collect();
        if all.is_empty() {
            continue;
        }
        let count = |st: &str| all.iter().filter(|c| c.status == st).count();
        let verified = (all.iter())
            .filter(|c| c.judged && c.violations == 0)
            .count();
        let switches: usize = all.iter().map(|c| c.switches).sum();
        let (lat, lat90) = super::stats::median_p90(all.iter().map(|c| c.latency_s));
        let (step, _) = super::stats::median_p90(runs.iter().map(|r| r.step_s));
        s += &format!(
            "{e:<10} | {:>7} | {:>7} | {:>7} | {:>6} | {verified:>8} | {switches:>8} | {lat:>14.3} {lat90:>6.3} | {step:>21.1}\n",
            all.len(),
            count("arrived"),
            count("stopped"),
            count("failed"),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(t: f64, step: usize, x: f64) -> PlanFrame {
        PlanFrame {
            t,
            step,
            phase: "moving".into(),
            ground_nodes: vec![0, 1, 2],
            nodes: vec![[x, 0.0, 0.0], [x + 1.0, 1.0, 0.0], [x + 2.0, -1.0, 0.0]],
            lengths: vec![],
            member_forces: vec![],
        }
    }

    #[test]
    fn a_change_lies_ahead_on_the_path_and_comes_before_the_robot_does() {
        let frames: Vec<PlanFrame> = (0..100)
            .map(|i| frame(i as f64, i / 10, i as f64 * 0.2))
            .collect();
        for k in 0..20 {
            let c = pick(&frames, 7, k).unwrap();
            // The box is centred on the feet of a frame in the middle of the trajectory ...
            // (frame i has its first foot at x = 0.2 i and t = i; 99 frames after the first).
            let reached = ((c.center[0] - 1.0) / 0.2).round();
            assert!((29.0..=79.0).contains(&reached), "{c:?}");
            // ... and dropped before the robot stands there.
            assert!(c.at_s > 0.0 && c.at_s <= 0.6 * reached + 1e-9, "{c:?}");
            assert_eq!(pick(&frames, 7, k), Some(c));
        }
        assert_ne!(pick(&frames, 7, 0), pick(&frames, 8, 0));
        assert_eq!(step_seconds(&frames), 9.0);
        assert!(pick(&frames[..1], 7, 0).is_none());
    }
}
