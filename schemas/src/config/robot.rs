//! The graph's `[robot]`, `[constraints]` and `[plan]` sections, with the paper's defaults.

use serde::{Deserialize, Serialize};

/// `[robot]`: the truss. Metres and kilograms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Nominal member length L_nom, metres (the paper leaves it open; 2.0 m is the middle of
    /// the 1.1-3.25 m actuator range, rounded).
    pub l_nom: f64,
    /// Mass of one node, kg.
    pub node_mass: f64,
    /// Mass of one member, kg.
    pub member_mass: f64,
    /// Position of a member's centre of mass along it, as a fraction from its first node.
    pub member_com_fraction: f64,
    /// Member diameter, metres (collision distance between members that share no node).
    pub member_diameter: f64,
    /// Gravity, m/s^2.
    pub gravity: f64,
    /// A named topology: one of the eight convex deltahedra
    /// ([`super::topology::NAMED`]); replaces `node_count` and `members`. Absent: those two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub topology: Option<String>,
    /// Number of nodes of the truss.
    pub node_count: usize,
    /// Members as node index pairs; empty means the octahedron (every pair of the six nodes
    /// except the opposite pairs (0,3), (1,4), (2,5)).
    pub members: Vec<[usize; 2]>,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            l_nom: 2.0,
            node_mass: 1.0,
            member_mass: 2.0,
            member_com_fraction: 0.5,
            member_diameter: 0.1,
            gravity: 9.81,
            topology: None,
            node_count: 6,
            members: Vec::new(),
        }
    }
}

impl RobotConfig {
    /// Height of a nominal support triangle, h = sqrt(3)/2 L_nom, metres.
    pub fn support_height(&self) -> f64 {
        3f64.sqrt() / 2.0 * self.l_nom
    }

    /// Checks the section; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        positive("l_nom", self.l_nom)?;
        non_negative("node_mass", self.node_mass)?;
        non_negative("member_mass", self.member_mass)?;
        non_negative("member_diameter", self.member_diameter)?;
        positive("gravity", self.gravity)?;
        if !(0.0..=1.0).contains(&self.member_com_fraction) {
            return Err("`member_com_fraction` must be in [0, 1]".into());
        }
        super::Topology::from_config(self).map(|_| ())
    }
}

/// `[constraints]`: paper Table I and the margins the paper leaves open.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintsConfig {
    /// Shortest member, metres.
    pub l_min: f64,
    /// Longest member, metres.
    pub l_max: f64,
    /// Smallest angle between two members meeting at a node, degrees.
    pub theta_min_deg: f64,
    /// Largest angle between two members meeting at a node, degrees.
    pub theta_max_deg: f64,
    /// Lower limit of the manipulability measure (dimensionless).
    pub kappa_min: f64,
    /// Largest compressive member force, newtons.
    pub f_comp: f64,
    /// Largest tensile member force, newtons.
    pub f_tens: f64,
    /// Static friction coefficient of the terrain.
    pub mu: f64,
    /// Least distance from the centre of mass's ground projection to a support polygon edge,
    /// metres.
    pub stability_margin: f64,
    /// Largest distance of a ground node from the terrain surface, metres.
    pub contact_tolerance: f64,
    /// Largest distance any node may move between two trajectory frames, metres (the bound
    /// `vtt verify` applies).
    pub max_frame_step: f64,
}

impl Default for ConstraintsConfig {
    fn default() -> Self {
        Self {
            l_min: 1.1,
            l_max: 3.25,
            theta_min_deg: 25.0,
            theta_max_deg: 155.0,
            kappa_min: 0.2,
            f_comp: 200.0,
            f_tens: 100.0,
            mu: 0.5,
            stability_margin: 0.1,
            contact_tolerance: 0.005,
            max_frame_step: 0.1,
        }
    }
}

impl ConstraintsConfig {
    /// Checks the section; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        positive("l_min", self.l_min)?;
        // NaN compares as nothing, so it fails too.
        if self.l_max.partial_cmp(&self.l_min) != Some(std::cmp::Ordering::Greater) {
            return Err("`l_max` must exceed `l_min`".into());
        }
        if !(0.0 < self.theta_min_deg
            && self.theta_min_deg < self.theta_max_deg
            && self.theta_max_deg < 180.0)
        {
            return Err("need 0 < `theta_min_deg` < `theta_max_deg` < 180".into());
        }
        non_negative("kappa_min", self.kappa_min)?;
        positive("f_comp", self.f_comp)?;
        positive("f_tens", self.f_tens)?;
        positive("mu", self.mu)?;
        non_negative("stability_margin", self.stability_margin)?;
        positive("contact_tolerance", self.contact_tolerance)?;
        positive("max_frame_step", self.max_frame_step)?;
        Ok(())
    }
}

/// `[plan]`: the problem. Ground-plane points, world frame, metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanConfig {
    /// Start [x, y]: the robot starts in its nominal pose around it.
    pub start: [f64; 2],
    /// Goal [x, y].
    pub goal: [f64; 2],
    /// Seed of the planner's random choices.
    pub seed: u64,
}

impl Default for PlanConfig {
    fn default() -> Self {
        Self {
            start: [3.0, 10.0],
            goal: [27.0, 10.0],
            seed: 1,
        }
    }
}

impl PlanConfig {
    /// Checks the section; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if self.start.iter().chain(&self.goal).any(|v| !v.is_finite()) {
            return Err("`start` and `goal` must be finite".into());
        }
        Ok(())
    }
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("`{name}` must be a positive number, got {v}"))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("`{name}` must be >= 0, got {v}"))
    }
}
