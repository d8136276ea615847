//! The graph's `[terrain]` section.

use serde::{Deserialize, Serialize};

/// Names accepted by `generator`: the paper's environments, two test surfaces and the suite
/// of ground like users bring (see the terrain plugin's `generate` and `suite`).
pub const GENERATORS: [&str; 10] = [
    "holes", "spikes", "hills", "flat", "ramp", "fbm", "stairs", "rubble", "wall_gap", "trench",
];

/// Largest number of vertices a terrain may have, from any source: a square kilometre at
/// 0.25 m (4 001 x 4 001 samples) and a little more.
pub const MAX_VERTICES: usize = 17_000_000;
/// Largest number of triangles a terrain may have, from any source.
pub const MAX_TRIANGLES: usize = 34_000_000;
/// Side of the tiles a large map is sent in unless `tile_m` says otherwise, metres.
pub const DEFAULT_TILE_M: f64 = 32.0;
/// Triangles above which a map is sent in tiles unless `tile_above` says otherwise.
pub const DEFAULT_TILE_ABOVE: u64 = 1_000_000;

/// Where the terrain comes from: a seeded generator or a file. Sizes in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TerrainConfig {
    /// `holes`, `spikes`, `hills`, `flat`, `ramp`, `fbm`, `stairs`, `rubble`, `wall_gap` or
    /// `trench`; exclusive with `file`.
    pub generator: Option<String>,
    /// Path of an `.obj`, `.stl`, `.asc`, `.png`, `.tif`/`.tiff` (GeoTIFF), `.las`, `.laz` or
    /// `.ply` terrain (relative to the graph file); exclusive with `generator`.
    pub file: Option<String>,
    /// Seed of the generator.
    pub seed: u64,
    /// Extent along x, metres (generators).
    pub size_x: f64,
    /// Extent along y, metres (generators).
    pub size_y: f64,
    /// Grid spacing, metres (generators, PNG heightmaps, point clouds).
    pub resolution: f64,
    /// Amplitude of the rough ground that fills every environment, metres.
    pub roughness: f64,
    /// Radius kept free of features around the plan's start and goal, metres.
    pub clear_radius: f64,
    /// `holes`: number of large holes.
    pub large_holes: u32,
    /// `holes`: number of small holes; `spikes`: number of holes between the spikes.
    pub small_holes: u32,
    /// `spikes`: number of spikes.
    pub spikes: u32,
    /// `hills`: number of hills.
    pub hills: u32,
    /// `hills`: largest incline of a hill flank, degrees (each hill draws its own up to this).
    pub hill_max_incline_deg: f64,
    /// `ramp`: incline, degrees.
    pub ramp_angle_deg: f64,
    /// `ramp`: x where the incline starts, metres (flat before it).
    pub ramp_start_x: f64,
    /// `png`: height of the brightest pixel (65535), metres.
    pub z_scale: f64,
    /// `fbm`: Hurst exponent, octave amplitude ~ wavelength^H (1 smooth, 0.5 rough).
    pub fbm_hurst: f64,
    /// `fbm`: incline of the steepest triangle, degrees.
    pub fbm_max_slope_deg: f64,
    /// `stairs`, `wall_gap`, `trench`: x where the feature starts, metres.
    pub feature_x: f64,
    /// `stairs`: height of one rise, metres.
    pub stair_rise: f64,
    /// `stairs`: length of one tread along x, metres.
    pub stair_tread: f64,
    /// `stairs`: rises up (and as many down).
    pub stair_count: u32,
    /// `rubble`: boxes and rocks (alternating).
    pub rubble_count: u32,
    /// `wall_gap`: wall height, metres.
    pub wall_height: f64,
    /// `wall_gap`: width of the gap, metres.
    pub gap_width: f64,
    /// `wall_gap`: y of the gap's centre, metres.
    pub gap_y: f64,
    /// `trench`: width along x, metres.
    pub trench_width: f64,
    /// `trench`: depth, metres.
    pub trench_depth: f64,
    /// Point clouds: percentile of a grid sample's point heights taken as its height, in
    /// (0, 100] (100: the highest point; nearest rank).
    pub point_percentile: f64,
    /// Point clouds: samples no point fell near are filled from the nearest seen sample
    /// within this distance, metres; 0 leaves them out (not ground).
    pub fill_distance: f64,
    /// `[[terrain.change]]`: changes published as new terrain versions during the run, in
    /// order of `at_s` (they need an executor, whose `state` times them).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub change: Vec<super::TerrainChange>,
    /// With `file`: the file is read again whenever it is replaced during the run, and each
    /// reading is published as the next terrain version.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub watch: bool,
    /// A map of more than `tile_above` triangles is sent in square tiles of this side,
    /// metres (at least 4): its triangles ordered by tile, and every node that reads it builds
    /// the BVH of only the tiles it asks about.
    pub tile_m: f64,
    /// Triangles above which the map is sent in tiles (below, one mesh as a whole).
    pub tile_above: u64,
}

impl Default for TerrainConfig {
    fn default() -> Self {
        Self {
            generator: None,
            file: None,
            seed: 1,
            size_x: 30.0,
            size_y: 20.0,
            resolution: 0.25,
            roughness: 0.04,
            clear_radius: 2.5,
            large_holes: 3,
            small_holes: 8,
            spikes: 12,
            hills: 5,
            hill_max_incline_deg: 40.0,
            ramp_angle_deg: 20.0,
            ramp_start_x: 10.0,
            z_scale: 1.0,
            fbm_hurst: 0.75,
            fbm_max_slope_deg: 20.0,
            feature_x: 12.0,
            stair_rise: 0.25,
            stair_tread: 2.5,
            stair_count: 3,
            rubble_count: 40,
            wall_height: 1.5,
            gap_width: 3.0,
            gap_y: 4.0,
            trench_width: 5.0,
            trench_depth: 3.0,
            point_percentile: 95.0,
            fill_distance: 0.0,
            change: Vec::new(),
            watch: false,
            tile_m: DEFAULT_TILE_M,
            tile_above: DEFAULT_TILE_ABOVE,
        }
    }
}

impl TerrainConfig {
    /// The point-cloud fields: `point_percentile` in (0, 100], `fill_distance` >= 0 m.
    fn validate_points(&self) -> Result<(), String> {
        if !(self.point_percentile > 0.0 && self.point_percentile <= 100.0) {
            return Err(format!(
                "`point_percentile` must be in (0, 100], got {}",
                self.point_percentile
            ));
        }
        if !(self.fill_distance.is_finite() && self.fill_distance >= 0.0) {
            return Err(format!(
                "`fill_distance` must be >= 0 metres, got {}",
                self.fill_distance
            ));
        }
        Ok(())
    }

    /// `tile_m` in [8, 4e6] metres (a tile holds at least its 4 m halo and triangles up to
    /// 4 m wide from the tiles beside it).
    fn validate_tiles(&self) -> Result<(), String> {
        if !(self.tile_m.is_finite() && (8.0..=4.0e6).contains(&self.tile_m)) {
            return Err(format!(
                "`tile_m` must be 8 .. 4000000 metres, got {}",
                self.tile_m
            ));
        }
        Ok(())
    }

    /// Checks the section for contradictions; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        match (&self.generator, &self.file) {
            (Some(_), Some(_)) => return Err("give either `generator` or `file`, not both".into()),
            (None, None) => return Err("give `generator` or `file`".into()),
            (Some(g), None) if !GENERATORS.contains(&g.as_str()) => {
                return Err(format!(
                    "`generator` must be one of {:?}, got {g:?}",
                    GENERATORS
                ))
            }
            _ => {}
        }
        let positive = [
            ("size_x", self.size_x),
            ("size_y", self.size_y),
            ("resolution", self.resolution),
            ("z_scale", self.z_scale),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("`{name}` must be a positive number, got {v}"));
            }
        }
        if self.resolution > self.size_x.min(self.size_y) {
            return Err("`resolution` must be smaller than the terrain".into());
        }
        let cells = (self.size_x / self.resolution) * (self.size_y / self.resolution);
        if cells > MAX_TRIANGLES as f64 / 2.0 {
            return Err(format!(
                "{cells:.0} grid cells exceed the cap of {}; use a coarser `resolution`",
                MAX_TRIANGLES / 2
            ));
        }
        for (name, v) in [
            ("roughness", self.roughness),
            ("clear_radius", self.clear_radius),
            ("stair_rise", self.stair_rise),
            ("wall_height", self.wall_height),
            ("gap_width", self.gap_width),
            ("trench_width", self.trench_width),
            ("trench_depth", self.trench_depth),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("`{name}` must be >= 0, got {v}"));
            }
        }
        self.validate_points().and_then(|_| self.validate_tiles())?;
        super::change::validate_changes(&self.change)?;
        if self.watch && self.file.is_none() {
            return Err("`watch` needs a `file` to watch".into());
        }
        if !(0.0..=80.0).contains(&self.ramp_angle_deg) {
            return Err("`ramp_angle_deg` must be in [0, 80]".into());
        }
        if !(0.0..=60.0).contains(&self.fbm_max_slope_deg) {
            return Err("`fbm_max_slope_deg` must be in [0, 60]".into());
        }
        if !(0.0..=2.0).contains(&self.fbm_hurst) {
            return Err("`fbm_hurst` must be in [0, 2]".into());
        }
        if !(self.stair_tread.is_finite() && self.stair_tread > 0.01) {
            return Err("`stair_tread` must be more than 0.01 m".into());
        }
        if self.stair_count > 1000 {
            return Err("`stair_count` must be at most 1000".into());
        }
        if self.rubble_count > 100_000 {
            return Err("`rubble_count` must be at most 100000".into());
        }
        for (name, v) in [("feature_x", self.feature_x), ("gap_y", self.gap_y)] {
            if !v.is_finite() {
                return Err(format!("`{name}` must be a finite number, got {v}"));
            }
        }
        if !(0.0..=80.0).contains(&self.hill_max_incline_deg) {
            return Err("`hill_max_incline_deg` must be in [0, 80]".into());
        }
        Ok(())
    }
}
