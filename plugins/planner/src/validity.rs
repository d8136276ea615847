//! ConsViolation: is a pose on its ground nodes within every constraint of the robot model,
//! statics included?

use glam::DVec3;
use vtt_ground::TerrainQuery;
use vtt_robot::constraints::{force_margins, geometric_margins, ForceState, Margin};
use vtt_robot::{ConstraintsConfig, Robot};

/// Default of [`Validity::friction_limit`] (the planners' `friction_limit` param).
pub const DEFAULT_FRICTION_LIMIT: f64 = 0.9;

/// Everything a validity check needs.
pub struct Validity<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Table I limits and margins.
    pub cons: &'a ConstraintsConfig,
    /// The terrain.
    pub terrain: &'a TerrainQuery,
    /// Largest friction ratio ||f|| / (mu N) a planned pose may use (1 = the friction cone
    /// itself). Only a polygon's nominal pose is checked, not the rolling step into it, whose
    /// centre of mass travels across the polygon and loads each foot differently: a pose at
    /// the cone's edge (a foot on a flank steeper than atan(mu)) leaves that step no room,
    /// so planning keeps some friction in reserve.
    pub friction_limit: f64,
}

impl Validity<'_> {
    /// The geometric half of ConsViolation, checked first: the unit terrain normals under the
    /// ground nodes when every geometric constraint holds (statics is still to be asked),
    /// else the violated ones (a ground node off the terrain among them).
    pub fn geometry(&self, pose: &[DVec3], ground: &[usize]) -> Result<Vec<DVec3>, Vec<Margin>> {
        let geo: Vec<Margin> =
            geometric_margins(self.robot, self.cons, pose, ground, Some(self.terrain))
                .into_iter()
                .filter(Margin::violated)
                .collect();
        if !geo.is_empty() {
            return Err(geo);
        }
        self.terrain.normals_under(pose, ground).ok_or_else(|| {
            vec![Margin {
                kind: vtt_robot::constraints::Kind::GroundContact,
                index: 0,
                value: -1.0,
                grad: nalgebra::DVector::zeros(3 * self.robot.n()),
            }]
        })
    }

    /// The statics half of ConsViolation, for a pose whose geometry holds: the violated force
    /// margins of `state`, and a friction ratio over [`Self::friction_limit`].
    pub fn force_violations(&self, state: &ForceState) -> Vec<Margin> {
        let mut forces: Vec<Margin> = force_margins(self.cons, self.robot.n(), state)
            .into_iter()
            .filter(Margin::violated)
            .collect();
        if forces.is_empty() && state.max_friction_ratio > self.friction_limit {
            forces.push(Margin {
                kind: vtt_robot::constraints::Kind::Friction,
                index: 0,
                value: self.friction_limit - state.max_friction_ratio,
                grad: nalgebra::DVector::zeros(3 * self.robot.n()),
            });
        }
        forces
    }
}
