//! Planning messages: requests, support polygons, poses and trajectory frames.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::{MAX_MEMBERS, MAX_NODES};

/// A planning problem: roll from `start` to `goal` (ground-plane points, world frame, metres).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::PlanRequest")]
pub struct PlanRequest {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Start point [x, y] in metres; the robot starts in its nominal pose around it.
    pub start: [f64; 2],
    /// Goal point [x, y] in metres; planning ends when a support polygon contains it.
    pub goal: [f64; 2],
    /// Seed of every random choice of the planner (same seed, same plan).
    pub seed: u64,
}

/// Positions of the robot's nodes, world frame, metres, z up. Node `i` is `nodes[i]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::Pose")]
pub struct Pose {
    /// Node positions [x, y, z] in metres.
    pub nodes: [[f64; 3]; MAX_NODES],
}

/// One support polygon of the PRT tree (paper eq. 7) with its nominal pose.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::SupportPolygon")]
pub struct SupportPolygon {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Id of this polygon in its tree (0 for the start polygon).
    pub id: u32,
    /// Id of the parent polygon, [`crate::NO_ID`] for the start polygon.
    pub parent_id: u32,
    /// 1 when this polygon belongs to the final sequence S, 0 for a tree polygon.
    pub in_sequence: u32,
    /// Position of this polygon in S (0-based) when `in_sequence` is 1, else 0.
    pub sequence_index: u32,
    /// Number of polygons in S when `in_sequence` is 1, else 0.
    pub sequence_len: u32,
    /// The three feet [x, y, z] in metres, on the terrain.
    pub feet: [[f64; 3]; 3],
    /// Robot node standing on each foot (indices into the pose).
    pub node_ids: [u32; 3],
    /// Polygons in the planner's tree when S was extracted (sequence polygons), else 0.
    pub tree_size: u32,
    /// Seconds the planner spent on the search (sequence polygons), else 0.
    pub planner_s: f64,
    /// Nominal pose standing on this polygon (paper FindPose).
    pub pose: Pose,
    /// Version of the sequence this polygon belongs to (sequence polygons): 1 for the first
    /// sequence, one more for each sequence sent after a [`StepRefusal`]; 0 for tree polygons.
    pub sequence_version: u32,
    /// 1 when the planner answers a [`StepRefusal`] of this sequence with a new version; 0
    /// when it does not (a refused step then ends the launch).
    pub replans: u32,
    /// Version of the terrain mesh ([`crate::TerrainMeshHeader::mesh_id`]) this sequence was
    /// checked against (sequence polygons): 1 for the first map, else the newest version the
    /// planner had; 0 for tree polygons.
    pub terrain_version: u32,
    /// 1 when this version was sent after a terrain change: it replaces the steps from
    /// polygon `stance_index` on (MPT keeps the frames before it and transforms the rest on
    /// the new terrain). 0 for the first version and for one that answers a [`StepRefusal`].
    pub online: u32,
    /// With `online`, the index in S of the polygon the robot stands on when this version
    /// takes over; else 0.
    pub stance_index: u32,
    /// Reserved, zero.
    pub reserved: u32,
}

/// Most constraint kinds a [`StepRefusal`] names.
pub const REFUSAL_KINDS: usize = 8;

/// MPT's word to the planner that one rolling step of a sequence cannot be made: the revision
/// of eq. (10) could not bring a frame of the step inside the constraints. Sent on the
/// `refusal` topic; a planner that replans answers with a new sequence version whose first
/// `step + 1` polygons are those of the refused version (the steps MPT accepted).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::StepRefusal")]
pub struct StepRefusal {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Number of this refusal, from 1, in the order MPT sent them.
    pub seq: u32,
    /// Version of the refused sequence ([`SupportPolygon::sequence_version`]).
    pub sequence_version: u32,
    /// The refused step: index in S of the polygon rolled from (the step to S_step+1).
    pub step: u32,
    /// Tree id of the polygon rolled from (S_step).
    pub from_id: u32,
    /// Tree id of the polygon rolled onto (S_step+1).
    pub to_id: u32,
    /// Feet of S_step [x, y, z], metres, as the planner sent them.
    pub from_feet: [[f64; 3]; 3],
    /// Feet of S_step+1 [x, y, z], metres, as the planner sent them.
    pub to_feet: [[f64; 3]; 3],
    /// The frame of the step (index from the step's first frame) still violating after the
    /// revisions.
    pub frame: u32,
    /// Number of entries used in `kinds` and `margins`.
    pub kind_count: u32,
    /// Codes of the constraint kinds still violated, worst first (`vtt schemas` lists them:
    /// 0 length_min, 1 length_max, 2 angle_min, 3 angle_max, 4 manipulability,
    /// 5 member_collision, 6 node_clearance, 7 ground_contact, 8 member_clearance,
    /// 9 stability, 10 member_tension, 11 member_compression, 12 friction,
    /// 13 statics_infeasible, 14 no shared edge).
    pub kinds: [u32; REFUSAL_KINDS],
    /// Worst margin of each kind in `kinds` (negative: violated), in its kind's unit (metres,
    /// radians, newtons or a ratio).
    pub margins: [f64; REFUSAL_KINDS],
    /// Revisions MPT spent on the step.
    pub revisions: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Seconds since MPT started transforming.
    pub t: f64,
}

impl StepRefusal {
    /// The names of the kinds still violated, worst first ("unknown" for a code out of range).
    pub fn kind_names(&self) -> Vec<&'static str> {
        let used = (self.kind_count as usize).min(REFUSAL_KINDS);
        (self.kinds[..used].iter())
            .map(|&k| {
                REFUSAL_KIND_NAMES
                    .get(k as usize)
                    .copied()
                    .unwrap_or("unknown")
            })
            .collect()
    }

    /// "step k: from -> to, kind by amount, ...": the step, the polygons' ids and how far each
    /// kind is violated.
    pub fn describe(&self) -> String {
        let kinds: Vec<String> = (self.kind_names().iter().zip(&self.margins))
            .map(|(name, m)| format!("{name} by {:.3}", -m))
            .collect();
        let (from, to) = (self.from_id, self.to_id);
        format!("step {}: {from} -> {to}, {}", self.step, kinds.join(", "))
    }
}

/// Refusals named by [`describe_refusals`] (the rest counted).
pub const REFUSALS_LISTED: usize = 8;

/// "MPT refused N steps (step k: a -> b, kind by amount; ...)", the first
/// [`REFUSALS_LISTED`] described ([`StepRefusal::describe`]).
pub fn describe_refusals(refusals: &[StepRefusal]) -> String {
    let listed = refusals.iter().take(REFUSALS_LISTED);
    let mut list: Vec<String> = listed.map(StepRefusal::describe).collect();
    if refusals.len() > REFUSALS_LISTED {
        list.push(format!("{} more", refusals.len() - REFUSALS_LISTED));
    }
    format!("MPT refused {} steps ({})", refusals.len(), list.join("; "))
}

/// The names of [`StepRefusal::kinds`] codes, by code.
pub const REFUSAL_KIND_NAMES: [&str; 16] = [
    "length_min",
    "length_max",
    "angle_min",
    "angle_max",
    "manipulability",
    "member_collision",
    "node_clearance",
    "ground_contact",
    "member_clearance",
    "stability",
    "member_tension",
    "member_compression",
    "friction",
    "statics_infeasible",
    "no_shared_edge",
    "unrollable",
];

/// Phase of the one-step rolling motion primitive (paper Sec. III-A).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Centre of mass moves toward the shared edge.
    Moving = 0,
    /// The front node is brought down to its landing point.
    Landing = 1,
    /// Four ground nodes; the centre of mass moves into the next polygon.
    Transient = 2,
    /// Back to the nominal pose on the new polygon.
    Returning = 3,
}

impl SupportPolygon {
    /// Why this message cannot be used for a robot of `nodes` nodes (another schema version,
    /// a node id out of range, a non-finite coordinate), or `None`. Sequence fields are the
    /// reader's to check.
    pub fn problem(&self, nodes: usize) -> Option<String> {
        if self.schema_version != crate::SCHEMA_VERSION {
            return Some(format!(
                "schema version {} (expected {})",
                self.schema_version,
                crate::SCHEMA_VERSION
            ));
        }
        if self.node_ids.iter().any(|&i| i as usize >= nodes) {
            return Some(format!(
                "polygon {} has node ids {:?} out of range",
                self.id, self.node_ids
            ));
        }
        let finite = self
            .feet
            .iter()
            .chain(self.pose.nodes.iter())
            .flatten()
            .all(|v| v.is_finite());
        if !finite {
            return Some(format!("polygon {} has non-finite coordinates", self.id));
        }
        None
    }
}

impl Phase {
    /// Decodes the wire value; `None` for an unknown code.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Moving),
            1 => Some(Self::Landing),
            2 => Some(Self::Transient),
            3 => Some(Self::Returning),
            _ => None,
        }
    }

    /// Lower-case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Moving => "moving",
            Self::Landing => "landing",
            Self::Transient => "transient",
            Self::Returning => "returning",
        }
    }
}

/// One frame of the node trajectory.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::TrajectoryFrame")]
pub struct TrajectoryFrame {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Index of the rolling step (pair S_i, S_i+1) this frame belongs to.
    pub step: u32,
    /// [`Phase`] code.
    pub phase: u32,
    /// Bit i set when node i is a ground node in this frame.
    pub ground_mask: u32,
    /// Time since the start of the trajectory, seconds.
    pub t: f64,
    /// Node positions.
    pub pose: Pose,
    /// Member lengths in metres, in the robot's member order.
    pub lengths: [f64; MAX_MEMBERS],
    /// Member axial forces in newtons, tension positive.
    pub member_forces: [f64; MAX_MEMBERS],
    /// 1 on the last frame of the trajectory, else 0.
    pub last: u32,
    /// Version of the sequence whose step this frame belongs to
    /// ([`SupportPolygon::sequence_version`]).
    pub sequence_version: u32,
    /// Largest friction ratio ||f|| / (mu N) over the contacts (1 is the edge of the cone);
    /// NaN when statics was not solved for this frame.
    pub max_friction_ratio: f64,
    /// Version of the terrain mesh this frame was checked against
    /// ([`crate::TerrainMeshHeader::mesh_id`]).
    pub terrain_version: u32,
    /// Reserved, zero.
    pub reserved: u32,
}
