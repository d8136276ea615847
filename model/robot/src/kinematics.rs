//! Kinematics of the truss (paper Sec. II-A).
//!
//! Node positions are `&[DVec3]` (world frame, metres, z up). The node vector x of eq. (1)
//! stacks all x coordinates, then all y, then all z: coordinate k of node i is `x[k * n + i]`
//! ([`xi`]). Both Jacobians use that column order.

use glam::DVec3;
use nalgebra::{DMatrix, DVector};

use crate::{RobotConfig, Topology};

/// Index of coordinate `k` (0 = x, 1 = y, 2 = z) of node `node` in the node vector x (eq. 1).
pub fn xi(n: usize, node: usize, k: usize) -> usize {
    k * n + node
}

/// dL/dx of `members`: row m holds `units[m]`, the unit vector u of member (a, b) from a to
/// b, -u at node a's columns and +u at node b's; `col(node, k)` is the column of coordinate k
/// of `node` among `cols` (`None`: not a variable).
pub fn length_jacobian(
    members: &[[usize; 2]],
    units: &[DVec3],
    cols: usize,
    col: impl Fn(usize, usize) -> Option<usize>,
) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(members.len(), cols);
    for (row, (&[a, b], u)) in members.iter().zip(units).enumerate() {
        for k in 0..3 {
            if let Some(cb) = col(b, k) {
                j[(row, cb)] = u[k];
            }
            if let Some(ca) = col(a, k) {
                j[(row, ca)] = -u[k];
            }
        }
    }
    j
}

/// Stacks node positions into the node vector x of eq. (1).
pub fn to_x(p: &[DVec3]) -> DVector<f64> {
    let n = p.len();
    DVector::from_fn(3 * n, |r, _| p[r % n][r / n])
}

/// Node positions from the node vector x of eq. (1).
pub fn from_x(x: &DVector<f64>) -> Vec<DVec3> {
    let n = x.len() / 3;
    (0..n)
        .map(|i| DVec3::new(x[i], x[n + i], x[2 * n + i]))
        .collect()
}

/// The robot: topology plus masses, with the lumped mass each node carries for the centre of
/// mass (its own mass plus its share of every member at it).
#[derive(Debug, Clone)]
pub struct Robot {
    /// Nodes and members.
    pub topology: Topology,
    /// The `[robot]` section.
    pub config: RobotConfig,
    /// Mass attributed to each node for the centre of mass, kg.
    lumped_mass: Vec<f64>,
    /// Total mass, kg.
    total_mass: f64,
    /// The nominal shape ([`crate::shape`]), in no particular placement, metres.
    shape: Vec<DVec3>,
    /// The face the nominal pose stands on, counter-clockwise seen from above.
    rest_face: [usize; 3],
    /// The nominal shape standing on `rest_face` ([`Self::nominal_pose`]), metres.
    nominal: Vec<DVec3>,
}

impl Robot {
    /// The robot of `[robot]`.
    pub fn new(config: &RobotConfig) -> Result<Self, String> {
        config.validate()?;
        let topology = Topology::from_config(config)?;
        let mut lumped_mass = vec![config.node_mass; topology.node_count];
        for &[a, b] in &topology.members {
            lumped_mass[a] += config.member_mass * (1.0 - config.member_com_fraction);
            lumped_mass[b] += config.member_mass * config.member_com_fraction;
        }
        let total_mass = lumped_mass.iter().sum();
        let mut robot = Self {
            topology,
            config: config.clone(),
            lumped_mass,
            total_mass,
            shape: Vec::new(),
            rest_face: [0, 1, 2],
            nominal: Vec::new(),
        };
        if robot.is_octahedron() {
            robot.nominal = robot.regular_octahedron();
            robot.shape = robot.nominal.clone();
        } else {
            robot.shape = crate::shape::nominal_shape(&robot.topology, config.l_nom)?;
            robot.rest_face = robot.widest_stance();
            robot.nominal = robot.standing_on(robot.rest_face);
        }
        Ok(robot)
    }

    /// True for the octahedron of REFERENCE.md's labelling, whose nominal pose is closed form.
    pub fn is_octahedron(&self) -> bool {
        self.topology.node_count == 6
            && self.topology.members == crate::topology::octahedron_members()
    }

    /// The name of the topology: `[robot] topology`, "octahedron" for the default, else
    /// "truss of N nodes and M members".
    pub fn topology_name(&self) -> String {
        match &self.config.topology {
            Some(name) => name.clone(),
            None if self.is_octahedron() => "octahedron".into(),
            None => format!(
                "truss of {} nodes and {} members",
                self.n(),
                self.topology.members.len()
            ),
        }
    }

    /// The nominal shape in no particular placement, metres.
    pub fn shape(&self) -> &[DVec3] {
        &self.shape
    }

    /// The face the nominal pose stands on, counter-clockwise seen from above: (0, 1, 2) for
    /// the named topologies; else the first face with the largest centre-of-mass margin.
    pub fn rest_face(&self) -> [usize; 3] {
        self.rest_face
    }

    /// The nominal shape standing on `face` ([`crate::shape::standing_on`]): the face on
    /// z = 0 around the origin, `face[0]` toward +y, the body above. Metres.
    pub fn standing_on(&self, face: [usize; 3]) -> Vec<DVec3> {
        crate::shape::standing_on(&self.shape, face)
    }

    /// Signed horizontal distance, metres, from the centre of mass of `pose` to the nearest
    /// edge of the triangle of `face` (negative: outside, it tips).
    pub fn face_margin(&self, pose: &[DVec3], face: [usize; 3]) -> f64 {
        let c = self.com(pose).truncate();
        let [a, b, o] = face.map(|i| pose[i].truncate());
        let inside = (b - a).perp_dot(o - a).signum();
        [(a, b), (b, o), (o, a)]
            .iter()
            .map(|&(p, q)| inside * (q - p).perp_dot(c - p) / (q - p).length())
            .fold(f64::INFINITY, f64::min)
    }

    /// The centre-of-mass margin of the nominal shape standing on `face` on flat ground,
    /// metres ([`Self::face_margin`]): below the stability margin, the truss cannot stand on
    /// that face (8 of the gyroelongated square bipyramid's 16 faces tip it over).
    pub fn nominal_margin(&self, face: [usize; 3]) -> f64 {
        self.face_margin(&self.standing_on(face), face)
    }

    /// The first face whose standing pose has the largest centre-of-mass margin (to 1e-9 m),
    /// its nodes counter-clockwise seen from above in that pose.
    fn widest_stance(&self) -> [usize; 3] {
        let faces = &self.topology.faces;
        let margins: Vec<f64> = faces.iter().map(|&f| self.nominal_margin(f)).collect();
        let best = margins.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let k = margins.iter().position(|&m| m >= best - 1e-9).unwrap_or(0);
        self.counter_clockwise(faces[k])
    }

    /// `face` ordered counter-clockwise seen from above when the nominal shape stands on it.
    pub fn counter_clockwise(&self, [a, b, c]: [usize; 3]) -> [usize; 3] {
        let p = self.standing_on([a, b, c]);
        if (p[b] - p[a]).truncate().perp_dot((p[c] - p[a]).truncate()) >= 0.0 {
            [a, b, c]
        } else {
            [a, c, b]
        }
    }

    /// Number of nodes.
    pub fn n(&self) -> usize {
        self.topology.node_count
    }

    /// Total weight, newtons.
    pub fn weight(&self) -> f64 {
        self.total_mass * self.config.gravity
    }

    /// Mass attributed to node `i` for the centre of mass, kg.
    pub fn lumped_mass(&self, i: usize) -> f64 {
        self.lumped_mass[i]
    }

    /// The nominal pose: the nominal shape standing on [`Self::rest_face`], its centroid at
    /// the origin, `rest_face()[0]` toward +y (for the octahedron, face (0, 1, 2) with top
    /// node i+3 opposite bottom node i, see shared/REFERENCE.md). Metres.
    pub fn nominal_pose(&self) -> Vec<DVec3> {
        self.nominal.clone()
    }

    /// The regular octahedron standing on face (0, 1, 2), in closed form.
    fn regular_octahedron(&self) -> Vec<DVec3> {
        let l = self.config.l_nom;
        let r = l / 3f64.sqrt();
        let h = l * (2.0f64 / 3.0).sqrt();
        let at = |deg: f64, z: f64| {
            let a = deg.to_radians();
            DVec3::new(r * a.cos(), r * a.sin(), z)
        };
        vec![
            at(90.0, 0.0),
            at(210.0, 0.0),
            at(330.0, 0.0),
            at(270.0, h),
            at(30.0, h),
            at(150.0, h),
        ]
    }

    /// Member lengths L, metres, in member order.
    pub fn lengths(&self, p: &[DVec3]) -> Vec<f64> {
        self.topology
            .members
            .iter()
            .map(|&[a, b]| p[a].distance(p[b]))
            .collect()
    }

    /// Centre of mass, metres.
    pub fn com(&self, p: &[DVec3]) -> DVec3 {
        p.iter()
            .zip(&self.lumped_mass)
            .fold(DVec3::ZERO, |acc, (q, m)| acc + *q * *m)
            / self.total_mass
    }

    /// The centre-of-mass Jacobian M of eq. (2): 2 x 3n, d(x_C, y_C)/dx. Constant in x.
    pub fn com_jacobian(&self) -> DMatrix<f64> {
        let n = self.n();
        let mut m = DMatrix::zeros(2, 3 * n);
        for i in 0..n {
            let w = self.lumped_mass[i] / self.total_mass;
            m[(0, xi(n, i, 0))] = w;
            m[(1, xi(n, i, 1))] = w;
        }
        m
    }

    /// The inverse-kinematics Jacobian R of eq. (3): members x 3n, dL/dx. Row m holds the unit
    /// vector u of member (a, b) from a to b: -u at node a's columns, +u at node b's.
    pub fn ik_jacobian(&self, p: &[DVec3]) -> DMatrix<f64> {
        let n = self.n();
        let members = &self.topology.members;
        let units: Vec<DVec3> = members
            .iter()
            .map(|&[a, b]| (p[b] - p[a]).normalize_or_zero())
            .collect();
        length_jacobian(members, &units, 3 * n, |node, k| Some(xi(n, node, k)))
    }

    /// R restricted to the columns of the nodes not in `ground` (the controlled nodes).
    pub fn ik_jacobian_free(&self, p: &[DVec3], ground: &[usize]) -> DMatrix<f64> {
        let n = self.n();
        let r = self.ik_jacobian(p);
        let cols: Vec<usize> = (0..3)
            .flat_map(|k| {
                (0..n)
                    .filter(|i| !ground.contains(i))
                    .map(move |i| xi(n, i, k))
            })
            .collect();
        r.select_columns(&cols)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        Robot::new(&RobotConfig::default()).unwrap()
    }

    fn perturbed() -> Vec<DVec3> {
        let mut p = robot().nominal_pose();
        for (i, q) in p.iter_mut().enumerate() {
            *q += DVec3::new(
                0.07 * i as f64,
                -0.05 * (i % 3) as f64,
                0.03 * (i % 2) as f64,
            );
        }
        p
    }

    #[test]
    fn nominal_pose_matches_the_reference() {
        let r = robot();
        let p = r.nominal_pose();
        let expect = [
            [0.0, 1.1547, 0.0],
            [-1.0, -0.5774, 0.0],
            [1.0, -0.5774, 0.0],
            [0.0, -1.1547, 1.6330],
            [1.0, 0.5774, 1.6330],
            [-1.0, 0.5774, 1.6330],
        ];
        for (q, e) in p.iter().zip(expect) {
            for k in 0..3 {
                assert!((q[k] - e[k]).abs() < 1e-4, "{q:?} vs {e:?}");
            }
        }
        for l in r.lengths(&p) {
            assert!((l - 2.0).abs() < 1e-12);
        }
        let c = r.com(&p);
        assert!(c.truncate().length() < 1e-12 && (c.z - 0.8165).abs() < 1e-4);
        assert!((r.weight() - 294.3).abs() < 1e-9);
    }

    #[test]
    fn singular_values_match_the_reference() {
        let r = robot();
        let p = r.nominal_pose();
        let mut full: Vec<f64> = r
            .ik_jacobian(&p)
            .singular_values()
            .iter()
            .copied()
            .collect();
        full.sort_by(|a, b| b.partial_cmp(a).unwrap());
        let expect = [
            2.0, 1.732, 1.732, 1.732, 1.414, 1.414, 1.414, 1.0, 1.0, 1.0, 1.0, 1.0,
        ];
        for (s, e) in full.iter().zip(expect) {
            assert!((s - e).abs() < 1e-3, "{full:?}");
        }
        let mut free: Vec<f64> = r
            .ik_jacobian_free(&p, &[0, 1, 2])
            .singular_values()
            .iter()
            .copied()
            .collect();
        free.sort_by(|a, b| b.partial_cmp(a).unwrap());
        let expect = [
            1.811, 1.414, 1.414, 1.144, 1.144, 1.104, 0.707, 0.437, 0.437,
        ];
        for (s, e) in free.iter().zip(expect) {
            assert!((s - e).abs() < 1e-3, "{free:?}");
        }
        assert!((free[8] / free[0] - 0.241).abs() < 1e-3);
    }

    /// Central finite difference of `f` at `p` in the node-vector order of eq. (1).
    fn fd(p: &[DVec3], f: impl Fn(&[DVec3]) -> Vec<f64>) -> DMatrix<f64> {
        let x = to_x(p);
        let rows = f(p).len();
        let h = 1e-6;
        let mut j = DMatrix::zeros(rows, x.len());
        for c in 0..x.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            let (fp, fm) = (f(&from_x(&xp)), f(&from_x(&xm)));
            for r in 0..rows {
                j[(r, c)] = (fp[r] - fm[r]) / (2.0 * h);
            }
        }
        j
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let r = robot();
        let p = perturbed();
        let num_r = fd(&p, |q| r.lengths(q));
        assert!((r.ik_jacobian(&p) - num_r).amax() < 1e-8);
        let num_m = fd(&p, |q| {
            let c = r.com(q);
            vec![c.x, c.y]
        });
        assert!((r.com_jacobian() - num_m).amax() < 1e-8);
    }

    #[test]
    fn node_vector_order_is_eq_1() {
        let p = perturbed();
        let x = to_x(&p);
        assert_eq!(x[xi(6, 4, 1)], p[4].y);
        assert_eq!(x[7], p[1].y);
        assert_eq!(from_x(&x), p);
    }
}
