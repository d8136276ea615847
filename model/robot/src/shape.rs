//! The nominal shape of a truss: node positions with every member as near L_nom as the
//! topology allows, and that shape standing on one of its faces. Metres; the standing frame
//! has the face on z = 0 around the origin and the body above (z up).
//!
//! The shape is found from the members alone: the graph Laplacian's eigenvectors 2-4 (a
//! spectral embedding, which places a polyhedral graph's nodes around a convex body) scaled
//! to the mean length L_nom, then Levenberg-Marquardt on the member length residuals over
//! every node. For the eight convex deltahedra this reaches every member at L_nom to 1e-12 m
//! in a handful of iterations (a convex deltahedron is rigid, so that shape is unique up to a
//! rigid motion: Cauchy's theorem); a shape that is not convex is refused.

use glam::DVec3;
use nalgebra::{DMatrix, DVector, SymmetricEigen};

use crate::kinematics::length_jacobian;
use crate::polygon::lm_trial;
use crate::Topology;

/// Iterations of Levenberg-Marquardt at most.
const ITERATIONS: usize = 200;
/// Distance (metres) a node may lie beyond a face's plane and the shape still count convex.
const CONVEX_TOLERANCE: f64 = 1e-6;

/// The nominal shape of `topology` (any rigid placement): every member at `l_nom` when the
/// topology allows it, else the least-squares closest; `Err` when the shape found is not
/// convex (a face with nodes on both sides of its plane).
pub fn nominal_shape(topology: &Topology, l_nom: f64) -> Result<Vec<DVec3>, String> {
    let mut p = spectral_guess(topology, l_nom);
    let members = &topology.members;
    let all: Vec<usize> = (0..topology.node_count).collect();
    let col = |node: usize, k: usize| Some(3 * node + k);
    let residuals = |p: &[DVec3]| {
        DVector::from_iterator(
            members.len(),
            members.iter().map(|&[a, b]| p[a].distance(p[b]) - l_nom),
        )
    };
    let (mut r, mut lambda) = (residuals(&p), 1e-3);
    for _ in 0..ITERATIONS {
        let units: Vec<DVec3> = members
            .iter()
            .map(|&[a, b]| (p[b] - p[a]).normalize_or_zero())
            .collect();
        let j = length_jacobian(members, &units, 3 * all.len(), col);
        if r.amax() < 1e-13 || (j.transpose() * &r).amax() < 1e-15 {
            break;
        }
        let Some(trial) = lm_trial(&j, &r, lambda, &all, &p) else {
            lambda *= 10.0;
            continue;
        };
        let rt = residuals(&trial);
        if rt.norm_squared() < r.norm_squared() {
            (p, r) = (trial, rt);
            lambda = (lambda * 0.3).max(1e-12);
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    if let Some(f) = concave_face(topology, &p) {
        return Err(format!(
            "the shape closest to these members is not convex: nodes lie on both sides of face {f:?}"
        ));
    }
    Ok(first_face_counter_clockwise(topology, p))
}

/// `p`, mirrored if need be so that the first face, in ascending node order, is
/// counter-clockwise seen from above when the shape stands on it (the spectral embedding has
/// either handedness; this fixes one, so that the named topologies' face (0, 1, 2) is
/// counter-clockwise as their labelling says).
fn first_face_counter_clockwise(topology: &Topology, p: Vec<DVec3>) -> Vec<DVec3> {
    let Some(&[a, b, c]) = topology.faces.first() else {
        return p;
    };
    let up = standing_on(&p, [a, b, c]);
    if (up[b] - up[a])
        .truncate()
        .perp_dot((up[c] - up[a]).truncate())
        >= 0.0
    {
        p
    } else {
        p.into_iter().map(|q| DVec3::new(-q.x, q.y, q.z)).collect()
    }
}

/// Largest |L - L_nom| of `p`, metres.
pub fn worst_length_error(topology: &Topology, p: &[DVec3], l_nom: f64) -> f64 {
    topology
        .members
        .iter()
        .map(|&[a, b]| (p[a].distance(p[b]) - l_nom).abs())
        .fold(0.0, f64::max)
}

/// `shape` moved rigidly to stand on `face`: the face on z = 0 with its centroid at the
/// origin, the other nodes above, and `face[0]` in the +y direction from the centroid (as
/// the octahedron's node 0 in its nominal pose).
pub fn standing_on(shape: &[DVec3], face: [usize; 3]) -> Vec<DVec3> {
    let [a, b, c] = face.map(|i| shape[i]);
    let centroid = (a + b + c) / 3.0;
    let mut up = (b - a).cross(c - a).normalize();
    let body = shape.iter().fold(DVec3::ZERO, |s, q| s + *q) / shape.len() as f64;
    if up.dot(body - centroid) < 0.0 {
        up = -up;
    }
    let toward = (a - centroid).normalize();
    let side = up.cross(toward);
    // Rows of the rotation: the new x, y, z axes in the old frame (y = toward face[0]).
    shape
        .iter()
        .map(|q| {
            let d = *q - centroid;
            DVec3::new(-d.dot(side), d.dot(toward), d.dot(up))
        })
        .collect()
}

/// The first face of `topology` with nodes of `p` more than [`CONVEX_TOLERANCE`] on both
/// sides of its plane.
fn concave_face(topology: &Topology, p: &[DVec3]) -> Option<[usize; 3]> {
    topology.faces.iter().copied().find(|f| {
        let [a, b, c] = f.map(|i| p[i]);
        let n = (b - a).cross(c - a).normalize();
        let sides = p.iter().map(|q| n.dot(*q - a));
        let (lo, hi) = sides.fold((0.0f64, 0.0f64), |(lo, hi), s| (lo.min(s), hi.max(s)));
        lo < -CONVEX_TOLERANCE && hi > CONVEX_TOLERANCE
    })
}

/// The spectral embedding: node i at (v2[i], v3[i], v4[i]), the eigenvectors of the graph
/// Laplacian with the second to fourth smallest eigenvalues, scaled to mean member length
/// `l_nom`.
fn spectral_guess(topology: &Topology, l_nom: f64) -> Vec<DVec3> {
    let n = topology.node_count;
    let mut lap = DMatrix::<f64>::zeros(n, n);
    for &[a, b] in &topology.members {
        lap[(a, b)] -= 1.0;
        lap[(b, a)] -= 1.0;
        lap[(a, a)] += 1.0;
        lap[(b, b)] += 1.0;
    }
    let eig = SymmetricEigen::new(lap);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let axis = |k: usize| {
        order
            .get(k)
            .map(|&c| eig.eigenvectors.column(c).clone_owned())
    };
    let (x, y, z) = (axis(1), axis(2), axis(3));
    let coord = |v: &Option<DVector<f64>>, i: usize| v.as_ref().map_or(0.0, |v| v[i]);
    let p: Vec<DVec3> = (0..n)
        .map(|i| DVec3::new(coord(&x, i), coord(&y, i), coord(&z, i)))
        .collect();
    let members = &topology.members;
    let mean = members
        .iter()
        .map(|&[a, b]| p[a].distance(p[b]))
        .sum::<f64>()
        / members.len().max(1) as f64;
    let scale = if mean > 1e-12 { l_nom / mean } else { 1.0 };
    p.into_iter().map(|q| q * scale).collect()
}
