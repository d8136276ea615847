//! `planner-prt`: the Polygon-based Random Tree search (see `vtt_planner::prt`).
fn main() -> std::process::ExitCode {
    use vtt_planner::plugin::{descriptor, run, Which};
    vtt_node::run(descriptor(Which::Prt), |ctx| run(ctx, Which::Prt))
}
