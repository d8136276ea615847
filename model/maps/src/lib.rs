//! Maps people bring, read into the terrain mesh every stage uses ([`vtt_ground::TerrainMesh`]).
//! No transport: the terrain plugin, `vtt check` and the tools call it in process.
//!
//! World frame, metres, z up, in the map's own coordinates.

pub mod geotiff;
pub mod grid;
pub mod ground;
pub mod load;
pub mod points;

pub use grid::Grid;
pub use load::{load, load_map, survey, Map, MapOptions, Survey};
