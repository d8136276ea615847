//! Support polygon planners for the truss robot.
//!
//! - [`polygon`]: Polygons (three feet, their nodes, a nominal pose), FootGen (the foot reached
//!   by rolling over an edge) and FindPose (paper Sec. III-C); [`fit`] FindPose's second stage
//!   on curved ground.
//! - [`expand`]: what both searches share: candidates at several reaches and their variants;
//!   [`stand`]: the start polygon and the goal test as searches.
//! - [`validity`]: ConsViolation, every constraint of the robot model plus statics.
//! - [`prt`]: the Polygon-based Random Tree search (paper Algorithm 1); [`lookahead`] its
//!   statics asked ahead of need.
//! - [`astar`]: a deterministic best-first search over the same successors, as a baseline.
//! - [`refusals`]: the steps MPT refused, and the routes a replanning search may send.
//! - [`shortcut`]: a found route made again along its own footholds in fewer rolls.
//! - [`registry`]: the [`Planner`] trait and [`PLANNERS`], the one table of planners.
//! - [`plugin`]: the process body every planner binary runs.

pub mod astar;
pub mod expand;
pub mod fit;
pub mod lookahead;
pub mod paper;
pub mod plugin;
pub mod polygon;
pub mod prt;
pub mod refusals;
pub mod registry;
pub mod session;
pub mod shortcut;
pub mod stand;
pub mod validity;

pub use polygon::Polygon;
pub use registry::{Planner, PLANNERS};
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
    /// No polygon around the start stands (the best try in the message).
    #[error("the start pose cannot stand: {0}")]
    StartInfeasible(String),
    /// No polygon around the goal stands (the best try in the message).
    #[error("no pose containing the goal can stand: {0}")]
    GoalInfeasible(String),
    /// Every successor of every polygon in the tree was tried and none contains the goal.
    #[error("exhausted: every polygon reachable from {from} was tried ({tree} polygons, nearest {nearest_m:.2} m from the goal; {iterations} iterations, {seconds:.2} s)")]
    Exhausted {
        /// Where the robot starts from: "the start", or after a refused step "where the robot
        /// stands".
        from: &'static str,
        /// Iterations run.
        iterations: u64,
        /// Seconds spent.
        seconds: f64,
        /// Polygons in the tree.
        tree: usize,
        /// Distance from the goal to the nearest polygon centroid, metres.
        nearest_m: f64,
    },
    /// The budget (iterations or seconds) ran out before a polygon contained the goal.
    #[error("budget spent: no polygon reached the goal within the budget ({iterations} iterations, {seconds:.2} s, tree of {tree} polygons; nearest polygon {nearest_m:.2} m from the goal)")]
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
    /// The planner's params are unusable (the message names the param).
    #[error("{0}")]
    Params(String),
    /// A refusal names no step of the planner's tree.
    #[error("{0}")]
    Refusal(String),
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

impl PlanError {
    /// The end of a search that did not reach `goal`: [`PlanError::Exhausted`] when every
    /// successor was tried (from `from`: "the start", "where the robot stands"), else
    /// [`PlanError::Budget`].
    pub fn unreached(
        (exhausted, from): (bool, &'static str),
        tree: &[Polygon],
        goal: glam::DVec2,
        iterations: u64,
        seconds: f64,
    ) -> Self {
        let nearest_m = tree
            .iter()
            .map(|p| p.centroid().truncate().distance(goal))
            .fold(f64::INFINITY, f64::min);
        let tree = tree.len();
        if exhausted {
            PlanError::Exhausted {
                from,
                iterations,
                seconds,
                tree,
                nearest_m,
            }
        } else {
            PlanError::Budget {
                iterations,
                seconds,
                tree,
                nearest_m,
            }
        }
    }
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
