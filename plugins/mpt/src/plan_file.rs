//! `plan.json` and `lengths.csv`: the product a robot consumes (a contract that tools and
//! tests read). Both are written whole or not at all (temporary file, then rename).
//!
//! `plan.json` (format "vtt-plan/1"): `robot` {topology (when named), members, node_mass, member_mass,
//! member_com_fraction, l_nom, member_diameter, gravity}, `constraints` {l_min, l_max,
//! theta_min_deg, theta_max_deg, kappa_min, f_comp, f_tens, mu, stability_margin,
//! contact_tolerance, max_frame_step}, `start`, `goal` ([x, y]), `sequence` [{feet,
//! ground_nodes, pose}], `trajectory` {dt, frames [{t, step, phase, ground_nodes, nodes,
//! lengths, member_forces}]}, `stats` (with `replans`), `refusals` [{sequence_version, step,
//! polygons, feet, frame, kinds [{kind, margin}], revisions, t_s}], and `source` {vtt_version, git_revision, terrain
//! {generator, seed | file, sha256}}: what made the plan (absent from plans written before it
//! existed). Metres, newtons, seconds; world frame, z up.
//! `lengths.csv`: `t,L1..Lm` (m members: 12 for the octahedron), one row per frame: the
//! actuator commands.

use std::io::Write;
use std::path::Path;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use vtt_node::files::write_atomic;
use vtt_robot::polygon::Polygon;
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::config::TerrainConfig;

use crate::mpt::MptResult;

/// The plan file's format tag.
pub const FORMAT: &str = "vtt-plan/1";

/// `robot`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanRobot {
    /// The `[robot] topology` name, when the graph gave one (the members say the same).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub topology: Option<String>,
    /// Members as node pairs.
    pub members: Vec<[usize; 2]>,
    /// kg.
    pub node_mass: f64,
    /// kg.
    pub member_mass: f64,
    /// Fraction along the member.
    pub member_com_fraction: f64,
    /// m.
    pub l_nom: f64,
    /// m.
    #[serde(default = "default_diameter")]
    pub member_diameter: f64,
    /// m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity: f64,
}

fn default_diameter() -> f64 {
    RobotConfig::default().member_diameter
}

fn default_gravity() -> f64 {
    RobotConfig::default().gravity
}

impl PlanRobot {
    /// The `[robot]` section this describes.
    pub fn config(&self) -> RobotConfig {
        RobotConfig {
            l_nom: self.l_nom,
            node_mass: self.node_mass,
            member_mass: self.member_mass,
            member_com_fraction: self.member_com_fraction,
            member_diameter: self.member_diameter,
            gravity: self.gravity,
            topology: None,
            node_count: self.members.iter().flatten().max().map_or(0, |m| m + 1),
            members: self.members.clone(),
        }
    }
}

/// One polygon of `sequence`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanPolygon {
    /// Feet [x, y, z], metres.
    pub feet: Vec<[f64; 3]>,
    /// Node on each foot.
    pub ground_nodes: Vec<usize>,
    /// Nominal pose.
    pub pose: Vec<[f64; 3]>,
}

/// One frame of `trajectory.frames`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanFrame {
    /// Seconds from the start.
    pub t: f64,
    /// Step index.
    pub step: usize,
    /// `moving`, `landing`, `transient` or `returning`.
    pub phase: String,
    /// Ground nodes.
    pub ground_nodes: Vec<usize>,
    /// Node positions, metres.
    pub nodes: Vec<[f64; 3]>,
    /// Member lengths, metres.
    pub lengths: Vec<f64>,
    /// Member axial forces, newtons, tension positive.
    pub member_forces: Vec<f64>,
}

/// `trajectory`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanTrajectory {
    /// Seconds between frames.
    pub dt: f64,
    /// The frames.
    pub frames: Vec<PlanFrame>,
}

/// `stats`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanStats {
    /// Planner seconds (PRT time in the paper's Table II).
    pub prt_s: f64,
    /// Trajectory seconds (MPT time in Table II).
    pub mpt_s: f64,
    /// Polygons in the planner's tree.
    pub tree_size: usize,
    /// Rolling steps (sequence length - 1).
    pub steps: usize,
    /// Trajectory frames.
    pub frames: usize,
    /// Revisions (eq. 10) performed.
    pub revisions: usize,
    /// Statics questions asked by MPT for the trajectory (not the primitives' check on flat
    /// ground, which its log reports).
    pub statics_calls: u64,
    /// Messages MPT sent to the statics server (a batch is one; 0 in process), those of the
    /// primitives' check on flat ground included (the server's count is the clients' sum).
    #[serde(default)]
    pub statics_round_trips: u64,
    /// New sequences the planner sent after MPT refused a step (`refusals` lists them) or
    /// after a terrain change (`online_replans` of them).
    #[serde(default)]
    pub replans: usize,
    /// Of `replans`, the sequences sent after a terrain change (absent: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub online_replans: usize,
    /// The terrain versions the trajectory's frames were made against, in order (absent: the
    /// first map only, version 1).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub terrain_versions: Vec<u32>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// One entry of `refusals`: a step MPT could not make, in the sequence version it refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanRefusal {
    /// The refused sequence's version (the first is 1).
    pub sequence_version: u32,
    /// The step: index in that sequence of the polygon rolled from.
    pub step: usize,
    /// Tree ids of the polygons rolled from and onto.
    pub polygons: [u32; 2],
    /// Their feet [x, y, z], metres.
    pub feet: [Vec<[f64; 3]>; 2],
    /// The frame of the step (from its first) still violating after the revisions.
    pub frame: usize,
    /// The constraint kinds still violated, worst first.
    pub kinds: Vec<PlanViolation>,
    /// Revisions spent on the step.
    pub revisions: usize,
    /// Seconds since MPT started transforming.
    pub t_s: f64,
}

/// A constraint kind and its worst margin (negative: violated; metres, radians, newtons or a
/// ratio, as the kind's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanViolation {
    /// `length_min`, `stability`, ... (`no_shared_edge` when the polygons share no edge,
    /// `unrollable` when their roll has no primitive).
    pub kind: String,
    /// Worst margin.
    pub margin: f64,
}

/// What made a plan: the code and the terrain, enough to make it again with the out dir's
/// `graph.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanSource {
    /// The vtt version (of the MPT plugin that wrote the plan).
    pub vtt_version: String,
    /// The git revision that plugin was built from, when it was built from a checkout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub git_revision: Option<String>,
    /// The terrain.
    pub terrain: TerrainSource,
}

/// Where the terrain came from: a generator and its seed, or a file and its SHA-256.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct TerrainSource {
    /// The generator (`[terrain] generator`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generator: Option<String>,
    /// Its seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The terrain file, as the graph names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// SHA-256 of the file's bytes, lowercase hex.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sha256: Option<String>,
}

impl PlanSource {
    /// The source of a plan made by this build on terrain `cfg` (a file relative to
    /// `graph_dir`; a file that cannot be read is an error).
    pub fn of(cfg: &TerrainConfig, graph_dir: &Path) -> Result<Self, String> {
        let terrain = match &cfg.file {
            Some(f) => TerrainSource {
                generator: None,
                seed: None,
                file: Some(f.clone()),
                sha256: Some(file_sha256(&graph_dir.join(f))?),
            },
            None => TerrainSource {
                generator: cfg.generator.clone(),
                seed: Some(cfg.seed),
                file: None,
                sha256: None,
            },
        };
        Ok(Self {
            vtt_version: env!("CARGO_PKG_VERSION").into(),
            git_revision: option_env!("VTT_GIT_REVISION").map(str::to_string),
            terrain,
        })
    }
}

/// SHA-256 of the bytes of `path`, lowercase hex.
pub fn file_sha256(path: &Path) -> Result<String, String> {
    use sha2::{Digest, Sha256};
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// The JSON Schema (draft 2020-12) of `plan.json`, derived from [`PlanFile`]; shipped as
/// `docs/plan.schema.json` (`cargo run -p vtt-mpt --example plan_schema` writes it out).
pub fn plan_schema() -> String {
    let schema = schemars::schema_for!(PlanFile);
    serde_json::to_string_pretty(&schema).expect("a schema is JSON") + "\n"
}

/// The whole `plan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlanFile {
    /// The format tag, "vtt-plan/1" ([`FORMAT`]).
    #[schemars(extend("const" = "vtt-plan/1"))]
    pub format: String,
    /// The robot.
    pub robot: PlanRobot,
    /// The limits the plan was made and is verified with.
    pub constraints: ConstraintsConfig,
    /// [x, y], metres.
    pub start: [f64; 2],
    /// [x, y], metres.
    pub goal: [f64; 2],
    /// The support polygon sequence S.
    pub sequence: Vec<PlanPolygon>,
    /// The node trajectory.
    pub trajectory: PlanTrajectory,
    /// Times and counts.
    pub stats: PlanStats,
    /// The steps MPT refused, in order (each answered by a new sequence; `sequence` is the
    /// last).
    #[serde(default)]
    pub refusals: Vec<PlanRefusal>,
    /// What made the plan (absent from in-process plans and from plans written before it
    /// was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<PlanSource>,
}

impl PlanFile {
    /// The plan of sequence `seq` and its trajectory `result` from `start` to `goal`
    /// ([x, y] metres); `timing` is (planner seconds, MPT seconds, tree size).
    pub fn assemble(
        robot: &Robot,
        cons: &ConstraintsConfig,
        (start, goal): ([f64; 2], [f64; 2]),
        seq: &[Polygon],
        result: &MptResult,
        (prt_s, mpt_s, tree_size): (f64, f64, usize),
    ) -> Self {
        let frames = result.frames.iter().map(|f| PlanFrame {
            t: f.t,
            step: f.step,
            phase: f.phase.name().into(),
            ground_nodes: f.ground.clone(),
            nodes: f.nodes.iter().map(|q| q.to_array()).collect(),
            lengths: f.lengths.clone(),
            member_forces: f.member_forces.clone(),
        });
        let sequence = seq.iter().map(|p| PlanPolygon {
            feet: p.feet.iter().map(|f| f.to_array()).collect(),
            ground_nodes: p.nodes.to_vec(),
            pose: p.pose.iter().map(|q| q.to_array()).collect(),
        });
        Self {
            format: FORMAT.into(),
            robot: Self::robot_of(robot),
            constraints: cons.clone(),
            start,
            goal,
            sequence: sequence.collect(),
            trajectory: PlanTrajectory {
                dt: result.dt,
                frames: frames.collect(),
            },
            stats: PlanStats {
                prt_s,
                mpt_s,
                tree_size,
                steps: seq.len().saturating_sub(1),
                frames: result.frames.len(),
                revisions: result.revisions,
                statics_calls: result.statics_calls,
                statics_round_trips: 0,
                replans: 0,
                online_replans: 0,
                terrain_versions: Vec::new(),
            },
            refusals: Vec::new(),
            source: None,
        }
    }

    /// The robot section of a plan for `robot`.
    pub fn robot_of(robot: &Robot) -> PlanRobot {
        let c = &robot.config;
        PlanRobot {
            topology: robot.config.topology.clone(),
            members: robot.topology.members.clone(),
            node_mass: c.node_mass,
            member_mass: c.member_mass,
            member_com_fraction: c.member_com_fraction,
            l_nom: c.l_nom,
            member_diameter: c.member_diameter,
            gravity: c.gravity,
        }
    }

    /// Where `self` and `other` first differ in anything but `stats` (timings and counts),
    /// described in a line; `None` when they are the same plan, bit for bit.
    pub fn first_difference(&self, other: &Self) -> Option<String> {
        fn head(p: &PlanFile) -> (&str, &PlanRobot, &ConstraintsConfig, [f64; 2], [f64; 2]) {
            (&p.format, &p.robot, &p.constraints, p.start, p.goal)
        }
        if head(self) != head(other) {
            return Some("robot, limits, start or goal differ".into());
        }
        if self.sequence.len() != other.sequence.len() {
            let (a, b) = (self.sequence.len(), other.sequence.len());
            return Some(format!("sequences of {a} and {b} polygons"));
        }
        if let Some(i) = (0..self.sequence.len()).find(|&i| self.sequence[i] != other.sequence[i]) {
            return Some(format!("polygon S_{i} differs"));
        }
        let (a, b) = (&self.trajectory, &other.trajectory);
        if a.frames.len() != b.frames.len() || a.dt != b.dt {
            let (na, nb) = (a.frames.len(), b.frames.len());
            return Some(format!("trajectories of {na} and {nb} frames"));
        }
        (0..a.frames.len())
            .find(|&k| a.frames[k] != b.frames[k])
            .map(|k| format!("frame {k} differs"))
    }

    /// Reads and parses a plan file.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let plan: Self =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if plan.format != FORMAT {
            return Err(format!(
                "{}: format {:?}, expected {FORMAT:?}",
                path.display(),
                plan.format
            ));
        }
        Ok(plan)
    }

    /// Writes `plan.json` and `lengths.csv` into `dir`, each atomically.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let json = serde_json::to_vec_pretty(self).map_err(std::io::Error::other)?;
        write_atomic(&dir.join("plan.json"), &json)?;
        let mut csv = Vec::new();
        let members = self.robot.members.len();
        write!(csv, "t")?;
        for m in 1..=members {
            write!(csv, ",L{m}")?;
        }
        writeln!(csv)?;
        for f in &self.trajectory.frames {
            write!(csv, "{}", f.t)?;
            for l in &f.lengths {
                write!(csv, ",{l}")?;
            }
            writeln!(csv)?;
        }
        write_atomic(&dir.join("lengths.csv"), &csv)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_file_hash_is_sha256() {
        let dir = std::env::temp_dir().join(format!("vtt-sha-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("abc");
        std::fs::write(&f, b"abc").unwrap();
        // FIPS 180-2, appendix B.1.
        assert_eq!(
            super::file_sha256(&f).unwrap(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert!(super::file_sha256(&dir.join("missing")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_shipped_schema_is_the_one_the_types_give() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/plan.schema.json");
        let shipped = std::fs::read_to_string(path).unwrap_or_default();
        assert!(
            shipped == super::plan_schema(),
            "{path} is not the schema of PlanFile: run \
             `cargo run -p vtt-mpt --example plan_schema > docs/plan.schema.json`"
        );
    }
}
