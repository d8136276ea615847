//! The one-step rolling motion primitive (paper Sec. III-A), generated on flat ground for one
//! [`Roll`]: the nominal shape standing on face (c, a, b), rolling over edge (a, b) so that the
//! node `front` (the third node of the other face on that edge) lands on the mirror image of
//! c across the edge. For the octahedron: face (0, 1, 2) over edge (1, 2), node 3 landing;
//! the phases below are written in those labels.
//!
//! Each step of length `dt` sets the node velocity xdot as the solution of eq. (5),
//! min ||xdot - k (d - Lap x)||, where Lap is the graph Laplacian of the truss and d sums, at
//! each node, L_nom times the unit vectors of its members (so d - Lap x pulls every member
//! back toward L_nom; k = `shape_gain`), subject to: ground nodes fixed, and the centre of
//! mass velocity the phase asks for (M xdot = v_C, eq. 2). Four phases:
//! 1. moving: v_C toward the next support centre at `com_speed` until the centre of mass is
//!    within `stability_margin + margin_buffer` of the edge (1, 2);
//! 2. landing: v_C = 0; node 3 is brought to its landing point along the arc around edge
//!    (1, 2) at `node_speed` (the path nearest its landing point that keeps members 3-1 and
//!    3-2 at their length), the other free nodes follow eq. (5);
//! 3. transient: four ground nodes; v_C toward the next centre until the centre of mass is
//!    `stability_margin + margin_buffer` inside the new polygon (1, 2, 3);
//! 4. returning: the nodes off the new face (0, 4, 5) move straight toward the nominal pose
//!    on the new face at up to `node_speed`.
//!
//! The last pose is the first one relabelled (0 <-> 3) and mirrored across the edge, so
//! primitives chain. A truss whose landing leaves no free node to hold the centre of mass (the
//! tetrahedron: its one free node is the one that lands) has no primitive.

use glam::{DVec2, DVec3};
use nalgebra::{DMatrix, DVector};
use vtt_robot::rolls::Roll;
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_schemas::Phase;

/// Parameters of the primitive (TOML params of `mpt-primitive`).
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveParams {
    /// Integration step, seconds.
    pub dt: f64,
    /// Centre of mass speed in the moving and transient phases, m/s.
    pub com_speed: f64,
    /// Largest node speed in the landing and returning phases, m/s.
    pub node_speed: f64,
    /// Gain k of the shape-restoring term of eq. (5), 1/s.
    pub shape_gain: f64,
    /// Extra distance beyond the stability margin at which the moving and transient phases
    /// end, metres.
    pub margin_buffer: f64,
    /// Frame budget of one primitive.
    pub max_frames: usize,
}

impl Default for PrimitiveParams {
    fn default() -> Self {
        Self {
            dt: 0.1,
            com_speed: 0.2,
            node_speed: 0.4,
            shape_gain: 2.0,
            margin_buffer: 0.02,
            max_frames: 5000,
        }
    }
}

/// One frame of a primitive or trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Phase.
    pub phase: Phase,
    /// Ground nodes in this frame.
    pub ground: Vec<usize>,
    /// Node positions, metres.
    pub nodes: Vec<DVec3>,
}

/// The primitive u(t): frames `dt` apart, first = x_ini, last = x_fin.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// The frames.
    pub frames: Vec<Frame>,
    /// Seconds between frames.
    pub dt: f64,
    /// The roll it makes, in the robot's labels.
    pub roll: Roll,
}

/// Signed distance of `c` from the line through `a`, `b`, positive on the side of `inside`.
fn side_distance(a: DVec2, b: DVec2, inside: DVec2, c: DVec2) -> f64 {
    let e = b - a;
    let s = e.perp_dot(c - a) / e.length();
    if e.perp_dot(inside - a) >= 0.0 {
        s
    } else {
        -s
    }
}

/// Why the primitive could not be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("motion primitive: {0}")]
pub struct PrimitiveError(pub String);

struct Step<'a> {
    robot: &'a Robot,
    params: &'a PrimitiveParams,
}

impl Step<'_> {
    /// Solves eq. (5) for one velocity: free-node velocities closest to the shape term, with
    /// centre of mass velocity `vc`; node `given` (if any) moves at the given velocity.
    fn velocity(
        &self,
        x: &[DVec3],
        ground: &[usize],
        vc: Option<DVec2>,
        given: Option<(usize, DVec3)>,
    ) -> Result<Vec<DVec3>, PrimitiveError> {
        let robot = self.robot;
        let n = robot.n();
        let l_nom = robot.config.l_nom;
        let free: Vec<usize> = (0..n)
            .filter(|i| !ground.contains(i) && given.is_none_or(|(g, _)| g != *i))
            .collect();
        // Shape term r = k (d - Lap x): for each member, (L_nom - l) along it, at both ends.
        let mut r = vec![DVec3::ZERO; n];
        for &[a, b] in &robot.topology.members {
            let d = x[a] - x[b];
            let l = d.length();
            let u = d / l;
            r[a] += u * (l_nom - l);
            r[b] -= u * (l_nom - l);
        }
        if vc.is_some() && free.is_empty() {
            return Err(PrimitiveError(match given {
                Some((g, _)) => {
                    format!("while node {g} lands no free node is left to hold the centre of mass")
                }
                None => "no free node is left to move the centre of mass".into(),
            }));
        }
        let nf = 3 * free.len();
        let rows = if vc.is_some() { 2 } else { 0 };
        let mut kkt = DMatrix::zeros(nf + rows, nf + rows);
        let mut rhs = DVector::zeros(nf + rows);
        for (i, &f) in free.iter().enumerate() {
            let t = r[f] * self.params.shape_gain;
            for k in 0..3 {
                kkt[(3 * i + k, 3 * i + k)] = 1.0;
                rhs[3 * i + k] = t[k];
            }
        }
        let total: f64 = (0..n).map(|i| robot.lumped_mass(i)).sum();
        if let Some(mut v) = vc {
            if let Some((g, vg)) = given {
                v -= vg.truncate() * (robot.lumped_mass(g) / total);
            }
            for (i, &f) in free.iter().enumerate() {
                let w = robot.lumped_mass(f) / total;
                for k in 0..2 {
                    kkt[(nf + k, 3 * i + k)] = w;
                    kkt[(3 * i + k, nf + k)] = w;
                }
            }
            rhs[nf] = v.x;
            rhs[nf + 1] = v.y;
        }
        let sol = kkt
            .lu()
            .solve(&rhs)
            .ok_or_else(|| PrimitiveError("singular velocity problem".into()))?;
        let mut v = vec![DVec3::ZERO; n];
        for (i, &f) in free.iter().enumerate() {
            v[f] = DVec3::new(sol[3 * i], sol[3 * i + 1], sol[3 * i + 2]);
        }
        if let Some((g, vg)) = given {
            v[g] = vg;
        }
        Ok(v)
    }
}

/// The state of [`Primitive::generate`] through the four phases of eq. (5).
struct Generator<'a> {
    step: Step<'a>,
    roll: Roll,
    /// Horizontal unit direction from the centre of mass to the next support's centre.
    dir: DVec2,
    /// Distance past an edge at which the centre of mass stops, m.
    stop_at: f64,
    frames: Vec<Frame>,
    /// Current pose, metres.
    x: Vec<DVec3>,
}

impl Generator<'_> {
    fn push(&mut self, phase: Phase, ground: &[usize]) -> Result<(), PrimitiveError> {
        let max = self.step.params.max_frames;
        if self.frames.len() >= max {
            return Err(PrimitiveError(format!(
                "more than {max} frames (stuck in the {} phase)",
                phase_name(phase)
            )));
        }
        self.frames.push(Frame {
            phase,
            ground: ground.to_vec(),
            nodes: self.x.clone(),
        });
        Ok(())
    }

    fn advance(&mut self, v: &[DVec3]) {
        let dt = self.step.params.dt;
        for (q, dv) in self.x.iter_mut().zip(v) {
            *q += *dv * dt;
        }
    }

    /// 1. Moving: the centre of mass toward the next support centre.
    fn moving(&mut self) -> Result<(), PrimitiveError> {
        let (robot, params) = (self.step.robot, self.step.params);
        let start = self.roll.start;
        let [p0, p1, p2] = start.map(|i| self.frames[0].nodes[i].truncate());
        loop {
            let c = robot.com(&self.x).truncate();
            let left = side_distance(p1, p2, p0, c) - self.stop_at;
            if left <= 1e-12 {
                return Ok(());
            }
            let speed = params.com_speed.min(left / params.dt);
            let v = self
                .step
                .velocity(&self.x, &start, Some(self.dir * speed), None)?;
            self.advance(&v);
            self.push(Phase::Moving, &start)?;
        }
    }

    /// 2. Landing: centre of mass held, node 3 along the arc around edge (1, 2).
    fn landing(&mut self, landing: DVec3) -> Result<(), PrimitiveError> {
        let params = self.step.params;
        let dt = params.dt;
        let (start, front) = (self.roll.start, self.roll.front);
        let axis = (self.x[start[2]] - self.x[start[1]]).normalize();
        let hinge = (self.x[start[1]] + self.x[start[2]]) / 2.0;
        let arm = |q: DVec3| q - hinge - axis * axis.dot(q - hinge);
        let along = |q: DVec3| axis.dot(q - hinge);
        loop {
            let at = self.x[front];
            let (now, goal) = (arm(at), arm(landing));
            let left = now.cross(goal).dot(axis).atan2(now.dot(goal));
            if left.abs() < 1e-12 && at.distance(landing) < 1e-12 {
                self.x[front] = landing;
                return Ok(());
            }
            // Turn about the edge at `node_speed`, closing the radius and axial offset to the
            // landing point's in proportion (the moving phase may have bent members 3-1, 3-2).
            let radius = now.length();
            let turn = left.signum() * (params.node_speed * dt / radius).min(left.abs());
            let f = if left.abs() > 1e-12 { turn / left } else { 1.0 };
            let r = radius + (goal.length() - radius) * f;
            let a = along(at) + (along(landing) - along(at)) * f;
            let next =
                hinge + axis * a + (glam::DQuat::from_axis_angle(axis, turn) * now).normalize() * r;
            let next = if (f - 1.0).abs() < 1e-12 {
                landing
            } else {
                next
            };
            let v3 = (next - at) / dt;
            let v = self
                .step
                .velocity(&self.x, &start, Some(DVec2::ZERO), Some((front, v3)))?;
            self.advance(&v);
            self.x[front] = next;
            // The frame in which node 3 touches down already has it in contact.
            let four = self.roll.four();
            let contact: &[usize] = if next == landing { &four } else { &start };
            self.push(Phase::Landing, contact)?;
        }
    }

    /// 3. Transient: four ground nodes, the centre of mass into the new polygon.
    fn transient(&mut self, landing: DVec3) -> Result<(), PrimitiveError> {
        let (robot, params) = (self.step.robot, self.step.params);
        let (four, start) = (self.roll.four(), self.roll.start);
        let [p1, p2] = [start[1], start[2]].map(|i| self.frames[0].nodes[i].truncate());
        let pl = landing.truncate();
        loop {
            let c = robot.com(&self.x).truncate();
            let left = self.stop_at - side_distance(p1, p2, pl, c);
            if left <= 1e-12 {
                return Ok(());
            }
            let speed = params.com_speed.min(left / params.dt);
            let v = self
                .step
                .velocity(&self.x, &four, Some(self.dir * speed), None)?;
            self.advance(&v);
            self.push(Phase::Transient, &four)?;
        }
    }

    /// 4. Returning: the nodes off the new face (0, 4, 5) straight to the nominal pose on it.
    fn returning(&mut self, final_pose: &[DVec3]) -> Result<(), PrimitiveError> {
        let params = self.step.params;
        let end = self.roll.end();
        let off: Vec<usize> = (0..self.x.len()).filter(|i| !end.contains(i)).collect();
        loop {
            let mut moved = false;
            for &i in &off {
                let to = final_pose[i] - self.x[i];
                let d = to.length();
                if d > 1e-12 {
                    let s = (params.node_speed * params.dt).min(d);
                    self.x[i] += to / d * s;
                    moved = true;
                }
            }
            if !moved {
                return Ok(());
            }
            self.push(Phase::Returning, &end)?;
        }
    }
}

fn phase_name(p: Phase) -> &'static str {
    p.name()
}

impl Primitive {
    /// Generates the primitive of [`Roll::first`] for `robot` with the stability margin
    /// of `cons`.
    pub fn generate(
        robot: &Robot,
        cons: &ConstraintsConfig,
        params: &PrimitiveParams,
    ) -> Result<Self, PrimitiveError> {
        let roll = Roll::first(robot)
            .ok_or_else(|| PrimitiveError("the rest face has no neighbour to roll onto".into()))?;
        Self::generate_roll(robot, cons, params, roll, robot.nominal_pose())
    }

    /// Generates the primitive of `roll` starting from `x`, the nominal shape standing on
    /// `roll.start` on flat ground (z = 0).
    pub fn generate_roll(
        robot: &Robot,
        cons: &ConstraintsConfig,
        params: &PrimitiveParams,
        roll: Roll,
        x: Vec<DVec3>,
    ) -> Result<Self, PrimitiveError> {
        let [c, a, b] = roll.start;
        let landing = x[a] + x[b] - x[c];
        let final_pose = vtt_robot::polygon::find_pose(robot, &[x[a], landing, x[b]], &roll.end());
        let (p1, p2) = (x[a].truncate(), x[b].truncate());
        let next_centre = (p1 + p2 + landing.truncate()) / 3.0;
        let mut g = Generator {
            step: Step { robot, params },
            roll,
            dir: (next_centre - robot.com(&x).truncate()).normalize(),
            stop_at: cons.stability_margin + params.margin_buffer,
            frames: vec![Frame {
                phase: Phase::Moving,
                ground: roll.start.to_vec(),
                nodes: x.clone(),
            }],
            x,
        };
        g.moving()?;
        g.landing(landing)?;
        g.transient(landing)?;
        g.returning(&final_pose)?;
        Ok(Self {
            frames: g.frames,
            dt: params.dt,
            roll,
        })
    }

    /// First pose x_ini.
    pub fn first(&self) -> &[DVec3] {
        &self.frames[0].nodes
    }

    /// Last pose x_fin.
    pub fn last(&self) -> &[DVec3] {
        &self.frames[self.frames.len() - 1].nodes
    }
}
