//! A roll back over an edge the trajectory rolled forward, made from the forward step's frames.
//!
//! After a refused step the planner's new sequence starts where the robot stands and often
//! goes back the way it came (S_k -> S_k-1 -> ...) before it takes another branch. Every
//! constraint of a frame is a function of its pose alone (quasi-static: geometry, statics,
//! friction), so the forward step's frames in reverse order are a roll from S_k back to
//! S_k-1 that holds wherever the forward one held, with the same member forces. MPT takes
//! them instead of transforming and revising the primitive again, when the robot stands
//! exactly where that forward step ended and the terrain has not changed since it was made
//! (the phase labels stay the forward step's).

use std::ops::Range;

use crate::mpt::TrajFrame;

/// A step of the trajectory, by the tree ids of the polygons it joins, and its frames: from
/// its start pose (the last frame of the step before, or its own first) to its last.
#[derive(Debug, Clone, PartialEq)]
pub struct MadeStep {
    /// Polygon it rolled from.
    pub from: u32,
    /// Polygon it rolled onto.
    pub to: u32,
    /// Step index.
    pub step: usize,
    /// Its frames in the trajectory, the start pose first.
    pub frames: Range<usize>,
}

/// The frames of a roll from polygon `from` back onto `to`, after the robot's pose (the last
/// of `frames`): a made step from `to` onto `from` that ended in exactly that pose, its
/// frames reversed without the first (the robot's pose itself). `None` when there is none.
pub fn reversed(
    frames: &[TrajFrame],
    made: &[MadeStep],
    from: u32,
    to: u32,
) -> Option<Vec<TrajFrame>> {
    let here = frames.last()?;
    let forward = made
        .iter()
        .rev()
        .find(|m| m.from == to && m.to == from && frames[m.frames.end - 1].nodes == here.nodes)?;
    let back = frames[forward.frames.clone()].iter().rev().skip(1);
    Some(back.cloned().collect())
}

#[cfg(test)]
mod tests {
    use glam::DVec3;
    use vtt_schemas::Phase;

    use super::{reversed, MadeStep};
    use crate::mpt::TrajFrame;

    /// A frame of step `step` with node 0 at (x, 0, 0).
    fn frame(step: usize, x: f64) -> TrajFrame {
        TrajFrame {
            t: 0.0,
            step,
            phase: Phase::Moving,
            ground: vec![1, 2, 3],
            nodes: vec![DVec3::new(x, 0.0, 0.0)],
            lengths: vec![x],
            member_forces: vec![-x],
            max_friction_ratio: 0.1,
        }
    }

    #[test]
    fn a_roll_back_is_the_forward_frames_reversed_from_where_the_robot_stands() {
        // Step 0 rolled polygon 0 onto 4 (x 0 -> 2), step 1 polygon 4 onto 7 (x 2 -> 4).
        let frames: Vec<TrajFrame> = [(0, 0.0), (0, 1.0), (0, 2.0), (1, 3.0), (1, 4.0)]
            .map(|(s, x)| frame(s, x))
            .to_vec();
        let made = vec![
            MadeStep {
                from: 0,
                to: 4,
                step: 0,
                frames: 0..3,
            },
            MadeStep {
                from: 4,
                to: 7,
                step: 1,
                frames: 2..5,
            },
        ];
        let back = reversed(&frames, &made, 7, 4).expect("step 1 rolled back");
        let xs: Vec<f64> = back.iter().map(|f| f.nodes[0].x).collect();
        assert_eq!(xs, [3.0, 2.0]);
        assert_eq!(
            back[1].member_forces,
            [-2.0],
            "the forward statics come along"
        );
        // Not from a pose the forward step did not end in, nor a roll never made forward.
        assert!(
            reversed(&frames, &made, 4, 0).is_none(),
            "the robot is not on polygon 4"
        );
        assert!(reversed(&frames, &made, 7, 9).is_none());
        assert!(reversed(&[], &made, 7, 4).is_none());
    }
}
