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

vtt_node::params! {
    /// The params every planner reads: how far candidates are distorted and the search's
    /// budget (declared once here for every planner's descriptor).
    pub struct SearchParams {
        /// how far a candidate foot moves toward its target, m
        pub distortion_margin: f64 = 0.2, range(0.0, 1.0);
        /// iteration budget
        pub max_iterations: u64 = 200_000, range(1, 100_000_000);
        /// wall-clock budget, s
        pub max_seconds: f64 = 60.0, range(0.01, 86_400.0);
        /// make the found route again along its own footholds in fewer rolls where it can (crate::shortcut; false: the route as the search found it)
        pub shortcut: bool = true;
    }
}

impl SearchParams {
    /// True when `iterations` or the expander's clock have spent the budget.
    pub fn spent(&self, iterations: u64, ex: &Expander) -> bool {
        iterations >= self.max_iterations || ex.elapsed() >= self.max_seconds
    }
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
    /// Its own params (none by default); the ones every planner shares ([`SearchParams`] and
    /// the node's, [`crate::plugin::NodeParams`]) are added by [`crate::plugin::descriptor`].
    fn params(&self) -> Vec<ParamDecl> {
        Vec::new()
    }
    /// Searches from `problem.start` for a polygon that contains `problem.goal`, reading its
    /// params and the [`SearchParams`] from `params` (declaration defaults filled in). The
    /// result's `sequence` runs from the start polygon (id 0) to the goal's, each the child of
    /// the one before.
    fn solve(
        &self,
        ex: &mut Expander,
        problem: &Problem,
        params: &Params,
        hooks: &mut Hooks,
    ) -> Result<Plan, PlanError>;

    /// A search that [`Search::next`] runs to its first sequence, and after each refusal
    /// ([`Expander::refuse`]) on from the tree it has to the next. By default one [`solve`]
    /// that does not replan: `next` after a refusal says so ([`PlanError::Refusal`]).
    ///
    /// [`solve`]: Planner::solve
    fn search<'a>(
        &'a self,
        _ex: &mut Expander,
        problem: &Problem,
        params: &Params,
        _hooks: &mut Hooks,
    ) -> Result<Box<dyn Search + 'a>, PlanError> {
        Ok(Box::new(OneShot {
            planner: self,
            problem: *problem,
            params: params.clone(),
            tree: None,
        }))
    }
}

/// A planner's one [`Planner::solve`] as a [`Search`] that does not replan.
struct OneShot<'a, P: ?Sized> {
    planner: &'a P,
    problem: Problem,
    params: Params,
    /// The tree of the sequence given, once given.
    tree: Option<Vec<Polygon>>,
}

impl<P: Planner + ?Sized> Search for OneShot<'_, P> {
    fn next(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Result<Plan, PlanError> {
        if self.tree.is_some() {
            let name = self.planner.name();
            return Err(PlanError::Refusal(format!("{name} does not replan")));
        }
        let plan = (self.planner).solve(ex, &self.problem, &self.params, hooks)?;
        self.tree = Some(plan.tree.clone());
        Ok(plan)
    }

    fn tree(&self) -> &[Polygon] {
        self.tree.as_deref().unwrap_or_default()
    }
}

/// A planner's search, kept between sequences: its tree, and whatever it searches by (PRT
/// its candidates and random stream, A* its open list).
pub trait Search {
    /// Searches on until a polygon ends it ([`Expander::is_goal`]); the plan's sequence is
    /// then the accepted part and the route on ([`Expander::reached`]). Before the first call
    /// after a refusal, the expander has recorded it: the search drops whatever extends a dead
    /// polygon ([`crate::refusals::Refusals::is_dead`]).
    fn next(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Result<Plan, PlanError>;

    /// The tree so far, by id.
    fn tree(&self) -> &[Polygon];
}

/// Every planner this crate builds, in the order `vtt plugins` lists them.
pub static PLANNERS: &[&dyn Planner] = &[&crate::prt::Prt, &crate::astar::Astar];

/// The planner called `name`.
pub fn find(name: &str) -> Option<&'static dyn Planner> {
    PLANNERS.iter().copied().find(|p| p.name() == name)
}
