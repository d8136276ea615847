//! Terrain characterization (paper Sec. III-B, eq. 6, Fig. 4).
//!
//! A triangle whose incline exceeds atan(mu) cannot hold a foot by friction alone and is
//! excluded from the search, except near the base ground: the paper keeps "a certain portion
//! of the steep surface" near the base because the robot can stand with a foot there while the
//! others are on level ground (Fig. 4b). We define that band as follows, and make both sizes
//! parameters of `terrain-slope`:
//!
//! - The *base ground* of a steep triangle is the highest usable (not steep) triangle centroid
//!   *below* it (no higher than its lowest vertex) within horizontal distance
//!   `keep_radius_fraction * h` of its centroid, with h = sqrt(3)/2 L_nom the height of a
//!   nominal support triangle (default fraction 1.0: one rolling step away). Usable ground
//!   above the triangle (the flat top of a hill just over its flank) is not a base: the foot
//!   would hang below the other feet on the steep face.
//! - The steep triangle is kept (`KeptNearBase`) when its highest vertex is at most
//!   `keep_band_fraction * h` above that base ground (default 0.25, i.e. 0.43 m for
//!   L_nom = 2 m: the lowest quarter of a step's height, where a foot rests against the bottom
//!   of a wall or hill flank and the reactions of the other feet can take the tangential load).
//! - With no usable ground below it within reach, a steep triangle is excluded.

use vtt_schemas::TriangleClass;

use crate::TerrainMesh;

/// Parameters of the characterization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeRule {
    /// Friction coefficient mu (dimensionless).
    pub mu: f64,
    /// Height of a nominal support triangle, h = sqrt(3)/2 L_nom, metres.
    pub h: f64,
    /// Band kept above base ground, as a fraction of h.
    pub keep_band_fraction: f64,
    /// Horizontal search radius for base ground, as a fraction of h.
    pub keep_radius_fraction: f64,
}

impl SlopeRule {
    /// The steepest usable incline, atan(mu), radians.
    pub fn max_incline(&self) -> f64 {
        self.mu.atan()
    }
}

/// Marks every triangle of `mesh` usable, excluded-steep or kept-near-base.
pub fn characterize(mesh: &mut TerrainMesh, rule: &SlopeRule) {
    characterize_where(mesh, rule, &|_| true);
}

/// [`characterize`] for the triangles whose centroid `pick` takes (the others keep their
/// class); returns how many were classified.
pub fn characterize_where(
    mesh: &mut TerrainMesh,
    rule: &SlopeRule,
    pick: &dyn Fn([f64; 3]) -> bool,
) -> usize {
    // A hair of tolerance so a surface exactly at atan(mu) counts as usable.
    let limit = rule.max_incline() + 1e-9;
    let n = mesh.triangles.len();
    let steep: Vec<bool> = (0..n).map(|t| mesh.incline(t) > limit).collect();
    let radius = (rule.keep_radius_fraction * rule.h).max(1e-6);
    let band = rule.keep_band_fraction * rule.h;
    let centroid = |t: usize| {
        let c = mesh.corners(t);
        [
            (c[0][0] + c[1][0] + c[2][0]) / 3.0,
            (c[0][1] + c[1][1] + c[2][1]) / 3.0,
            (c[0][2] + c[1][2] + c[2][2]) / 3.0,
        ]
    };
    // Usable triangles by index (4 bytes each, their centroids computed when asked: a
    // square kilometre has 32 million).
    let usable = (0..n)
        .filter(|&t| !steep[t])
        .map(|t| (t as u32, centroid(t)));
    let grid = Buckets::new(usable, radius);
    let mut classes = mesh.classes.clone();
    classes.resize(n, TriangleClass::Usable);
    let mut picked = 0;
    for (t, &is_steep) in steep.iter().enumerate() {
        let c = centroid(t);
        if !pick(c) {
            continue;
        }
        picked += 1;
        if !is_steep {
            classes[t] = TriangleClass::Usable;
            continue;
        }
        let z = mesh.corners(t).map(|v| v[2]);
        let top = z.iter().copied().fold(f64::MIN, f64::max);
        let bottom = z.iter().copied().fold(f64::MAX, f64::min);
        let kept = grid
            .highest_below(&|t| centroid(t as usize), [c[0], c[1], bottom], radius)
            .is_some_and(|base| top - base <= band);
        classes[t] = if kept {
            TriangleClass::KeptNearBase
        } else {
            TriangleClass::ExcludedSteep
        };
    }
    mesh.classes = classes;
    picked
}

/// Points, by index, bucketed on a square grid of cell `cell` for radius queries.
struct Buckets {
    cell: f64,
    map: std::collections::HashMap<(i64, i64), Vec<u32>>,
}

impl Buckets {
    /// Buckets of the points (index, position).
    fn new(points: impl Iterator<Item = (u32, [f64; 3])>, cell: f64) -> Self {
        let mut map: std::collections::HashMap<(i64, i64), Vec<u32>> = Default::default();
        for (i, p) in points {
            map.entry(Self::key(p[0], p[1], cell)).or_default().push(i);
        }
        Self { cell, map }
    }

    fn key(x: f64, y: f64, cell: f64) -> (i64, i64) {
        ((x / cell).floor() as i64, (y / cell).floor() as i64)
    }

    /// Highest z, at most `q`'s, of the points (`point` of an index) within horizontal
    /// distance `r` of `q`'s (x, y).
    fn highest_below(&self, point: &dyn Fn(u32) -> [f64; 3], q: [f64; 3], r: f64) -> Option<f64> {
        let [x, y, z] = q;
        let (kx, ky) = Self::key(x, y, self.cell);
        let mut best: Option<f64> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &i in self.map.get(&(kx + dx, ky + dy)).into_iter().flatten() {
                    let p = point(i);
                    if p[2] <= z && (p[0] - x).powi(2) + (p[1] - y).powi(2) <= r * r {
                        best = Some(best.map_or(p[2], |b| b.max(p[2])));
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::generate;
    use crate::TerrainConfig;

    const RULE: SlopeRule = SlopeRule {
        mu: 0.5,
        h: 1.7320508075688772,
        keep_band_fraction: 0.25,
        keep_radius_fraction: 1.0,
    };

    fn ramp(angle: f64) -> TerrainMesh {
        generate(
            &TerrainConfig {
                generator: Some("ramp".into()),
                ramp_angle_deg: angle,
                ramp_start_x: 10.0,
                size_x: 20.0,
                size_y: 6.0,
                ..TerrainConfig::default()
            },
            &[],
        )
        .unwrap()
    }

    #[test]
    fn twenty_degree_ramp_is_usable_with_mu_half() {
        let mut m = ramp(20.0);
        characterize(&mut m, &RULE);
        assert_eq!(m.class_counts(), (m.triangles.len(), 0, 0));
    }

    #[test]
    fn thirty_degree_ramp_is_excluded_except_the_band_near_its_base() {
        let mut m = ramp(30.0);
        characterize(&mut m, &RULE);
        let (usable, excluded, kept) = m.class_counts();
        assert!(usable > 0 && excluded > 0 && kept > 0);
        let band = RULE.keep_band_fraction * RULE.h;
        for t in 0..m.triangles.len() {
            let top = m.corners(t).iter().map(|v| v[2]).fold(f64::MIN, f64::max);
            let steep = m.incline(t) > 0.5f64.atan();
            match m.classes[t] {
                TriangleClass::Usable => assert!(!steep),
                // The base ground is the flat part at z = 0.
                TriangleClass::KeptNearBase => assert!(steep && top <= band + 1e-12),
                TriangleClass::ExcludedSteep => assert!(steep && top > band - 1e-12),
            }
        }
    }

    /// A flat-topped hill (mesa): flat base at z = 0, 35 degree flanks, flat top at 1.5 m.
    fn mesa() -> TerrainMesh {
        let (n, res) = (81, 0.25);
        let slope = 35f64.to_radians().tan();
        let h: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64 * res - 10.0, (k / n) as f64 * res - 10.0);
                let r = x.hypot(y);
                ((6.0 - r) * slope).clamp(0.0, 1.5)
            })
            .collect();
        TerrainMesh::from_heightmap(n, n, res, [-10.0, -10.0], &h).unwrap()
    }

    #[test]
    fn on_a_flat_topped_hill_only_the_flank_foot_is_kept() {
        let mut m = mesa();
        characterize(&mut m, &RULE);
        let band = RULE.keep_band_fraction * RULE.h;
        // The usable ground at the foot: the flat, and the cells where the flank starts.
        let centroid_z = |t: usize| m.corners(t).iter().map(|v| v[2]).sum::<f64>() / 3.0;
        let foot = (0..m.triangles.len())
            .filter(|&t| m.classes[t] == TriangleClass::Usable && centroid_z(t) < 0.75)
            .map(centroid_z)
            .fold(0.0, f64::max);
        assert!(foot < 0.1, "{foot}");
        let (mut kept_low, mut excluded_high) = (0, 0);
        for t in 0..m.triangles.len() {
            let c = m.corners(t);
            let top = c.iter().map(|v| v[2]).fold(f64::MIN, f64::max);
            if m.classes[t] == TriangleClass::KeptNearBase {
                // Kept flank lies within the band above the base ground at the foot, never
                // under the summit (z = 1.5).
                assert!(top <= foot + band + 1e-9, "kept at top {top}");
                kept_low += 1;
            }
            let bottom = c.iter().map(|v| v[2]).fold(f64::MAX, f64::min);
            if m.incline(t) > 0.5f64.atan() && bottom > 1.5 - band {
                assert_eq!(
                    m.classes[t],
                    TriangleClass::ExcludedSteep,
                    "under the summit"
                );
                excluded_high += 1;
            }
        }
        assert!(
            kept_low > 0 && excluded_high > 0,
            "{kept_low} {excluded_high}"
        );
    }

    #[test]
    fn steep_ground_far_from_any_base_is_excluded() {
        let mut m = ramp(30.0);
        let rule = SlopeRule {
            keep_radius_fraction: 0.01,
            ..RULE
        };
        characterize(&mut m, &rule);
        assert_eq!(m.class_counts().2, 0);
    }
}
