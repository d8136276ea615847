//! The robot played in time. It stands on a polygon until it holds the whole next step,
//! checked against the newest terrain version it knows, then rolls through the step's frames
//! at their times (`speed` times faster than real time) and stands again. A new sequence
//! version is therefore taken only at a step boundary. A step once started is finished,
//! unless a terrain version that comes while it rolls breaks the rest of it (the landing
//! polygon gone under a pit, a box in the way): then the robot rolls back through the frames
//! it played, in reverse (each one a static equilibrium), to the polygon it left, or stops
//! at once where it is when the way back or the pose it holds is broken too
//! ([`Player::on_terrain_change`]).

use vtt_schemas::{RobotState, RobotStatus, TrajectoryFrame, MAX_MEMBERS, SCHEMA_VERSION};

use crate::timeline::{StepFrames, Timeline};

/// One frame as executed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Executed {
    /// Wall seconds since the executor started when it was commanded.
    pub wall_s: f64,
    /// The frame (its sequence and terrain versions, step, time, pose and lengths).
    pub frame: TrajectoryFrame,
    /// The newest terrain version known when it was commanded (in force).
    pub terrain_in_force: u32,
}

/// A change of sequence version, at the start of step `step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Switch {
    /// The step the new version's frames start with.
    pub step: usize,
    /// Version executed before.
    pub from: u32,
    /// Version executed from this step on.
    pub to: u32,
    /// Wall seconds since the executor started.
    pub wall_s: f64,
    /// Robot time, seconds.
    pub t: f64,
}

/// A step given up mid-roll: the robot rolled back to the polygon it started from.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollback {
    /// The step (and the polygon of S it rolled back to).
    pub step: usize,
    /// Frames of the step it had played when it turned.
    pub played: usize,
    /// Wall seconds since the executor started when it turned.
    pub wall_s: f64,
    /// Robot time when it turned, seconds.
    pub t: f64,
    /// The terrain version that broke the rest of the step.
    pub terrain_version: u32,
    /// What the new version breaks (the first frame ahead that does not hold).
    pub reason: String,
}

/// Why the robot cannot go on.
#[derive(Debug, Clone, PartialEq)]
pub struct Halt(pub String);

/// The step being rolled.
#[derive(Debug, Clone)]
struct Rolling {
    /// Its frames (a roll back: the played frames reversed, timed on from the turn).
    frames: StepFrames,
    /// Index of the next frame to command.
    next: usize,
    /// The pose the robot stood in when the step began.
    from: Option<TrajectoryFrame>,
    /// True when rolling back to the polygon the step started from.
    back: bool,
}

/// The player: where the robot is and what it has done.
#[derive(Debug, Clone)]
pub struct Player {
    /// Every step received.
    pub timeline: Timeline,
    /// Robot seconds per wall second (1 real time).
    pub speed: f64,
    /// Largest node move between frames, metres: a step's first frame must be this close to
    /// where the robot stands.
    pub max_frame_step: f64,
    /// Newest terrain version known.
    pub terrain: u32,
    /// What the robot is doing.
    pub status: RobotStatus,
    /// Step executing, or next.
    pub step: usize,
    /// The step being rolled.
    rolling: Option<Rolling>,
    /// Wall time at which the step being rolled started, and its frame time then.
    start: (f64, f64),
    /// Robot time minus frame time, seconds: the time spent rolling steps back.
    shift: f64,
    /// Wall time the last frame was due.
    last_due: f64,
    /// True when the robot has stood waiting for the step it is to start.
    waited: bool,
    /// Every frame executed, in order.
    pub executed: Vec<Executed>,
    /// Every change of sequence version.
    pub switches: Vec<Switch>,
    /// Every step rolled back.
    pub rollbacks: Vec<Rollback>,
}

impl Player {
    /// A robot standing before step 0, playing at `speed`.
    pub fn new(speed: f64, max_frame_step: f64) -> Self {
        Self {
            timeline: Timeline::default(),
            speed,
            max_frame_step,
            terrain: 1,
            status: RobotStatus::Standing,
            step: 0,
            rolling: None,
            start: (0.0, 0.0),
            shift: 0.0,
            last_due: 0.0,
            waited: false,
            executed: Vec::new(),
            switches: Vec::new(),
            rollbacks: Vec::new(),
        }
    }

    /// The last frame executed.
    pub fn pose(&self) -> Option<&TrajectoryFrame> {
        self.executed.last().map(|e| &e.frame)
    }

    /// The last frame executed with its time on the frames' clock (the robot's clock less
    /// the time spent rolling steps back), as MPT made it.
    fn stance(&self) -> Option<TrajectoryFrame> {
        self.pose().map(|p| TrajectoryFrame {
            t: p.t - self.shift,
            ..*p
        })
    }

    /// Index in S of the polygon the robot stands on when its current step ends.
    pub fn hold_index(&self) -> usize {
        match (self.status, &self.rolling) {
            (RobotStatus::Rolling, Some(r)) if !r.back => self.step + 1,
            _ => self.step,
        }
    }

    /// Plays everything due by wall time `wall` (seconds since the executor started).
    pub fn advance(&mut self, wall: f64) -> Result<(), Halt> {
        loop {
            match self.status {
                RobotStatus::Standing => {
                    if !self.begin_step(wall)? {
                        return Ok(());
                    }
                }
                RobotStatus::Rolling => {
                    if !self.roll(wall) {
                        return Ok(());
                    }
                }
                RobotStatus::Arrived | RobotStatus::Stopped => return Ok(()),
            }
        }
    }

    /// Starts the next step when it is whole and checked against the newest terrain; false
    /// while the robot must stand.
    fn begin_step(&mut self, wall: f64) -> Result<bool, Halt> {
        let step = self.timeline.ready(self.step);
        let Some(step) = step.filter(|s| s.terrain_version >= self.terrain) else {
            self.waited = true;
            return Ok(false);
        };
        let first = &step.frames[0];
        // The step begins when its first frame is due, on the newest terrain known then: as
        // the last step ended when it was ready, now when the robot waited for it.
        let t0 = self.stance().map_or(first.t, |p| p.t);
        let lead = (first.t - t0) / self.speed;
        let begin = if self.waited {
            wall - lead
        } else {
            self.last_due
        };
        if begin + lead > wall {
            return Ok(false);
        }
        if let Some(at) = self.pose() {
            let moved = max_node_move(at, first);
            if moved > self.max_frame_step + 1e-9 {
                return Err(Halt(format!(
                    "the frames of step {} (sequence {}) start {moved:.3} m from where the robot stands",
                    self.step, step.version
                )));
            }
            if at.sequence_version != step.version {
                self.switches.push(Switch {
                    step: self.step,
                    from: at.sequence_version,
                    to: step.version,
                    wall_s: wall,
                    t: at.t,
                });
            }
        }
        self.waited = false;
        self.start = (begin, t0);
        self.rolling = Some(Rolling {
            frames: step.clone(),
            next: 0,
            from: self.stance(),
            back: false,
        });
        self.status = RobotStatus::Rolling;
        Ok(true)
    }

    /// Commands the frames of the rolling step due by `wall`; true when the step ended.
    fn roll(&mut self, wall: f64) -> bool {
        let Some(r) = &mut self.rolling else {
            return false;
        };
        while let Some(f) = r.frames.frames.get(r.next) {
            let due = self.start.0 + (f.t - self.start.1) / self.speed;
            if due > wall {
                return false;
            }
            let mut frame = *f;
            frame.t += self.shift;
            self.executed.push(Executed {
                wall_s: due,
                frame,
                terrain_in_force: self.terrain,
            });
            self.last_due = due;
            r.next += 1;
        }
        let ends = r.frames.ends && !r.back;
        self.status = match ends {
            true => RobotStatus::Arrived,
            false => RobotStatus::Standing,
        };
        match r.back {
            // Back on the polygon the step left: the robot's clock ran on through the roll
            // forward and back, the frames' clock is where the step began.
            true => {
                self.shift += 2.0 * (r.frames.frames.last().map_or(0.0, |f| f.t) - self.start.1)
            }
            false if !ends => self.step += 1,
            false => {}
        }
        self.rolling = None;
        true
    }

    /// A newer terrain version came (`self.terrain` already set to it) at wall time `wall`:
    /// when the rest of the rolling step does not hold on it (`fault` names what a frame
    /// breaks), the robot turns and rolls back to the polygon the step left; when the way
    /// back does not hold either, or the pose it holds does not, it stops at once where it
    /// stands (`Err` says why). `Some` says what it did.
    pub fn on_terrain_change(
        &mut self,
        wall: f64,
        fault: &dyn Fn(&TrajectoryFrame) -> Option<String>,
    ) -> Result<Option<String>, Halt> {
        let Some(r) = self.rolling.as_ref().filter(|r| !r.back) else {
            return Ok(None);
        };
        let ahead = r.frames.frames[r.next..].iter().find_map(fault);
        let Some(ahead) = ahead else {
            return Ok(None);
        };
        let back: Vec<TrajectoryFrame> = (r.frames.frames[..r.next].iter().rev())
            .skip(1)
            .chain(r.from.as_ref())
            .copied()
            .collect();
        let (step, terrain) = (self.step, self.terrain);
        let under = self.pose().and_then(fault);
        let behind = back.iter().find_map(fault);
        let why = match (under, behind) {
            (Some(under), _) => Some(format!(
                "it changed the ground under the robot where it stands ({under})"
            )),
            (None, Some(behind)) => Some(format!(
                "it breaks the rest of the step ({ahead}) and the way back ({behind})"
            )),
            (None, None) => None,
        };
        if let Some(why) = why {
            self.rolling = None;
            self.status = RobotStatus::Stopped;
            return Err(Halt(format!(
                "stopped mid-step {step} on terrain version {terrain}: {why}"
            )));
        }
        let played = r.next;
        if played == 0 {
            (self.rolling, self.status, self.waited) = (None, RobotStatus::Standing, true);
            return Ok(Some(format!(
                "terrain version {} breaks step {step} ({ahead}) before its first frame: standing on polygon {step} of S",
                self.terrain
            )));
        }
        self.turn_back(back);
        let t = self.pose().map_or(0.0, |p| p.t);
        self.rollbacks.push(Rollback {
            step,
            played,
            wall_s: wall,
            t,
            terrain_version: self.terrain,
            reason: ahead.clone(),
        });
        Ok(Some(format!(
            "terrain version {} breaks the rest of step {step} ({ahead}): rolling back through its {played} frames played to polygon {step} of S",
            self.terrain
        )))
    }

    /// Rolls the frames `back` (the played ones reversed, then the pose the step left),
    /// timed on from the last frame commanded as the forward frames were spaced.
    fn turn_back(&mut self, back: Vec<TrajectoryFrame>) {
        let Some(here) = self.stance().map(|p| p.t) else {
            return;
        };
        let frames: Vec<TrajectoryFrame> = (back.into_iter())
            .map(|mut f| {
                f.t = 2.0 * here - f.t;
                f.step = self.step as u32;
                f.last = 0;
                f
            })
            .collect();
        let Some(r) = self.rolling.as_mut() else {
            return;
        };
        r.frames.frames = frames;
        (r.next, r.back) = (0, true);
        self.start = (self.last_due, here);
    }

    /// Plays what is due by `wall` of the step being rolled, and no further step; true once
    /// the robot stands (what a stop request lets it do).
    pub fn finish_step(&mut self, wall: f64) -> bool {
        if self.status == RobotStatus::Rolling {
            self.roll(wall);
        }
        self.status != RobotStatus::Rolling
    }

    /// Stops for good where the robot stands (it must not be rolling).
    pub fn stop(&mut self) {
        if self.status != RobotStatus::Arrived {
            self.status = RobotStatus::Stopped;
        }
    }

    /// The state message at wall time `wall`, for a robot of `members` members.
    pub fn state(&self, wall: f64, members: usize) -> RobotState {
        let mut s = RobotState {
            schema_version: SCHEMA_VERSION,
            status: self.status as u32,
            step: self.step as u32,
            hold_index: self.hold_index() as u32,
            terrain_version: self.terrain,
            frame: self.executed.len() as u32,
            wall_s: wall,
            ..Default::default()
        };
        if let Some(f) = self.pose() {
            s.sequence_version = f.sequence_version;
            s.t = f.t;
            s.pose = f.pose;
            let m = members.min(MAX_MEMBERS);
            s.lengths[..m].copy_from_slice(&f.lengths[..m]);
        }
        s
    }
}

/// Largest distance a node moves from frame `a` to frame `b`, metres.
pub fn max_node_move(a: &TrajectoryFrame, b: &TrajectoryFrame) -> f64 {
    (a.pose.nodes.iter().zip(&b.pose.nodes))
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timeline::tests::frame;

    /// Steps `from..to` of `version` on terrain `terrain`, two frames a step 0.1 s apart (the
    /// trajectory's frames at t = 0.1 k), the last one marked when `ends`.
    fn steps(p: &mut Player, (from, to): (u32, u32), version: u32, terrain: u32, ends: bool) {
        for s in from..to {
            for k in 0..2 {
                let i = 2 * s + k;
                let last = ends && s + 1 == to && k == 1;
                p.timeline
                    .file(&frame(s, version, terrain, 0.1 * i as f64, last))
                    .unwrap();
            }
        }
    }

    #[test]
    fn frames_play_at_their_times_scaled_by_speed() {
        let mut p = Player::new(10.0, 1.0);
        steps(&mut p, (0, 3), 1, 1, true);
        p.advance(0.0).unwrap();
        assert_eq!(p.executed.len(), 1, "the start pose at once");
        p.advance(0.015).unwrap();
        assert_eq!(p.executed.len(), 2);
        assert_eq!(
            (p.status, p.step),
            (RobotStatus::Standing, 1),
            "step 1 begins when its first frame is due"
        );
        p.advance(1.0).unwrap();
        assert_eq!(p.executed.len(), 6);
        assert_eq!(p.status, RobotStatus::Arrived);
        let walls: Vec<f64> = p.executed.iter().map(|e| e.wall_s).collect();
        for (k, w) in walls.iter().enumerate() {
            assert!((w - 0.01 * k as f64).abs() < 1e-12, "{walls:?}");
        }
    }

    #[test]
    fn it_waits_for_a_whole_step_and_for_frames_checked_on_the_newest_terrain() {
        let mut p = Player::new(1000.0, 1.0);
        steps(&mut p, (0, 2), 1, 1, false);
        p.advance(10.0).unwrap();
        assert_eq!(
            (p.status, p.step),
            (RobotStatus::Standing, 1),
            "step 1 is not whole"
        );
        p.terrain = 2;
        steps(&mut p, (2, 4), 1, 1, true);
        p.advance(20.0).unwrap();
        assert_eq!(
            (p.status, p.step),
            (RobotStatus::Standing, 1),
            "checked on terrain 1 only"
        );
        assert_eq!(p.state(20.0, 12).hold_index, 1);
        steps(&mut p, (1, 4), 2, 2, true);
        p.advance(30.0).unwrap();
        assert_eq!(
            p.status,
            RobotStatus::Rolling,
            "a step waited for starts when it comes"
        );
        p.advance(31.0).unwrap();
        assert_eq!(p.status, RobotStatus::Arrived);
        assert_eq!(p.switches.len(), 1);
        assert_eq!(
            (p.switches[0].step, p.switches[0].from, p.switches[0].to),
            (1, 1, 2)
        );
        assert!(p.executed[2..]
            .iter()
            .all(|e| e.frame.sequence_version == 2));
    }

    #[test]
    fn a_map_known_before_the_next_steps_first_frame_is_due_holds_that_step() {
        let mut p = Player::new(10.0, 1.0);
        steps(&mut p, (0, 3), 1, 1, true);
        p.advance(0.015).unwrap();
        assert_eq!(
            p.executed.len(),
            2,
            "step 0 played, step 1's first frame due at 0.02"
        );
        p.terrain = 2;
        p.advance(1.0).unwrap();
        assert_eq!((p.status, p.step), (RobotStatus::Standing, 1));
        assert!(p.executed.iter().all(|e| e.terrain_in_force == 1));
    }

    #[test]
    fn a_stop_lets_the_rolling_step_end_and_starts_no_other() {
        let mut p = Player::new(10.0, 1.0);
        steps(&mut p, (0, 3), 1, 1, true);
        p.advance(0.005).unwrap();
        assert_eq!(p.status, RobotStatus::Rolling);
        assert!(!p.finish_step(0.005));
        assert!(p.finish_step(5.0), "step 0 ends");
        assert_eq!(
            (p.status, p.step, p.executed.len()),
            (RobotStatus::Standing, 1, 2)
        );
        p.stop();
        p.advance(10.0).unwrap();
        assert_eq!((p.status, p.executed.len()), (RobotStatus::Stopped, 2));
    }

    /// What a frame breaks on the new ground, if anything.
    type Fault = dyn Fn(&TrajectoryFrame) -> Option<String>;

    /// The fault of a frame at or after frame time `t`.
    fn beyond(t: f64) -> impl Fn(&TrajectoryFrame) -> Option<String> {
        move |f: &TrajectoryFrame| (f.t >= t - 1e-9).then(|| format!("ground_contact at {}", f.t))
    }

    #[test]
    fn a_step_broken_ahead_mid_roll_is_rolled_back_and_planned_again() {
        let mut p = Player::new(10.0, 1.0);
        steps(&mut p, (0, 3), 1, 1, true);
        p.advance(0.025).unwrap();
        assert_eq!(
            (p.status, p.step, p.executed.len()),
            (RobotStatus::Rolling, 1, 3)
        );
        p.terrain = 2;
        let what = p.on_terrain_change(0.025, &beyond(0.3)).unwrap();
        assert!(what.unwrap().contains("rolling back"));
        assert_eq!(p.hold_index(), 1, "it will stand where step 1 began");
        p.advance(1.0).unwrap();
        assert_eq!((p.status, p.step), (RobotStatus::Standing, 1));
        let stance = p.executed[1].frame.pose;
        assert_eq!(p.pose().unwrap().pose, stance, "back where step 1 began");
        assert_eq!(p.rollbacks.len(), 1);
        assert_eq!((p.rollbacks[0].step, p.rollbacks[0].played), (1, 1));
        // A step 1 checked on the new ground: taken, on the robot's clock.
        steps(&mut p, (1, 3), 2, 2, true);
        p.advance(2.0).unwrap();
        assert_eq!(
            p.status,
            RobotStatus::Rolling,
            "it waited: the step starts now"
        );
        p.advance(3.0).unwrap();
        assert_eq!(p.status, RobotStatus::Arrived);
        let t: Vec<f64> = p.executed.iter().map(|e| e.frame.t).collect();
        assert!(t.windows(2).all(|w| w[1] > w[0]), "{t:?}");
        let walls: Vec<f64> = p.executed.iter().map(|e| e.wall_s).collect();
        assert!(walls.windows(2).all(|w| w[1] >= w[0]), "{walls:?}");
        assert_eq!(p.executed.last().unwrap().frame.sequence_version, 2);
    }

    #[test]
    fn a_change_that_breaks_nothing_ahead_lets_the_step_roll_on() {
        let mut p = Player::new(10.0, 1.0);
        steps(&mut p, (0, 3), 1, 1, true);
        p.advance(0.025).unwrap();
        p.terrain = 2;
        assert_eq!(p.on_terrain_change(0.025, &beyond(9.0)), Ok(None));
        assert_eq!(p.hold_index(), 2);
        p.advance(0.035).unwrap();
        assert_eq!((p.status, p.step), (RobotStatus::Standing, 2));
    }

    #[test]
    fn a_change_that_breaks_the_way_back_too_stops_the_robot_where_it_is() {
        // Ahead and behind broken, the pose the robot holds not; then the pose itself.
        let ahead_and_behind =
            |f: &TrajectoryFrame| (f.t >= 0.3 || f.t <= 0.15).then(|| "x".into());
        let cases: [(&Fault, &str); 2] = [
            (&ahead_and_behind, "way back"),
            (&beyond(0.0), "under the robot"),
        ];
        for (fault, says) in cases {
            let mut p = Player::new(10.0, 1.0);
            steps(&mut p, (0, 3), 1, 1, true);
            p.advance(0.025).unwrap();
            p.terrain = 2;
            let e = p.on_terrain_change(0.025, fault).unwrap_err();
            assert!(
                e.0.contains("stopped mid-step 1") && e.0.contains(says),
                "{e:?}"
            );
            assert_eq!(p.status, RobotStatus::Stopped);
            p.advance(1.0).unwrap();
            assert_eq!(p.executed.len(), 3, "no frame after the stop");
        }
    }

    #[test]
    fn a_step_that_does_not_start_where_the_robot_stands_halts_it() {
        let mut p = Player::new(1000.0, 0.05);
        steps(&mut p, (0, 1), 1, 1, false);
        let mut far = frame(1, 1, 1, 5.0, true);
        far.pose.nodes[0] = [9.0, 0.0, 0.0];
        p.timeline.file(&far).unwrap();
        let e = p.advance(10.0).unwrap_err();
        assert!(e.0.contains("step 1 (sequence 1) start"), "{e:?}");
    }
}
