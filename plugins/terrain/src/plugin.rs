//! The terrain process: build the terrain of `[terrain]`, characterize it (or not), publish it
//! once for all later nodes, write `terrain.obj` into the out dir, then serve until stopped.

use std::path::Path;
use std::time::Duration;

use vtt_node::{
    Lifetime, NodeContext, ParamDecl, PluginDescriptor, PortDecl, Qos, SdkError, SliceInput,
};
use vtt_robot::{ConstraintsConfig, PlanConfig, RobotConfig};
use vtt_schemas::{wire_type_name, TerrainMeshHeader, TerrainTriangle, TerrainVertex};

use crate::classify::{characterize, SlopeRule};
use crate::{generate, load, TerrainConfig, TerrainError, TerrainMesh};

/// Output port carrying the vertex slice.
pub const VERTICES_PORT: &str = "vertices";
/// Output port carrying the triangle slice.
pub const TRIANGLES_PORT: &str = "triangles";

/// The two terrain ports: outputs of the terrain plugins, and the inputs every consumer
/// declares (the ones [`receive`] reads).
pub fn mesh_ports() -> Vec<PortDecl> {
    vec![
        PortDecl::topic(
            VERTICES_PORT,
            wire_type_name::<TerrainVertex>(),
            "terrain vertices (slice, header vtt::TerrainMeshHeader), history 1",
        ),
        PortDecl::topic(
            TRIANGLES_PORT,
            wire_type_name::<TerrainTriangle>(),
            "terrain triangles with class (slice, header vtt::TerrainMeshHeader), history 1",
        ),
    ]
}

/// Descriptor of `terrain-slope` (characterize = true) or `terrain-none`.
pub fn descriptor(characterize: bool) -> PluginDescriptor {
    let (name, summary, params) = if characterize {
        (
            "terrain-slope",
            "terrain with slope characterization: ground steeper than atan(mu) is excluded, except a band near base ground (paper Sec. III-B)",
            vec![
                ParamDecl::float(
                    "keep_band_fraction",
                    0.25,
                    0.0,
                    2.0,
                    "steep ground kept up to this height above base ground, as a fraction of h = sqrt(3)/2 L_nom",
                ),
                ParamDecl::float(
                    "keep_radius_fraction",
                    1.0,
                    0.0,
                    5.0,
                    "horizontal reach within which base ground is looked for, as a fraction of h",
                ),
            ],
        )
    } else {
        (
            "terrain-none",
            "the same terrain with nothing excluded (the paper's \"w/o TC\")",
            vec![],
        )
    };
    PluginDescriptor {
        name: name.into(),
        kind: "terrain".into(),
        summary: summary.into(),
        lifetime: Lifetime::Service,
        inputs: vec![],
        outputs: mesh_ports(),
        params,
    }
}

/// Builds the graph's terrain: generated or loaded, with the plan's start and goal kept clear.
pub fn build(
    cfg: &TerrainConfig,
    plan: &PlanConfig,
    graph_dir: &Path,
) -> Result<TerrainMesh, TerrainError> {
    cfg.validate().map_err(TerrainError::Config)?;
    match &cfg.file {
        Some(f) => load::load(&graph_dir.join(f), cfg.resolution, cfg.z_scale),
        None => generate::generate(cfg, &[plan.start, plan.goal]),
    }
}

/// The slope rule of a `terrain-slope` parameter map.
pub fn slope_rule(
    params: &std::collections::BTreeMap<String, serde_json::Value>,
    robot: &RobotConfig,
    cons: &ConstraintsConfig,
) -> Result<SlopeRule, SdkError> {
    Ok(SlopeRule {
        mu: cons.mu,
        h: robot.support_height(),
        keep_band_fraction: vtt_node::param_from(params, "keep_band_fraction")?,
        keep_radius_fraction: vtt_node::param_from(params, "keep_radius_fraction")?,
    })
}

/// The process body of both terrain plugins. The ports are opened first, so that the
/// readers' connections are made while the mesh is built; the OBJ copy is written after the
/// mesh is sent, off the planner's critical path.
pub fn run(ctx: &mut NodeContext, characterized: bool) -> Result<(), Box<dyn std::error::Error>> {
    let v_out = ctx.slice_output::<TerrainVertex, TerrainMeshHeader>(VERTICES_PORT, Qos::LATEST)?;
    let t_out =
        ctx.slice_output::<TerrainTriangle, TerrainMeshHeader>(TRIANGLES_PORT, Qos::LATEST)?;
    let cfg: TerrainConfig = ctx.section("terrain")?;
    let plan: PlanConfig = ctx.section("plan")?;
    let robot: RobotConfig = ctx.section("robot")?;
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let mut mesh = build(&cfg, &plan, Path::new(&ctx.spec().graph_dir))?;
    if characterized {
        characterize(&mut mesh, &slope_rule(&ctx.spec().params, &robot, &cons)?);
    }
    let (header, verts, tris) = mesh.to_wire(1, cons.mu, characterized);
    v_out.send(&header, &verts)?;
    t_out.send(&header, &tris)?;
    let (usable, excluded, kept) = mesh.class_counts();
    ctx.info(&format!(
        "terrain: {} vertices, {} triangles ({usable} usable, {excluded} excluded, {kept} kept near base)",
        mesh.vertices.len(),
        mesh.triangles.len()
    ));
    mesh.write_obj(&ctx.out_dir().join("terrain.obj"))?;
    ctx.ready();
    // History holds the mesh for late joiners only while the publishers live.
    ctx.serve_history(&[&v_out, &t_out])?;
    Ok(())
}

/// The consumer side of the terrain mesh: its `vertices` and `triangles` inputs. Open it
/// before other start-up work, so that the terrain node's first send finds its readers
/// connected.
pub struct MeshInputs {
    vertices: SliceInput<TerrainVertex, TerrainMeshHeader>,
    triangles: SliceInput<TerrainTriangle, TerrainMeshHeader>,
}

impl MeshInputs {
    /// Opens both inputs of `ctx`.
    pub fn open(ctx: &NodeContext) -> Result<Self, SdkError> {
        Ok(Self {
            vertices: ctx.slice_input(VERTICES_PORT, Qos::LATEST)?,
            triangles: ctx.slice_input(TRIANGLES_PORT, Qos::LATEST)?,
        })
    }

    /// Waits up to `timeout` for both halves of one mesh.
    pub fn receive(&self, ctx: &NodeContext, timeout: Duration) -> Result<TerrainMesh, SdkError> {
        let deadline = std::time::Instant::now() + timeout;
        let (mut verts, mut tris) = (None, None);
        loop {
            while let Some(v) = self.vertices.try_recv()? {
                verts = Some(v);
            }
            while let Some(t) = self.triangles.try_recv()? {
                tris = Some(t);
            }
            if let (Some((hv, v)), Some((ht, t))) = (&verts, &tris) {
                if hv.mesh_id == ht.mesh_id {
                    return TerrainMesh::from_wire(hv, v, t).map_err(|e| SdkError::BadMessage {
                        port: "terrain".into(),
                        reason: e.to_string(),
                    });
                }
            }
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return Err(SdkError::Timeout {
                    port: "vertices/triangles".into(),
                    seconds: timeout.as_secs_f64(),
                });
            }
            ctx.wait(&[&self.vertices, &self.triangles], Some(left))?;
        }
    }
}
