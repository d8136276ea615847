//! `planner-astar`: the best-first baseline (see `vtt_planner::astar`).
fn main() -> std::process::ExitCode {
    use vtt_planner::plugin::{descriptor, run, Which};
    vtt_node::run(descriptor(Which::Astar), |ctx| run(ctx, Which::Astar))
}
