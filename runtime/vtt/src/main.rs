//! `vtt`: the command-line front of the runtime. Everything it does lives in the `vtt` library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use vtt::check::check;
use vtt::graph::Graph;
use vtt::launch::{launch, LaunchOptions};
use vtt::registry;

#[derive(Parser)]
#[command(
    name = "vtt",
    version,
    about = "Locomotion planning runtime for truss robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// List every built-in plugin: name, ports (name, message type), params.
    Plugins {
        /// Print the descriptors as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Validate a graph without running it.
    Check {
        /// The graph file (TOML).
        graph: PathBuf,
        /// Override a field: `key=value` (value as TOML), nodes by id: `node.<id>.<field>`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Check a graph, run it, and write its products and summary.json into --out.
    Launch {
        /// The graph file (TOML).
        graph: PathBuf,
        /// Output directory (default: out/<graph name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a field: `key=value` (value as TOML), nodes by id: `node.<id>.<field>`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Do not echo node log lines.
        #[arg(long)]
        quiet: bool,
        /// Live view in Rerun: spawn, connect[=URL], save[=FILE] or serve[=[ADDR:]PORT] (127.0.0.1 unless ADDR is given); sets the
        /// graph's viz-rerun node (adds one, id `viz`, if there is none).
        #[arg(long, value_name = "MODE")]
        viewer: Option<String>,
    },
    /// Run the benchmark: every (environment, seed, TC mode) case through the process graph.
    Bench {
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
    },
    /// Re-check a written plan (plan.json, lengths.csv, terrain.obj in DIR) against every
    /// constraint; exits non-zero if anything is violated.
    Verify {
        /// The output directory of a launch.
        dir: PathBuf,
        /// Judge by this graph's [robot], [constraints] and terrain (default: the paper's
        /// Table I, the default robot and the written terrain.obj).
        #[arg(long)]
        graph: Option<PathBuf>,
        /// Print the counts as JSON.
        #[arg(long)]
        json: bool,
    },
}

fn load_checked(
    graph: &Path,
    set: &[String],
    viewer: Option<&str>,
) -> Result<vtt::check::CheckedGraph, ExitCode> {
    let mut g = Graph::load(graph, set).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    if let Some(v) = viewer {
        vtt::viewer::apply(&mut g.file, v).map_err(|e| {
            eprintln!("error: {e}");
            ExitCode::from(2)
        })?;
    }
    check(g).map_err(|errors| {
        for e in &errors {
            eprintln!("error: {e}");
        }
        eprintln!("{}: {} error(s)", graph.display(), errors.len());
        ExitCode::from(2)
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Plugins { json } => {
            let mut ok = true;
            let mut all = Vec::new();
            for (name, d) in registry::builtins() {
                match d {
                    Ok(d) if json => all.push(d),
                    Ok(d) => println!("{}", registry::render(&d)),
                    Err(e) => {
                        ok = false;
                        eprintln!("{name}: {e}");
                    }
                }
            }
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&all).expect("descriptors serialise")
                );
            }
            if ok {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            }
        }
        Cmd::Check { graph, set } => match load_checked(&graph, &set, None) {
            Ok(cg) => {
                println!(
                    "{}: ok ({} nodes: {})",
                    graph.display(),
                    cg.nodes.len(),
                    cg.nodes
                        .iter()
                        .map(|n| format!("{}={}", n.entry.id, n.descriptor.name))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Cmd::Bench {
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
        } => {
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
                "graph" => vtt::envs::Pairs::Graph,
                "random" => vtt::envs::Pairs::Random { min_distance },
                other => {
                    eprintln!("vtt bench: --pairs must be graph or random, not {other:?}");
                    return ExitCode::from(2);
                }
            };
            let opts = vtt::bench::BenchOptions {
                graphs,
                envs: envs.clone(),
                seeds,
                tc: tc.clone(),
                planner,
                out_dir: out,
                pairs,
            };
            bench(&opts, json, ompl_log, scaling)
        }
        Cmd::Verify { dir, graph, json } => verify(&dir, graph.as_deref(), json),
        Cmd::Launch {
            graph,
            out,
            set,
            quiet,
            viewer,
        } => {
            let cg = match load_checked(&graph, &set, viewer.as_deref()) {
                Ok(cg) => cg,
                Err(code) => return code,
            };
            let out_dir = out.unwrap_or_else(|| {
                PathBuf::from("out").join(graph.file_stem().unwrap_or_default())
            });
            let opts = LaunchOptions {
                out_dir: out_dir.clone(),
                echo: !quiet,
            };
            match launch(&cg, &opts) {
                Ok(r) if r.success => {
                    println!(
                        "vtt: {} finished in {:.2} s; outputs in {}",
                        graph.display(),
                        r.wall_s,
                        out_dir.display()
                    );
                    ExitCode::SUCCESS
                }
                Ok(r) => {
                    eprintln!("vtt: {}", r.error.as_deref().unwrap_or("launch failed"));
                    if let Some(n) = r.failed_node.as_ref().and_then(|id| r.nodes.get(id)) {
                        eprintln!("vtt: last log lines of that node ({}):", n.log_file);
                        for l in &n.last_log {
                            eprintln!("  | {l}");
                        }
                    }
                    eprintln!("vtt: summary in {}", out_dir.join("summary.json").display());
                    ExitCode::FAILURE
                }
                Err(e) => {
                    eprintln!("vtt: cannot launch: {e}");
                    ExitCode::FAILURE
                }
            }
        }
    }
}

fn bench(
    opts: &vtt::bench::BenchOptions,
    json: Option<PathBuf>,
    ompl_log: Option<PathBuf>,
    scaling: bool,
) -> ExitCode {
    use indicatif::{ProgressBar, ProgressStyle};
    let machine = vtt::bench::machine();
    let total = opts.envs.len() as u64 * opts.seeds * opts.tc.len() as u64;
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} [{elapsed}]") {
        bar.set_style(style);
    }
    let mut cases = Vec::new();
    let mut interrupted = false;
    'all: for env in &opts.envs {
        for &tc in &opts.tc {
            for seed in 1..=opts.seeds {
                bar.set_message(format!("{env} tc={tc} seed {seed}"));
                match vtt::bench::run_case(opts, env, seed, tc, &[]) {
                    Ok(c) => {
                        if let Some(e) = &c.error {
                            bar.println(format!("{env} tc={tc} seed {seed}: {e}"));
                        }
                        cases.push(c);
                    }
                    Err(vtt::bench::Interrupted) => {
                        interrupted = true;
                        break 'all;
                    }
                }
                bar.inc(1);
            }
        }
    }
    bar.finish_and_clear();
    println!(
        "vtt bench on {machine} ({} cases{})",
        cases.len(),
        if interrupted { ", interrupted" } else { "" }
    );
    println!("{}", vtt::bench::table(&cases, &opts.envs));
    let mut unwritten = false;
    if let Some(p) = &json {
        let doc = serde_json::json!({ "machine": machine, "cases": cases });
        if let Err(e) =
            vtt::bench::write(p, &serde_json::to_string_pretty(&doc).unwrap_or_default())
        {
            eprintln!("vtt bench: {}: {e}", p.display());
            unwritten = true;
        }
    }
    if let Some(p) = &ompl_log {
        for (file, text) in vtt::bench::ompl_logs(p, &cases, &opts.envs, &machine) {
            match vtt::bench::write(&file, &text) {
                Ok(()) => println!("OMPL benchmark log: {}", file.display()),
                Err(e) => {
                    eprintln!("vtt bench: {}: {e}", file.display());
                    unwritten = true;
                }
            }
        }
    }
    if scaling && !interrupted {
        match vtt::bench::scaling(opts, &|m| eprintln!("scaling: {m}")) {
            Ok(t) => println!("{t}"),
            Err(vtt::bench::Interrupted) => interrupted = true,
        }
    }
    let failed = cases.iter().any(|c| !c.success || c.violations > 0);
    if interrupted || failed || unwritten {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// `vtt verify`: exit 0 when clean, 1 with violations, 2 when the plan cannot be judged.
fn verify(dir: &std::path::Path, graph: Option<&std::path::Path>, json: bool) -> ExitCode {
    let judge = match graph {
        None => Ok(vtt::verify::Judge::table_one()),
        Some(g) => vtt::graph::Graph::load(g, &[])
            .map_err(|e| e.to_string())
            .and_then(|g| vtt::verify::Judge::from_graph(&g)),
    };
    let r = match judge.and_then(|j| vtt::verify::verify(dir, &j)) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("vtt verify: {e}");
            return ExitCode::from(2);
        }
    };
    if json {
        let v = serde_json::json!({
            "frames": r.frames,
            "violations": r.violations,
            "total": r.total(),
            "findings": r.findings,
            "worst_member_force_difference_n": r.worst_force_difference,
        });
        println!("{v}");
    } else {
        println!("{}: {} frames checked", dir.display(), r.frames);
        for line in &r.findings {
            println!("  {line}");
        }
        for (kind, count) in &r.violations {
            println!("  {kind}: {count}");
        }
        for (kind, frame, value) in &r.examples {
            let at = if *frame == usize::MAX {
                "plan".to_string()
            } else {
                format!("frame {frame}")
            };
            println!("  e.g. {kind} at {at} (margin {value:.3e})");
        }
        println!(
            "worst member force difference {:.2e} N",
            r.worst_force_difference
        );
        println!("{} violation(s)", r.total());
    }
    if r.total() == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
