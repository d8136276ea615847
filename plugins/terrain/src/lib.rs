//! Terrain for vtt: where it comes from, what of it a foot may use, and how it is queried.
//!
//! - [`TerrainConfig`] is the graph's `[terrain]` section (defined in the contract).
//! - [`generate`] builds the paper's three environments (holes, spikes, hills) and `flat` and
//!   `ramp` from a seed, [`suite`] ground like users bring (fBm landscapes, stairs, rubble, a
//!   wall with a gap, a trench); [`load`] (the model library `vtt_maps`) reads the map files.
//! - [`classify`] marks each triangle usable, excluded-steep or kept-near-base (paper
//!   Sec. III-B, Fig. 4).
//! - [`TerrainMesh`] holds the result and [`TerrainQuery`] answers questions about it; both
//!   are the shared library `vtt_ground`, re-exported here.
//! - [`change`] applies `[[terrain.change]]` to the mesh; [`versions`] publishes each change,
//!   and a watched map file read again, as the next mesh version during a run.
//! - [`plugin`] is the process body shared by `terrain-slope` and `terrain-none`.
//!
//! World frame, metres, z up, everywhere.

pub mod change;
pub mod classify;
pub mod generate;
pub mod plugin;
mod rng;
pub mod suite;
pub mod versions;

pub use vtt_ground::{error, mesh, query, TerrainError, TerrainMesh, TerrainQuery};
pub use vtt_maps::load;
pub use vtt_schemas::config::TerrainConfig;
