//! The terrain process: build the terrain of `[terrain]`, characterize it (or not), publish it
//! once for all later nodes, write `terrain.obj` into the out dir, then serve until stopped.

use std::path::Path;

use vtt_ground::tiles::{order_by_tile, TileLayout};
use vtt_node::mesh::{self, TRIANGLES_PORT, VERTICES_PORT};
use vtt_node::{topics, Lifetime, NodeContext, PluginDescriptor, Qos, SdkError};
use vtt_robot::{ConstraintsConfig, PlanConfig, RobotConfig};
use vtt_schemas::{TerrainMeshHeader, TerrainTriangle, TerrainVertex};

use crate::classify::{characterize, SlopeRule};
use crate::versions::{write_obj, Versions, Watch};
use crate::{generate, load, TerrainConfig, TerrainError, TerrainMesh};

vtt_node::params! {
    /// The params of `terrain-slope` (Sec. III-B's exception band).
    pub struct SlopeParams {
        /// steep ground kept up to this height above base ground, as a fraction of h = sqrt(3)/2 L_nom
        pub keep_band_fraction: f64 = 0.25, range(0.0, 2.0);
        /// horizontal reach within which base ground is looked for, as a fraction of h
        pub keep_radius_fraction: f64 = 1.0, range(0.0, 5.0);
    }
}

/// Descriptor of `terrain-slope` (characterize = true) or `terrain-none`.
pub fn descriptor(characterize: bool) -> PluginDescriptor {
    let (name, summary, params) = if characterize {
        (
            "terrain-slope",
            "terrain with slope characterization: ground steeper than atan(mu) is excluded, except a band near base ground (paper Sec. III-B)",
            SlopeParams::decls(),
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
        inputs: vec![topics::STATE.decl().optional()],
        outputs: mesh::ports(),
        params,
    }
}

/// Builds the graph's terrain: generated or loaded, with the plan's start and goal kept clear.
pub fn build(
    cfg: &TerrainConfig,
    plan: &PlanConfig,
    graph_dir: &Path,
) -> Result<TerrainMesh, TerrainError> {
    build_map(cfg, plan, graph_dir).map(|m| m.mesh)
}

/// [`build`], with a line on where the terrain lies and where it came from. A map of more
/// than `tile_above` triangles comes with its triangles in tile order ([`tile_mm`]).
pub fn build_map(
    cfg: &TerrainConfig,
    plan: &PlanConfig,
    graph_dir: &Path,
) -> Result<load::Map, TerrainError> {
    let mut map = source_map(cfg, plan, graph_dir)?;
    let tile_mm = tile_mm(cfg, &map.mesh);
    if tile_mm > 0 {
        let (lo, hi) = map.mesh.bounds();
        let layout = TileLayout::new(lo, hi, f64::from(tile_mm) / 1e3);
        order_by_tile(&mut map.mesh, &layout)?;
        map.about += &format!(
            "; sent in {} x {} tiles of {} m",
            layout.count[0], layout.count[1], layout.side
        );
    }
    Ok(map)
}

/// The tile side a mesh is sent with, millimetres: `tile_m` when it has more than
/// `tile_above` triangles, else 0 (sent whole).
pub fn tile_mm(cfg: &TerrainConfig, mesh: &TerrainMesh) -> u32 {
    match mesh.triangles.len() as u64 > cfg.tile_above {
        true => (cfg.tile_m * 1e3).round() as u32,
        false => 0,
    }
}

/// The map `[terrain]` names, generated or loaded.
fn source_map(
    cfg: &TerrainConfig,
    plan: &PlanConfig,
    graph_dir: &Path,
) -> Result<load::Map, TerrainError> {
    cfg.validate().map_err(TerrainError::Config)?;
    match (&cfg.file, &cfg.generator) {
        (Some(f), _) => load::load_map(&graph_dir.join(f), &load::MapOptions::of(cfg)),
        (None, generator) => {
            let mesh = generate::generate(cfg, &[plan.start, plan.goal])?;
            let (lo, hi) = mesh.bounds();
            let about = format!(
                "generator {} (seed {}), x {:.3} .. {:.3}, y {:.3} .. {:.3} m",
                generator.as_deref().unwrap_or("?"),
                cfg.seed,
                lo[0],
                hi[0],
                lo[1],
                hi[1]
            );
            Ok(load::Map { mesh, about })
        }
    }
}

/// The slope rule of a `terrain-slope` parameter map.
pub fn slope_rule(
    params: &vtt_node::Params,
    robot: &RobotConfig,
    cons: &ConstraintsConfig,
) -> Result<SlopeRule, SdkError> {
    let p = SlopeParams::from_params(params)?;
    Ok(SlopeRule {
        mu: cons.mu,
        h: robot.support_height(),
        keep_band_fraction: p.keep_band_fraction,
        keep_radius_fraction: p.keep_radius_fraction,
    })
}

/// The process body of both terrain plugins. The ports are opened first, so that the
/// readers' connections are made while the mesh is built; the OBJ copy is written after the
/// mesh is sent, off the planner's critical path.
pub fn run(ctx: &mut NodeContext, characterized: bool) -> Result<(), Box<dyn std::error::Error>> {
    let v_out = ctx.slice_output::<TerrainVertex, TerrainMeshHeader>(VERTICES_PORT, Qos::LATEST)?;
    let t_out =
        ctx.slice_output::<TerrainTriangle, TerrainMeshHeader>(TRIANGLES_PORT, Qos::LATEST)?;
    let state_in = ctx.open_optional_input(&topics::STATE)?;
    let cfg: TerrainConfig = ctx.section("terrain")?;
    let plan: PlanConfig = ctx.section("plan")?;
    let robot: RobotConfig = ctx.section("robot")?;
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let graph_dir = Path::new(&ctx.spec().graph_dir);
    let watched = graph_dir.join(cfg.file.as_deref().unwrap_or_default());
    let read_at = cfg
        .watch
        .then(|| crate::versions::stamp(&watched))
        .flatten();
    let map = build_map(&cfg, &plan, graph_dir)?;
    ctx.info(&format!("terrain: {}", map.about));
    let mut mesh = map.mesh;
    let rule = match characterized {
        true => Some(slope_rule(&ctx.spec().params, &robot, &cons)?),
        false => None,
    };
    if let Some(rule) = &rule {
        characterize(&mut mesh, rule);
    }
    let publish = |mesh: &TerrainMesh, version: u32| -> Result<(), SdkError> {
        let mut header = mesh.wire_header(version, cons.mu, characterized);
        header.tile_mm = tile_mm(&cfg, mesh);
        v_out.send_from_fn(&header, mesh.vertices.len(), |i| mesh.wire_vertex(i))?;
        t_out.send_from_fn(&header, mesh.triangles.len(), |t| mesh.wire_triangle(t))
    };
    publish(&mesh, 1)?;
    let (usable, excluded, kept) = mesh.class_counts();
    ctx.info(&format!(
        "terrain: {} vertices, {} triangles ({usable} usable, {excluded} excluded, {kept} kept near base)",
        mesh.vertices.len(),
        mesh.triangles.len()
    ));
    write_obj(ctx, &mesh, 1)?;
    if !cfg.change.is_empty() && state_in.is_none() {
        return Err("[[terrain.change]] is timed by the robot's clock, but the graph has no executor (no node outputs `state`)".into());
    }
    let reload = || build_map(&cfg, &plan, graph_dir).map(|m| m.mesh);
    let versions = Versions {
        changes: &cfg.change,
        rule: rule.as_ref(),
        publish: &publish,
        outputs: [&v_out, &t_out],
        watch: (cfg.watch).then_some(Watch {
            path: watched,
            reload: &reload,
            read_at,
        }),
    };
    if versions.watch.is_some() || !cfg.change.is_empty() {
        versions.play(ctx, state_in.as_ref(), mesh)?;
    }
    // History holds the mesh for late joiners only while the publishers live.
    ctx.serve_history(&[&v_out, &t_out])?;
    Ok(())
}
