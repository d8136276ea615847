//! `vtt verify` (run through `vtt`, or as `vtt-verify`): re-checks a written plan against
//! every constraint with the judge's own geometry and statics.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use vtt_tools::verify::{self as judge, Judge};

/// Re-check a written plan (plan.json, lengths.csv, terrain.obj in DIR) against every
/// constraint; exits non-zero if anything is violated.
#[derive(Parser)]
#[command(name = "vtt verify", bin_name = "vtt verify", version)]
struct Args {
    /// The output directory of a launch.
    dir: PathBuf,
    /// Judge by this graph's [robot], [constraints] and terrain (default: the paper's
    /// Table I, the default robot and the written terrain.obj).
    #[arg(long)]
    graph: Option<PathBuf>,
    /// Print the counts as JSON.
    #[arg(long)]
    json: bool,
    /// Judge what the executor did (executed.json, executed.csv), each frame on the terrain
    /// version in force when it ran, instead of the plan.
    #[arg(long)]
    executed: bool,
}

fn main() -> ExitCode {
    let Args {
        dir,
        graph,
        json,
        executed,
    } = Args::parse();
    verify(&dir, graph.as_deref(), json, executed)
}

/// `vtt verify`: exit 0 when clean, 1 with violations, 2 when the plan cannot be judged.
fn verify(
    dir: &std::path::Path,
    graph: Option<&std::path::Path>,
    json: bool,
    executed: bool,
) -> ExitCode {
    let judge = match graph {
        None => Ok(Judge::table_one()),
        Some(g) => vtt::graph::Graph::load(g, &[])
            .map_err(|e| e.to_string())
            .and_then(|g| Judge::from_graph(&g)),
    };
    let judged = judge.and_then(|j| match executed {
        true => judge::verify_executed(dir, &j),
        false => judge::verify(dir, &j),
    });
    let r = match judged {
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
