//! `terrain-slope`: the terrain with slope characterization (see `vtt_terrain::classify`).
fn main() -> std::process::ExitCode {
    vtt_node::run(vtt_terrain::plugin::descriptor(true), |ctx| {
        vtt_terrain::plugin::run(ctx, true)
    })
}
