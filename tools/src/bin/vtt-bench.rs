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
#[command(name = "vtt bench", bin_name = "vtt bench", version)]
struct Args {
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
}

fn main() -> ExitCode {
    let Args {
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
    } = Args::parse();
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
    let machine = bench::machine();
    let (cases, mut interrupted) = run_cases(opts);
    println!(
        "vtt bench on {machine} ({} cases, load {}{}{})",
        cases.len(),
        opts.load,
        opts.set
            .iter()
            .map(|s| format!(", --set {s}"))
            .collect::<String>(),
        if interrupted { ", interrupted" } else { "" }
    );
    println!("{}", bench::table(&cases, &opts.envs));
    let unwritten = !write_results(opts, &cases, &machine, json, ompl_log);
    if scaling && !interrupted {
        match bench::scaling(opts, &|m| eprintln!("scaling: {m}")) {
            Ok(t) => println!("{t}"),
            Err(Interrupted) => interrupted = true,
        }
    }
    let failed = cases.iter().any(|c| !c.success || c.violations > 0);
    if interrupted || failed || unwritten {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Every case of `opts`, with a progress bar; true when Ctrl-C stopped them.
fn run_cases(opts: &BenchOptions) -> (Vec<bench::CaseResult>, bool) {
    use indicatif::{ProgressBar, ProgressStyle};
    let total = opts.envs.len() as u64 * opts.seeds * opts.tc.len() as u64;
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} [{elapsed}]") {
        bar.set_style(style);
    }
    let mut cases = Vec::new();
    for env in &opts.envs {
        for &tc in &opts.tc {
            for seed in 1..=opts.seeds {
                bar.set_message(format!("{env} tc={tc} seed {seed}"));
                let Ok(c) = bench::run_case(opts, env, seed, tc, &[]) else {
                    bar.finish_and_clear();
                    return (cases, true);
                };
                if let Some(e) = &c.error {
                    bar.println(format!("{env} tc={tc} seed {seed}: {e}"));
                }
                cases.push(c);
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    (cases, false)
}

/// Writes the JSON and the OMPL logs asked for; false when one could not be written (said).
fn write_results(
    opts: &BenchOptions,
    cases: &[bench::CaseResult],
    machine: &str,
    json: Option<PathBuf>,
    ompl_log: Option<PathBuf>,
) -> bool {
    let mut written = true;
    if let Some(p) = &json {
        let doc = serde_json::json!({
            "machine": machine,
            "load": opts.load,
            "set": opts.set,
            "cases": cases,
        });
        if let Err(e) = bench::write(p, &serde_json::to_string_pretty(&doc).unwrap_or_default()) {
            eprintln!("vtt bench: {}: {e}", p.display());
            written = false;
        }
    }
    if let Some(p) = &ompl_log {
        for (file, text) in bench::ompl_logs(p, cases, &opts.envs, machine) {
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
