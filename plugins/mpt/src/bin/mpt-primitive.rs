//! `mpt-primitive`: motion primitive transformation (see `vtt_mpt`).
fn main() -> std::process::ExitCode {
    vtt_node::run(vtt_mpt::plugin::descriptor(), vtt_mpt::plugin::run)
}
