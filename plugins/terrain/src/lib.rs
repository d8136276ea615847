//! Terrain for vtt: where it comes from, what of it a foot may use, and how it is queried.
//!
//! - [`TerrainConfig`] is the graph's `[terrain]` section (defined in the contract).
//! - [`generate`] builds the paper's three environments (holes, spikes, hills) and `flat` and
//!   `ramp` from a seed, [`suite`] ground like users bring (fBm landscapes, stairs, rubble, a
//!   wall with a gap, a trench); [`load`] reads OBJ, STL, ESRI ASCII grids and 16-bit PNG heightmaps.
//! - [`classify`] marks each triangle usable, excluded-steep or kept-near-base (paper
//!   Sec. III-B, Fig. 4).
//! - [`mesh::TerrainMesh`] holds the result; [`query::TerrainQuery`] answers height, normal and
//!   class questions with a parry3d BVH.
//! - [`plugin`] is the process body shared by `terrain-slope` and `terrain-none`.
//!
//! World frame, metres, z up, everywhere.

pub mod classify;
pub mod error;
pub mod generate;
pub mod load;
pub mod mesh;
pub mod plugin;
pub mod query;
mod rng;
pub mod suite;

pub use error::TerrainError;
pub use mesh::TerrainMesh;
pub use query::TerrainQuery;
pub use vtt_schemas::config::TerrainConfig;
