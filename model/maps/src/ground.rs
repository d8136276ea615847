//! Whether a point of the ground plane has ground under it, for `vtt check`'s start and goal.

use vtt_ground::TerrainMesh;

/// `None` when some triangle of `mesh` lies under `p` (x, y in metres, map frame); else why
/// not: outside the map's extent, or over a gap in it.
pub fn off_ground(mesh: &TerrainMesh, p: [f64; 2]) -> Option<String> {
    let (lo, hi) = mesh.bounds();
    if let Some(out) = outside(lo, hi, p) {
        return Some(out);
    }
    (!under(mesh, p)).then(|| GAP.into())
}

/// True when some triangle of `mesh` lies under `p`.
pub(crate) fn under(mesh: &TerrainMesh, p: [f64; 2]) -> bool {
    (0..mesh.triangles.len()).any(|t| contains(mesh.corners(t), p))
}

/// Why a point over a gap has no ground.
pub(crate) const GAP: &str = "over no ground (a gap in the map: nodata or unseen)";

/// Why `p` is off a map of bounds (min, max), when it is outside them.
pub(crate) fn outside(lo: [f64; 3], hi: [f64; 3], p: [f64; 2]) -> Option<String> {
    let out = p[0] < lo[0] || p[0] > hi[0] || p[1] < lo[1] || p[1] > hi[1];
    out.then(|| {
        format!(
            "outside the map (x {:.3} .. {:.3}, y {:.3} .. {:.3} m)",
            lo[0], hi[0], lo[1], hi[1]
        )
    })
}

/// True when the triangle's projection on the ground plane holds `p` (edges included).
pub(crate) fn contains([a, b, c]: [[f64; 3]; 3], p: [f64; 2]) -> bool {
    let side =
        |u: [f64; 3], v: [f64; 3]| (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
    let (s1, s2, s3) = (side(a, b), side(b, c), side(c, a));
    (s1 >= 0.0 && s2 >= 0.0 && s3 >= 0.0) || (s1 <= 0.0 && s2 <= 0.0 && s3 <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_on_ground_outside_or_over_a_gap() {
        // 3 x 3 samples over [0, 2]^2, the south-east corner missing: its triangle goes.
        let mut z = vec![0.0; 9];
        z[2] = f64::NAN;
        let g = crate::Grid {
            nx: 3,
            ny: 3,
            x0: 0.0,
            y0: 0.0,
            dx: 1.0,
            dy: 1.0,
            z,
        };
        let m = g.to_mesh().unwrap();
        assert_eq!(off_ground(&m, [0.5, 0.5]), None);
        assert_eq!(off_ground(&m, [2.0, 2.0]), None, "edges count");
        assert!(off_ground(&m, [1.9, 0.1]).unwrap().contains("gap"));
        assert!(off_ground(&m, [-0.1, 1.0])
            .unwrap()
            .contains("outside the map"));
    }
}
