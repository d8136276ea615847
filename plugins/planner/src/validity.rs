//! ConsViolation: is a pose on its ground nodes within every constraint of the robot model,
//! statics included?

use glam::DVec3;
use vtt_robot::constraints::{force_margins, geometric_margins, Margin, StaticsOracle};
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_terrain::TerrainQuery;

use crate::PlanError;

/// Everything a validity check needs.
pub struct Validity<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Table I limits and margins.
    pub cons: &'a ConstraintsConfig,
    /// The terrain.
    pub terrain: &'a TerrainQuery,
}

impl Validity<'_> {
    /// The violated constraints of `pose` standing on `ground` (empty when it is valid), and
    /// whether statics was asked: geometry is checked first, statics only for a geometrically
    /// valid pose.
    pub fn violations(
        &self,
        pose: &[DVec3],
        ground: &[usize],
        statics: &mut dyn StaticsOracle,
    ) -> Result<(Vec<Margin>, bool), PlanError> {
        let geo: Vec<Margin> =
            geometric_margins(self.robot, self.cons, pose, ground, Some(self.terrain))
                .into_iter()
                .filter(Margin::violated)
                .collect();
        if !geo.is_empty() {
            return Ok((geo, false));
        }
        let Some(normals) = self.terrain.normals_under(pose, ground) else {
            let off = Margin {
                kind: vtt_robot::constraints::Kind::GroundContact,
                index: 0,
                value: -1.0,
                grad: nalgebra::DVector::zeros(3 * self.robot.n()),
            };
            return Ok((vec![off], false));
        };
        let state = statics
            .forces(pose, ground, &normals)
            .map_err(PlanError::Statics)?;
        let forces = force_margins(self.cons, self.robot.n(), &state)
            .into_iter()
            .filter(Margin::violated)
            .collect();
        Ok((forces, true))
    }
}

/// "kind #index by value" for each violation, worst first.
pub fn describe(violations: &[Margin]) -> String {
    let mut v: Vec<&Margin> = violations.iter().collect();
    v.sort_by(|a, b| {
        a.value
            .partial_cmp(&b.value)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    v.iter()
        .take(5)
        .map(|m| format!("{} #{} by {:.3}", m.kind.name(), m.index, -m.value))
        .collect::<Vec<_>>()
        .join(", ")
}
