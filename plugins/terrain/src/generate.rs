//! Seeded terrain generators: the paper's three environments (Sec. IV, after Hirose) and two
//! simple test surfaces. Every generator is a heightmap over [0, size_x] x [0, size_y] with
//! grid spacing `resolution`, filled with rough ground, and deterministic for a seed.
//!
//! - `holes` (environment 1): `large_holes` holes of radius 1.5-3 m and depth 0.6-1.5 m and
//!   `small_holes` of radius 0.3-0.8 m and depth 0.15-0.5 m, flat-bottomed with 0.35 m walls.
//! - `spikes` (environment 2): `spikes` cones of radius 0.4-1.0 m and height 0.4-1.5 m, and
//!   `small_holes` small holes between them.
//! - `hills` (environment 3): `hills` Gaussian hills of width sigma 1.5-3 m, each with its
//!   steepest flank drawn uniformly in 8 degrees to `hill_max_incline_deg`.
//! - `flat`: z = 0 plus rough ground; `ramp`: flat up to `ramp_start_x`, then a plane rising
//!   along +x at `ramp_angle_deg` (no rough ground, so inclines are exact).
//!
//! The generators of ground that resembles real sites (`fbm`, `stairs`, `rubble`, `wall_gap`,
//! `trench`) are in [`crate::suite`].
//!
//! Features are kept `clear_radius` (plus their own size) away from the given clear points
//! (the plan's start and goal) so the robot can stand there.

use crate::rng::Rand;
use crate::{TerrainConfig, TerrainError, TerrainMesh};

pub use vtt_schemas::config::GENERATORS;

/// Spacing of the rough-ground noise lattice, metres.
pub(crate) const ROUGH_CELL_M: f64 = 1.0;
/// Width of a hole's wall, metres.
const HOLE_WALL_M: f64 = 0.35;
/// Attempts to place one feature away from the clear points before it is dropped.
pub(crate) const PLACEMENT_ATTEMPTS: usize = 64;

#[derive(Debug, Clone, Copy)]
enum Feature {
    Hole {
        c: [f64; 2],
        r: f64,
        depth: f64,
    },
    Spike {
        c: [f64; 2],
        r: f64,
        height: f64,
    },
    Hill {
        c: [f64; 2],
        sigma: f64,
        height: f64,
    },
}

impl Feature {
    fn reach(&self) -> f64 {
        match *self {
            Feature::Hole { r, .. } | Feature::Spike { r, .. } => r,
            Feature::Hill { sigma, .. } => 2.5 * sigma,
        }
    }

    fn centre(&self) -> [f64; 2] {
        match *self {
            Feature::Hole { c, .. } | Feature::Spike { c, .. } | Feature::Hill { c, .. } => c,
        }
    }

    fn height_at(&self, x: f64, y: f64) -> f64 {
        let c = self.centre();
        let d = ((x - c[0]).powi(2) + (y - c[1]).powi(2)).sqrt();
        match *self {
            Feature::Hole { r, depth, .. } => {
                let inner = (r - HOLE_WALL_M).max(0.0);
                if d <= inner {
                    -depth
                } else if d < r {
                    -depth * (r - d) / (r - inner)
                } else {
                    0.0
                }
            }
            Feature::Spike { r, height, .. } => {
                if d < r {
                    height * (1.0 - d / r)
                } else {
                    0.0
                }
            }
            Feature::Hill { sigma, height, .. } => {
                height * (-(d * d) / (2.0 * sigma * sigma)).exp()
            }
        }
    }
}

/// Builds the terrain named by `cfg.generator`.
pub fn generate(cfg: &TerrainConfig, clear: &[[f64; 2]]) -> Result<TerrainMesh, TerrainError> {
    cfg.validate().map_err(TerrainError::Config)?;
    let name = cfg
        .generator
        .as_deref()
        .ok_or_else(|| TerrainError::Config("no `generator`".into()))?;
    if crate::suite::SUITE.contains(&name) {
        return crate::suite::generate(name, cfg, clear);
    }
    let nx = (cfg.size_x / cfg.resolution).round() as usize + 1;
    let ny = (cfg.size_y / cfg.resolution).round() as usize + 1;
    let mut rng = Rand::new(cfg.seed);
    let features = place_features(name, cfg, clear, &mut rng);
    let rough = if matches!(name, "ramp") {
        None
    } else {
        Some(RoughGround::new(cfg, ROUGH_CELL_M, cfg.roughness, &mut rng))
    };
    let ramp_slope = cfg.ramp_angle_deg.to_radians().tan();
    let mut heights = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let x = i as f64 * cfg.resolution;
            let y = j as f64 * cfg.resolution;
            let mut z = match name {
                "ramp" => (x - cfg.ramp_start_x).max(0.0) * ramp_slope,
                _ => 0.0,
            };
            if let Some(r) = &rough {
                z += r.at(x, y);
            }
            // Holes cut into whatever is there; raised features add up.
            let mut cut: f64 = 0.0;
            for f in &features {
                let h = f.height_at(x, y);
                match f {
                    Feature::Hole { .. } => cut = cut.min(h),
                    _ => z += h,
                }
            }
            heights.push(z + cut);
        }
    }
    TerrainMesh::from_heightmap(nx, ny, cfg.resolution, [0.0, 0.0], &heights)
}

fn place_features(
    name: &str,
    cfg: &TerrainConfig,
    clear: &[[f64; 2]],
    rng: &mut Rand,
) -> Vec<Feature> {
    let mut out = Vec::new();
    let mut place = |rng: &mut Rand, make: &dyn Fn(&mut Rand, [f64; 2]) -> Feature| {
        for _ in 0..PLACEMENT_ATTEMPTS {
            let c = [rng.range(0.0, cfg.size_x), rng.range(0.0, cfg.size_y)];
            let f = make(rng, c);
            let free = clear.iter().all(|p| {
                ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt()
                    > cfg.clear_radius + f.reach()
            });
            if free {
                out.push(f);
                return;
            }
        }
    };
    let small_hole = |rng: &mut Rand, c| Feature::Hole {
        c,
        r: rng.range(0.3, 0.8),
        depth: rng.range(0.15, 0.5),
    };
    match name {
        "holes" => {
            for _ in 0..cfg.large_holes {
                place(rng, &|rng, c| Feature::Hole {
                    c,
                    r: rng.range(1.5, 3.0),
                    depth: rng.range(0.6, 1.5),
                });
            }
            for _ in 0..cfg.small_holes {
                place(rng, &small_hole);
            }
        }
        "spikes" => {
            for _ in 0..cfg.spikes {
                place(rng, &|rng, c| Feature::Spike {
                    c,
                    r: rng.range(0.4, 1.0),
                    height: rng.range(0.4, 1.5),
                });
            }
            for _ in 0..cfg.small_holes {
                place(rng, &small_hole);
            }
        }
        "hills" => {
            let max_incline = cfg.hill_max_incline_deg.max(8.0);
            for _ in 0..cfg.hills {
                place(rng, &|rng, c| {
                    let sigma = rng.range(1.5, 3.0);
                    let incline = rng.range(8.0, max_incline).to_radians();
                    // Steepest slope of a Gaussian is height / sigma * exp(-1/2).
                    let height = incline.tan() * sigma * 0.5f64.exp();
                    Feature::Hill { c, sigma, height }
                });
            }
        }
        _ => {}
    }
    out
}

/// Smooth value noise: random heights in [-amplitude, amplitude] on a lattice of spacing
/// `cell` metres, blended with a smoothstep.
pub(crate) struct RoughGround {
    nx: usize,
    cell: f64,
    values: Vec<f64>,
}

impl RoughGround {
    pub(crate) fn new(cfg: &TerrainConfig, cell: f64, amplitude: f64, rng: &mut Rand) -> Self {
        let nx = (cfg.size_x / cell).ceil() as usize + 2;
        let ny = (cfg.size_y / cell).ceil() as usize + 2;
        let values = (0..nx * ny)
            .map(|_| rng.range(-1.0, 1.0) * amplitude)
            .collect();
        Self { nx, cell, values }
    }

    pub(crate) fn at(&self, x: f64, y: f64) -> f64 {
        let (fx, fy) = (x / self.cell, y / self.cell);
        let (i, j) = (fx.floor() as usize, fy.floor() as usize);
        let s = |t: f64| t * t * (3.0 - 2.0 * t);
        let (u, v) = (s(fx - i as f64), s(fy - j as f64));
        let g = |a: usize, b: usize| self.values[b * self.nx + a];
        let bottom = g(i, j) * (1.0 - u) + g(i + 1, j) * u;
        let top = g(i, j + 1) * (1.0 - u) + g(i + 1, j + 1) * u;
        bottom * (1.0 - v) + top * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(name: &str, seed: u64) -> TerrainConfig {
        TerrainConfig {
            generator: Some(name.into()),
            seed,
            ..TerrainConfig::default()
        }
    }

    #[test]
    fn generators_are_deterministic_per_seed() {
        for name in GENERATORS {
            let a = generate(&cfg(name, 7), &[]).unwrap();
            let b = generate(&cfg(name, 7), &[]).unwrap();
            assert_eq!(a, b, "{name}");
        }
        for name in ["holes", "spikes", "hills", "flat"] {
            let a = generate(&cfg(name, 7), &[]).unwrap();
            let c = generate(&cfg(name, 8), &[]).unwrap();
            assert_ne!(a.vertices, c.vertices, "{name}: seed must matter");
        }
    }

    #[test]
    fn environments_have_their_features_and_keep_start_clear() {
        let start = [3.0, 10.0];
        let holes = generate(&cfg("holes", 1), &[start]).unwrap();
        let (lo, hi) = holes.bounds();
        assert!(lo[2] < -0.5, "large holes are deep: min z {}", lo[2]);
        assert_eq!((hi[0], hi[1]), (30.0, 20.0));
        let spikes = generate(&cfg("spikes", 1), &[start]).unwrap();
        assert!(spikes.bounds().1[2] > 0.4);
        let hills = generate(&cfg("hills", 1), &[start]).unwrap();
        assert!(hills.bounds().1[2] > 0.5);
        // Around the start only rough ground remains.
        for m in [&holes, &spikes, &hills] {
            for v in &m.vertices {
                let d = ((v[0] - start[0]).powi(2) + (v[1] - start[1]).powi(2)).sqrt();
                if d < 2.5 {
                    assert!(v[2].abs() <= 0.04 + 1e-12, "{v:?}");
                }
            }
        }
    }

    #[test]
    fn ramp_has_the_requested_incline() {
        let mut c = cfg("ramp", 0);
        c.ramp_angle_deg = 30.0;
        let m = generate(&c, &[]).unwrap();
        let steepest = (0..m.triangles.len())
            .map(|t| m.incline(t))
            .fold(0.0, f64::max);
        assert!((steepest.to_degrees() - 30.0).abs() < 1e-9);
    }
}
