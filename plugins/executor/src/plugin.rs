//! The `executor-sim` process: a simulated robot that is where it is commanded. It reads the
//! trajectory and the terrain versions, plays the frames in time ([`Player`]), publishes
//! the robot's [`RobotState`] on `state` at `rate_hz` (and at once when its status, step or
//! known terrain version changes), and writes `executed.csv` and `executed.json` when it ends.
//! A stop request while it rolls lets the step end first (up to `stop_grace_s`).

use std::time::{Duration, Instant};

use vtt_ground::TerrainQuery;
use vtt_node::mesh::MeshInputs;
use vtt_node::{
    topics, Event, Flow, Input, Lifetime, NodeContext, Output, PluginDescriptor, SdkError,
};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::{RobotState, RobotStatus, TrajectoryFrame};

use crate::ground::FrameCheck;
use crate::player::{Halt, Player};
use crate::record::{self, Known};
use crate::timeline::Misfiled;

vtt_node::params! {
    /// The params of `executor-sim`.
    pub struct ExecutorParams {
        /// robot seconds per wall second: 1 real time, 10 ten times faster
        pub speed: f64 = 1.0, range(0.01, 1_000_000.0);
        /// state messages per second, Hz
        pub rate_hz: f64 = 50.0, range(0.1, 1000.0);
        /// wall seconds a stop request waits for the rolling step to end, s
        pub stop_grace_s: f64 = 1.0, range(0.0, 60.0);
        /// wall seconds the robot stands after a terrain change for a step checked on it before it stops for good, s
        pub wait_s: f64 = 120.0, range(0.1, 86_400.0);
    }
}

/// Descriptor of `executor-sim`.
pub fn descriptor() -> PluginDescriptor {
    PluginDescriptor {
        name: "executor-sim".into(),
        kind: "executor".into(),
        summary: "a simulated robot: plays the trajectory in time, takes a new sequence version only at a step boundary, publishes its state".into(),
        lifetime: Lifetime::Task,
        inputs: [topics::TRAJECTORY.decl()]
            .into_iter()
            .chain(vtt_node::mesh::ports())
            .collect(),
        outputs: vec![topics::STATE.decl()],
        params: [ExecutorParams::decls(), vtt_node::mesh::MeshParams::decls()].concat(),
    }
}

/// The running executor: its ports, the player and what it knows.
struct Run<'a> {
    ctx: &'a NodeContext,
    traj_in: &'a Input<TrajectoryFrame>,
    mesh_in: &'a MeshInputs,
    state_out: &'a Output<RobotState>,
    robot: &'a Robot,
    cons: &'a ConstraintsConfig,
    player: Player,
    known: Vec<Known>,
    clock: Instant,
    /// Robot nodes and members.
    sizes: (usize, usize),
    period: f64,
    /// Longest wall wait for a step checked on a new terrain version, s.
    wait_s: f64,
    /// Wall time, status, step and terrain of the last state sent.
    sent: Option<(f64, u32, u32, u32)>,
}

impl Run<'_> {
    fn wall(&self) -> f64 {
        self.clock.elapsed().as_secs_f64()
    }

    /// Files the frames that came and learns of newer terrain versions.
    fn take_inputs(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        while let Some(f) = self.traj_in.try_recv()? {
            match self.player.timeline.file(&f) {
                Ok(()) | Err(Misfiled::Stale) => {}
                Err(Misfiled::Gap { step, have }) => {
                    return Err(format!(
                    "executor-sim: a frame of step {step} came before step {have} (sequence {})",
                    f.sequence_version
                )
                    .into())
                }
            }
        }
        while let Some(m) = self.mesh_in.poll_newer(self.player.terrain)? {
            let version = m.version();
            self.player.terrain = version;
            if self.player.status == RobotStatus::Rolling {
                let tiles = self.mesh_in.tile_cache();
                let ground = m.into_built(|w| TerrainQuery::from_slices(w, tiles))?;
                self.judge_rest(&ground)?;
            }
            let t = self.player.pose().map_or(0.0, |p| p.t);
            self.known.push(Known {
                version,
                wall_s: self.wall(),
                t,
                hold: self.player.hold_index(),
                checked_wall_s: None,
            });
            self.ctx.info(&format!(
                "executor-sim: terrain version {version} at t = {t:.2} s; standing on polygon {} of S when this step ends until frames checked on it come",
                self.player.hold_index()
            ));
        }
        self.note_checked();
        Ok(())
    }

    /// Judges the rest of the rolling step on a new terrain version `ground`: the robot
    /// finishes it, rolls it back, or stops where it stands (an error saying why).
    fn judge_rest(&mut self, ground: &TerrainQuery) -> Result<(), Box<dyn std::error::Error>> {
        let check = FrameCheck {
            robot: self.robot,
            cons: self.cons,
            ground,
        };
        let wall = self.wall();
        match self.player.on_terrain_change(wall, &|f| check.fault(f)) {
            Ok(Some(what)) => self.ctx.info(&format!("executor-sim: {what}")),
            Ok(None) => {}
            Err(Halt(why)) => return Err(format!("executor-sim: {why}").into()),
        }
        Ok(())
    }

    /// Notes when each terrain version's step from its hold polygon came checked on it.
    fn note_checked(&mut self) {
        let wall = self.wall();
        for k in self.known.iter_mut().filter(|k| k.checked_wall_s.is_none()) {
            let ready = self.player.timeline.ready(k.hold);
            if ready.is_some_and(|s| s.terrain_version >= k.version) {
                k.checked_wall_s = Some(wall);
            }
        }
    }

    /// Sends the state when it is due or something changed.
    fn publish(&mut self) -> Result<(), SdkError> {
        let wall = self.wall();
        let s = self.player.state(wall, self.sizes.1);
        let key = (s.status, s.step, s.terrain_version);
        let due = match self.sent {
            None => true,
            Some((w, a, b, c)) => wall - w >= self.period || (a, b, c) != key,
        };
        if due {
            self.state_out.send(&s)?;
            self.sent = Some((wall, key.0, key.1, key.2));
        }
        Ok(())
    }

    /// One turn of the loop: inputs, play, state.
    fn turn(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        self.take_inputs()?;
        let wall = self.wall();
        self.player
            .advance(wall)
            .map_err(|Halt(why)| format!("executor-sim: {why}"))?;
        self.publish()?;
        self.check_wait(wall)
    }

    /// Fails when the robot has stood longer than `wait_s` since a terrain version came with
    /// no step checked on it (a planner that does not read `state` never sends one).
    fn check_wait(&self, wall: f64) -> Result<(), Box<dyn std::error::Error>> {
        let Some(k) = self.known.last().filter(|k| k.checked_wall_s.is_none()) else {
            return Ok(());
        };
        let standing = self.player.status == RobotStatus::Standing;
        if k.version > 1 && standing && wall - k.wall_s > self.wait_s {
            return Err(format!(
                "executor-sim: standing on polygon {} for {:.0} s: no step checked on terrain version {} came (does the planner read `state`?)",
                self.player.step, self.wait_s, k.version
            )
            .into());
        }
        Ok(())
    }

    /// Plays until the robot arrives or a stop is requested.
    fn play(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        let inputs = self.mesh_in.wakeables();
        let wake: [&dyn vtt_node::Wakeable; 3] = [self.traj_in, inputs[0], inputs[1]];
        let tick = Duration::from_secs_f64(self.period.min(0.005));
        let mut stopped = false;
        self.ctx.ready();
        self.ctx.events(
            &wake,
            Some(tick),
            |event| -> Result<Flow, Box<dyn std::error::Error>> {
                if event == Event::Stop {
                    stopped = true;
                    return Ok(Flow::Break);
                }
                self.turn()?;
                Ok(match self.player.status {
                    RobotStatus::Arrived => Flow::Break,
                    _ => Flow::Continue,
                })
            },
        )?;
        if stopped {
            return Err(SdkError::StopRequested.into());
        }
        Ok(())
    }

    /// After a stop request: lets the rolling step end (up to `grace` seconds), then stands.
    fn finish_step(&mut self, grace: f64) -> Option<String> {
        let until = self.wall() + grace;
        while !self.player.finish_step(self.wall()) && self.wall() < until {
            std::thread::sleep(Duration::from_millis(2));
        }
        let mid_step = self.player.status == RobotStatus::Rolling;
        self.player.stop();
        let _ = self.publish();
        let where_ = format!(
            "step {} (polygon {} of S)",
            self.player.step,
            self.player.hold_index()
        );
        Some(match mid_step {
            true => format!("stop requested; stopped mid-step {where_} after {grace} s"),
            false => format!("stop requested; standing before {where_}"),
        })
    }
}

/// The process body.
pub fn run(ctx: &mut NodeContext) -> Result<(), Box<dyn std::error::Error>> {
    let traj_in = ctx.open_input(&topics::TRAJECTORY)?;
    let mesh_in = MeshInputs::open(ctx)?;
    let state_out = ctx.open_output(&topics::STATE)?;
    let p = ExecutorParams::from_params(&ctx.spec().params)?;
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let first = mesh_in.receive(ctx, Duration::from_secs(30))?.version();
    let ctx_ref: &NodeContext = ctx;
    let mut run = Run {
        ctx: ctx_ref,
        traj_in: &traj_in,
        mesh_in: &mesh_in,
        state_out: &state_out,
        robot: &robot,
        cons: &cons,
        player: Player::new(p.speed, cons.max_frame_step),
        known: vec![Known {
            version: first,
            wall_s: 0.0,
            t: 0.0,
            hold: 0,
            checked_wall_s: None,
        }],
        clock: Instant::now(),
        sizes: (robot.n(), robot.topology.members.len()),
        period: 1.0 / p.rate_hz,
        wait_s: p.wait_s,
        sent: None,
    };
    run.player.terrain = first;
    let result = run.play();
    let reason = match &result {
        Ok(()) => None,
        Err(e) if is_stop(e.as_ref()) => run.finish_step(p.stop_grace_s),
        Err(e) => {
            run.player.stop();
            Some(e.to_string())
        }
    };
    record::write(
        &ctx_ref.out_dir(),
        &run.player,
        run.sizes,
        &run.known,
        reason.as_deref(),
    )?;
    log_end(ctx_ref, &run.player, reason.as_deref());
    result
}

fn is_stop(e: &(dyn std::error::Error + 'static)) -> bool {
    matches!(e.downcast_ref::<SdkError>(), Some(SdkError::StopRequested))
}

/// One line on what was executed.
fn log_end(ctx: &NodeContext, p: &Player, reason: Option<&str>) {
    let t = p.pose().map_or(0.0, |f| f.t);
    ctx.info(&format!(
        "executor-sim: {} after {} frames, {} steps, t = {t:.2} s, {} switches{}",
        p.status.name(),
        p.executed.len(),
        p.executed.last().map_or(0, |e| e.frame.step + 1),
        p.switches.len(),
        reason.map(|r| format!(": {r}")).unwrap_or_default()
    ));
}
