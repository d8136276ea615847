//! Trajectory frames filed by step as MPT sends them. MPT sends a step's frames together,
//! steps in order; a newer sequence version starts at some step and replaces that step and
//! every later one of older versions (its earlier steps are the older version's).

use vtt_schemas::TrajectoryFrame;

/// The frames of one step of one sequence version.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFrames {
    /// Sequence version the frames belong to.
    pub version: u32,
    /// Terrain version they were checked against.
    pub terrain_version: u32,
    /// The frames, in time order (a step after the first leaves out its first frame, which is
    /// the last of the step before).
    pub frames: Vec<TrajectoryFrame>,
    /// True once the whole step has arrived (a frame of the next step came, or this step ends
    /// the trajectory).
    pub complete: bool,
    /// True when the step ends the trajectory (its last frame is marked `last`).
    pub ends: bool,
}

/// Every step received, by index.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timeline {
    /// Step `k` at index `k`.
    pub steps: Vec<StepFrames>,
}

/// Why a frame was not filed.
#[derive(Debug, Clone, PartialEq)]
pub enum Misfiled {
    /// A frame of an older version than the step holds: superseded, dropped.
    Stale,
    /// A frame of a step beyond the next one: a gap in the trajectory.
    Gap { step: u32, have: usize },
}

impl Timeline {
    /// Files frame `f`.
    pub fn file(&mut self, f: &TrajectoryFrame) -> Result<(), Misfiled> {
        let s = f.step as usize;
        if s > self.steps.len() {
            return Err(Misfiled::Gap {
                step: f.step,
                have: self.steps.len(),
            });
        }
        if let Some(held) = self.steps.get(s) {
            if f.sequence_version < held.version {
                return Err(Misfiled::Stale);
            }
            if f.sequence_version > held.version {
                self.steps.truncate(s);
            }
        }
        if s > 0 {
            self.steps[s - 1].complete = true;
        }
        if s == self.steps.len() {
            self.steps.push(StepFrames {
                version: f.sequence_version,
                terrain_version: f.terrain_version,
                frames: Vec::new(),
                complete: false,
                ends: false,
            });
        }
        let step = &mut self.steps[s];
        step.terrain_version = step.terrain_version.min(f.terrain_version);
        step.frames.push(*f);
        if f.last == 1 {
            step.complete = true;
            step.ends = true;
        }
        Ok(())
    }

    /// Step `k` when it has arrived whole.
    pub fn ready(&self, k: usize) -> Option<&StepFrames> {
        self.steps
            .get(k)
            .filter(|s| s.complete && !s.frames.is_empty())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A frame of `step` of `version` at time `t`, checked against terrain `terrain`.
    pub fn frame(step: u32, version: u32, terrain: u32, t: f64, last: bool) -> TrajectoryFrame {
        let mut f = TrajectoryFrame {
            step,
            sequence_version: version,
            terrain_version: terrain,
            t,
            last: last as u32,
            ..Default::default()
        };
        f.pose.nodes[0] = [t, 0.0, 0.0];
        f
    }

    #[test]
    fn a_step_is_whole_when_the_next_begins_or_the_trajectory_ends() {
        let mut tl = Timeline::default();
        tl.file(&frame(0, 1, 1, 0.0, false)).unwrap();
        tl.file(&frame(0, 1, 1, 0.1, false)).unwrap();
        assert!(tl.ready(0).is_none());
        tl.file(&frame(1, 1, 1, 0.2, false)).unwrap();
        assert_eq!(tl.ready(0).unwrap().frames.len(), 2);
        assert!(tl.ready(1).is_none());
        tl.file(&frame(1, 1, 1, 0.3, true)).unwrap();
        assert!(tl.ready(1).unwrap().ends);
    }

    #[test]
    fn a_newer_version_replaces_its_steps_and_the_later_ones() {
        let mut tl = Timeline::default();
        for s in 0..4 {
            tl.file(&frame(s, 1, 1, s as f64, s == 3)).unwrap();
        }
        tl.file(&frame(2, 2, 2, 2.0, false)).unwrap();
        assert_eq!(tl.steps.len(), 3);
        assert_eq!(tl.steps[1].version, 1);
        assert!(tl.ready(1).is_some(), "step 1 stays whole");
        assert_eq!((tl.steps[2].version, tl.steps[2].terrain_version), (2, 2));
        assert!(tl.ready(2).is_none());
        assert_eq!(tl.file(&frame(2, 1, 1, 2.0, false)), Err(Misfiled::Stale));
        assert_eq!(
            tl.file(&frame(4, 2, 2, 4.0, false)),
            Err(Misfiled::Gap { step: 4, have: 3 })
        );
    }
}
