//! `vtt`: the command-line front of the runtime. Everything it does lives in the `vtt` library.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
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
        /// A map file to plan on instead of the graph's terrain (OBJ, STL, ASC, PNG, GeoTIFF,
        /// LAS, LAZ, PLY), relative to this directory: the same as `--set terrain.file=...`
        /// with the path made absolute; start and goal stay in `[plan]`, in the map's coordinates.
        #[arg(long, value_name = "FILE")]
        terrain: Option<PathBuf>,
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
        /// Record every topic message into <out>/messages.mcap (as `[record] enabled = true`).
        #[arg(long)]
        record: bool,
        /// A map file to plan on instead of the graph's terrain (OBJ, STL, ASC, PNG, GeoTIFF,
        /// LAS, LAZ, PLY), relative to this directory: the same as `--set terrain.file=...`
        /// with the path made absolute; start and goal stay in `[plan]`, in the map's coordinates.
        #[arg(long, value_name = "FILE")]
        terrain: Option<PathBuf>,
        /// Run only this host's part of a graph split across `[hosts]`, linked to the other
        /// hosts over Zenoh (start each host's part, in any order); without it the whole
        /// graph runs on this machine.
        #[arg(long, value_name = "NAME")]
        host: Option<String>,
    },
    /// Run a graph with the --live nodes (and every statics server) live and every other
    /// node's topics played back from a recording, in recorded order.
    Replay {
        /// The recording (`messages.mcap` of `vtt launch --record`).
        file: PathBuf,
        /// The graph to run (default: the one the recording was made with).
        #[arg(long)]
        graph: Option<PathBuf>,
        /// Ids of the nodes to run live, comma-separated.
        #[arg(long, value_delimiter = ',', value_name = "ID,ID")]
        live: Vec<String>,
        /// Override a field: `key=value` (value as TOML), nodes by id: `node.<id>.<field>`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (default: `replay` beside the recording).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not echo node log lines.
        #[arg(long)]
        quiet: bool,
        /// How recorded messages are spaced: `recorded` keeps the time between them, `order`
        /// sends them as fast as the readers take them; `auto`: `recorded` for a run with a
        /// robot's state (an online run), else `order`.
        #[arg(long, value_enum, default_value_t)]
        pace: vtt::replay::Pace,
    },
    /// The wire types: their layouts as JSON (size, alignment, fields with offsets and C
    /// types), or with --python the `ctypes` module of the Python SDK.
    Schemas {
        /// Print `runtime/python/vtt_node/messages.py` instead.
        #[arg(long)]
        python: bool,
    },
    /// Recordings of launches (`vtt launch --record`).
    Record {
        #[command(subcommand)]
        command: RecordCmd,
    },
    /// Any other verb runs the executable `vtt-<verb>` beside vtt with the remaining
    /// arguments (this workspace builds `vtt-bench` and `vtt-verify`; `vtt bench --help`).
    #[command(external_subcommand)]
    External(Vec<OsString>),
}

#[derive(Subcommand)]
enum RecordCmd {
    /// Channels (type, producer, messages, bytes), time span and attachments of a recording.
    Inspect {
        /// The MCAP file (`messages.mcap` in a launch's out dir).
        file: PathBuf,
        /// Print it as JSON (`channels` by id with `topic`, `schema`, `producer`, `messages`,
        /// `bytes`, `span_ns`; `attachments`; `cut_off`).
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
        let dir = g.dir();
        vtt::viewer::apply(&mut g.file, v, &dir).map_err(|e| {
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
    let help = format!(
        "Other commands (vtt-<verb> beside vtt): {}",
        external_verbs().join(", ")
    );
    let matches = Cli::command().after_help(help).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    match cli.command {
        Cmd::Plugins { json } => plugins(json),
        Cmd::Check {
            graph,
            set,
            terrain,
        } => match with_terrain(set, terrain) {
            Ok(set) => check_graph(&graph, &set),
            Err(code) => code,
        },
        Cmd::External(args) => external(&args),
        Cmd::Record {
            command: RecordCmd::Inspect { file, json },
        } => inspect(&file, json),
        Cmd::Schemas { python } => {
            if python {
                print_out(&vtt::python::messages_module())
            } else {
                let layouts = vtt_schemas::layout::all_layouts();
                let json = serde_json::to_string_pretty(&layouts).expect("layouts serialise");
                print_out(&format!("{json}\n"))
            }
        }
        Cmd::Replay {
            file,
            graph,
            live,
            set,
            out,
            quiet,
            pace,
        } => replay(&file, graph.as_deref(), &live, &set, out, quiet, pace),
        Cmd::Launch {
            graph,
            out,
            set,
            quiet,
            viewer,
            record,
            terrain,
            host,
        } => match with_terrain(set, terrain) {
            Ok(set) => launch_graph(
                &graph,
                out,
                &set,
                (quiet, viewer.as_deref(), record),
                host.as_deref(),
            ),
            Err(code) => code,
        },
    }
}

/// The overrides with `--terrain FILE` as one more: `terrain.file` set to its absolute path.
fn with_terrain(mut set: Vec<String>, terrain: Option<PathBuf>) -> Result<Vec<String>, ExitCode> {
    let Some(path) = terrain else {
        return Ok(set);
    };
    let abs = std::path::absolute(&path).map_err(|e| {
        eprintln!("error: --terrain {}: {e}", path.display());
        ExitCode::from(2)
    })?;
    let quoted = toml::Value::String(abs.to_string_lossy().into_owned()).to_string();
    set.push(format!("terrain.file={quoted}"));
    Ok(set)
}

/// `vtt plugins [--json]`.
fn plugins(json: bool) -> ExitCode {
    let mut ok = true;
    let mut all = Vec::new();
    let found = registry::discover();
    if found.is_empty() {
        eprintln!(
            "vtt: no plugins in {} (build the workspace with cargo build --release)",
            registry::plugin_dir().display()
        );
        return ExitCode::FAILURE;
    }
    for (name, d) in found {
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

/// `vtt check GRAPH`.
fn check_graph(graph: &Path, set: &[String]) -> ExitCode {
    match load_checked(graph, set, None) {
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
            if let Some(map) = &cg.map {
                println!("terrain: {map}");
            }
            for line in vtt::hosts::describe(&cg) {
                println!("{line}");
            }
            ExitCode::SUCCESS
        }
        Err(code) => code,
    }
}

/// `vtt launch GRAPH`.
fn launch_graph(
    graph: &Path,
    out: Option<PathBuf>,
    set: &[String],
    (quiet, viewer, record): (bool, Option<&str>, bool),
    host: Option<&str>,
) -> ExitCode {
    let cg = match load_checked(graph, set, viewer) {
        Ok(cg) => cg,
        Err(code) => return code,
    };
    let out_dir =
        out.unwrap_or_else(|| PathBuf::from("out").join(graph.file_stem().unwrap_or_default()));
    let opts = LaunchOptions {
        out_dir: out_dir.clone(),
        echo: !quiet,
        record: record || cg.graph.file.record.enabled,
        replay: None,
        host: host.map(str::to_string),
    };
    run_launch(&graph.display().to_string(), &cg, &opts)
}

/// `vtt replay FILE`.
fn replay(
    file: &Path,
    graph: Option<&Path>,
    live: &[String],
    set: &[String],
    out: Option<PathBuf>,
    quiet: bool,
    pace: vtt::replay::Pace,
) -> ExitCode {
    let fail = |e: String| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let recorded = match vtt::replay::read(file, pace) {
        Ok(r) => r,
        Err(e) => return fail(e),
    };
    let cg = match graph {
        Some(g) => load_checked(g, set, None),
        None => {
            let Some(text) = recorded.graph.clone() else {
                return fail(format!(
                    "{}: no graph.toml attached; give --graph",
                    file.display()
                ));
            };
            let origin = file.with_file_name(vtt::record::GRAPH_ATTACHMENT);
            match Graph::parse(&origin, text, set) {
                Ok(g) => check(g).map_err(|errors| {
                    errors.iter().for_each(|e| eprintln!("error: {e}"));
                    ExitCode::from(2)
                }),
                Err(e) => return fail(e.to_string()),
            }
        }
    };
    let cg = match cg.map(|cg| vtt::replay::live_graph(cg, &recorded, live)) {
        Ok(Ok(cg)) => cg,
        Ok(Err(e)) => return fail(e),
        Err(code) => return code,
    };
    let out_dir = out.unwrap_or_else(|| file.with_file_name("replay"));
    let opts = LaunchOptions {
        out_dir,
        echo: !quiet,
        record: false,
        replay: Some(std::sync::Arc::new(recorded)),
        host: None,
    };
    run_launch(&file.display().to_string(), &cg, &opts)
}

/// Runs `cg` (`what` names it) and says how it ended.
fn run_launch(what: &str, cg: &vtt::check::CheckedGraph, opts: &LaunchOptions) -> ExitCode {
    let result = launch(cg, opts);
    if let Some(rec) = result.as_ref().ok().and_then(|r| r.record.as_ref()) {
        warn_recording(rec);
    }
    match result {
        Ok(r) if r.success => {
            println!(
                "vtt: {} finished in {:.2} s; outputs in {}",
                what,
                r.wall_s,
                opts.out_dir.display()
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
            eprintln!(
                "vtt: summary in {}",
                opts.out_dir.join("summary.json").display()
            );
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("vtt: cannot launch: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Says on stderr what a recording may lack.
fn warn_recording(rec: &vtt::record::RecordReport) {
    if let Some(e) = &rec.error {
        eprintln!("vtt: the recording {} stopped early: {e}", rec.file);
    }
    if !rec.unrecorded.is_empty() {
        eprintln!(
            "vtt: not recorded (a message type the recorder cannot read): {}",
            rec.unrecorded.join(", ")
        );
    }
    if !rec.possibly_lost.is_empty() {
        eprintln!(
            "vtt: the recorder fell behind on {}: its buffer was full, so messages may be missing from {}",
            rec.possibly_lost.join(", "),
            rec.file
        );
    }
}

/// Writes `text` to stdout; a reader that stopped reading (`| head`) ends it quietly.
fn print_out(text: &str) -> ExitCode {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vtt: cannot write to stdout: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `vtt record inspect FILE [--json]`.
fn inspect(file: &Path, json: bool) -> ExitCode {
    match vtt::inspect::inspect(file) {
        Ok(summary) if json => {
            let text = serde_json::to_string_pretty(&summary).expect("an inspection serialises");
            print_out(&format!("{text}\n"))
        }
        Ok(summary) => print_out(&summary.to_string()),
        Err(e) => {
            eprintln!("vtt: {}: {e}", file.display());
            ExitCode::FAILURE
        }
    }
}

/// `vtt`'s own directory, where its verbs and the built-in plugins are.
fn own_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The verbs found as `vtt-<verb>` executables in [`own_dir`], sorted.
fn external_verbs() -> Vec<String> {
    let mut verbs: Vec<String> = std::fs::read_dir(own_dir())
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let verb = name.strip_prefix("vtt-")?.to_string();
            (!verb.contains('.') && e.path().is_file()).then_some(verb)
        })
        .collect();
    verbs.sort();
    verbs
}

/// Replaces this process by `vtt-<verb>` from `vtt`'s own directory with the rest
/// of `args`: same pid, signals and exit status, as git and cargo run their external verbs.
fn external(args: &[OsString]) -> ExitCode {
    use std::os::unix::process::CommandExt;
    let Some((verb, rest)) = args.split_first() else {
        return ExitCode::from(2);
    };
    let exe = own_dir().join(format!("vtt-{}", verb.to_string_lossy()));
    if !exe.is_file() {
        eprintln!(
            "vtt: unknown command {:?} (no {}); see vtt --help",
            verb.to_string_lossy(),
            exe.display()
        );
        return ExitCode::from(2);
    }
    let e = std::process::Command::new(&exe).args(rest).exec();
    eprintln!("vtt: cannot run {}: {e}", exe.display());
    ExitCode::FAILURE
}
