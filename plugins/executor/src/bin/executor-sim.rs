//! `executor-sim`: plays the trajectory in time as a simulated robot (see `vtt_executor`).
fn main() -> std::process::ExitCode {
    vtt_node::run(
        vtt_executor::plugin::descriptor(),
        vtt_executor::plugin::run,
    )
}
