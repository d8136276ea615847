//! `rogue-publisher`: a test plugin (run through `exec`) that stands where the planner should
//! and publishes garbage on `tree` and `sequence`: non-finite coordinates, node ids out of
//! range, or another schema version (param `garbage`). Consumers must refuse it by name.

use vtt_node::{Lifetime, Output, ParamDecl, PluginDescriptor, PortDecl, Qos};
use vtt_schemas::{wire_type_name, SupportPolygon, SCHEMA_VERSION};

fn descriptor() -> PluginDescriptor {
    PluginDescriptor {
        name: "rogue-publisher".into(),
        kind: "test".into(),
        summary: "test plugin: publishes malformed polygons".into(),
        lifetime: Lifetime::Task,
        inputs: vec![],
        outputs: ["tree", "sequence"]
            .into_iter()
            .map(|p| PortDecl::topic(p, wire_type_name::<SupportPolygon>(), "garbage"))
            .collect(),
        params: vec![ParamDecl::string(
            "garbage",
            "nan",
            &["nan", "index", "version"],
            "what is wrong with every polygon",
        )],
    }
}

fn main() -> std::process::ExitCode {
    vtt_node::run(descriptor(), |ctx| {
        let garbage: String = ctx.param("garbage")?;
        let tree: Output<SupportPolygon> = ctx.output("tree", Qos::STREAM)?;
        let seq: Output<SupportPolygon> = ctx.output("sequence", Qos::STREAM)?;
        for i in 0..3u32 {
            let mut p = SupportPolygon {
                schema_version: SCHEMA_VERSION,
                id: i,
                parent_id: i.wrapping_sub(1),
                in_sequence: 1,
                sequence_index: i,
                sequence_len: 3,
                feet: [
                    [i as f64, 0.0, 0.0],
                    [i as f64 + 1.0, 0.0, 0.0],
                    [i as f64, 1.0, 0.0],
                ],
                node_ids: [0, 1, 2],
                tree_size: 3,
                ..Default::default()
            };
            match garbage.as_str() {
                "nan" => p.feet[1][2] = f64::NAN,
                "index" => p.node_ids[2] = 17,
                _ => p.schema_version = SCHEMA_VERSION + 41,
            }
            tree.send(&p)?;
            seq.send(&p)?;
        }
        ctx.info(&format!("rogue: published 3 polygons with {garbage}"));
        Ok(())
    })
}
