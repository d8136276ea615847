//! Terrain mesh messages.
//!
//! A terrain mesh travels as two slice services published together by the terrain node:
//! `vertices` (`[TerrainVertex]`) and `triangles` (`[TerrainTriangle]`), each with the same
//! [`TerrainMeshHeader`] as iceoryx2 user header. A receiver pairs them by `mesh_id` and checks
//! that the slice lengths equal the header counts. Both services keep the last mesh as history,
//! so nodes that start late still receive it. A map that changes during the run is sent again
//! whole, with the next `mesh_id`.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// A terrain mesh as it lies in shared memory: the header and both slices, read in place.
pub trait MeshSlices {
    /// The header of the vertex slice (the mesh's).
    fn header(&self) -> &TerrainMeshHeader;
    /// The vertices, metres, world frame.
    fn vertices(&self) -> &[TerrainVertex];
    /// The triangles.
    fn triangles(&self) -> &[TerrainTriangle];
}

/// Classification of one terrain triangle (paper Sec. III-B).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TriangleClass {
    /// Incline at most atan(mu): a foot may stand here.
    Usable = 0,
    /// Incline above atan(mu) and not near base ground: excluded from the search.
    ExcludedSteep = 1,
    /// Steep, but within the band above base ground that the paper keeps (Fig. 4b).
    KeptNearBase = 2,
}

impl TriangleClass {
    /// Decodes the wire value; `None` for an unknown code.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Usable),
            1 => Some(Self::ExcludedSteep),
            2 => Some(Self::KeptNearBase),
            _ => None,
        }
    }

    /// True when a foot may be placed on a triangle of this class.
    pub fn is_standable(self) -> bool {
        !matches!(self, Self::ExcludedSteep)
    }
}

/// User header of both terrain slices.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::TerrainMeshHeader")]
pub struct TerrainMeshHeader {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Identifier shared by the vertex and triangle slices of one mesh, and its version: 1 for
    /// the first map, one more for each change published during the run
    /// (`[[terrain.change]]`); a consumer takes the newest.
    pub mesh_id: u32,
    /// Number of vertices in the `vertices` slice.
    pub vertex_count: u32,
    /// Number of triangles in the `triangles` slice.
    pub triangle_count: u32,
    /// Axis-aligned bounds of the mesh in the world frame, metres: min x, min y, min z.
    pub bounds_min: [f64; 3],
    /// Axis-aligned bounds of the mesh in the world frame, metres: max x, max y, max z.
    pub bounds_max: [f64; 3],
    /// Friction coefficient used for the classification (dimensionless).
    pub mu: f64,
    /// 1 when the triangles were characterized (terrain-slope), 0 when all are `Usable`.
    pub characterized: u32,
    /// Side of the square tiles the triangles are ordered by, millimetres; 0: not tiled.
    /// When not 0 the triangles are sorted (stably) by the tile of their centroid, tile
    /// (ix, iy) = floor((c - bounds_min) / side) clamped to the map, key iy * nx + ix with
    /// nx = max(1, ceil((bounds_max.x - bounds_min.x) / side)): a consumer finds one tile's
    /// triangles by binary search and reads only those. A consumer that ignores the field
    /// reads the same whole mesh. (Was `reserved`, zero: senders of that contract send an
    /// untiled mesh.)
    pub tile_mm: u32,
}

/// One mesh vertex, world frame, metres, z up.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::TerrainVertex")]
pub struct TerrainVertex {
    /// Position [x, y, z] in metres.
    pub p: [f64; 3],
}

/// One mesh triangle: indices into the vertex slice, counter-clockwise seen from above (its
/// normal points up, out of the ground), and its [`TriangleClass`] as `u32`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("vtt::TerrainTriangle")]
pub struct TerrainTriangle {
    /// Vertex indices, each < `vertex_count`.
    pub v: [u32; 3],
    /// [`TriangleClass`] code.
    pub class: u32,
}
