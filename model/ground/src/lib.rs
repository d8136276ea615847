//! The terrain as every stage sees it, shared by the terrain plugins that build it and the
//! planners, MPT and viewer that receive it (a model library, not a plugin: no transport;
//! [`TerrainQuery::from_slices`] reads the mesh as the node SDK received it, in place).
//!
//! - [`mesh::TerrainMesh`]: vertices, counter-clockwise triangles and a class per triangle,
//!   with its wire form ([`TerrainMesh::to_wire`], [`TerrainMesh::from_wire`]) and OBJ output.
//! - [`query::TerrainQuery`]: height, normal, class and member-clearance questions answered
//!   with a parry3d BVH, over the whole mesh or per tile of a map too large for one
//!   ([`tiles`]).
//!
//! World frame, metres, z up, everywhere.

pub mod error;
mod memo;
pub mod mesh;
pub mod query;
pub mod tiles;

pub use error::TerrainError;
pub use mesh::TerrainMesh;
pub use query::TerrainQuery;
