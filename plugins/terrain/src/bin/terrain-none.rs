//! `terrain-none`: the terrain with nothing excluded (the paper's "w/o TC").
fn main() -> std::process::ExitCode {
    vtt_node::run(vtt_terrain::plugin::descriptor(false), |ctx| {
        vtt_terrain::plugin::run(ctx, false)
    })
}
