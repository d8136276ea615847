//! What is logged where (entity paths in the crate docs): wire messages in, Rerun archetypes
//! out. Everything here is synchronous and cheap; the Rerun SDK batches and sends on its own
//! threads, so a slow viewer never blocks the caller.

use glam::{DVec3, Vec3};
use rerun::{Color, LineStrips3D, Mesh3D, Points3D, RecordingStream, Scalars};
use vtt_ground::TerrainMesh;
use vtt_robot::constraints::{convex_hull, stability_distance};
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_schemas::{
    RobotState, RobotStatus, StepRefusal, SupportPolygon, TrajectoryFrame, TriangleClass,
};

/// Timeline of the search: the polygon id, i.e. the order of addition to the tree.
pub const PRT_TIMELINE: &str = "prt_iteration";
/// Timeline of the trajectory, seconds.
pub const PLAN_TIMELINE: &str = "plan_time";

const USABLE: [u8; 4] = [150, 150, 140, 255];
const EXCLUDED: [u8; 4] = [200, 40, 40, 255];
const KEPT: [u8; 4] = [230, 170, 40, 255];
const TREE: [u8; 4] = [60, 110, 230, 255];
const SEQUENCE: [u8; 4] = [40, 190, 70, 255];
const REFUSED: [u8; 4] = [230, 40, 40, 255];
const NODE: [u8; 4] = [240, 240, 240, 255];
const GROUND_NODE: [u8; 4] = [30, 30, 30, 255];
const EXECUTED: [u8; 4] = [40, 200, 230, 255];

fn f32s(p: [f64; 3]) -> [f32; 3] {
    DVec3::from_array(p).as_vec3().to_array()
}

/// Colour of a member carrying `force` newtons (tension positive): grey at zero, towards red
/// in tension and blue in compression, fully saturated at the limit.
pub fn force_color(force: f64, f_tens: f64, f_comp: f64) -> Color {
    let grey = Vec3::splat(170.0);
    let (target, limit) = if force >= 0.0 {
        (Vec3::new(220.0, 30.0, 30.0), f_tens)
    } else {
        (Vec3::new(30.0, 60.0, 230.0), f_comp)
    };
    let s = if limit > 0.0 && force.is_finite() {
        (force.abs() / limit).min(1.0) as f32
    } else {
        1.0
    };
    let c = grey.lerp(target, s);
    Color::from_rgb(c.x as u8, c.y as u8, c.z as u8)
}

/// Logs into one recording for one robot.
pub struct Scene {
    rec: RecordingStream,
    robot: Robot,
    cons: ConstraintsConfig,
}

impl Scene {
    /// A scene logging to `rec`.
    pub fn new(rec: RecordingStream, robot: Robot, cons: ConstraintsConfig) -> Self {
        Self { rec, robot, cons }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The recording stream.
    pub fn recording(&self) -> &RecordingStream {
        &self.rec
    }

    /// `terrain`, static: one Mesh3D, vertices repeated per triangle so each triangle has
    /// its class colour and flat normal; and the world's axes at the root, z up.
    pub fn terrain(&self, mesh: &TerrainMesh) -> rerun::RecordingStreamResult<()> {
        self.rec
            .log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        self.rec.log_static("terrain", &Self::mesh3d(mesh))
    }

    /// `terrain` as the first of versions to come (a run with an executor): logged at
    /// `plan_time` 0 and `prt_iteration` 0 instead of static, so that each later version,
    /// logged at the robot time it came, is kept beside it in a saved recording.
    pub fn first_terrain_version(&self, mesh: &TerrainMesh) -> rerun::RecordingStreamResult<()> {
        self.rec
            .log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        self.search_time(0);
        self.rec.log("terrain", &Self::mesh3d(mesh))
    }

    /// The Mesh3D of `mesh`, each triangle in its class colour with its flat normal.
    fn mesh3d(mesh: &TerrainMesh) -> Mesh3D {
        let n = mesh.triangles.len();
        let mut positions = Vec::with_capacity(3 * n);
        let mut normals = Vec::with_capacity(3 * n);
        let mut colors = Vec::with_capacity(3 * n);
        for t in 0..n {
            let color = match mesh.classes[t] {
                TriangleClass::Usable => USABLE,
                TriangleClass::ExcludedSteep => EXCLUDED,
                TriangleClass::KeptNearBase => KEPT,
            };
            let normal = f32s(mesh.normal(t));
            for c in mesh.corners(t) {
                positions.push(f32s(c));
                normals.push(normal);
                colors.push(color);
            }
        }
        let indices = (0..n as u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]);
        Mesh3D::new(positions)
            .with_triangle_indices(indices)
            .with_vertex_normals(normals)
            .with_vertex_colors(colors)
    }

    /// `terrain/tiles/<key>`, static: one tile of a tiled map at full resolution.
    pub fn tile(&self, key: usize, mesh: &TerrainMesh) -> rerun::RecordingStreamResult<()> {
        self.rec
            .log_static(format!("terrain/tiles/{key}"), &Self::mesh3d(mesh))
    }

    /// `plan/start` and `plan/goal`, static, at the given points (metres).
    pub fn plan_ends(&self, start: [f64; 3], goal: [f64; 3]) -> rerun::RecordingStreamResult<()> {
        for (path, p, label) in [("plan/start", start, "start"), ("plan/goal", goal, "goal")] {
            self.rec.log_static(
                path,
                &Points3D::new([f32s(p)])
                    .with_radii([0.25])
                    .with_colors([[250, 250, 60, 255]])
                    .with_labels([label]),
            )?;
        }
        Ok(())
    }

    fn strip(feet: &[[f64; 3]; 3]) -> Vec<[f32; 3]> {
        let mut s: Vec<[f32; 3]> = feet.iter().map(|&f| f32s(f)).collect();
        s.push(s[0]);
        s
    }

    /// Search data carries both timelines: `prt_iteration` replays the search, and
    /// `plan_time = 0` keeps the tree and sequence in view while the trajectory plays.
    fn search_time(&self, iteration: u32) {
        self.rec.set_time_sequence(PRT_TIMELINE, iteration as i64);
        self.rec.set_duration_secs(PLAN_TIMELINE, 0.0);
    }

    /// `prt/tree/<id>` at `prt_iteration = id`: one polygon added to the tree.
    pub fn tree_polygon(&self, p: &SupportPolygon) -> rerun::RecordingStreamResult<()> {
        self.search_time(p.id);
        self.rec.log(
            format!("prt/tree/{}", p.id),
            &LineStrips3D::new([Self::strip(&p.feet)])
                .with_colors([TREE])
                .with_radii([0.02]),
        )
    }

    /// `prt/refused/<seq>`: the polygon MPT could not roll onto, red, labelled with the step
    /// and the constraint kinds still violated (the next sequence replaces `prt/sequence`).
    pub fn refusal(&self, r: &StepRefusal) -> rerun::RecordingStreamResult<()> {
        let label = format!("refused step {}: {}", r.step, r.kind_names().join(", "));
        self.rec.log(
            format!("prt/refused/{}", r.seq),
            &LineStrips3D::new([Self::strip(&r.to_feet)])
                .with_colors([REFUSED])
                .with_radii([0.05])
                .with_labels([label]),
        )
    }

    /// `prt/sequence`, at the last polygon's `prt_iteration`: every polygon of S in order.
    pub fn sequence(&self, seq: &[SupportPolygon]) -> rerun::RecordingStreamResult<()> {
        self.search_time(seq.iter().map(|p| p.id).max().unwrap_or(0));
        self.rec.log(
            "prt/sequence",
            &LineStrips3D::new(seq.iter().map(|p| Self::strip(&p.feet)))
                .with_colors([SEQUENCE])
                .with_radii([0.04]),
        )
    }

    /// Everything under `robot/` and `plots/` for one trajectory frame, at `plan_time = t`.
    pub fn frame(&self, f: &TrajectoryFrame) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        rec.disable_timeline(PRT_TIMELINE);
        rec.set_duration_secs(PLAN_TIMELINE, f.t);
        let n = self.robot.n();
        let p = vtt_robot::wire::pose_nodes(&f.pose, n);
        let ground: Vec<usize> = (0..n).filter(|i| f.ground_mask & (1 << i) != 0).collect();
        self.robot_at(f, &p, &ground)?;
        self.plots(f, &p, &ground)
    }

    /// The truss of frame `f` (node positions `p`, metres), its centre of mass and support.
    fn robot_at(
        &self,
        f: &TrajectoryFrame,
        p: &[DVec3],
        ground: &[usize],
    ) -> rerun::RecordingStreamResult<()> {
        let (rec, n) = (&self.rec, self.robot.n());
        let members = &self.robot.topology.members;
        rec.log(
            "robot/members",
            &LineStrips3D::new(
                members
                    .iter()
                    .map(|&[a, b]| [p[a].as_vec3().to_array(), p[b].as_vec3().to_array()]),
            )
            .with_colors(
                f.member_forces[..members.len()]
                    .iter()
                    .map(|&force| force_color(force, self.cons.f_tens, self.cons.f_comp)),
            )
            .with_radii([0.04]),
        )?;
        let on_ground = |i: usize| ground.contains(&i);
        rec.log(
            "robot/nodes",
            &Points3D::new(p.iter().map(|q| q.as_vec3().to_array()))
                .with_colors((0..n).map(|i| if on_ground(i) { GROUND_NODE } else { NODE }))
                .with_radii((0..n).map(|i| if on_ground(i) { 0.12 } else { 0.08 }))
                .with_labels((0..n).map(|i| i.to_string())),
        )?;
        let com = self.robot.com(p);
        let floor = ground
            .iter()
            .map(|&g| p[g].z)
            .reduce(f64::min)
            .unwrap_or(com.z);
        rec.log(
            "robot/com",
            &Points3D::new([com.as_vec3().to_array()])
                .with_radii([0.1])
                .with_colors([[255, 140, 0, 255]]),
        )?;
        rec.log(
            "robot/com_ground",
            &Points3D::new([[com.x as f32, com.y as f32, floor as f32]])
                .with_radii([0.06])
                .with_colors([[255, 140, 0, 255]]),
        )?;
        let hull = convex_hull(p, ground);
        let mut support: Vec<[f32; 3]> = hull.iter().map(|&g| p[g].as_vec3().to_array()).collect();
        if let Some(&first) = support.first() {
            support.push(first);
        }
        rec.log(
            "robot/support",
            &LineStrips3D::new([support])
                .with_colors([SEQUENCE])
                .with_radii([0.03]),
        )
    }

    /// The plots of frame `f`: member forces and lengths, friction ratio, stability margin.
    fn plots(
        &self,
        f: &TrajectoryFrame,
        p: &[DVec3],
        ground: &[usize],
    ) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        let members = &self.robot.topology.members;
        for (m, (&force, &length)) in f.member_forces[..members.len()]
            .iter()
            .zip(&f.lengths)
            .enumerate()
        {
            rec.log(format!("plots/member_force/{m}"), &Scalars::single(force))?;
            rec.log(format!("plots/member_length/{m}"), &Scalars::single(length))?;
        }
        if f.max_friction_ratio.is_finite() {
            rec.log(
                "plots/friction_ratio",
                &Scalars::single(f.max_friction_ratio),
            )?;
        }
        if let Some(d) = stability_distance(&self.robot, p, ground) {
            rec.log("plots/stability_margin", &Scalars::single(d))?;
        }
        Ok(())
    }

    /// `executed/members` and `executed/nodes` at `plan_time` = the robot time of `s`: the
    /// robot as the executor commands it, beside the planned one under `robot/`.
    pub fn executed(&self, s: &RobotState) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        rec.disable_timeline(PRT_TIMELINE);
        rec.set_duration_secs(PLAN_TIMELINE, s.t);
        let p = vtt_robot::wire::pose_nodes(&s.pose, self.robot.n());
        let members = &self.robot.topology.members;
        rec.log(
            "executed/members",
            &LineStrips3D::new(
                members
                    .iter()
                    .map(|&[a, b]| [p[a].as_vec3().to_array(), p[b].as_vec3().to_array()]),
            )
            .with_colors([EXECUTED])
            .with_radii([0.025]),
        )?;
        rec.log(
            "executed/nodes",
            &Points3D::new(p.iter().map(|q| q.as_vec3().to_array()))
                .with_colors([EXECUTED])
                .with_radii([0.06]),
        )?;
        let status = RobotStatus::from_u32(s.status).map_or("unknown", RobotStatus::name);
        let text = format!(
            "step {} ({status}), sequence {}, terrain {}",
            s.step, s.sequence_version, s.terrain_version
        );
        rec.log("executed/status", &rerun::TextLog::new(text))
    }

    /// A later terrain version: `terrain` and a line on `terrain/versions` at `plan_time` =
    /// the robot time it came, `t` (the view shows the version in force at the time shown).
    pub fn terrain_version(
        &self,
        mesh: &TerrainMesh,
        version: u32,
        t: f64,
    ) -> rerun::RecordingStreamResult<()> {
        self.rec.disable_timeline(PRT_TIMELINE);
        self.rec.set_duration_secs(PLAN_TIMELINE, t);
        self.rec.log("terrain", &Self::mesh3d(mesh))?;
        let text = format!("terrain version {version} at t = {t:.2} s");
        self.rec.log("terrain/versions", &rerun::TextLog::new(text))
    }
}
