//! The planner interface and the one table of planners.
//!
//! A planner implements [`Planner`], in the spirit of OMPL's `Planner::solve(termination)`:
//! it names itself, declares its own params, and searches from a [`Problem`] with an
//! [`Expander`] (the successors, validity and statics every planner shares). [`PLANNERS`]
//! lists them; the binaries ([`crate::plugin::main`]), the bench's in-process path and the
//! conformance suite (`tests/tests/planner_conformance.rs`) all read it. Adding a planner is a
//! file implementing the trait, a line in [`PLANNERS`] and a binary that is a copy of
//! `src/bin/planner-prt.rs` (see `docs/write-a-planner.md`).

use glam::DVec2;
use vtt_node::{ParamDecl, Params};

use crate::expand::Expander;
use crate::{Plan, PlanError, Polygon};

/// What to plan: start and goal (x, y; metres, world frame) and the seed of any randomness
/// (the graph's `[plan] seed`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem {
    /// Start, metres.
    pub start: DVec2,
    /// Goal, metres.
    pub goal: DVec2,
    /// Seed.
    pub seed: u64,
}

/// What a search reports and when it must end early: `on_add` sees every polygon as it is
/// added to the tree (the start first); once `stop` returns true the search ends with
/// [`PlanError::Stopped`]. Poll `stop` once per iteration; it is cheap.
pub struct Hooks<'a> {
    /// Called with every polygon added.
    pub on_add: &'a mut dyn FnMut(&Polygon),
    /// True when the node was asked to stop.
    pub stop: &'a dyn Fn() -> bool,
}

/// A planner plugin's algorithm.
pub trait Planner: Sync {
    /// The plugin name (`planner-prt`): its executable and the graph's `plugin`.
    fn name(&self) -> &'static str;
    /// One line for `vtt plugins`.
    fn summary(&self) -> &'static str;
    /// Its own params (none by default); the ones every planner shares (`max_iterations`,
    /// `max_seconds`, `distortion_margin`, the expander's and the statics timeout) are added
    /// by [`crate::plugin::descriptor`].
    fn params(&self) -> Vec<ParamDecl> {
        Vec::new()
    }
    /// Searches from `problem.start` for a polygon that contains `problem.goal`, reading its
    /// params from `params` (declaration defaults filled in). The result's `sequence` runs
    /// from the start polygon (id 0) to the goal's, each the child of the one before.
    fn solve(
        &self,
        ex: &mut Expander,
        problem: &Problem,
        params: &Params,
        hooks: &mut Hooks,
    ) -> Result<Plan, PlanError>;
}

/// Every planner this crate builds, in the order `vtt plugins` lists them.
pub static PLANNERS: &[&dyn Planner] = &[&crate::prt::Prt, &crate::astar::Astar];

/// The planner called `name`.
pub fn find(name: &str) -> Option<&'static dyn Planner> {
    PLANNERS.iter().copied().find(|p| p.name() == name)
}
