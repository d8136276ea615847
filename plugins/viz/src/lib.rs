//! `viz-rerun`: a graph node that only listens (terrain, PRT tree, sequence, trajectory) and
//! logs what it hears to Rerun, live.
//!
//! # Entity paths (a contract: blueprints and scripts rely on them)
//! | path | archetype | timeline | what |
//! |---|---|---|---|
//! | `terrain` | Mesh3D | static (with an executor: `plan_time`, one row per version) | the mesh; usable ground grey, excluded red, kept near base amber; a tiled map: a coarse overview (at most 250 000 samples) |
//! | `terrain/tiles/<key>` | Mesh3D | static | a tiled map: each tile the sequence stands on, at full resolution |
//! | `plan/start`, `plan/goal` | Points3D | static | on the terrain surface |
//! | `prt/tree/<id>` | LineStrips3D | `prt_iteration` (and `plan_time` 0) | each support polygon as it is added, blue |
//! | `prt/sequence` | LineStrips3D | `prt_iteration` (and `plan_time` 0) | the chosen polygons, green, one strip each |
//! | `robot/members` | LineStrips3D | `plan_time` | 12 strips coloured by axial force |
//! | `robot/nodes` | Points3D | `plan_time` | ground nodes larger and dark |
//! | `robot/com`, `robot/com_ground` | Points3D | `plan_time` | centre of mass and its projection |
//! | `robot/support` | LineStrips3D | `plan_time` | the support polygon (hull of ground nodes) |
//! | `executed/members`, `executed/nodes` | LineStrips3D, Points3D | `plan_time` (robot time) | with an executor: the robot as commanded, cyan |
//! | `executed/status` | TextLog | `plan_time` | its step, status, sequence and terrain versions |
//! | `terrain/versions` | TextLog | `plan_time` | each later terrain version as it came (logged at `terrain` at the same time) |
//! | `plots/member_force/<m>` | Scalars | `plan_time` | axial force, N, tension positive |
//! | `plots/member_length/<m>` | Scalars | `plan_time` | length, m |
//! | `plots/friction_ratio` | Scalars | `plan_time` | largest ||f||/(mu N), 1 = cone edge |
//! | `plots/stability_margin` | Scalars | `plan_time` | COM projection to support edge, m |
//!
//! `prt_iteration` is the polygon id (the order in which the planner added polygons);
//! `plan_time` is the trajectory time in seconds. Member colours: tension red, compression
//! blue, saturation = |force| / limit (f_tens or f_comp), grey at zero. Positions are the world
//! frame, metres, z up, handed to Rerun as f32.
//!
//! The Rerun SDK here is 0.36.3; a viewer must be the same version
//! (`pip install rerun-sdk==0.36.3`).

pub mod ground;
pub mod inspect;
pub mod layout;
pub mod plugin;
pub mod scene;
pub mod sink;
pub mod web;

/// The Rerun SDK this crate links, for code that drives a [`scene::Scene`] itself (the
/// in-memory recording tests): Rerun stays a dependency of this crate alone.
pub use rerun;

/// The Rerun version this crate links; viewers must match it.
pub const RERUN_VERSION: &str = "0.36.3";
