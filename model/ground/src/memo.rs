//! A bounded memo of member clearances. A rolling step keeps its ground nodes still, so the
//! members between feet are the same segments in every frame and revision of the step, and
//! a buried one costs dozens of point projections each time it is measured. Answers are
//! keyed by the exact bits of the two ends: a hit is the answer the query would compute.

use std::collections::HashMap;
use std::sync::Mutex;

use glam::DVec3;
use vtt_robot::constraints::Clearance;

/// Segments remembered; when full the memo starts again empty.
const MEMO_ENTRIES: usize = 4096;

/// The clearance of each segment asked recently.
#[derive(Default)]
pub(crate) struct ClearanceMemo {
    answers: Mutex<HashMap<[u64; 6], Option<Clearance>>>,
}

impl ClearanceMemo {
    /// The remembered clearance of `a`-`b`, else `compute`'s (then remembered).
    pub(crate) fn get_or(
        &self,
        a: DVec3,
        b: DVec3,
        compute: impl FnOnce() -> Option<Clearance>,
    ) -> Option<Clearance> {
        let key = [a.x, a.y, a.z, b.x, b.y, b.z].map(f64::to_bits);
        if let Some(c) = self.lock().get(&key) {
            return *c;
        }
        let c = compute();
        let mut answers = self.lock();
        if answers.len() >= MEMO_ENTRIES {
            answers.clear();
        }
        answers.insert(key, c);
        c
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<[u64; 6], Option<Clearance>>> {
        // A poisoned memo holds only complete answers: keep using it.
        self.answers.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clearance(d: f64) -> Option<Clearance> {
        Some(Clearance {
            distance: d,
            normal: DVec3::Z,
            s: 0.5,
        })
    }

    #[test]
    fn a_segment_is_computed_once_and_another_is_not_confused_with_it() {
        let memo = ClearanceMemo::default();
        let (a, b) = (DVec3::new(0.0, 0.0, 1.0), DVec3::new(1.0, 0.0, 1.0));
        assert_eq!(memo.get_or(a, b, || clearance(0.3)), clearance(0.3));
        assert_eq!(
            memo.get_or(a, b, || panic!("computed again")),
            clearance(0.3)
        );
        let nudged = b + DVec3::new(0.0, 0.0, f64::EPSILON);
        assert_eq!(memo.get_or(a, nudged, || clearance(0.4)), clearance(0.4));
        assert_eq!(memo.get_or(b, a, || None), None);
    }

    #[test]
    fn a_full_memo_starts_again() {
        let memo = ClearanceMemo::default();
        let b = DVec3::ONE;
        for k in 0..=MEMO_ENTRIES {
            memo.get_or(DVec3::splat(k as f64), b, || clearance(k as f64));
        }
        assert_eq!(memo.lock().len(), 1);
        let first = DVec3::ZERO;
        assert_eq!(memo.get_or(first, b, || clearance(-1.0)), clearance(-1.0));
    }
}
