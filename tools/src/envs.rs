//! What a `vtt bench` environment name means, and the start-goal pairs of its cases.
//!
//! - `NAME`: the shipped graph `NAME.toml`; without terrain characterization `NAME-no-tc.toml`
//!   when it exists, else `NAME.toml` with its terrain node swapped to `terrain-none`.
//! - `file:PATH`: a terrain file (`.obj`, `.stl`, `.asc`, `.png`) on the pipeline of
//!   `holes.toml`, for ground nobody here generated.
//!
//! Pairs are the graph's own start and goal, or (`--pairs random`) drawn per seed: uniform
//! over the terrain kept [`EDGE_MARGIN_M`] inside its bounds, at least `min_distance` apart,
//! so every heading occurs.

use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use vtt::graph::Graph;

/// Distance kept between a random start or goal and the terrain's edge, metres.
pub const EDGE_MARGIN_M: f64 = 2.5;
/// Prefix of a terrain-file environment.
pub const FILE_PREFIX: &str = "file:";
/// The graph whose pipeline a terrain-file environment runs on.
pub const FILE_BASE_GRAPH: &str = "holes.toml";
/// Draws of a random pair before giving up.
const PAIR_DRAWS: usize = 10_000;

/// Where the start and goal of each case come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pairs {
    /// The graph's `[plan]` start and goal.
    Graph,
    /// Drawn from the case's seed, at least this many metres apart.
    Random {
        /// Smallest start-goal distance, metres.
        min_distance: f64,
    },
}

impl Pairs {
    /// As the JSON document names it: `graph` or `random:<min_distance>`.
    pub fn label(&self) -> String {
        match self {
            Pairs::Graph => "graph".into(),
            Pairs::Random { min_distance } => format!("random:{min_distance}"),
        }
    }
}

/// Loads the graph of environment `env` with TC on or off and `overrides` applied.
pub fn load(graphs: &Path, env: &str, tc: bool, overrides: &[String]) -> Result<Graph, String> {
    let mut set = overrides.to_vec();
    let file = env.strip_prefix(FILE_PREFIX);
    let no_tc = graphs.join(format!("{env}-no-tc.toml"));
    let path = match file {
        Some(_) => graphs.join(FILE_BASE_GRAPH),
        None if !tc && no_tc.exists() => no_tc.clone(),
        None => graphs.join(format!("{env}.toml")),
    };
    if !tc && path != no_tc {
        set.push("node.terrain.plugin=terrain-none".into());
    }
    let mut g = Graph::load(&path, &set).map_err(|e| e.to_string())?;
    if let Some(file) = file {
        let abs = std::fs::canonicalize(file).map_err(|e| format!("{file}: {e}"))?;
        g.file.terrain.generator = None;
        g.file.terrain.file = Some(abs.to_string_lossy().into_owned());
    }
    Ok(g)
}

/// The start and goal of seed `seed` on `g`'s terrain; `Err` when the terrain cannot be built
/// or is too small for the distance.
pub fn random_pair(
    g: &Graph,
    seed: u64,
    min_distance: f64,
) -> Result<([f64; 2], [f64; 2]), String> {
    let mesh = vtt_terrain::plugin::build(&g.file.terrain, &g.file.plan, &g.dir())
        .map_err(|e| e.to_string())?;
    let (lo, hi) = mesh.bounds();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5e_ed0f_9a15);
    let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut point = || {
        let m = EDGE_MARGIN_M;
        [
            lo[0] + m + unit() * (hi[0] - lo[0] - 2.0 * m),
            lo[1] + m + unit() * (hi[1] - lo[1] - 2.0 * m),
        ]
    };
    for _ in 0..PAIR_DRAWS {
        let (s, t) = (point(), point());
        if (s[0] - t[0]).hypot(s[1] - t[1]) >= min_distance {
            return Ok((s, t));
        }
    }
    Err(format!(
        "no start-goal pair {min_distance} m apart fits {EDGE_MARGIN_M} m inside the terrain"
    ))
}

/// The environment's name as a file-name part (`file:a/b.asc` -> `file-b`).
pub fn slug(env: &str) -> String {
    match env.strip_prefix(FILE_PREFIX) {
        Some(f) => format!(
            "file-{}",
            PathBuf::from(f)
                .file_stem()
                .map_or("terrain".into(), |s| s.to_string_lossy().into_owned())
        ),
        None => env.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graphs() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../graphs")
    }

    fn terrain_plugin(g: &Graph) -> &str {
        &g.file
            .node
            .iter()
            .find(|n| n.id == "terrain")
            .unwrap()
            .plugin
    }

    #[test]
    fn without_tc_a_graph_uses_its_no_tc_file_or_swaps_the_terrain_plugin() {
        let holes = load(&graphs(), "holes", false, &[]).unwrap();
        assert!(holes.path.ends_with("holes-no-tc.toml"));
        assert_eq!(terrain_plugin(&holes), "terrain-none");
        let stairs = load(&graphs(), "stairs", false, &[]).unwrap();
        assert!(stairs.path.ends_with("stairs.toml"));
        assert_eq!(terrain_plugin(&stairs), "terrain-none");
        let on = load(&graphs(), "stairs", true, &[]).unwrap();
        assert_eq!(terrain_plugin(&on), "terrain-slope");
    }

    #[test]
    fn a_file_environment_runs_the_file_on_the_base_pipeline() {
        let asc = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/landscape.asc");
        let env = format!("{FILE_PREFIX}{}", asc.display());
        let g = load(&graphs(), &env, true, &[]).unwrap();
        assert_eq!(g.file.terrain.generator, None);
        assert!(g
            .file
            .terrain
            .file
            .as_deref()
            .unwrap()
            .ends_with("landscape.asc"));
        assert_eq!(slug(&env), "file-landscape");
        assert!(load(&graphs(), "file:/no/such.asc", true, &[])
            .unwrap_err()
            .contains("/no/such.asc"));
    }

    #[test]
    fn random_pairs_are_far_enough_apart_inside_the_terrain_and_seeded() {
        let g = load(&graphs(), "fbm-medium", true, &[]).unwrap();
        let mut headings = Vec::new();
        for seed in 1..=40 {
            let (s, t) = random_pair(&g, seed, 12.0).unwrap();
            assert!((s[0] - t[0]).hypot(s[1] - t[1]) >= 12.0);
            for p in [s, t] {
                assert!(
                    (2.5..=27.5).contains(&p[0]) && (2.5..=17.5).contains(&p[1]),
                    "{p:?}"
                );
            }
            assert_eq!(random_pair(&g, seed, 12.0).unwrap(), (s, t));
            headings.push((t[1] - s[1]).atan2(t[0] - s[0]));
        }
        // Every quadrant of heading occurs.
        for q in 0..4 {
            let lo = -std::f64::consts::PI + q as f64 * std::f64::consts::FRAC_PI_2;
            let hits = headings
                .iter()
                .filter(|h| (lo..lo + std::f64::consts::FRAC_PI_2).contains(*h));
            assert!(hits.count() > 0, "quadrant {q}");
        }
        assert!(random_pair(&g, 1, 40.0)
            .unwrap_err()
            .contains("no start-goal pair"));
    }
}
