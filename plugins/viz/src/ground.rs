//! What the viewer draws of the terrain: the whole mesh, or for a tiled map a coarse
//! overview of it plus the tiles the sequence stands on, at full resolution.

use std::borrow::Cow;
use std::collections::BTreeSet;

use vtt_ground::tiles::Overview;
use vtt_ground::{TerrainError, TerrainMesh, TerrainQuery};
use vtt_maps::grid::Grid;
use vtt_schemas::SupportPolygon;

/// Samples of a tiled map's overview, at most (a 1 km square: a sample every 2 m).
pub const OVERVIEW_SAMPLES: f64 = 250_000.0;

/// The mesh logged at `terrain`: the whole mesh, or a tiled map's overview.
pub fn picture(terrain: &TerrainQuery) -> Result<Cow<'_, TerrainMesh>, TerrainError> {
    if let Some(mesh) = terrain.mesh() {
        return Ok(Cow::Borrowed(mesh));
    }
    let (lo, hi) = terrain.bounds();
    let cell = ((hi[0] - lo[0]) * (hi[1] - lo[1]) / OVERVIEW_SAMPLES).sqrt();
    let overview = terrain
        .overview(cell.max(0.25))
        .expect("a map not held whole is tiled");
    overview_mesh(&overview).map(Cow::Owned)
}

/// The overview's grid as a mesh (no triangle at a gap), each triangle in the class of the
/// sample nearest its centroid.
fn overview_mesh(o: &Overview) -> Result<TerrainMesh, TerrainError> {
    let [nx, ny] = o.count;
    let grid = Grid {
        nx,
        ny,
        x0: o.origin[0],
        y0: o.origin[1],
        dx: o.cell,
        dy: o.cell,
        z: o.z.clone(),
    };
    let mut mesh = grid.to_mesh()?;
    for t in 0..mesh.triangles.len() {
        let c = mesh.corners(t);
        let at = |k: usize| {
            let mid = (c[0][k] + c[1][k] + c[2][k]) / 3.0;
            (((mid - o.origin[k]) / o.cell).round() as usize).min(o.count[k] - 1)
        };
        mesh.classes[t] = o.class[at(1) * nx + at(0)];
    }
    Ok(mesh)
}

/// The tiles of a tiled map under the feet of `seq` not in `drawn` yet, at full resolution
/// (key and mesh); `drawn` gains their keys. Empty for a map held whole.
pub fn tiles_along(
    terrain: &TerrainQuery,
    seq: &[SupportPolygon],
    drawn: &mut BTreeSet<usize>,
) -> Result<Vec<(usize, TerrainMesh)>, TerrainError> {
    let Some(layout) = terrain.tiles().map(|s| s.layout) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for foot in seq.iter().flat_map(|p| p.feet) {
        let key = layout.key(layout.tile(foot[0], foot[1]));
        if drawn.insert(key) {
            if let Some(tile) = terrain.tile_mesh(foot[0], foot[1]) {
                out.push(tile?);
            }
        }
    }
    Ok(out)
}
