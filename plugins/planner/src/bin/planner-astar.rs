//! `planner-astar`: runs the planner of `vtt_planner::PLANNERS` named like this binary.
fn main() -> std::process::ExitCode {
    vtt_planner::plugin::main(env!("CARGO_BIN_NAME"))
}
