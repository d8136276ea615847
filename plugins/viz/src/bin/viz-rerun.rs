//! `viz-rerun`: live Rerun view of a vtt graph (see `vtt_viz`).
fn main() -> std::process::ExitCode {
    vtt_node::run(vtt_viz::plugin::descriptor(), vtt_viz::plugin::run)
}
