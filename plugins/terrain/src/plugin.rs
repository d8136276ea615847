//! The terrain process: build the terrain of `[terrain]`, characterize it (or not), publish it
//! once for all later nodes, write `terrain.obj` into the out dir, then serve until stopped.

use std::path::Path;

use vtt_node::mesh::{self, TRIANGLES_PORT, VERTICES_PORT};
use vtt_node::{
    topics, Event, Flow, Input, Lifetime, NodeContext, PluginDescriptor, Qos, SdkError,
};
use vtt_robot::{ConstraintsConfig, PlanConfig, RobotConfig};
use vtt_schemas::{RobotState, TerrainMeshHeader, TerrainTriangle, TerrainVertex};

use crate::classify::{characterize, SlopeRule};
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

/// [`build`], with a line on where the terrain lies and where it came from.
pub fn build_map(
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
    let map = build_map(&cfg, &plan, Path::new(&ctx.spec().graph_dir))?;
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
        let header = mesh.wire_header(version, cons.mu, characterized);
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
    if !cfg.change.is_empty() {
        let Some(state_in) = state_in else {
            return Err("[[terrain.change]] is timed by the robot's clock, but the graph has no executor (no node outputs `state`)".into());
        };
        let changes = Changes {
            list: &cfg.change,
            rule: rule.as_ref(),
            publish: &publish,
            outputs: [&v_out, &t_out],
        };
        changes.play(ctx, &state_in, mesh)?;
    }
    // History holds the mesh for late joiners only while the publishers live.
    ctx.serve_history(&[&v_out, &t_out])?;
    Ok(())
}

/// Writes version `version` of the mesh as `terrain.obj` (version 1) or
/// `terrain-v<version>.obj` into the out dir.
fn write_obj(ctx: &NodeContext, mesh: &TerrainMesh, version: u32) -> Result<(), String> {
    let name = match version {
        1 => "terrain.obj".to_string(),
        v => format!("terrain-v{v}.obj"),
    };
    let obj = ctx.out_dir().join(name);
    vtt_node::files::write_atomic(&obj, mesh.to_obj().as_bytes())
        .map_err(|e| format!("{}: {e}", obj.display()))
}

/// The graph's changes, each published as the next version once the robot's clock reaches it.
struct Changes<'a> {
    list: &'a [vtt_schemas::config::TerrainChange],
    rule: Option<&'a SlopeRule>,
    publish: &'a dyn Fn(&TerrainMesh, u32) -> Result<(), SdkError>,
    /// The mesh writers, refreshed for readers that join late.
    outputs: [&'a dyn vtt_node::Refresh; 2],
}

impl Changes<'_> {
    /// Plays every change on `mesh` as `state` reaches its `at_s`; returns when all are
    /// published (or on stop).
    fn play(
        &self,
        ctx: &NodeContext,
        state_in: &Input<RobotState>,
        mut mesh: TerrainMesh,
    ) -> Result<(), Box<dyn std::error::Error>> {
        ctx.ready();
        let mut next = 0;
        let mut failed: Option<Box<dyn std::error::Error>> = None;
        let [v, t] = self.outputs;
        let wake: [&dyn vtt_node::Wakeable; 3] = [state_in, v.as_wakeable(), t.as_wakeable()];
        let result = ctx.events(&wake, None, |event| {
            if event == Event::Stop {
                return Err(SdkError::StopRequested);
            }
            self.outputs.iter().for_each(|o| o.refresh());
            let mut t = f64::NEG_INFINITY;
            while let Some(s) = state_in.try_recv()? {
                t = t.max(s.t);
            }
            while next < self.list.len() && self.list[next].at_s <= t {
                if let Err(e) = self.one(ctx, &mut mesh, next, t) {
                    failed = Some(e);
                    return Ok(Flow::Break);
                }
                next += 1;
            }
            Ok(match next == self.list.len() {
                true => Flow::Break,
                false => Flow::Continue,
            })
        });
        match (failed, result) {
            (Some(e), _) => Err(e),
            (None, Err(SdkError::StopRequested)) => Ok(()),
            (None, r) => Ok(r?),
        }
    }

    /// Applies change `k` at robot time `t` and publishes it as version `k + 2`.
    fn one(
        &self,
        ctx: &NodeContext,
        mesh: &mut TerrainMesh,
        k: usize,
        t: f64,
    ) -> Result<(), Box<dyn std::error::Error>> {
        let c = &self.list[k];
        let version = k as u32 + 2;
        let clock = std::time::Instant::now();
        let applied = crate::change::apply(mesh, c, self.rule)
            .map_err(|e| format!("[[terrain.change]] {k}: {e}"))?;
        (self.publish)(mesh, version)?;
        ctx.info(&format!(
            "terrain: version {version} at t = {t:.2} s: {:?} of {:.2} m at ({:.2}, {:.2}), {:.2} x {:.2} m: {} vertices moved, {} triangles characterized again, {:.3} s",
            c.kind, c.height, c.center[0], c.center[1], c.size[0], c.size[1],
            applied.moved, applied.reclassified, clock.elapsed().as_secs_f64()
        ));
        write_obj(ctx, mesh, version)?;
        Ok(())
    }
}
