//! `terrain-probe`: a test plugin (run through `exec`) that receives the terrain over
//! iceoryx2 like any planner would, writes what it got to `<out>/probe.json`, optionally holds
//! for a while (so tests can kill or interrupt a running graph) and fails on request.

use std::time::Duration;

use vtt_node::mesh::MeshInputs;
use vtt_node::{Lifetime, ParamDecl, PluginDescriptor};

fn descriptor() -> PluginDescriptor {
    PluginDescriptor {
        name: "terrain-probe".into(),
        kind: "test".into(),
        summary: "test plugin: receives the terrain and reports it".into(),
        lifetime: Lifetime::Task,
        inputs: vtt_node::mesh::ports(),
        outputs: vec![],
        params: vec![
            ParamDecl::float(
                "hold_seconds",
                0.0,
                0.0,
                3600.0,
                "time to stay alive after receiving, s",
            ),
            ParamDecl::bool("fail", false, "fail (exit non-zero) after holding"),
            ParamDecl::float(
                "busy_seconds",
                0.0,
                0.0,
                3600.0,
                "after opening its inputs, stay busy this long as a computation would (asleep outside any wait), then honour a stop that came meanwhile",
            ),
        ],
    }
}

fn main() -> std::process::ExitCode {
    vtt_node::run(descriptor(), |ctx| {
        let inputs = MeshInputs::open(ctx)?;
        let busy: f64 = ctx.param("busy_seconds")?;
        if busy > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(busy));
            if ctx.stop_requested() {
                return Err(vtt_node::SdkError::StopRequested.into());
            }
        }
        let timeout = Duration::from_secs(20);
        let mesh = inputs.receive_as(ctx, timeout, vtt_terrain::TerrainMesh::from_wire)?;
        let (usable, excluded, kept) = mesh.class_counts();
        let report = serde_json::json!({
            "vertices": mesh.vertices.len(),
            "triangles": mesh.triangles.len(),
            "usable": usable,
            "excluded": excluded,
            "kept": kept,
            "bounds": mesh.bounds(),
        });
        std::fs::write(ctx.out_dir().join("probe.json"), report.to_string())?;
        ctx.info(&format!(
            "probe: received {} triangles",
            mesh.triangles.len()
        ));
        let hold: f64 = ctx.param("hold_seconds")?;
        if hold > 0.0 {
            // Sleeps on the stop signal, not in a poll loop.
            ctx.wait(&[], Some(Duration::from_secs_f64(hold)))?;
        }
        if ctx.param::<bool>("fail")? {
            return Err("probe asked to fail".into());
        }
        Ok(())
    })
}
