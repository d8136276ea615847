//! The judge's statics: eq. (4) as written, assembled here from the node positions, solved
//! exactly when no friction cone binds.
//!
//! Unknowns X: the end forces F_{n,1}, F_{n,2} the two end nodes apply to each member n
//! (newtons, world frame), then the reaction F_{R,i} of each ground node. Equalities A X = b:
//! each member's force balance under its weight w_n (3 rows) and moment balance about its first
//! node, L_n x F_{n,2} + L_CM x w_n = 0, along two unit directions perpendicular to L_n built
//! here by Gram-Schmidt from the world axis least aligned with it (the third component is
//! identically zero); each node's force balance W_i - sum F_{n,k} + F_{R,i} = 0.
//!
//! The program minimises ||X|| subject to A X = b and the friction cones. Its least-norm
//! solution without the cones, X = A^T (A A^T)^-1 b (Cholesky, nalgebra), is therefore its
//! optimum whenever that X lies inside every cone; only when a cone binds is the cone program
//! itself needed ([`solve`]).
//!
//! A plan's member forces are judged as a witness ([`witness`]), not against that optimum: the
//! statics of a truss on three or more feet are indeterminate, and any force set in
//! equilibrium, inside the cones and the limits, is a valid answer of any statics plugin.

use glam::DVec3;
use nalgebra::{DMatrix, DVector};
use vtt_statics::solve::Infeasibility;
use vtt_statics::{StaticsProblem, StaticsSolver};

use super::geometry::{Model, Surface};

/// A solution of the equalities of eq. (4) with least norm.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// Axial force of each member, newtons, tension positive: (F_{n,2} - F_{n,1}) . u_n / 2.
    pub member_forces: Vec<f64>,
    /// Reaction at each ground node, in the order given, newtons.
    pub reactions: Vec<DVec3>,
    /// Largest |A X - b|, newtons.
    pub residual: f64,
}

impl Equilibrium {
    /// Friction ratio ||f_t|| / (mu N) of each reaction with the unit normals `normals`;
    /// infinite for a reaction that pulls on the ground.
    pub fn friction_ratios(&self, normals: &[DVec3], mu: f64) -> Vec<f64> {
        friction_ratios(&self.reactions, normals, mu)
    }
}

/// Two unit vectors perpendicular to `l` and to each other.
fn perpendicular_pair(l: DVec3) -> (DVec3, DVec3) {
    let u = l.normalize();
    let axis = [DVec3::X, DVec3::Y, DVec3::Z]
        .into_iter()
        .min_by(|a, b| a.dot(u).abs().total_cmp(&b.dot(u).abs()))
        .unwrap_or(DVec3::X);
    let e1 = (axis - u * axis.dot(u)).normalize();
    (e1, u.cross(e1))
}

/// The equality rows A X = b of eq. (4) for pose `p` standing on `ground`.
fn assemble(model: &Model, p: &[DVec3], ground: &[usize]) -> (DMatrix<f64>, DVector<f64>) {
    let nm = model.members.len();
    let (rows, cols) = (5 * nm + 3 * p.len(), 6 * nm + 3 * ground.len());
    let mut a = DMatrix::zeros(rows, cols);
    let mut b = DVector::zeros(rows);
    let w_member = DVec3::new(0.0, 0.0, -model.member_mass * model.gravity);
    let w_node = DVec3::new(0.0, 0.0, -model.node_mass * model.gravity);
    let mut row = 0;
    for (m, &[i, j]) in model.members.iter().enumerate() {
        for k in 0..3 {
            a[(row, 6 * m + k)] = 1.0;
            a[(row, 6 * m + 3 + k)] = 1.0;
            b[row] = -w_member[k];
            row += 1;
        }
        let l = p[j] - p[i];
        let (e1, e2) = perpendicular_pair(l);
        for e in [e1, e2] {
            // e . (L x F2) = (e x L) . F2
            let c = e.cross(l);
            for k in 0..3 {
                a[(row, 6 * m + 3 + k)] = c[k];
            }
            b[row] = -e.dot((l * model.com_fraction).cross(w_member));
            row += 1;
        }
    }
    for node in 0..p.len() {
        for k in 0..3 {
            for (m, &[i, j]) in model.members.iter().enumerate() {
                if i == node {
                    a[(row, 6 * m + k)] = -1.0;
                }
                if j == node {
                    a[(row, 6 * m + 3 + k)] = -1.0;
                }
            }
            if let Some(g) = ground.iter().position(|&g| g == node) {
                a[(row, 6 * nm + 3 * g + k)] = 1.0;
            }
            b[row] = -w_node[k];
            row += 1;
        }
    }
    (a, b)
}

/// A A^T, summed column by column over the few rows each column touches (A is sparse: at
/// most four rows meet in a column).
fn gram(a: &DMatrix<f64>) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(a.nrows(), a.nrows());
    for col in a.column_iter() {
        let rows: Vec<(usize, f64)> = col
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, v)| (i, *v))
            .collect();
        for &(i, vi) in &rows {
            for &(j, vj) in &rows {
                g[(i, j)] += vi * vj;
            }
        }
    }
    g
}

/// The least-norm solution of eq. (4)'s equalities; `None` when they are singular (a
/// mechanism: no unique least-norm answer to compare with).
pub fn least_norm(model: &Model, p: &[DVec3], ground: &[usize]) -> Option<Equilibrium> {
    let (a, b) = assemble(model, p, ground);
    let y = gram(&a).cholesky()?.solve(&b);
    let x = a.transpose() * y;
    let residual = (&a * &x - &b).amax();
    let nm = model.members.len();
    let v3 = |o: usize| DVec3::new(x[o], x[o + 1], x[o + 2]);
    let member_forces = model
        .members
        .iter()
        .enumerate()
        .map(|(m, &[i, j])| (v3(6 * m + 3) - v3(6 * m)).dot((p[j] - p[i]).normalize()) / 2.0)
        .collect();
    let reactions = (0..ground.len()).map(|g| v3(6 * nm + 3 * g)).collect();
    Some(Equilibrium {
        member_forces,
        reactions,
        residual,
    })
}

/// The ground reactions that a set of member axial forces needs, and how far the free nodes are
/// from balance with them.
#[derive(Debug, Clone, PartialEq)]
pub struct Witness {
    /// Reaction at each ground node, in the order given, newtons: each is fixed by its node's
    /// balance (a ground node takes any force from the ground), so it is unique.
    pub reactions: Vec<DVec3>,
    /// Largest |force balance| over the nodes off the ground, newtons.
    pub residual: f64,
}

/// Member axial forces `forces` (newtons, tension positive) taken as a witness of eq. (4) for
/// pose `p` on `ground`: each member's end forces follow from its axial force and its weight
/// (F_{n,2} = s_n u_n - c w_n, F_{n,1} = -s_n u_n - (1 - c) w_n, axial force
/// s_n + (1 - 2c)(u_n . w_n) / 2), each ground node's reaction from its balance, and the
/// residual from the balances of the other nodes. `None` when `forces` has not one finite
/// value per member.
pub fn witness(model: &Model, p: &[DVec3], ground: &[usize], forces: &[f64]) -> Option<Witness> {
    if forces.len() != model.members.len() || forces.iter().any(|f| !f.is_finite()) {
        return None;
    }
    let w = DVec3::new(0.0, 0.0, -model.member_mass * model.gravity);
    let c = model.com_fraction;
    // Sum over each node of the forces it applies to its members.
    let mut applied = vec![DVec3::ZERO; p.len()];
    for (&[i, j], &axial) in model.members.iter().zip(forces) {
        let u = (p[j] - p[i]).normalize();
        let s = axial - (1.0 - 2.0 * c) * w.dot(u) / 2.0;
        applied[i] += -s * u - (1.0 - c) * w;
        applied[j] += s * u - c * w;
    }
    let w_node = DVec3::new(0.0, 0.0, -model.node_mass * model.gravity);
    // Node balance W_i - applied_i + F_R,i = 0.
    let reactions = ground.iter().map(|&g| applied[g] - w_node).collect();
    let residual = (0..p.len())
        .filter(|n| !ground.contains(n))
        .map(|n| (w_node - applied[n]).abs().max_element())
        .fold(0.0, f64::max);
    Some(Witness {
        reactions,
        residual,
    })
}

/// Friction ratio ||f_t|| / (mu N) of each reaction with the unit normals `normals`; infinite
/// for a reaction that pulls on the ground.
pub fn friction_ratios(reactions: &[DVec3], normals: &[DVec3], mu: f64) -> Vec<f64> {
    reactions
        .iter()
        .zip(normals)
        .map(|(r, n)| {
            let normal = r.dot(*n);
            let tangential = (*r - *n * normal).length();
            if normal > 0.0 {
                tangential / (mu * normal)
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

/// Most normal combinations tried for feet on edges ([`normal_choices`]).
pub const MAX_NORMAL_CHOICES: usize = 8;

/// The normals under the ground nodes of `p`, one set per way of choosing a face for each
/// foot on an edge or a vertex ([`Surface::top_normals`]), the ray's own choice first, at most
/// [`MAX_NORMAL_CHOICES`]; `None` when a node is off the terrain.
pub fn normal_choices(surface: &Surface, p: &[DVec3], ground: &[usize]) -> Option<Vec<Vec<DVec3>>> {
    let each: Vec<Vec<DVec3>> = ground
        .iter()
        .map(|&g| surface.top_normals(p[g].x, p[g].y))
        .collect();
    if each.iter().any(Vec::is_empty) {
        return None;
    }
    let mut sets: Vec<Vec<DVec3>> = vec![Vec::new()];
    for options in &each {
        let grown = sets.len() * options.len();
        let options = if grown > MAX_NORMAL_CHOICES {
            &options[..1]
        } else {
            &options[..]
        };
        sets = (sets.iter())
            .flat_map(|s| options.iter().map(move |n| [s.as_slice(), &[*n]].concat()))
            .collect();
    }
    Some(sets)
}

/// The friction ratio of each reaction on the face of its foot that holds it best (an edge
/// foot may use either face; [`normal_choices`] lists them): per foot the least ratio.
pub fn best_friction_ratios(reactions: &[DVec3], choices: &[Vec<DVec3>], mu: f64) -> Vec<f64> {
    let ratios: Vec<Vec<f64>> = choices
        .iter()
        .map(|n| friction_ratios(reactions, n, mu))
        .collect();
    (0..reactions.len())
        .map(|i| ratios.iter().map(|r| r[i]).fold(f64::INFINITY, f64::min))
        .collect()
}

/// Member forces (newtons, tension positive) and friction ratios (per ground node) of frame
/// `p` standing on `ground` with friction `mu` on `surface`: the least-norm equilibrium when it
/// fits every cone, else the cone program `cones` (Clarabel, the full eq. 4). `Err` names
/// the finding: `ground_node_off_terrain`, `friction` (no reactions inside the cones hold the
/// robot), `statics_infeasible` (the solver found no answer) or `statics_refused` (it would
/// not take the pose).
pub fn solve(
    model: &Model,
    surface: &Surface,
    mu: f64,
    cones: &mut StaticsSolver,
    p: &[DVec3],
    ground: &[usize],
) -> Result<(Vec<f64>, Vec<f64>), &'static str> {
    let choices = normal_choices(surface, p, ground).ok_or("ground_node_off_terrain")?;
    let mut first = None;
    for normals in choices {
        match solve_on(model, mu, cones, (p, ground), normals) {
            Ok(solved) => return Ok(solved),
            Err(e) => {
                first.get_or_insert(e);
            }
        }
    }
    Err(first.unwrap_or("ground_node_off_terrain"))
}

/// [`solve`] with the feet on faces of unit normals `normals`.
fn solve_on(
    model: &Model,
    mu: f64,
    cones: &mut StaticsSolver,
    (p, ground): (&[DVec3], &[usize]),
    normals: Vec<DVec3>,
) -> Result<(Vec<f64>, Vec<f64>), &'static str> {
    let exact = least_norm(model, p, ground)
        .filter(|e| e.residual <= 1e-9 * (1.0 + model.weight()))
        .map(|e| {
            let ratios = e.friction_ratios(&normals, mu);
            (e.member_forces, ratios)
        })
        .filter(|(_, ratios)| !ratios.iter().any(|&r| r > 1.0));
    if let Some(solved) = exact {
        return Ok(solved);
    }
    let problem = StaticsProblem {
        pose: p.to_vec(),
        ground: ground.to_vec(),
        normals,
        mu,
    };
    let r = cones.solve(&problem).map_err(|_| "statics_refused")?;
    match (r.infeasible, r.member_forces) {
        (Some(Infeasibility::Friction), _) => Err("friction"),
        (Some(Infeasibility::Solver), _) | (_, None) => Err("statics_infeasible"),
        (_, Some(forces)) => Ok((forces, r.friction_ratio)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vtt_terrain::TerrainMesh;

    /// A ridge along y = 0: two faces rising towards it from both sides at slope 0.5.
    fn ridge() -> Surface {
        let v = vec![
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [-1.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [-1.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let t = vec![[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4]];
        Surface::new(&TerrainMesh::new(v, t).unwrap()).unwrap()
    }

    #[test]
    fn a_foot_on_an_edge_may_use_the_cone_of_either_face() {
        let s = ridge();
        let inside = s.top_normals(0.3, -0.5);
        assert_eq!(inside.len(), 1);
        let on_edge = s.top_normals(0.3, 0.0);
        assert_eq!(on_edge.len(), 2, "{on_edge:?}");
        let expect = |sign: f64| DVec3::new(0.0, -sign * 0.5, 1.0).normalize();
        for sign in [1.0, -1.0] {
            assert!(
                on_edge.iter().any(|n| n.distance(expect(sign)) < 1e-12),
                "{on_edge:?}"
            );
        }
        // A reaction leaning towards +y: within mu = 0.5 of the face whose normal leans the
        // same way, far outside the other face's cone.
        let r = [expect(-1.0) * 10.0 + DVec3::new(0.0, 0.5, 0.0)];
        let choices: Vec<Vec<DVec3>> = on_edge.iter().map(|n| vec![*n]).collect();
        let best = best_friction_ratios(&r, &choices, 0.5)[0];
        let worst = choices
            .iter()
            .map(|c| friction_ratios(&r, c, 0.5)[0])
            .fold(0.0, f64::max);
        assert!(best < 0.2 && worst > 0.5, "best {best}, worst {worst}");
        let p = [DVec3::new(0.3, 0.0, 0.5), DVec3::new(0.3, -0.5, 0.25)];
        let sets = normal_choices(&s, &p, &[0, 1]).unwrap();
        assert_eq!(sets.len(), 2);
        assert!(sets.iter().all(|set| set.len() == 2 && set[1] == inside[0]));
    }
}
