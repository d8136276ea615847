//! The `viz-rerun` process: listens to the graph and logs to Rerun (see [`crate::scene`]).

use std::collections::BTreeSet;
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use vtt_ground::TerrainQuery;
use vtt_node::mesh::MeshInputs;
use vtt_node::topics;
use vtt_node::{Event, Flow, Input, Lifetime, NodeContext, PluginDescriptor, SdkError, Wakeable};
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_schemas::{
    RobotState, RobotStatus, StepRefusal, SupportPolygon, TrajectoryFrame, SCHEMA_VERSION,
};

use crate::ground;
use crate::scene::Scene;
use crate::sink::{Mode, Server};
use crate::web::WebViewer;

/// Default gRPC URL of a viewer (Rerun's default port).
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

vtt_node::params! {
    /// The params of `viz-rerun`.
    pub struct VizParams {
        /// where the recording goes: an .rrd file, a running viewer, a spawned viewer, a gRPC server viewers connect to, or that server with Rerun's web viewer beside it (a URL for a browser)
        pub mode: String = String::from("save"), choices["save", "connect", "spawn", "serve", "web"];
        /// mode save: the .rrd file, relative to the out dir
        pub file: String = String::from("recording.rrd");
        /// mode connect: gRPC URL of the viewer
        pub url: String = String::from(DEFAULT_URL);
        /// modes serve and web: TCP port of the gRPC server
        pub port: u16 = 9876, range(1, 65535);
        /// modes serve and web: address the servers listen on; 0.0.0.0 exposes them on every interface, without authentication
        pub bind: String = String::from("127.0.0.1");
        /// mode web: TCP port of the web viewer's HTTP server
        pub web_port: u16 = 9090, range(1, 65535);
        /// how long to wait at the end for the viewer to take the data, s
        pub flush_timeout_s: f64 = 10.0, range(0.0, 600.0);
        /// modes serve and web: how long the server (and so the launch) stays up after the run, s; -1: until Ctrl-C
        pub linger_s: f64 = -1.0, range(-1.0, 1e9);
        /// modes serve and web: how much of the recording the server keeps for late viewers, as Rerun parses it ("2GB", "25%"); beyond it the oldest data goes
        pub memory_limit: String = String::from("25%");
    }
}

/// Descriptor of `viz-rerun`.
pub fn descriptor() -> PluginDescriptor {
    PluginDescriptor {
        name: "viz-rerun".into(),
        kind: "viz".into(),
        summary: format!(
            "live view in Rerun {} of terrain, PRT tree, sequence and trajectory (listens only)",
            crate::RERUN_VERSION
        ),
        lifetime: Lifetime::Task,
        inputs: vtt_node::mesh::ports()
            .into_iter()
            .chain([
                topics::TREE.decl(),
                topics::SEQUENCE.decl(),
                topics::TRAJECTORY.decl(),
                topics::REFUSAL.decl(),
                topics::STATE.decl().optional(),
            ])
            .collect(),
        outputs: vec![],
        params: [VizParams::decls(), vtt_node::mesh::MeshParams::decls()].concat(),
    }
}

/// What was logged.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Tree polygons.
    pub tree: usize,
    /// Sequence polygons.
    pub sequence: usize,
    /// Trajectory frames.
    pub frames: usize,
    /// Steps MPT refused.
    pub refusals: usize,
    /// Messages refused (wrong schema version, non-finite numbers, bad indices).
    pub rejected: usize,
}

fn finite(v: &[[f64; 3]]) -> bool {
    v.iter().flatten().all(|x| x.is_finite())
}

/// Why a tree or sequence message is refused, if it is.
pub fn check_polygon(p: &SupportPolygon, n: usize) -> Option<String> {
    if let Some(why) = p.problem(n) {
        return Some(why);
    }
    if p.in_sequence == 1 && (p.sequence_len == 0 || p.sequence_index >= p.sequence_len) {
        return Some(format!(
            "polygon {} has sequence index {} of {}",
            p.id, p.sequence_index, p.sequence_len
        ));
    }
    None
}

/// Why a trajectory frame is refused, if it is.
pub fn check_frame(f: &TrajectoryFrame, n: usize) -> Option<String> {
    if f.schema_version != SCHEMA_VERSION {
        return Some(format!(
            "schema version {} (expected {SCHEMA_VERSION})",
            f.schema_version
        ));
    }
    if !f.t.is_finite() || !finite(&f.pose.nodes[..n]) {
        return Some(format!("frame at t = {} has non-finite values", f.t));
    }
    if f.ground_mask >> n != 0 {
        return Some(format!(
            "frame at t = {} names ground nodes beyond {n}",
            f.t
        ));
    }
    None
}

/// Warns when nothing listens at a `connect` URL: the recording is buffered, planning goes on.
fn probe_viewer(ctx: &NodeContext, url: &str) {
    let host_port = url
        .split("://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_default();
    let reachable = host_port
        .to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .is_some_and(|a| TcpStream::connect_timeout(&a, Duration::from_millis(500)).is_ok());
    if !reachable {
        ctx.warn(&format!(
            "viz: no viewer answers at {url}; planning goes on, the data waits in memory for one"
        ));
    }
}

/// The process body. The inputs are opened before the recording, so that the terrain node's
/// first send does not wait for a viewer to start; `tree` last, because a planner's first
/// send waits for it: by then every input is open, and a stop can no longer interrupt an
/// open (whatever arrived is then logged, see [`listen`]).
pub fn run(ctx: &mut NodeContext) -> Result<(), Box<dyn std::error::Error>> {
    let mesh_in = MeshInputs::open(ctx)?;
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let plan: PlanConfig = ctx.section("plan")?;
    let traj_in = ctx.open_input(&topics::TRAJECTORY)?;
    let seq_in = ctx.open_input(&topics::SEQUENCE)?;
    let tree_in = ctx.open_input(&topics::TREE)?;
    let refusal_in = ctx.open_input(&topics::REFUSAL)?;
    let state_in = ctx.open_optional_input(&topics::STATE)?;
    let p = VizParams::from_params(&ctx.spec().params)?;
    let mode = Mode::from_params(
        &p.mode,
        &p.file,
        &p.url,
        Server {
            bind: p.bind.clone(),
            port: p.port,
            memory_limit: p.memory_limit.clone(),
        },
        p.web_port,
        &ctx.out_dir(),
    )?;
    if mode.exposed() {
        ctx.warn(&format!(
            "viz: {}: reachable from other machines, without authentication",
            mode.describe()
        ));
    }
    let recording_id = ctx.spec().iox_prefix.clone();
    let rec = match mode.open(&recording_id) {
        Ok(r) => {
            ctx.info(&format!("viz: {}", mode.describe()));
            r
        }
        Err(e) => {
            // Planning goes on and a recording is still left behind.
            let fallback = Mode::Save(ctx.out_dir().join("recording.rrd"));
            ctx.warn(&format!("viz: {e}; {} instead", fallback.describe()));
            fallback.open(&recording_id)?
        }
    };
    if let Mode::Connect(u) = &mode {
        probe_viewer(ctx, u);
    }
    let web = web_viewer(ctx, &mode);
    let scene = Scene::new(rec, robot.clone(), cons);
    ctx.ready();
    let inputs = Inputs {
        tree: &tree_in,
        seq: &seq_in,
        traj: &traj_in,
        refusal: &refusal_in,
        state: state_in.as_ref(),
    };
    let result = listen(ctx, &scene, &plan, &mesh_in, &inputs);
    let flush = Duration::from_secs_f64(p.flush_timeout_s);
    if let Err(e) = scene.recording().flush_with_timeout(flush) {
        ctx.warn(&format!(
            "viz: the viewer did not take all data within {flush:?} ({e}); the rest is dropped"
        ));
        // Dropping a recording stream waits for its sink without a deadline; with no viewer
        // that is forever. The process ends right after this, which ends the stream's threads.
        std::mem::forget(scene);
    }
    let counts = result?;
    ctx.info(&format!(
        "viz: logged {} tree polygons, {} sequence polygons, {} trajectory frames, {} refused steps ({} messages refused)",
        counts.tree, counts.sequence, counts.frames, counts.refusals, counts.rejected
    ));
    let linger_s = p.linger_s;
    if let (Some(server), true) = (mode.server(), linger_s != 0.0) {
        let mut to = format!("rerun --connect {}", server.url());
        if let Some(w) = &web {
            to = format!("open {} in a browser, or {to}", w.url);
        }
        linger(ctx, &to, linger_s)?;
    }
    Ok(())
}

/// Mode web: starts the web viewer and says which page to open; without it the gRPC server
/// still serves (`rerun --connect`), and the warning says why.
fn web_viewer(ctx: &NodeContext, mode: &Mode) -> Option<WebViewer> {
    let Mode::Web { server, web_port } = mode else {
        return None;
    };
    match WebViewer::start(server, *web_port, &ctx.out_dir().join("web-viewer.log")) {
        Ok(w) => {
            ctx.info(&format!("viz: open {} in a browser", w.url));
            Some(w)
        }
        Err(e) => {
            ctx.warn(&format!(
                "viz: {e}; the recording is still served at {}",
                server.url()
            ));
            None
        }
    }
}

/// Modes serve and web: keeps the server, with the whole recording, up after the run for
/// `linger_s` seconds (negative: until the launch is stopped), saying how to look (`to`).
fn linger(ctx: &NodeContext, to: &str, linger_s: f64) -> Result<(), SdkError> {
    let how_long = if linger_s < 0.0 {
        "until Ctrl-C".to_string()
    } else {
        format!("for {linger_s} s (Ctrl-C ends it sooner)")
    };
    ctx.info(&format!(
        "viz: the run is done; its recording is served {how_long}: {to}"
    ));
    ctx.linger((linger_s >= 0.0).then(|| Duration::from_secs_f64(linger_s)))
}

/// Logs the terrain, then everything that arrives until the last trajectory frame.
fn listen(
    ctx: &NodeContext,
    scene: &Scene,
    plan: &PlanConfig,
    mesh_in: &MeshInputs,
    inputs: &Inputs,
) -> Result<Counts, Box<dyn std::error::Error>> {
    let Inputs {
        tree: tree_in,
        seq: seq_in,
        traj: traj_in,
        refusal: refusal_in,
        state: state_in,
    } = *inputs;
    let terrain = first_terrain(ctx, mesh_in)?;
    let mut logger = Logger {
        ctx,
        scene,
        n: scene.robot().n(),
        counts: Counts::default(),
        seq: Vec::new(),
        expected_tree: None,
        online: state_in.is_some(),
        robot_t: 0.0,
        terrain: terrain.as_ref(),
        drawn: BTreeSet::new(),
    };
    // On a stop, even one before the terrain came (a graph that failed early), what did arrive
    // is still logged, or refused where it is malformed, before the viewer stops.
    let drain = |logger: &mut Logger| -> LogResult<()> {
        logger.tree(tree_in)?;
        logger.sequence(seq_in)?;
        logger.refusals(refusal_in)?;
        logger.trajectory(traj_in).map(drop)
    };
    let Some(terrain) = &terrain else {
        drain(&mut logger)?;
        return Ok(logger.counts);
    };
    let picture = ground::picture(terrain)?;
    match state_in {
        Some(_) => scene.first_terrain_version(&picture)?,
        None => scene.terrain(&picture)?,
    }
    drop(picture);
    let on_ground = |xy: [f64; 2]| {
        terrain
            .surface_at(xy[0], xy[1])
            .map_or([xy[0], xy[1], 0.0], |s| s.p)
    };
    scene.plan_ends(on_ground(plan.start), on_ground(plan.goal))?;
    let mut inputs: Vec<&dyn Wakeable> = vec![tree_in, seq_in, refusal_in, traj_in];
    if let Some(s) = state_in {
        inputs.push(s);
        inputs.extend(mesh_in.wakeables());
    }
    let mut version = 1;
    ctx.events(
        &inputs,
        None,
        |event| -> Result<Flow, Box<dyn std::error::Error>> {
            match (event, state_in) {
                (Event::Data(0), _) => logger.tree(tree_in)?,
                (Event::Data(1), _) => logger.sequence(seq_in)?,
                (Event::Data(2), _) => logger.refusals(refusal_in)?,
                (Event::Data(3), _) => return logger.trajectory(traj_in),
                (Event::Data(4), Some(s)) => return logger.states(s),
                (Event::Data(_), _) => logger.mesh(mesh_in, &mut version)?,
                (Event::Timeout, _) => {}
                (Event::Stop, _) => {
                    drain(&mut logger)?;
                    return Ok(Flow::Break);
                }
            }
            Ok(Flow::Continue)
        },
    )?;
    Ok(logger.counts)
}

/// The first terrain to come, as a query; `None` when the node is stopped before it came.
fn first_terrain(
    ctx: &NodeContext,
    mesh_in: &MeshInputs,
) -> Result<Option<TerrainQuery>, SdkError> {
    let tiles = mesh_in.tile_cache();
    let received = mesh_in
        .receive(ctx, Duration::from_secs(30))
        .and_then(|m| m.into_built(|w| TerrainQuery::from_slices(w, tiles)));
    match received {
        Ok(terrain) => Ok(Some(terrain)),
        Err(SdkError::StopRequested) => Ok(None),
        Err(e) => Err(e),
    }
}

/// The topics `listen` reads.
#[derive(Clone, Copy)]
struct Inputs<'a> {
    tree: &'a Input<SupportPolygon>,
    seq: &'a Input<SupportPolygon>,
    traj: &'a Input<TrajectoryFrame>,
    refusal: &'a Input<StepRefusal>,
    /// The executed robot, when the graph has an executor.
    state: Option<&'a Input<RobotState>>,
}

/// What `listen` logs to the scene and counts, message by message.
struct Logger<'a> {
    ctx: &'a NodeContext,
    scene: &'a Scene,
    /// Robot nodes.
    n: usize,
    counts: Counts,
    /// The polygons of S received so far, by index.
    seq: Vec<Option<SupportPolygon>>,
    /// Tree size the planner reported with S.
    expected_tree: Option<usize>,
    /// The graph has an executor: the run ends when the robot does, not with the first
    /// trajectory's last frame, and the map may change.
    online: bool,
    /// Robot time of the last state, seconds.
    robot_t: f64,
    /// The terrain in force, once it came.
    terrain: Option<&'a TerrainQuery>,
    /// Tiles of a tiled map drawn at full resolution, by key.
    drawn: BTreeSet<usize>,
}

type LogResult<T> = Result<T, Box<dyn std::error::Error>>;

impl Logger<'_> {
    fn refuse(&mut self, why: String) {
        if self.counts.rejected == 0 {
            self.ctx.warn(&format!("viz: refused a message: {why}"));
        }
        self.counts.rejected += 1;
    }

    fn tree(&mut self, input: &Input<SupportPolygon>) -> LogResult<()> {
        while let Some(p) = input.try_recv()? {
            match check_polygon(&p, self.n) {
                Some(why) => self.refuse(why),
                None => {
                    self.scene.tree_polygon(&p)?;
                    self.counts.tree += 1;
                }
            }
        }
        Ok(())
    }

    fn sequence(&mut self, input: &Input<SupportPolygon>) -> LogResult<()> {
        while let Some(p) = input.try_recv()? {
            match check_polygon(&p, self.n) {
                Some(why) => self.refuse(why),
                None if p.in_sequence != 1 => {
                    self.refuse(format!("polygon {} on sequence is not in S", p.id))
                }
                None => {
                    // A new sequence version (after a refused step) replaces the one in force.
                    let len = p.sequence_len as usize;
                    let version = self.seq.iter().flatten().next().map(|q| q.sequence_version);
                    if self.seq.len() != len || version.is_some_and(|v| v != p.sequence_version) {
                        self.seq = vec![None; len];
                    }
                    self.seq[p.sequence_index as usize] = Some(p);
                    self.expected_tree = Some(p.tree_size as usize);
                    if self.seq.iter().all(Option::is_some) {
                        let s: Vec<SupportPolygon> = self.seq.iter().flatten().copied().collect();
                        self.scene.sequence(&s)?;
                        self.counts.sequence = s.len();
                        self.tiles_along(&s)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn refusals(&mut self, input: &Input<StepRefusal>) -> LogResult<()> {
        while let Some(r) = input.try_recv()? {
            if r.schema_version != SCHEMA_VERSION || !finite(&r.to_feet) {
                self.refuse(format!("refusal {} is malformed", r.seq));
                continue;
            }
            self.scene.refusal(&r)?;
            self.counts.refusals += 1;
        }
        Ok(())
    }

    /// Logs the frames that arrived; [`Flow::Break`] after the last one.
    fn trajectory(&mut self, input: &Input<TrajectoryFrame>) -> LogResult<Flow> {
        while let Some(f) = input.try_recv()? {
            if let Some(why) = check_frame(&f, self.n) {
                self.refuse(why);
                continue;
            }
            self.scene.frame(&f)?;
            self.counts.frames += 1;
            if f.last == 1 && !self.online {
                let tree = self.counts.tree;
                if let Some(t) = self.expected_tree.filter(|&t| t != tree) {
                    let text = format!("viz: the tree has {t} polygons, {tree} were received");
                    self.ctx.warn(&text);
                }
                return Ok(Flow::Break);
            }
        }
        Ok(Flow::Continue)
    }

    /// Logs the executed robot; [`Flow::Break`] once it has arrived or stopped.
    fn states(&mut self, input: &Input<RobotState>) -> LogResult<Flow> {
        while let Some(s) = input.try_recv()? {
            if s.schema_version != SCHEMA_VERSION || !finite(&s.pose.nodes[..self.n]) {
                self.refuse(format!("state at t = {} is malformed", s.t));
                continue;
            }
            self.scene.executed(&s)?;
            self.robot_t = s.t;
            if matches!(
                RobotStatus::from_u32(s.status),
                Some(RobotStatus::Arrived | RobotStatus::Stopped)
            ) {
                return Ok(Flow::Break);
            }
        }
        Ok(Flow::Continue)
    }

    /// Logs a terrain version newer than `version`, if one came.
    fn mesh(&mut self, mesh_in: &MeshInputs, version: &mut u32) -> LogResult<()> {
        if let Some(m) = mesh_in.poll_newer(*version)? {
            *version = m.version();
            let tiles = mesh_in.tile_cache();
            let terrain = m.into_built(|w| TerrainQuery::from_slices(w, tiles))?;
            let picture = ground::picture(&terrain)?;
            self.scene
                .terrain_version(&picture, *version, self.robot_t)?;
        }
        Ok(())
    }

    /// Logs the tiles of a tiled map that `seq` stands on and were not drawn yet.
    fn tiles_along(&mut self, seq: &[SupportPolygon]) -> LogResult<()> {
        let Some(terrain) = self.terrain else {
            return Ok(());
        };
        for (key, mesh) in ground::tiles_along(terrain, seq, &mut self.drawn)? {
            self.scene.tile(key, &mesh)?;
        }
        Ok(())
    }
}
