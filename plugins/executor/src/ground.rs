//! What a new terrain version breaks of a frame the robot is to command: the constraints the
//! ground decides (a free node's height above it, a ground node's contact with it, a member's
//! clearance over it), judged on the new mesh with the same code as the planner's and MPT's.
//! The rest of a frame's constraints (lengths, angles, manipulability, member collisions) do
//! not change with the ground and were met when MPT made it.

use glam::DVec3;
use vtt_ground::TerrainQuery;
use vtt_robot::constraints::{describe, geometric_margins, Ground, Kind, Margin};
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_schemas::TrajectoryFrame;

/// A margin this far below zero is broken, metres (the margins MPT met are >= 0).
const BROKEN: f64 = 1e-6;

/// The robot and its limits, judging frames on one terrain version.
pub struct FrameCheck<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Its limits (contact tolerance, member diameter through the robot).
    pub cons: &'a ConstraintsConfig,
    /// The terrain version.
    pub ground: &'a TerrainQuery,
}

impl FrameCheck<'_> {
    /// What `f` breaks on this ground (the worst margins), `None` when it holds.
    pub fn fault(&self, f: &TrajectoryFrame) -> Option<String> {
        let n = self.robot.n();
        let p: Vec<DVec3> = f.pose.nodes[..n].iter().map(|&q| DVec3::from(q)).collect();
        let ground: Vec<usize> = (0..n).filter(|i| f.ground_mask & (1 << i) != 0).collect();
        let margins = geometric_margins(
            self.robot,
            self.cons,
            &p,
            &ground,
            Some(self.ground as &dyn Ground),
        );
        let broken: Vec<Margin> = (margins.into_iter())
            .filter(|m| on_ground(m.kind) && m.value < -BROKEN)
            .collect();
        (!broken.is_empty()).then(|| describe(&broken))
    }
}

/// True for the constraints the ground decides.
fn on_ground(kind: Kind) -> bool {
    matches!(
        kind,
        Kind::NodeClearance | Kind::GroundContact | Kind::MemberClearance
    )
}
