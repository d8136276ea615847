//! `statics-socp`: serves statics requests with the exact friction cone (see `vtt_statics`).
fn main() -> std::process::ExitCode {
    vtt_node::run(vtt_statics::plugin::descriptor(false), |ctx| {
        vtt_statics::plugin::run(ctx, false)
    })
}
