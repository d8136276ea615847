//! `vtt bench`: the paper's Table II on the real process graph, with the same work done
//! in-process beside it (the IPC and process overhead as a ratio), JSON and OMPL benchmark
//! log output, and a scaling mode (time versus goal distance and terrain resolution).

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::DVec2;
use serde::Serialize;
use vtt::check::{check, CheckedGraph};
use vtt::launch::{launch, LaunchOptions};
use vtt_mpt::mpt::{Checker, MptParams, MptResult, Trajectory};
use vtt_mpt::plan_file::{PlanFile, PlanRefusal};
use vtt_mpt::plugin::{not_refusable, refusal_list, replans_spent};
use vtt_mpt::Primitives;
use vtt_planner::expand::Expander;
use vtt_planner::plugin::NodeParams;
use vtt_planner::registry::{self, Hooks, Problem, Search};
use vtt_planner::Polygon;
use vtt_robot::Robot;
use vtt_terrain::classify::characterize;
use vtt_terrain::TerrainQuery;

use crate::envs::{self, Pairs};

mod load;
mod ompl;
pub mod online;
mod shard;
mod stats;
mod table;

pub use load::Load;
pub use ompl::ompl_logs;
pub use shard::{merge, read, BenchDoc, Shard};
pub use table::table;

/// One benchmark case: environment, seed, terrain characterization, planner.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct CaseResult {
    /// Environment (graph name without `-no-tc`).
    pub env: String,
    /// Seed of terrain and planner.
    pub seed: u64,
    /// Terrain characterization on.
    pub tc: bool,
    /// Planner plugin.
    pub planner: String,
    /// The launch succeeded and wrote a plan.
    pub success: bool,
    /// Violations found by the same check as `vtt verify`.
    pub violations: usize,
    /// Planner seconds (Table II "PRT").
    #[serde(deserialize_with = "shard::nan::f64")]
    pub prt_s: f64,
    /// Trajectory seconds (Table II "MPT").
    #[serde(deserialize_with = "shard::nan::f64")]
    pub mpt_s: f64,
    /// End-to-end wall time of the launch, process start-up included, seconds.
    #[serde(deserialize_with = "shard::nan::f64")]
    pub wall_s: f64,
    /// Polygons in the tree.
    pub tree_size: usize,
    /// Rolling steps.
    pub steps: usize,
    /// MPT revisions.
    pub revisions: usize,
    /// Steps MPT refused (each sent back to the planner); also counted for a failed case.
    pub refused: usize,
    /// New sequences the planner sent after a refusal.
    pub replans: usize,
    /// Rolling steps per metre of start-goal distance (NaN without a plan).
    #[serde(deserialize_with = "shard::nan::f64")]
    pub steps_per_m: f64,
    /// Statics questions the planner asked (its work in units that do not depend on the
    /// machine: what terrain characterization saves).
    pub prt_statics_calls: u64,
    /// Planner iterations (Algorithm 1's loop: one expansion each).
    pub prt_iterations: u64,
    /// Messages to the statics server for the whole plan, planner's and MPT's (a batch of
    /// poses is one).
    pub statics_round_trips: u64,
    /// The same terrain, planner and MPT run in one process, files written, seconds.
    #[serde(deserialize_with = "shard::nan::f64")]
    pub inprocess_s: f64,
    /// How the in-process plan compares with the graph's: `same` (bit for bit but timings),
    /// `differs: <first difference>`, `failed: <why>`, or empty when the graph made no plan.
    pub inprocess_plan: String,
    /// Start of the case, [x, y] metres.
    #[serde(deserialize_with = "shard::nan::pair")]
    pub start: [f64; 2],
    /// Goal of the case, [x, y] metres.
    #[serde(deserialize_with = "shard::nan::pair")]
    pub goal: [f64; 2],
    /// `planned`, or why not: `exhausted` (every reachable polygon tried), `budget`,
    /// `start` or `goal` (no pose there stands), `mpt` (no trajectory), `failed` (other).
    pub outcome: String,
    /// Why it failed, if it did.
    pub error: Option<String>,
    /// The launches with a robot and a changed map (`--online N`), of a planned case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub online: Option<online::OnlineRun>,
}

/// The `outcome` of a failed case from its error.
pub fn outcome(error: Option<&str>) -> &'static str {
    let Some(e) = error else {
        return "failed";
    };
    // The planners' own phrases, and a failed node of kind mpt (plugin `mpt-...`); anything
    // else (a graph that does not check, a crash) is `failed`.
    let kinds = [
        ("exhausted: every polygon", "exhausted"),
        ("budget spent:", "budget"),
        ("the start pose cannot stand", "start"),
        ("the start [", "start"),
        ("no pose containing the goal", "goal"),
        ("the goal [", "goal"),
        ("(mpt-", "mpt"),
    ];
    kinds
        .iter()
        .find(|(needle, _)| e.contains(needle))
        .map_or("failed", |(_, k)| k)
}

/// What to run.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Directory of the shipped graphs.
    pub graphs: PathBuf,
    /// Environments.
    pub envs: Vec<String>,
    /// Seeds 1..=seeds.
    pub seeds: u64,
    /// TC modes to run.
    pub tc: Vec<bool>,
    /// Planner plugin.
    pub planner: String,
    /// Where each case's outputs go.
    pub out_dir: PathBuf,
    /// Start-goal pairs: the graph's or random per seed.
    pub pairs: Pairs,
    /// Busy-loop threads running beside the benchmark ([`Load`]).
    pub load: usize,
    /// `PATH=VALUE` overrides applied to every case's graph, after the case's own.
    pub set: Vec<String>,
    /// The slice of the cases to run.
    pub shard: Shard,
    /// Launches with a robot and a changed map after each planned case (`--online N`).
    pub online: Option<online::OnlineOptions>,
}

/// The cases of `opts` in run order (environment, TC mode, seed), this shard's only.
pub fn case_list(opts: &BenchOptions) -> Vec<(String, bool, u64)> {
    let mut all = Vec::new();
    for env in &opts.envs {
        for &tc in &opts.tc {
            all.extend((1..=opts.seeds).map(|seed| (env.clone(), tc, seed)));
        }
    }
    (all.into_iter().enumerate())
        .filter(|(i, _)| opts.shard.takes(*i))
        .map(|(_, c)| c)
        .collect()
}

/// A description of this machine (cores, processor, memory).
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown processor".into());
    let mem_gib = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .next()
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or(0.0, |kib| kib / 1024.0 / 1024.0);
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cores} cores, {cpu}, {mem_gib:.0} GiB")
}

/// The checked graph of one case.
pub fn case_graph(
    opts: &BenchOptions,
    env: &str,
    tc: bool,
    overrides: &[String],
) -> Result<CheckedGraph, String> {
    let mut set = overrides.to_vec();
    // One line swaps the planner: its own params sit in a section named for it.
    set.push(format!("node.planner.plugin={}", opts.planner));
    let mut g = envs::load(&opts.graphs, env, tc, &set)?;
    // The bench times planning: a viewer node is left out.
    let (dir, file) = (g.dir(), g.file.clone());
    let viewer = |n: &vtt::graph::NodeEntry| {
        vtt::viewer::kind_of(&file, n, &dir).as_deref() == Some(vtt::viewer::VIEWER_KIND)
    };
    g.file.node.retain(|n| !viewer(n));
    checked(g)
}

/// `g` checked, its errors joined in one line.
fn checked(g: vtt::graph::Graph) -> Result<CheckedGraph, String> {
    check(g).map_err(|es| {
        es.iter()
            .map(|e| e.to_string())
            .collect::<Vec<_>>()
            .join("; ")
    })
}

/// The overrides of one case: seeds, and a random start and goal when asked for.
fn case_overrides(
    opts: &BenchOptions,
    env: &str,
    seed: u64,
    tc: bool,
) -> Result<Vec<String>, String> {
    let mut set = vec![format!("terrain.seed={seed}"), format!("plan.seed={seed}")];
    if let Pairs::Random { min_distance } = opts.pairs {
        let g = envs::load(&opts.graphs, env, tc, &set)?;
        let (s, t) = envs::random_pair(&g, seed, min_distance)?;
        set.push(format!("plan.start=[{}, {}]", s[0], s[1]));
        set.push(format!("plan.goal=[{}, {}]", t[0], t[1]));
    }
    Ok(set)
}

fn node_params<'a>(cg: &'a CheckedGraph, id: &str) -> Result<&'a vtt::check::CheckedNode, String> {
    cg.nodes
        .iter()
        .find(|n| n.entry.id == id)
        .ok_or_else(|| format!("the graph has no `{id}` node"))
}

/// Runs terrain, planner and MPT of `cg` in this process with the in-process statics solver
/// and writes `plan.json` and `lengths.csv` into `out`, as the graph's MPT node does; returns
/// the seconds taken and the plan.
pub fn in_process(cg: &CheckedGraph, out: &Path) -> Result<(f64, PlanFile), String> {
    let t = Instant::now();
    let f = &cg.graph.file;
    let robot = Robot::new(&f.robot)?;
    let cons = &f.constraints;
    let terrain = terrain_of(cg)?;
    let statics_node = node_params(cg, "statics")?;
    let pyramid = statics_node.descriptor.name == "statics-pyramid";
    let mut statics =
        vtt_statics::plugin::solver(&statics_node.params, pyramid, robot.clone(), cons.clone())
            .map_err(|e| e.to_string())?;
    let planner = node_params(cg, "planner")?;
    let (start, goal) = (
        DVec2::from_array(f.plan.start),
        DVec2::from_array(f.plan.goal),
    );
    let node = NodeParams::from_params(&planner.params).map_err(|e| e.to_string())?;
    let mut mpt_statics = statics.clone();
    let mpt_node = node_params(cg, "mpt")?;
    let mpt_params =
        vtt_mpt::plugin::NodeParams::from_params(&mpt_node.params).map_err(|e| e.to_string())?;
    let (pp, mp) = (mpt_params.primitive(), mpt_params.mpt());
    let mut prims = Primitives::generate(&robot, cons, &pp).map_err(|e| e.to_string())?;
    if let Some(fp) = mpt_params.flat() {
        (prims.revise_on_flat(&robot, cons, &mut statics.clone(), &fp))
            .map_err(|e| e.to_string())?;
    }
    let mut ex = node.expander(&robot, cons, &terrain, &mut statics);
    let name = planner.descriptor.name.as_str();
    let algorithm = registry::find(name)
        .ok_or_else(|| format!("planner {name} has no in-process implementation"))?;
    let problem = Problem {
        start,
        goal,
        seed: f.plan.seed,
    };
    let mut checker = Checker {
        robot: &robot,
        cons,
        terrain: &terrain,
        statics: &mut mpt_statics,
        statics_calls: 0,
    };
    let mut no_op = |_: &Polygon| {};
    let hooks = &mut Hooks {
        on_add: &mut no_op,
        stop: &|| false,
    };
    let mut search = algorithm
        .search(&mut ex, &problem, &planner.params, hooks)
        .map_err(|e| e.to_string())?;
    let mut looped = Loop {
        mp: &mp,
        max_replans: mpt_params.max_replans,
        prt_s: 0.0,
        mpt_s: 0.0,
    };
    let (seq, tree_size, result, refusals) =
        looped.run(&mut ex, search.as_mut(), hooks, (&mut checker, &prims))?;
    let mut plan = PlanFile::assemble(
        &robot,
        cons,
        (f.plan.start, f.plan.goal),
        &seq,
        &result,
        (looped.prt_s, looped.mpt_s, tree_size),
    );
    plan.stats.replans = refusals.len();
    plan.refusals = refusals;
    std::fs::create_dir_all(out)
        .and_then(|_| plan.write(out))
        .map_err(|e| format!("{}: {e}", out.display()))?;
    Ok((t.elapsed().as_secs_f64(), plan))
}

/// The terrain `cg`'s terrain node would publish, characterized as it would be.
fn terrain_of(cg: &CheckedGraph) -> Result<TerrainQuery, String> {
    let f = &cg.graph.file;
    let terrain_node = node_params(cg, "terrain")?;
    let mut mesh = vtt_terrain::plugin::build(&f.terrain, &f.plan, &cg.graph.dir())
        .map_err(|e| e.to_string())?;
    if terrain_node.descriptor.name == "terrain-slope" {
        let rule = vtt_terrain::plugin::slope_rule(&terrain_node.params, &f.robot, &f.constraints)
            .map_err(|e| e.to_string())?;
        characterize(&mut mesh, &rule);
    }
    TerrainQuery::new(mesh).map_err(|e| e.to_string())
}

/// The planner and MPT in one process, in the loop the graph runs: a step MPT refuses goes
/// back to the planner, which searches on to the next sequence; MPT keeps the steps it made.
struct Loop<'a> {
    mp: &'a MptParams,
    max_replans: usize,
    /// Planner seconds.
    prt_s: f64,
    /// MPT seconds.
    mpt_s: f64,
}

/// The final sequence, the tree size, the trajectory and the refusals.
type Looped = (Vec<Polygon>, usize, MptResult, Vec<PlanRefusal>);

impl Loop<'_> {
    fn run(
        &mut self,
        ex: &mut Expander,
        search: &mut dyn Search,
        hooks: &mut Hooks,
        (checker, prims): (&mut Checker, &Primitives),
    ) -> Result<Looped, String> {
        let mut traj = Trajectory::default();
        let mut refusals: Vec<PlanRefusal> = Vec::new();
        loop {
            let t = Instant::now();
            let plan = search.next(ex, hooks).map_err(|e| match refusals.len() {
                0 => e.to_string(),
                _ => format!(
                    "{}; the planner found no other sequence: {e}",
                    refusal_list(&refusals)
                ),
            })?;
            self.prt_s += t.elapsed().as_secs_f64();
            let seq: Vec<Polygon> = plan.sequence_polygons().into_iter().cloned().collect();
            let version = refusals.len() as u32 + 1;
            let t = Instant::now();
            let made = traj.extend(checker, prims, &seq, self.mp, &mut |_| {}, &|| false);
            self.mpt_s += t.elapsed().as_secs_f64();
            let Err(e) = made else {
                return Ok((seq, plan.tree.len(), traj.result(checker, prims), refusals));
            };
            let r = (e.refusal(&seq, version, self.mpt_s))
                .ok_or_else(|| not_refusable(&e, &refusals))?;
            if refusals.len() >= self.max_replans {
                refusals.push(r);
                return Err(replans_spent(&refusals, self.max_replans));
            }
            (ex.refuse(search.tree(), &plan.sequence, r.step)).map_err(|e| e.to_string())?;
            refusals.push(r);
        }
    }
}

/// The bench was stopped (Ctrl-C) in the middle of a launch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interrupted;

/// Runs one case through the real process graph (then in-process, for the overhead ratio).
/// `Err` only when the launch was interrupted.
pub fn run_case(
    opts: &BenchOptions,
    env: &str,
    seed: u64,
    tc: bool,
    extra: &[String],
) -> Result<CaseResult, Interrupted> {
    let mut r = case(opts, env, seed, tc, extra)?;
    r.outcome = if r.success {
        "planned".into()
    } else {
        outcome(r.error.as_deref()).into()
    };
    Ok(r)
}

impl CaseResult {
    /// A case not run yet: nothing measured (NaN seconds, zero counts), no outcome.
    fn blank(env: &str, seed: u64, tc: bool, planner: &str) -> Self {
        CaseResult {
            env: env.into(),
            seed,
            tc,
            planner: planner.into(),
            success: false,
            violations: 0,
            prt_s: f64::NAN,
            mpt_s: f64::NAN,
            wall_s: f64::NAN,
            tree_size: 0,
            steps: 0,
            revisions: 0,
            refused: 0,
            replans: 0,
            steps_per_m: f64::NAN,
            prt_statics_calls: 0,
            prt_iterations: 0,
            statics_round_trips: 0,
            inprocess_s: f64::NAN,
            inprocess_plan: String::new(),
            start: [f64::NAN; 2],
            goal: [f64::NAN; 2],
            outcome: String::new(),
            error: None,
            online: None,
        }
    }
}

fn case(
    opts: &BenchOptions,
    env: &str,
    seed: u64,
    tc: bool,
    extra: &[String],
) -> Result<CaseResult, Interrupted> {
    let mut r = CaseResult::blank(env, seed, tc, &opts.planner);
    let cg = case_overrides(opts, env, seed, tc).and_then(|mut set| {
        set.extend(extra.iter().cloned());
        set.extend(opts.set.iter().cloned());
        case_graph(opts, env, tc, &set)
    });
    let cg = match cg {
        Ok(cg) => cg,
        Err(e) => {
            r.error = Some(e);
            return Ok(r);
        }
    };
    r.start = cg.graph.file.plan.start;
    r.goal = cg.graph.file.plan.goal;
    let out = opts.out_dir.join(format!(
        "{}-{}-{seed}",
        envs::slug(env),
        if tc { "tc" } else { "no-tc" }
    ));
    let _ = std::fs::remove_dir_all(&out);
    let report = match launch(
        &cg,
        &LaunchOptions {
            out_dir: out.clone(),
            echo: false,
            record: cg.graph.file.record.enabled,
            replay: None,
            host: None,
        },
    ) {
        Ok(rep) => rep,
        Err(e) => {
            r.error = Some(e.to_string());
            return Ok(r);
        }
    };
    if report
        .error
        .as_deref()
        .is_some_and(|e| e.starts_with("interrupted"))
    {
        return Err(Interrupted);
    }
    r.wall_s = report.wall_s;
    if !report.success {
        r.refused = refused_in(report.error.as_deref().unwrap_or_default());
        r.error = report.error;
        return Ok(r);
    }
    let plan = match PlanFile::read(&out.join("plan.json")) {
        Ok(plan) => plan,
        Err(e) => {
            r.error = Some(e);
            return Ok(r);
        }
    };
    r.planned(&plan);
    judge(&mut r, &cg, &out, &plan);
    if let Some(o) = opts.online {
        r.online = Some(online::run(&cg, &plan, seed, o, &out)?);
    }
    Ok(r)
}

impl CaseResult {
    /// The figures of a launch that wrote `plan`.
    fn planned(&mut self, plan: &PlanFile) {
        let r = self;
        r.prt_s = plan.stats.prt_s;
        r.mpt_s = plan.stats.mpt_s;
        r.tree_size = plan.stats.tree_size;
        r.steps = plan.stats.steps;
        r.revisions = plan.stats.revisions;
        (r.refused, r.replans) = (plan.refusals.len(), plan.stats.replans);
        let distance = DVec2::from(plan.start).distance(DVec2::from(plan.goal));
        r.steps_per_m = plan.stats.steps as f64 / distance;
        r.statics_round_trips = plan.stats.statics_round_trips;
        r.success = true;
    }
}

/// The planner's counts, `vtt verify`'s violations and the in-process plan of the launch
/// of `cg` that wrote `plan` into `out`.
fn judge(r: &mut CaseResult, cg: &CheckedGraph, out: &Path, plan: &PlanFile) {
    match planner_counts(&out.join("sequence.json")) {
        Ok((calls, iterations, trips)) => {
            (r.prt_statics_calls, r.prt_iterations) = (calls, iterations);
            r.statics_round_trips += trips;
        }
        Err(e) => r.error = Some(e),
    }
    let judged =
        crate::verify::Judge::from_graph(&cg.graph).and_then(|j| crate::verify::verify(out, &j));
    match judged {
        Ok(v) => r.violations = v.total(),
        Err(e) => {
            r.success = false;
            r.error = Some(e);
        }
    }
    r.inprocess_plan = match in_process(cg, &out.join("inprocess")) {
        Ok((s, mine)) => {
            r.inprocess_s = s;
            match plan.first_difference(&mine) {
                None => "same".into(),
                Some(d) => format!("differs: {d}"),
            }
        }
        Err(e) => format!("failed: {e}"),
    };
}

/// N of "MPT refused N steps" in a failed launch's error, else 0.
fn refused_in(error: &str) -> usize {
    let Some((_, rest)) = error.split_once("MPT refused ") else {
        return 0;
    };
    let n = rest.split_whitespace().next().unwrap_or_default();
    n.parse().unwrap_or(0)
}

/// The planner's `statics_calls`, `iterations` and `statics_round_trips` (0 when a planner
/// does not report it) from the `sequence.json` it wrote.
fn planner_counts(path: &Path) -> Result<(u64, u64, u64), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let doc: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let count = |field: &str| {
        doc[field]
            .as_u64()
            .ok_or_else(|| format!("{}: no {field}", path.display()))
    };
    let trips = doc["statics_round_trips"].as_u64().unwrap_or(0);
    Ok((count("statics_calls")?, count("iterations")?, trips))
}

/// The scaling cases: goal distance on the first environment, then terrain resolution.
pub fn scaling(opts: &BenchOptions, progress: &dyn Fn(&str)) -> Result<String, Interrupted> {
    let env = opts.envs.first().cloned().unwrap_or_else(|| "holes".into());
    let mut s = format!("Scaling on {env} (seed 1, TC on): distance\n   goal m | PRT s | MPT s | steps | MPT s/step\n");
    for d in [10.0, 20.0, 40.0, 80.0] {
        progress(&format!("distance {d} m"));
        let size = (d + 10.0f64).max(30.0);
        let set = vec![
            format!("terrain.size_x={size:.1}"),
            "plan.start=[5.0, 10.0]".into(),
            format!("plan.goal=[{:.1}, 10.0]", 5.0 + d),
        ];
        let c = run_case(opts, &env, 1, true, &set)?;
        s += &format!(
            "{d:>9} | {:>5.3} | {:>5.3} | {:>5} | {:.4}{}\n",
            c.prt_s,
            c.mpt_s,
            c.steps,
            c.mpt_s / c.steps.max(1) as f64,
            c.error.map(|e| format!("  ({e})")).unwrap_or_default()
        );
    }
    s += "resolution (goal 24 m)\n   res m | triangles | PRT s | MPT s\n";
    for res in [0.5, 0.25, 0.125] {
        progress(&format!("resolution {res} m"));
        let c = run_case(opts, &env, 1, true, &[format!("terrain.resolution={res}")])?;
        let tris = 2.0 * (30.0 / res) * (20.0 / res);
        s += &format!(
            "{res:>8} | {tris:>9.0} | {:>5.3} | {:>5.3}{}\n",
            c.prt_s,
            c.mpt_s,
            c.error.map(|e| format!("  ({e})")).unwrap_or_default()
        );
    }
    Ok(s)
}

/// Writes `text` to `path`, creating its directory.
pub fn write(path: &Path, text: &str) -> std::io::Result<()> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)?;
    }
    vtt_node::files::write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::outcome;

    #[test]
    fn outcomes_come_from_the_true_cause() {
        let planner = "node `planner` (planner-prt) failed: exit code 1: planner-prt: ";
        let cases = [
            ("exhausted: every polygon reachable from the start was tried (9 polygons, nearest 3.00 m from the goal; 9 iterations, 0.01 s)", "exhausted"),
            ("budget spent: no polygon reached the goal within the budget (1 iterations, 0.00 s, tree of 1 polygons; nearest polygon 9.00 m from the goal)", "budget"),
            ("the start pose cannot stand: member_clearance #3 by 0.087", "start"),
            ("no pose containing the goal can stand: friction", "goal"),
            ("the goal [40.0, 10.0] is outside the terrain", "goal"),
        ];
        for (e, kind) in cases {
            assert_eq!(outcome(Some(&format!("{planner}{e}"))), kind, "{e}");
        }
        let mpt = "node `mpt` (mpt-primitive) failed: exit code 1: mpt-primitive: step 3 ...";
        assert_eq!(outcome(Some(mpt)), "mpt");
        // A graph that does not check names params such as `max_candidate_attempts`.
        let check = "graphs/g.toml:51:79: node.planner.params.x: plugin planner-prt has no param `x` (it has: mixing_factor, max_candidate_attempts)";
        assert_eq!(outcome(Some(check)), "failed");
        assert_eq!(outcome(None), "failed");
    }
}
