//! `statics-pyramid`: serves statics requests with an inscribed friction pyramid.
fn main() -> std::process::ExitCode {
    vtt_node::run(vtt_statics::plugin::descriptor(true), |ctx| {
        vtt_statics::plugin::run(ctx, true)
    })
}
