//! The statics cone program (paper eq. 4).
//!
//! Unknowns X: the forces F_{n,1}, F_{n,2} that the two end nodes apply to every member n
//! (end 1 is the member's first node), then the ground reaction F_{R,i} of every ground node,
//! all in newtons, world frame. Equalities A_f X = B_f:
//! - force balance of each member under its weight w_n: F_{n,1} + F_{n,2} + w_n = 0;
//! - moment balance of each member about its first node: L_n x F_{n,2} + L_CM x w_n = 0, taken
//!   along two directions perpendicular to L_n (the component along L_n is identically zero,
//!   so keeping it would make A_f rank deficient);
//! - force balance of each node: W_i - sum of F_{n,k} of its members + F_{R,i} = 0.
//!
//! Reduced form (the default, [`Formulation::Reduced`]): the two member equations fix a
//! member's end forces up to one scalar s_n. With c the centre-of-mass fraction, force balance
//! and the moment balance give F_{n,2} + c w_n = s_n u_n, so F_{n,2} = s_n u_n - c w_n and
//! F_{n,1} = -s_n u_n - (1 - c) w_n. Substituting leaves the node balances in s and F_R, and
//! 1/2 ||X||^2 = sum_n [s_n^2 + (1 - 2c)(u_n . w_n) s_n] + 1/2 sum_i ||F_{R,i}||^2 + constant:
//! the same minimiser in 12 + 3g unknowns instead of 72 + 3g.
//!
//! Objective: min ||X||, solved as min 1/2 ||X||^2 (same minimiser, a QP objective).
//! Cones: ||f_i|| <= mu N_i at each ground node, N_i = F_{R,i} . n_i along the terrain normal
//! and f_i the tangential rest: a second-order cone, or, for [`FrictionModel::Pyramid`], the
//! pyramid of `facets` planes inscribed in it (conservative by at most 1 - cos(pi/facets)).
//!
//! The axial force of member n (tension positive) is (F_{n,2} - F_{n,1}) . u_n / 2, u_n the unit
//! vector from its first to its second node. A solution is then checked against the member
//! force limits.

use crate::closed_form;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use glam::DVec3;
use thiserror::Error;
use vtt_robot::{ConstraintsConfig, Robot};

/// [`StaticsResult::solver_status`] of an answer taken from the closed form, no cone active.
pub const CLOSED_FORM: &str = "ClosedForm";

/// Largest coordinate accepted, metres: a projected map's own coordinates (UTM northings
/// reach 1e7 m) keep about 1e-8 m of resolution in the member vectors the program uses.
pub const MAX_COORDINATE: f64 = 1e8;

/// Largest distance of a node from the pose's first node, metres: beyond it the program is
/// too badly scaled to solve (found by fuzzing: a node 7e9 m away gave a "solution" out of
/// equilibrium). The program uses member vectors only, so where the pose lies does not matter.
pub const MAX_EXTENT: f64 = 1e6;

/// Largest equilibrium residual accepted, as a fraction of (1 N + the robot's weight); a
/// solution further out of balance is reported as a solver failure, not as standing.
pub const RESIDUAL_LIMIT: f64 = 1e-6;

/// How the friction cone is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionModel {
    /// The exact second-order cone ||f|| <= mu N.
    Cone,
    /// An inscribed pyramid with this many faces (>= 3).
    Pyramid {
        /// Number of faces.
        facets: usize,
    },
}

/// One statics question: the robot model's (pose in metres, world frame; ground nodes; the
/// unit terrain normal under each, in `ground`'s order; friction coefficient).
pub type StaticsProblem = vtt_robot::constraints::StaticsQuery;

/// Why a problem was refused before solving.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum StaticsError {
    /// A coordinate, normal or mu is NaN or infinite.
    #[error("non-finite input: {0}")]
    NonFinite(String),
    /// A ground node index is out of range or repeated, or there is none.
    #[error("bad ground nodes: {0}")]
    BadGround(String),
    /// Two nodes of a member coincide.
    #[error("member {member} has coincident nodes")]
    Coincident {
        /// Member index.
        member: usize,
    },
    /// A normal is not a usable direction.
    #[error("normal of ground node {0} is zero")]
    BadNormal(usize),
    /// mu is not positive.
    #[error("mu must be positive, got {0}")]
    BadMu(f64),
    /// Clarabel refused the problem data.
    #[error("solver setup: {0}")]
    Setup(String),
}

/// Why a solved pose cannot stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Infeasibility {
    /// No reactions inside the friction cones balance the robot (slip or tip).
    Friction,
    /// Member exceeds the tension limit.
    MemberTension(usize),
    /// Member exceeds the compression limit.
    MemberCompression(usize),
    /// The solver stopped without an answer.
    Solver,
}

/// The answer to a [`StaticsProblem`].
#[derive(Debug, Clone, PartialEq)]
pub struct StaticsResult {
    /// `None` when the pose stands, else why not.
    pub infeasible: Option<Infeasibility>,
    /// Member axial forces, newtons, tension positive (`None` without a solution).
    pub member_forces: Option<Vec<f64>>,
    /// Reaction at each ground node (order of `ground`), newtons.
    pub reactions: Vec<DVec3>,
    /// ||f|| / (mu N) at each ground node.
    pub friction_ratio: Vec<f64>,
    /// Largest equilibrium residual, newtons or newton-metres.
    pub residual: f64,
    /// Clarabel's status, or [`CLOSED_FORM`] when no cone was active and Clarabel was not run.
    pub solver_status: String,
}

impl StaticsResult {
    /// True when the pose stands.
    pub fn feasible(&self) -> bool {
        self.infeasible.is_none()
    }

    /// Largest friction ratio (0 without contacts).
    pub fn max_friction_ratio(&self) -> f64 {
        self.friction_ratio.iter().copied().fold(0.0, f64::max)
    }
}

/// The statics solver for one robot and its force limits.
#[derive(Debug, Clone)]
pub struct StaticsSolver {
    robot: Robot,
    limits: ConstraintsConfig,
    model: FrictionModel,
    formulation: Formulation,
    closed_form: bool,
}

/// Which unknowns the cone program is written in; both give the same member forces and
/// reactions (tested), the reduced one about a quarter of the variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Eq. (4) as written: 6 end-force components per member plus the reactions
    /// (81 unknowns for 12 members and 3 ground nodes).
    Full,
    /// One unknown per member plus the reactions (21 unknowns for 12 members and 3 ground
    /// nodes), the member balances solved in closed form (module docs).
    #[default]
    Reduced,
}

/// The cone program's equality rows and quadratic objective 1/2 x'Px + q'x (P diagonal).
struct Program {
    eq: Rows,
    p_diag: Vec<f64>,
    q: Vec<f64>,
    /// Column of the first ground reaction's x component.
    reaction_col: usize,
}

/// Two unit vectors perpendicular to `v` and to each other.
fn perpendiculars(v: DVec3) -> (DVec3, DVec3) {
    let u = v.normalize();
    let a = u.any_orthonormal_vector();
    (a, u.cross(a))
}

/// Sparse rows collected as triplets.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn row(&mut self, entries: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(j, v) in entries {
            if v != 0.0 {
                self.i.push(r);
                self.j.push(j);
                self.v.push(v);
            }
        }
        self.b.push(rhs);
    }

    fn len(&self) -> usize {
        self.b.len()
    }

    /// Largest |b - A x| over the first `n_eq` rows (the equalities).
    fn residual(&self, x: &[f64], n_eq: usize) -> f64 {
        let mut res = self.b[..n_eq].to_vec();
        for ((&i, &j), &v) in self.i.iter().zip(&self.j).zip(&self.v) {
            if i < n_eq {
                res[i] -= v * x[j];
            }
        }
        res.iter().fold(0.0f64, |m, r| m.max(r.abs()))
    }

    /// True when s = b - A x lies in `cones` (the rows in order; zero cones are not checked:
    /// they are the equalities, see [`Self::residual`]).
    fn inside(&self, x: &[f64], cones: &[SupportedConeT<f64>]) -> bool {
        let mut s = self.b.clone();
        for ((&i, &j), &v) in self.i.iter().zip(&self.j).zip(&self.v) {
            s[i] -= v * x[j];
        }
        let mut at = 0;
        cones.iter().all(|cone| match *cone {
            SupportedConeT::ZeroConeT(n) => {
                at += n;
                true
            }
            SupportedConeT::SecondOrderConeT(n) => {
                let c = &s[at..at + n];
                at += n;
                c[0] >= c[1..].iter().map(|v| v * v).sum::<f64>().sqrt()
            }
            SupportedConeT::NonnegativeConeT(n) => {
                at += n;
                s[at - n..at].iter().all(|&v| v >= 0.0)
            }
            _ => false,
        })
    }
}

impl StaticsSolver {
    /// A solver for `robot` with the force limits of `limits`.
    pub fn new(robot: Robot, limits: ConstraintsConfig, model: FrictionModel) -> Self {
        Self {
            robot,
            limits,
            model,
            formulation: Formulation::default(),
            closed_form: true,
        }
    }

    /// The same solver with (`true`, the default) or without the closed-form attempt before
    /// Clarabel (module [`crate::closed_form`]): the answers agree within Clarabel's
    /// tolerance (tested); the closed form's is exact.
    pub fn with_closed_form(mut self, closed_form: bool) -> Self {
        self.closed_form = closed_form;
        self
    }

    /// The same solver writing the program in `formulation`.
    pub fn with_formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    fn validate(&self, p: &StaticsProblem) -> Result<(), StaticsError> {
        let n = self.robot.n();
        if p.pose.len() != n {
            return Err(StaticsError::BadGround(format!(
                "pose has {} nodes, robot {n}",
                p.pose.len()
            )));
        }
        if let Some(i) = p.pose.iter().position(|q| !q.is_finite()) {
            return Err(StaticsError::NonFinite(format!(
                "node {i} at {}",
                p.pose[i]
            )));
        }
        if let Some(i) = p
            .pose
            .iter()
            .position(|q| q.abs().max_element() > MAX_COORDINATE)
        {
            return Err(StaticsError::NonFinite(format!(
                "node {i} at {} is beyond {MAX_COORDINATE} m",
                p.pose[i]
            )));
        }
        if let Some(i) = (p.pose.iter()).position(|q| q.distance(p.pose[0]) > MAX_EXTENT) {
            return Err(StaticsError::NonFinite(format!(
                "node {i} at {} is beyond {MAX_EXTENT} m of node 0",
                p.pose[i]
            )));
        }
        if !p.mu.is_finite() {
            return Err(StaticsError::NonFinite(format!("mu = {}", p.mu)));
        }
        if p.mu <= 0.0 {
            return Err(StaticsError::BadMu(p.mu));
        }
        if p.ground.is_empty() || p.ground.len() != p.normals.len() {
            return Err(StaticsError::BadGround(format!(
                "{} ground nodes with {} normals",
                p.ground.len(),
                p.normals.len()
            )));
        }
        for (k, &g) in p.ground.iter().enumerate() {
            if g >= n || p.ground[..k].contains(&g) {
                return Err(StaticsError::BadGround(format!(
                    "node {g} is out of range or repeated"
                )));
            }
            let nrm = p.normals[k];
            if !nrm.is_finite() {
                return Err(StaticsError::NonFinite(format!("normal of node {g}")));
            }
            if nrm.length() < 1e-9 {
                return Err(StaticsError::BadNormal(g));
            }
        }
        for (m, &[a, b]) in self.robot.topology.members.iter().enumerate() {
            if p.pose[a].distance(p.pose[b]) < 1e-9 {
                return Err(StaticsError::Coincident { member: m });
            }
        }
        Ok(())
    }

    /// Solves eq. (4) for `p` and checks the member force limits. The program is built with
    /// the ground nodes in ascending order, whatever their order in `p` (reactions and
    /// friction ratios are returned in `p`'s order), so the answer does not depend on how a
    /// caller lists them: the wire carries them as a mask.
    pub fn solve(&self, p: &StaticsProblem) -> Result<StaticsResult, StaticsError> {
        self.validate(p)?;
        let mut order: Vec<usize> = (0..p.ground.len()).collect();
        order.sort_by_key(|&k| p.ground[k]);
        let sorted = StaticsProblem {
            pose: p.pose.clone(),
            ground: order.iter().map(|&k| p.ground[k]).collect(),
            normals: order.iter().map(|&k| p.normals[k]).collect(),
            mu: p.mu,
        };
        let program = match self.formulation {
            Formulation::Full => self.full_program(&sorted),
            Formulation::Reduced => self.reduced_program(&sorted),
        };
        let mut r = self.solve_program(&sorted, program)?;
        unsort(&mut r.friction_ratio, &order);
        unsort(&mut r.reactions, &order);
        Ok(r)
    }

    /// Eq. (4) as written: six end-force unknowns per member, then the reactions.
    fn full_program(&self, p: &StaticsProblem) -> Program {
        let robot = &self.robot;
        let cfg = &robot.config;
        let members = &robot.topology.members;
        let nm = members.len();
        let f1 = |m: usize, k: usize| 6 * m + k;
        let f2 = |m: usize, k: usize| 6 * m + 3 + k;
        let rr = |g: usize, k: usize| 6 * nm + 3 * g + k;
        let wm = self.member_weight();
        let wn = self.node_weight();

        let mut eq = Rows::default();
        for (m, &[a, b]) in members.iter().enumerate() {
            for k in 0..3 {
                eq.row(&[(f1(m, k), 1.0), (f2(m, k), 1.0)], -wm[k]);
            }
            let l = p.pose[b] - p.pose[a];
            let lcm = l * cfg.member_com_fraction;
            let (e1, e2) = perpendiculars(l);
            for e in [e1, e2] {
                // e . (L x F2) = F2 . (e x L)
                let c = e.cross(l);
                eq.row(
                    &[(f2(m, 0), c.x), (f2(m, 1), c.y), (f2(m, 2), c.z)],
                    -e.dot(lcm.cross(wm)),
                );
            }
        }
        for node in 0..robot.n() {
            for k in 0..3 {
                let mut entries = Vec::new();
                for (m, &[a, b]) in members.iter().enumerate() {
                    if a == node {
                        entries.push((f1(m, k), -1.0));
                    } else if b == node {
                        entries.push((f2(m, k), -1.0));
                    }
                }
                if let Some(g) = p.ground.iter().position(|&g| g == node) {
                    entries.push((rr(g, k), 1.0));
                }
                eq.row(&entries, -wn[k]);
            }
        }
        let nv = 6 * nm + 3 * p.ground.len();
        Program {
            eq,
            p_diag: vec![1.0; nv],
            q: vec![0.0; nv],
            reaction_col: 6 * nm,
        }
    }

    /// Eq. (4) with the member balances solved by hand (module docs): one unknown s_n per
    /// member, then the reactions. Same minimiser as [`Self::full_program`].
    fn reduced_program(&self, p: &StaticsProblem) -> Program {
        let robot = &self.robot;
        let c = robot.config.member_com_fraction;
        let members = &robot.topology.members;
        let nm = members.len();
        let rr = |g: usize, k: usize| nm + 3 * g + k;
        let wm = self.member_weight();
        let wn = self.node_weight();
        let units: Vec<DVec3> = members
            .iter()
            .map(|&[a, b]| (p.pose[b] - p.pose[a]).normalize())
            .collect();
        let mut eq = Rows::default();
        for node in 0..robot.n() {
            for k in 0..3 {
                let mut entries = Vec::new();
                let mut rhs = -wn[k];
                for (m, &[a, b]) in members.iter().enumerate() {
                    if a == node {
                        // -F_{n,1} = s u + (1 - c) w
                        entries.push((m, units[m][k]));
                        rhs -= (1.0 - c) * wm[k];
                    } else if b == node {
                        // -F_{n,2} = -s u + c w
                        entries.push((m, -units[m][k]));
                        rhs -= c * wm[k];
                    }
                }
                if let Some(g) = p.ground.iter().position(|&g| g == node) {
                    entries.push((rr(g, k), 1.0));
                }
                eq.row(&entries, rhs);
            }
        }
        let nv = nm + 3 * p.ground.len();
        let mut p_diag = vec![1.0; nv];
        let mut q = vec![0.0; nv];
        for m in 0..nm {
            // 1/2 (|F_{n,1}|^2 + |F_{n,2}|^2) = s^2 + (1 - 2c)(u . w) s + constant
            p_diag[m] = 2.0;
            q[m] = (1.0 - 2.0 * c) * units[m].dot(wm);
        }
        Program {
            eq,
            p_diag,
            q,
            reaction_col: nm,
        }
    }

    fn member_weight(&self) -> DVec3 {
        let cfg = &self.robot.config;
        DVec3::new(0.0, 0.0, -cfg.member_mass * cfg.gravity)
    }

    fn node_weight(&self) -> DVec3 {
        let cfg = &self.robot.config;
        DVec3::new(0.0, 0.0, -cfg.node_mass * cfg.gravity)
    }

    /// Axial force of member `m` (tension positive) from the solution `x`.
    fn axial(&self, p: &StaticsProblem, x: &[f64], m: usize) -> f64 {
        let [a, b] = self.robot.topology.members[m];
        let u = (p.pose[b] - p.pose[a]).normalize();
        match self.formulation {
            Formulation::Full => {
                let v3 = |o: usize| DVec3::new(x[o], x[o + 1], x[o + 2]);
                (v3(6 * m + 3) - v3(6 * m)).dot(u) / 2.0
            }
            Formulation::Reduced => {
                let c = self.robot.config.member_com_fraction;
                x[m] + (1.0 - 2.0 * c) * self.member_weight().dot(u) / 2.0
            }
        }
    }

    fn solve_program(
        &self,
        p: &StaticsProblem,
        program: Program,
    ) -> Result<StaticsResult, StaticsError> {
        let Program {
            eq,
            p_diag,
            q,
            reaction_col,
        } = program;
        let n_eq = eq.len();
        let mut all = eq;
        let cones = self.friction_rows(p, reaction_col, &mut all);
        let limit = RESIDUAL_LIMIT * (1.0 + self.robot.weight());
        if self.closed_form {
            let triplets = (&all.i[..], &all.j[..], &all.v[..]);
            let x = closed_form::equality_qp(n_eq, triplets, &all.b[..n_eq], &p_diag, &q)
                .map(|x| (all.residual(&x, n_eq), x))
                .filter(|(residual, x)| *residual <= limit && all.inside(x, &cones));
            if let Some((residual, x)) = x {
                return Ok(self.evaluate(p, &x, reaction_col, residual, CLOSED_FORM));
            }
        }
        let nv = p_diag.len();
        let a = CscMatrix::new_from_triplets(
            all.len(),
            nv,
            all.i.clone(),
            all.j.clone(),
            all.v.clone(),
        );
        let pm = CscMatrix::new_from_triplets(nv, nv, (0..nv).collect(), (0..nv).collect(), p_diag);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_feas(1e-10)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .max_threads(1)
            .build()
            .map_err(|e| StaticsError::Setup(format!("{e:?}")))?;
        let mut solver = DefaultSolver::new(&pm, &q, &a, &all.b, &cones, settings)
            .map_err(|e| StaticsError::Setup(format!("{e:?}")))?;
        solver.solve();
        let status = solver.solution.status;
        let solver_status = format!("{status:?}");
        let failed = |why| StaticsResult {
            infeasible: Some(why),
            member_forces: None,
            reactions: vec![],
            friction_ratio: vec![],
            residual: f64::NAN,
            solver_status: solver_status.clone(),
        };
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Ok(failed(Infeasibility::Friction))
            }
            _ => return Ok(failed(Infeasibility::Solver)),
        }
        let x = &solver.solution.x;
        let residual = all.residual(x, n_eq);
        if residual > limit {
            // The interior-point method stopped short of equilibrium (badly scaled poses).
            return Ok(failed(Infeasibility::Solver));
        }
        Ok(self.evaluate(p, x, reaction_col, residual, &solver_status))
    }

    /// Appends the friction rows of every ground node to `rows` (cone coordinates s = b - A x,
    /// so A holds them negated) and returns the cones of all rows, the equalities first.
    fn friction_rows(
        &self,
        p: &StaticsProblem,
        reaction_col: usize,
        rows: &mut Rows,
    ) -> Vec<SupportedConeT<f64>> {
        let rr = |g: usize, k: usize| reaction_col + 3 * g + k;
        let mut cones = vec![SupportedConeT::ZeroConeT(rows.len())];
        for (g, &nrm) in p.normals.iter().enumerate() {
            let nrm = nrm.normalize();
            let (t1, t2) = perpendiculars(nrm);
            let cols = |v: DVec3| [(rr(g, 0), -v.x), (rr(g, 1), -v.y), (rr(g, 2), -v.z)];
            match self.model {
                FrictionModel::Cone => {
                    rows.row(&cols(nrm * p.mu), 0.0);
                    rows.row(&cols(t1), 0.0);
                    rows.row(&cols(t2), 0.0);
                    cones.push(SupportedConeT::SecondOrderConeT(3));
                }
                FrictionModel::Pyramid { facets } => {
                    let k = facets.max(3);
                    let inner = p.mu * (std::f64::consts::PI / k as f64).cos();
                    for j in 0..k {
                        let th = 2.0 * std::f64::consts::PI * j as f64 / k as f64;
                        let d = t1 * th.cos() + t2 * th.sin();
                        rows.row(&cols(nrm * inner - d), 0.0);
                    }
                    cones.push(SupportedConeT::NonnegativeConeT(k));
                }
            }
        }
        cones
    }

    /// Member forces, reactions, friction ratios and the limit check of the solution `x`.
    fn evaluate(
        &self,
        p: &StaticsProblem,
        x: &[f64],
        reaction_col: usize,
        residual: f64,
        solver_status: &str,
    ) -> StaticsResult {
        let rr = |g: usize, k: usize| reaction_col + 3 * g + k;
        let forces: Vec<f64> = (0..self.robot.topology.members.len())
            .map(|m| self.axial(p, x, m))
            .collect();
        let reactions: Vec<DVec3> = (0..p.ground.len())
            .map(|g| DVec3::new(x[rr(g, 0)], x[rr(g, 1)], x[rr(g, 2)]))
            .collect();
        let friction_ratio = reactions
            .iter()
            .zip(&p.normals)
            .map(|(r, n)| {
                let n = n.normalize();
                let normal = r.dot(n);
                let tangential = (*r - n * normal).length();
                if normal > 1e-12 {
                    tangential / (p.mu * normal)
                } else if tangential < 1e-9 {
                    0.0
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let mut infeasible = None;
        let mut worst = 0.0;
        for (m, &f) in forces.iter().enumerate() {
            let over_t = f - self.limits.f_tens;
            let over_c = -f - self.limits.f_comp;
            if over_t > worst {
                worst = over_t;
                infeasible = Some(Infeasibility::MemberTension(m));
            }
            if over_c > worst {
                worst = over_c;
                infeasible = Some(Infeasibility::MemberCompression(m));
            }
        }
        StaticsResult {
            infeasible,
            member_forces: Some(forces),
            reactions,
            friction_ratio,
            residual,
            solver_status: solver_status.to_string(),
        }
    }
}

/// Puts `v`, listed in sorted order (`v[j]` belongs to entry `order[j]`), back in the
/// original order; empty `v` (no solution) stays empty.
fn unsort<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
    if v.len() != order.len() {
        return;
    }
    let mut out = v.clone();
    for (j, &k) in order.iter().enumerate() {
        out[k] = v[j];
    }
    *v = out;
}

impl vtt_robot::constraints::StaticsOracle for StaticsSolver {
    fn mu(&self) -> f64 {
        self.limits.mu
    }

    fn forces_with_mu(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
        mu: f64,
    ) -> Result<vtt_robot::constraints::ForceState, String> {
        let r = self
            .solve(&StaticsProblem {
                pose: pose.to_vec(),
                ground: ground.to_vec(),
                normals: normals.to_vec(),
                mu,
            })
            .map_err(|e| e.to_string())?;
        Ok(r.force_state())
    }
}

impl StaticsResult {
    /// What the force constraints need of this result.
    pub fn force_state(&self) -> vtt_robot::constraints::ForceState {
        vtt_robot::constraints::ForceState {
            member_forces: match self.infeasible {
                Some(Infeasibility::Friction) | Some(Infeasibility::Solver) => None,
                _ => self.member_forces.clone(),
            },
            max_friction_ratio: self.max_friction_ratio(),
        }
    }
}
