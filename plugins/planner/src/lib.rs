//! Support polygon planners for the truss robot.
//!
//! - [`polygon`]: Polygons (three feet, their nodes, a nominal pose), FootGen (the foot reached
//!   by rolling over an edge) and FindPose (paper Sec. III-C).
//! - [`validity`]: ConsViolation, every constraint of the robot model plus statics.
//! - [`prt`]: the Polygon-based Random Tree search (paper Algorithm 1).
//! - [`astar`]: a deterministic best-first search over the same successors, as a baseline.
//! - [`plugin`]: the process body shared by `planner-prt` and `planner-astar`.

pub mod astar;
pub mod expand;
pub mod plugin;
pub mod polygon;
pub mod prt;
pub mod validity;

pub use polygon::Polygon;
pub use validity::{Validity, DEFAULT_FRICTION_LIMIT};

use thiserror::Error;

/// Why a planner produced no sequence.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum PlanError {
    /// The goal is not above the terrain.
    #[error("the goal {0:?} is outside the terrain")]
    GoalOutside([f64; 2]),
    /// The goal lies on ground excluded by terrain characterization.
    #[error("the goal {0:?} is on excluded (too steep) ground")]
    GoalExcluded([f64; 2]),
    /// The start is not above the terrain.
    #[error("the start {0:?} is outside the terrain")]
    StartOutside([f64; 2]),
    /// The nominal pose around the start violates constraints.
    #[error("the start pose cannot stand: {0}")]
    StartInfeasible(String),
    /// The budget ran out before a polygon contained the goal.
    #[error("no polygon reached the goal within the budget ({iterations} iterations, {seconds:.2} s, tree of {tree} polygons; nearest polygon {nearest_m:.2} m from the goal)")]
    Budget {
        /// Iterations run.
        iterations: u64,
        /// Seconds spent.
        seconds: f64,
        /// Polygons in the tree.
        tree: usize,
        /// Distance from the goal to the nearest polygon centroid, metres.
        nearest_m: f64,
    },
    /// Statics could not be asked (transport failure, refused request).
    #[error("{0}")]
    Statics(String),
    /// The node was asked to stop.
    #[error("stopped")]
    Stopped,
}

/// A planner's result: the tree and the sequence S from start to goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every polygon added, in order of addition (index = id).
    pub tree: Vec<Polygon>,
    /// Ids of the polygons of S, start first.
    pub sequence: Vec<u32>,
    /// Iterations run.
    pub iterations: u64,
    /// Statics questions asked.
    pub statics_calls: u64,
}

impl Plan {
    /// The polygons of S, start first.
    pub fn sequence_polygons(&self) -> Vec<&Polygon> {
        self.sequence
            .iter()
            .map(|&i| &self.tree[i as usize])
            .collect()
    }
}
