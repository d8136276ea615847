//! `vtt bench` (run through `vtt`, or as `vtt-bench`): every (environment, seed, TC mode)
//! case through the process graph, the same work in-process beside it, the table, JSON and
//! OMPL logs.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use vtt_tools::bench::{self, BenchOptions, Interrupted};
use vtt_tools::envs::Pairs;

/// Run the benchmark: every (environment, seed, TC mode) case through the process graph.
#[derive(Parser)]
#[command(
    name = "vtt bench",
    bin_name = "vtt bench",
    version,
    args_conflicts_with_subcommands = true
)]
struct Args {
    #[command(subcommand)]
    merge: Option<Merge>,
    /// Environments: shipped graph names (the paper's holes, spikes, hills; the terrain
    /// suite fbm-smooth, fbm-medium, fbm-rough, stairs, stairs-15, stairs-35, rubble,
    /// wall-gap, trench) or file:PATH (a terrain file on the holes pipeline).
    #[arg(long, default_value = "holes,spikes,hills", value_delimiter = ',')]
    envs: Vec<String>,
    /// Start-goal pairs: graph (the graph's own) or random (drawn per seed, every heading).
    #[arg(long, default_value = "graph")]
    pairs: String,
    /// Smallest start-goal distance of random pairs, metres.
    #[arg(long = "min-distance", default_value_t = 12.0)]
    min_distance: f64,
    /// Seeds 1..=N per environment and TC mode.
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// TC modes: on, off or both.
    #[arg(long, default_value = "both")]
    tc: String,
    /// Planner plugin.
    #[arg(long, default_value = "planner-prt")]
    planner: String,
    /// Write the cases as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write an OMPL benchmark log here (for Planner Arena); with several environments,
    /// one file per environment, `<stem>-<env>.<ext>` beside it (OMPL reads one
    /// experiment per file).
    #[arg(long = "ompl-log")]
    ompl_log: Option<PathBuf>,
    /// Also run the scaling cases (goal distance, terrain resolution).
    #[arg(long)]
    scaling: bool,
    /// Directory of the graphs.
    #[arg(long, default_value = "graphs")]
    graphs: PathBuf,
    /// Where the cases' outputs go.
    #[arg(long, default_value = "out/bench")]
    out: PathBuf,
    /// Busy-loop threads run beside the benchmark for its whole duration (0: none), to
    /// measure on shared cores.
    #[arg(long, default_value_t = 0)]
    load: usize,
    /// Override a graph value in every case, as for `vtt launch` (repeatable), for example
    /// `--set node.statics.params.closed_form=false`.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Run only the K-th of N deterministic slices of the cases (`1/2`, `2/2`: case i,
    /// in run order from 0, goes to the slice with i mod N = K - 1); join the slices' JSON
    /// with `vtt bench merge`.
    #[arg(long, value_name = "K/N", default_value = "1/1")]
    shard: bench::Shard,
    /// After each planned case, N launches of its graph with a simulated robot
    /// (`executor-sim`) and one box dropped on the path ahead (seeded place and time): the
    /// replan latency, what the robot did, `vtt verify --executed` of each.
    #[arg(long, value_name = "N", default_value_t = 0)]
    online: usize,
    /// The simulated robot's speed in those launches (times real time).
    #[arg(long = "online-speed", default_value_t = 50.0)]
    online_speed: f64,
}

#[derive(clap::Subcommand)]
enum Merge {
    /// Join the JSON of the shards of one campaign (`--shard K/N`, every K once) into the
    /// table, JSON and OMPL logs one run of every case would give.
    Merge {
        /// The shards' `--json` files.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Write the merged cases as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write the OMPL benchmark logs here, as a run does.
        #[arg(long = "ompl-log")]
        ompl_log: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let Args {
        merge,
        envs,
        pairs,
        min_distance,
        seeds,
        tc,
        planner,
        json,
        ompl_log,
        scaling,
        graphs,
        out,
        load,
        set,
        shard,
        online,
        online_speed,
    } = Args::parse();
    if let Some(Merge::Merge {
        shards,
        json,
        ompl_log,
    }) = merge
    {
        return merge_shards(&shards, json, ompl_log);
    }
    if !(online_speed.is_finite() && online_speed > 0.0) {
        eprintln!("vtt bench: --online-speed must be a positive number, not {online_speed}");
        return ExitCode::from(2);
    }
    if scaling && shard != bench::Shard::ALL {
        eprintln!("vtt bench: --scaling runs on one machine, not with --shard {shard}");
        return ExitCode::from(2);
    }
    let tc = match tc.as_str() {
        "both" => vec![true, false],
        "on" => vec![true],
        "off" => vec![false],
        other => {
            eprintln!("vtt bench: --tc must be on, off or both, not {other:?}");
            return ExitCode::from(2);
        }
    };
    let pairs = match pairs.as_str() {
        "graph" => Pairs::Graph,
        "random" => Pairs::Random { min_distance },
        other => {
            eprintln!("vtt bench: --pairs must be graph or random, not {other:?}");
            return ExitCode::from(2);
        }
    };
    let opts = BenchOptions {
        graphs,
        envs: envs.clone(),
        seeds,
        tc: tc.clone(),
        planner,
        out_dir: out,
        pairs,
        load,
        set,
        shard,
        online: (online > 0).then_some(bench::online::OnlineOptions {
            changes: online,
            speed: online_speed,
        }),
    };
    let _load = bench::Load::start(load);
    bench(&opts, json, ompl_log, scaling)
}

fn bench(
    opts: &BenchOptions,
    json: Option<PathBuf>,
    ompl_log: Option<PathBuf>,
    scaling: bool,
) -> ExitCode {
    let (cases, mut interrupted) = run_cases(opts);
    let doc = bench::BenchDoc {
        machine: bench::machine(),
        load: opts.load,
        set: opts.set.clone(),
        envs: opts.envs.clone(),
        seeds: opts.seeds,
        tc: opts.tc.clone(),
        planner: opts.planner.clone(),
        pairs: opts.pairs.label(),
        shard: (opts.shard != bench::Shard::ALL).then_some(opts.shard),
        online: opts.online,
        cases,
    };
    let written = report(&doc, interrupted, json, ompl_log);
    if scaling && !interrupted {
        match bench::scaling(opts, &|m| eprintln!("scaling: {m}")) {
            Ok(t) => println!("{t}"),
            Err(Interrupted) => interrupted = true,
        }
    }
    exit_code(&doc, interrupted, written)
}

/// `vtt bench merge`: the shards' documents joined, reported as one run's.
fn merge_shards(shards: &[PathBuf], json: Option<PathBuf>, ompl_log: Option<PathBuf>) -> ExitCode {
    let docs = shards
        .iter()
        .map(|p| bench::read(p).map(|d| (p.display().to_string(), d)))
        .collect::<Result<Vec<_>, String>>()
        .and_then(bench::merge);
    match docs {
        Ok(doc) => {
            let written = report(&doc, false, json, ompl_log);
            exit_code(&doc, false, written)
        }
        Err(e) => {
            eprintln!("vtt bench merge: {e}");
            ExitCode::from(2)
        }
    }
}

/// Failure when a case failed or broke a constraint (planned, or executed on a changed map:
/// also when what was executed could not be judged), the run was interrupted or an output
/// could not be written.
fn exit_code(doc: &bench::BenchDoc, interrupted: bool, written: bool) -> ExitCode {
    let unsafe_online = |c: &bench::CaseResult| {
        (c.online.iter().flat_map(|o| &o.changes)).any(|ch| ch.violations > 0 || !ch.judged)
    };
    let failed = (doc.cases.iter()).any(|c| !c.success || c.violations > 0 || unsafe_online(c));
    if interrupted || failed || !written {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Prints the heading and the table of `doc`, writes its JSON and OMPL logs when asked;
/// false when one could not be written (said).
fn report(
    doc: &bench::BenchDoc,
    interrupted: bool,
    json: Option<PathBuf>,
    ompl_log: Option<PathBuf>,
) -> bool {
    println!(
        "vtt bench on {} ({} cases, load {}{}{}{})",
        doc.machine,
        doc.cases.len(),
        doc.load,
        doc.set
            .iter()
            .map(|s| format!(", --set {s}"))
            .collect::<String>(),
        doc.shard
            .map(|s| format!(", shard {s}"))
            .unwrap_or_default(),
        if interrupted { ", interrupted" } else { "" }
    );
    println!("{}", bench::table(&doc.cases, &doc.envs));
    if doc.online.is_some() {
        println!("{}", bench::online::table(&doc.cases, &doc.envs));
    }
    write_results(doc, json, ompl_log)
}

/// Every case of `opts` (of its shard), with a progress bar; true when Ctrl-C stopped them.
fn run_cases(opts: &BenchOptions) -> (Vec<bench::CaseResult>, bool) {
    use indicatif::{ProgressBar, ProgressStyle};
    let list = bench::case_list(opts);
    let bar = ProgressBar::new(list.len() as u64);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} [{elapsed}]") {
        bar.set_style(style);
    }
    let mut cases = Vec::new();
    for (env, tc, seed) in list {
        bar.set_message(format!("{env} tc={tc} seed {seed}"));
        let Ok(c) = bench::run_case(opts, &env, seed, tc, &[]) else {
            bar.finish_and_clear();
            return (cases, true);
        };
        if let Some(e) = &c.error {
            bar.println(format!("{env} tc={tc} seed {seed}: {e}"));
        }
        cases.push(c);
        bar.inc(1);
    }
    bar.finish_and_clear();
    (cases, false)
}

/// Writes the JSON and the OMPL logs asked for; false when one could not be written (said).
fn write_results(doc: &bench::BenchDoc, json: Option<PathBuf>, ompl_log: Option<PathBuf>) -> bool {
    let mut written = true;
    if let Some(p) = &json {
        if let Err(e) = bench::write(p, &serde_json::to_string_pretty(doc).unwrap_or_default()) {
            eprintln!("vtt bench: {}: {e}", p.display());
            written = false;
        }
    }
    if let Some(p) = &ompl_log {
        for (file, text) in bench::ompl_logs(p, &doc.cases, &doc.envs, &doc.machine) {
            match bench::write(&file, &text) {
                Ok(()) => println!("OMPL benchmark log: {}", file.display()),
                Err(e) => {
                    eprintln!("vtt bench: {}: {e}", file.display());
                    written = false;
                }
            }
        }
    }
    written
}
