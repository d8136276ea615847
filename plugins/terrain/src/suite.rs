//! Generators of ground that resembles what users bring, rather than the paper's three
//! environments: continuous landscapes, stairs, rubble, a wall with a gap and a trench. Each is
//! a heightfield over [0, size_x] x [0, size_y] on the `resolution` grid, deterministic for a
//! seed; steps (stair risers, wall and trench sides) run along y and are near-vertical: two
//! grid lines [`STEP_M`] apart.
//!
//! - `fbm`: fractional Brownian motion, value noise summed over octaves of 8, 4, 2, 1 and
//!   0.5 m with amplitude proportional to wavelength^`fbm_hurst` (1.0 smooth, 0.5 rough),
//!   scaled so that its steepest triangle is `fbm_max_slope_deg`.
//! - `stairs`: `stair_count` rises of `stair_rise` on treads `stair_tread` long, up from
//!   `feature_x` along +x, one tread on top, then down again; rough ground on every tread.
//! - `rubble`: rough ground with `rubble_count` boxes (0.3-1.2 m sides, 0.1-0.45 m high,
//!   any yaw) and rocks (spherical caps of radius 0.2-0.7 m, 0.1-0.5 m high), kept
//!   `clear_radius` from the plan's start and goal.
//! - `wall_gap`: a wall 0.5 m thick and `wall_height` high across the terrain at `feature_x`,
//!   with one gap `gap_width` wide centred at y = `gap_y`.
//! - `trench`: a trench `trench_width` wide and `trench_depth` deep across the terrain from
//!   `feature_x`.

use crate::generate::{RoughGround, PLACEMENT_ATTEMPTS, ROUGH_CELL_M};
use crate::rng::Rand;
use crate::{TerrainConfig, TerrainError, TerrainMesh};

/// Names of the generators of this module.
pub const SUITE: [&str; 5] = ["fbm", "stairs", "rubble", "wall_gap", "trench"];

/// Horizontal width of a near-vertical step, metres.
pub const STEP_M: f64 = 0.001;
/// Octave wavelengths of `fbm`, metres.
const FBM_CELLS_M: [f64; 5] = [8.0, 4.0, 2.0, 1.0, 0.5];
/// Thickness of the `wall_gap` wall, metres.
const WALL_M: f64 = 0.5;

/// Builds the suite terrain named `name`.
pub fn generate(
    name: &str,
    cfg: &TerrainConfig,
    clear: &[[f64; 2]],
) -> Result<TerrainMesh, TerrainError> {
    let mut rng = Rand::new(cfg.seed);
    if name == "fbm" {
        return fbm(cfg, &mut rng);
    }
    let rough = RoughGround::new(cfg, ROUGH_CELL_M, cfg.roughness, &mut rng);
    let steps = steps_along_x(name, cfg);
    let xs = grid_lines(cfg.size_x, cfg.resolution, &steps);
    let ys = grid_lines(cfg.size_y, cfg.resolution, &[]);
    let mut heights = Vec::with_capacity(xs.len() * ys.len());
    match name {
        "rubble" => {
            let pieces = rubble(cfg, clear, &mut rng);
            for &y in &ys {
                for &x in &xs {
                    let top = pieces.iter().map(|p| p.height_at(x, y)).fold(0.0, f64::max);
                    heights.push(rough.at(x, y) + top);
                }
            }
        }
        _ => {
            for &y in &ys {
                for &x in &xs {
                    heights.push(rough.at(x, y) + step_height(name, cfg, &steps, x, y));
                }
            }
        }
    }
    TerrainMesh::from_grid(&xs, &ys, &heights)
}

/// Regular grid lines over [0, size] plus a line on each side of every step.
fn grid_lines(size: f64, res: f64, steps: &[f64]) -> Vec<f64> {
    let n = (size / res).round() as usize;
    let mut v: Vec<f64> = (0..=n).map(|i| (i as f64 * res).min(size)).collect();
    for &s in steps {
        v.extend([s - STEP_M / 2.0, s + STEP_M / 2.0]);
    }
    v.retain(|x| (0.0..=size).contains(x));
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < STEP_M / 4.0);
    v
}

/// x of every near-vertical step of `name`.
fn steps_along_x(name: &str, cfg: &TerrainConfig) -> Vec<f64> {
    let x0 = cfg.feature_x;
    match name {
        "stairs" => {
            let n = cfg.stair_count as usize;
            let up = (0..n).map(|k| x0 + k as f64 * cfg.stair_tread);
            let top_end = x0 + n as f64 * cfg.stair_tread;
            let down = (0..n).map(move |k| top_end + k as f64 * cfg.stair_tread);
            up.chain(down).collect()
        }
        "wall_gap" => vec![x0, x0 + WALL_M],
        "trench" => vec![x0, x0 + cfg.trench_width],
        _ => vec![],
    }
}

/// Height added by the steps of `stairs`, `wall_gap` or `trench` at (x, y).
fn step_height(name: &str, cfg: &TerrainConfig, steps: &[f64], x: f64, y: f64) -> f64 {
    let inside = |a: f64, b: f64| x > a && x < b;
    match name {
        "stairs" => {
            let n = cfg.stair_count as usize;
            let ups = steps[..n].iter().filter(|&&s| x > s).count();
            let downs = steps[n..].iter().filter(|&&s| x > s).count();
            (ups - downs) as f64 * cfg.stair_rise
        }
        "wall_gap" if inside(steps[0], steps[1]) && (y - cfg.gap_y).abs() > cfg.gap_width / 2.0 => {
            cfg.wall_height
        }
        "trench" if inside(steps[0], steps[1]) => -cfg.trench_depth,
        _ => 0.0,
    }
}

/// The `fbm` landscape, scaled to its steepest triangle.
fn fbm(cfg: &TerrainConfig, rng: &mut Rand) -> Result<TerrainMesh, TerrainError> {
    let octaves: Vec<RoughGround> = FBM_CELLS_M
        .iter()
        .map(|&cell| RoughGround::new(cfg, cell, cell.powf(cfg.fbm_hurst), rng))
        .collect();
    let res = cfg.resolution;
    let nx = (cfg.size_x / res).round() as usize + 1;
    let ny = (cfg.size_y / res).round() as usize + 1;
    let mut h = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (i as f64 * res, j as f64 * res);
            h.push(octaves.iter().map(|o| o.at(x, y)).sum::<f64>());
        }
    }
    let steepest = steepest_gradient(nx, ny, res, &h);
    let scale = cfg.fbm_max_slope_deg.to_radians().tan() / steepest.max(1e-12);
    h.iter_mut().for_each(|z| *z *= scale);
    TerrainMesh::from_heightmap(nx, ny, res, [0.0, 0.0], &h)
}

/// Largest |grad z| over the two triangles of every cell of a regular grid.
fn steepest_gradient(nx: usize, ny: usize, res: f64, h: &[f64]) -> f64 {
    let mut best: f64 = 0.0;
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let z = |di: usize, dj: usize| h[(j + dj) * nx + i + di];
            let lower = ((z(1, 0) - z(0, 0)).hypot(z(1, 1) - z(1, 0))) / res;
            let upper = ((z(1, 1) - z(0, 1)).hypot(z(0, 1) - z(0, 0))) / res;
            best = best.max(lower).max(upper);
        }
    }
    best
}

/// One piece of rubble.
#[derive(Debug, Clone, Copy)]
enum Piece {
    /// A box of half-sides `half` turned by `yaw` radians, `height` high.
    Block {
        c: [f64; 2],
        half: [f64; 2],
        yaw: f64,
        height: f64,
    },
    /// A spherical cap of base radius `r`, `height` high.
    Rock { c: [f64; 2], r: f64, height: f64 },
}

impl Piece {
    fn reach(&self) -> f64 {
        match *self {
            Piece::Block { half, .. } => half[0].hypot(half[1]),
            Piece::Rock { r, .. } => r,
        }
    }

    fn height_at(&self, x: f64, y: f64) -> f64 {
        match *self {
            Piece::Block {
                c,
                half,
                yaw,
                height,
            } => {
                let (dx, dy) = (x - c[0], y - c[1]);
                let (s, co) = yaw.sin_cos();
                let (u, v) = (co * dx + s * dy, -s * dx + co * dy);
                if u.abs() <= half[0] && v.abs() <= half[1] {
                    height
                } else {
                    0.0
                }
            }
            Piece::Rock { c, r, height } => {
                // The cap of a sphere through the base circle and the apex.
                let d2 = (x - c[0]).powi(2) + (y - c[1]).powi(2);
                if d2 >= r * r {
                    return 0.0;
                }
                let rs = (r * r + height * height) / (2.0 * height);
                (rs * rs - d2).sqrt() - (rs - height)
            }
        }
    }
}

fn rubble(cfg: &TerrainConfig, clear: &[[f64; 2]], rng: &mut Rand) -> Vec<Piece> {
    let mut out = Vec::new();
    for k in 0..cfg.rubble_count {
        for _ in 0..PLACEMENT_ATTEMPTS {
            let c = [rng.range(0.0, cfg.size_x), rng.range(0.0, cfg.size_y)];
            let p = if k % 2 == 0 {
                Piece::Block {
                    c,
                    half: [rng.range(0.15, 0.6), rng.range(0.15, 0.6)],
                    yaw: rng.range(0.0, std::f64::consts::PI),
                    height: rng.range(0.1, 0.45),
                }
            } else {
                Piece::Rock {
                    c,
                    r: rng.range(0.2, 0.7),
                    height: rng.range(0.1, 0.5),
                }
            };
            let free = clear
                .iter()
                .all(|q| (q[0] - c[0]).hypot(q[1] - c[1]) > cfg.clear_radius + p.reach());
            if free {
                out.push(p);
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(name: &str) -> TerrainConfig {
        TerrainConfig {
            generator: Some(name.into()),
            ..TerrainConfig::default()
        }
    }

    #[test]
    fn fbm_is_scaled_to_its_steepest_slope() {
        for hurst in [0.5, 0.75, 1.0] {
            let c = TerrainConfig {
                fbm_hurst: hurst,
                ..cfg("fbm")
            };
            let m = generate("fbm", &c, &[]).unwrap();
            let steepest = (0..m.triangles.len())
                .map(|t| m.incline(t))
                .fold(0.0, f64::max);
            assert!((steepest.to_degrees() - 20.0).abs() < 1e-6, "{hurst}");
            let (lo, hi) = m.bounds();
            assert!(
                hi[2] - lo[2] > 0.3,
                "hurst {hurst}: relief {}",
                hi[2] - lo[2]
            );
        }
    }

    #[test]
    fn stairs_rise_and_fall_by_the_rise_with_vertical_risers() {
        let c = TerrainConfig {
            roughness: 0.0,
            ..cfg("stairs")
        };
        let q = crate::TerrainQuery::new(generate("stairs", &c, &[]).unwrap()).unwrap();
        let z = |x: f64| q.surface_at(x, 10.0).unwrap().p[2];
        let (x0, t, r) = (c.feature_x, c.stair_tread, c.stair_rise);
        assert!(z(x0 - 0.1).abs() < 1e-12);
        for k in 0..c.stair_count as usize {
            let on = x0 + (k as f64 + 0.5) * t;
            assert!((z(on) - (k + 1) as f64 * r).abs() < 1e-12, "tread {k}");
        }
        let after = x0 + 2.0 * c.stair_count as f64 * t + 0.1;
        assert!(z(after).abs() < 1e-12);
        let riser = q.surface_at(x0, 10.0).unwrap();
        assert!(riser.normal[2].abs() < 0.01, "{:?}", riser.normal);
    }

    #[test]
    fn wall_has_one_gap_and_trench_spans_the_terrain() {
        let c = cfg("wall_gap");
        let q = crate::TerrainQuery::new(generate("wall_gap", &c, &[]).unwrap()).unwrap();
        let mid = c.feature_x + WALL_M / 2.0;
        assert!(q.surface_at(mid, c.gap_y).unwrap().p[2] < 0.1);
        assert!(q.surface_at(mid, c.gap_y + c.gap_width).unwrap().p[2] > 1.0);
        let c = cfg("trench");
        let q = crate::TerrainQuery::new(generate("trench", &c, &[]).unwrap()).unwrap();
        let mid = c.feature_x + c.trench_width / 2.0;
        for y in [0.5, 10.0, 19.5] {
            assert!(q.surface_at(mid, y).unwrap().p[2] < -1.0);
        }
    }

    #[test]
    fn rubble_keeps_start_and_goal_clear_and_is_deterministic() {
        let c = cfg("rubble");
        let start = [3.0, 10.0];
        let a = generate("rubble", &c, &[start]).unwrap();
        assert_eq!(a, generate("rubble", &c, &[start]).unwrap());
        assert!(a.bounds().1[2] > 0.3);
        for v in &a.vertices {
            if (v[0] - start[0]).hypot(v[1] - start[1]) < c.clear_radius {
                assert!(v[2].abs() <= c.roughness + 1e-12, "{v:?}");
            }
        }
    }
}
