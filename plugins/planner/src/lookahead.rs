//! Statics asked ahead of need. PRT makes at most one polygon per iteration and most of its
//! statics questions are answered "stands", so asking them one by one costs a round trip per
//! polygon. Instead a question whose answer is not known is a guess that the pose stands, and
//! the search goes on; after a few guesses (PRT's `statics_lookahead`, default 8), or when
//! the search ends, they are asked in one batch, and the search is taken back to just before
//! the first guess that was wrong, where it now finds the true answer. Every decision that stays was made on a true answer,
//! so the search is the one that asks one by one; a polygon is published only once every
//! guess before it held.

use std::collections::HashMap;

use vtt_robot::constraints::{ForceState, StaticsQuery};

use crate::expand::Expander;
use crate::{PlanError, Polygon};

/// The answers known and the guesses outstanding of one search whose state is `S`.
pub struct Ahead<S> {
    known: HashMap<Vec<u64>, ForceState>,
    /// Each guess: its question, the search just before the iteration that made it, and how
    /// many deferred polygons there were then.
    guesses: Vec<(StaticsQuery, S, usize)>,
    /// Polygons added while a guess was outstanding, not yet published.
    deferred: Vec<Polygon>,
}

/// The exact bits of a question.
fn key(q: &StaticsQuery) -> Vec<u64> {
    let points = q.pose.iter().chain(&q.normals).flat_map(|v| v.to_array());
    let ground = q.ground.iter().map(|&g| g as f64);
    points
        .chain(ground)
        .chain([q.mu])
        .map(f64::to_bits)
        .collect()
}

impl<S> Default for Ahead<S> {
    fn default() -> Self {
        Self {
            known: HashMap::new(),
            guesses: Vec::new(),
            deferred: Vec::new(),
        }
    }
}

impl<S> Ahead<S> {
    /// Whether the pose of `q` stands by `ex`'s limits when its answer is known; otherwise
    /// `q` becomes a guess made from `before()` (the search to go back to), and true.
    pub fn stands(&mut self, ex: &Expander, q: StaticsQuery, before: impl FnOnce() -> S) -> bool {
        if let Some(state) = self.known.get(&key(&q)) {
            return ex.validity.force_violations(state).is_empty();
        }
        self.guesses.push((q, before(), self.deferred.len()));
        true
    }

    /// Guesses outstanding.
    pub fn outstanding(&self) -> usize {
        self.guesses.len()
    }

    /// Publishes `p` through `on_add` now when no guess is outstanding, else once every
    /// guess before it has held.
    pub fn add(&mut self, p: &Polygon, on_add: &mut dyn FnMut(&Polygon)) {
        if self.guesses.is_empty() {
            on_add(p);
        } else {
            self.deferred.push(p.clone());
        }
    }

    /// Asks every outstanding guess in one batch (counted in `ex.statics_calls`). `None`
    /// when every guess held; else the search to go back to, from before the first wrong
    /// guess. The polygons added before that guess are published.
    pub fn settle(
        &mut self,
        ex: &mut Expander,
        on_add: &mut dyn FnMut(&Polygon),
    ) -> Result<Option<S>, PlanError> {
        let (queries, befores): (Vec<StaticsQuery>, Vec<(S, usize)>) =
            std::mem::take(&mut self.guesses)
                .into_iter()
                .map(|(q, before, published)| (q, (before, published)))
                .unzip();
        let states = ex.ask(&queries)?;
        let wrong = states
            .iter()
            .position(|s| !ex.validity.force_violations(s).is_empty());
        for (q, s) in queries.iter().zip(states) {
            self.known.insert(key(q), s);
        }
        let (back, published) = match wrong.and_then(|i| befores.into_iter().nth(i)) {
            Some((before, published)) => (Some(before), published),
            None => (None, self.deferred.len()),
        };
        self.deferred
            .drain(..)
            .take(published)
            .for_each(|p| on_add(&p));
        Ok(back)
    }
}
