//! The executed robot: what the executor reports while it plays the trajectory.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::{Pose, MAX_MEMBERS};

/// [`RobotState::status`]: what the robot is doing.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotStatus {
    /// Executing step `step`.
    Rolling = 0,
    /// Standing on polygon `step` of S, waiting for the frames of its next step (not yet
    /// received whole, or not yet checked against the newest terrain version).
    Standing = 1,
    /// Standing on the goal polygon: the trajectory is executed.
    Arrived = 2,
    /// Stopped on a stable stance, for good (a stop request, or no way on).
    Stopped = 3,
}

impl RobotStatus {
    /// Decodes the wire value; `None` for an unknown code.
    pub fn from_u32(v: u32) -> Option<Self> {
        [Self::Rolling, Self::Standing, Self::Arrived, Self::Stopped]
            .into_iter()
            .find(|s| *s as u32 == v)
    }

    /// Lower-case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rolling => "rolling",
            Self::Standing => "standing",
            Self::Arrived => "arrived",
            Self::Stopped => "stopped",
        }
    }
}

/// The robot as the executor commands it, published on `state` at a fixed rate (and at
/// once when its status, step or known terrain version changes). A planner replans from
/// polygon `hold_index`: the executor promises not to leave it before it holds frames
/// checked against terrain version `terrain_version`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::RobotState")]
pub struct RobotState {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// [`RobotStatus`] code.
    pub status: u32,
    /// The step executing (rolling from S_step to S_step+1), or the next one (standing on
    /// S_step).
    pub step: u32,
    /// Index in S of the polygon the robot stands on when its current step ends: `step + 1`
    /// while rolling, `step` while standing.
    pub hold_index: u32,
    /// Sequence version of the frames executed ([`crate::TrajectoryFrame::sequence_version`]).
    pub sequence_version: u32,
    /// Newest terrain version the executor knows ([`crate::TerrainMeshHeader::mesh_id`]).
    pub terrain_version: u32,
    /// Frames executed so far.
    pub frame: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Robot time: the trajectory time ([`crate::TrajectoryFrame::t`]) of the pose, seconds.
    pub t: f64,
    /// Seconds since the executor started (wall clock).
    pub wall_s: f64,
    /// Commanded node positions, world frame, metres.
    pub pose: Pose,
    /// Commanded member lengths, metres, in the robot's member order.
    pub lengths: [f64; MAX_MEMBERS],
}
