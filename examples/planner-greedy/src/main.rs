//! The `planner-greedy` executable: the planner as a graph node.
fn main() -> std::process::ExitCode {
    vtt_planner::plugin::serve(&planner_greedy::Greedy)
}
