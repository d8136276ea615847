//! The terrain mesh on the wire: the two ports a terrain plugin publishes (vertices and
//! triangles, each a slice with a [`TerrainMeshHeader`], history 1) and [`MeshInputs`], the
//! consumer side that waits for both halves of one mesh.

use std::cell::RefCell;
use std::time::{Duration, Instant};

use vtt_schemas::{wire_type_name, TerrainMeshHeader, TerrainTriangle, TerrainVertex};

use crate::{Event, Flow, NodeContext, PortDecl, Qos, SdkError, SliceInput, SliceSample, Wakeable};

/// Port carrying the vertex slice.
pub const VERTICES_PORT: &str = "vertices";
/// Port carrying the triangle slice.
pub const TRIANGLES_PORT: &str = "triangles";

/// The two terrain ports: outputs of the terrain plugins, and the inputs every consumer
/// declares (the ones [`MeshInputs`] reads).
pub fn ports() -> Vec<PortDecl> {
    vec![
        PortDecl::topic(
            VERTICES_PORT,
            wire_type_name::<TerrainVertex>(),
            "terrain vertices (slice, header vtt::TerrainMeshHeader), history 1",
        ),
        PortDecl::topic(
            TRIANGLES_PORT,
            wire_type_name::<TerrainTriangle>(),
            "terrain triangles with class (slice, header vtt::TerrainMeshHeader), history 1",
        ),
    ]
}

/// One mesh as it arrived, both halves read in place in shared memory (nothing is copied
/// and nothing in it is checked yet); the vertex half's header describes the mesh.
pub struct WireMesh {
    /// The vertices (metres, world frame) and the mesh header.
    pub vertices: SliceSample<TerrainVertex, TerrainMeshHeader>,
    /// The triangles (vertex indices and class), with the same `mesh_id`.
    pub triangles: SliceSample<TerrainTriangle, TerrainMeshHeader>,
}

/// The consumer side of the terrain mesh: its `vertices` and `triangles` inputs. Open it
/// before other start-up work, so that the terrain node's first send finds its readers
/// connected.
pub struct MeshInputs {
    vertices: SliceInput<TerrainVertex, TerrainMeshHeader>,
    triangles: SliceInput<TerrainTriangle, TerrainMeshHeader>,
    /// Halves read by [`Self::poll_newer`] whose other half had not come yet.
    pending: RefCell<Halves>,
    /// The node's [`MeshParams::tile_cache`].
    tile_cache: usize,
}

/// The newest vertex and triangle halves read, not yet paired.
type Halves = (
    Option<SliceSample<TerrainVertex, TerrainMeshHeader>>,
    Option<SliceSample<TerrainTriangle, TerrainMeshHeader>>,
);

impl MeshInputs {
    /// Opens both inputs of `ctx`.
    pub fn open(ctx: &NodeContext) -> Result<Self, SdkError> {
        Ok(Self {
            vertices: ctx.slice_input(VERTICES_PORT, Qos::LATEST)?,
            triangles: ctx.slice_input(TRIANGLES_PORT, Qos::LATEST)?,
            pending: RefCell::new((None, None)),
            tile_cache: tile_cache(&ctx.spec().params)? as usize,
        })
    }

    /// Tiles of a tiled map this node keeps built at once (its `tile_cache` param).
    pub fn tile_cache(&self) -> usize {
        self.tile_cache
    }

    /// The two inputs, to wait on with other ports (a new terrain version wakes them).
    pub fn wakeables(&self) -> [&dyn Wakeable; 2] {
        [&self.vertices, &self.triangles]
    }

    /// The newest whole mesh with a version (`mesh_id`) above `after` that has arrived, without
    /// waiting; a half whose other half is still to come is kept for the next call.
    pub fn poll_newer(&self, after: u32) -> Result<Option<WireMesh>, SdkError> {
        let mut pending = self.pending.borrow_mut();
        while let Some(v) = self.vertices.try_borrow()? {
            pending.0 = Some(v);
        }
        while let Some(t) = self.triangles.try_borrow()? {
            pending.1 = Some(t);
        }
        let id = |h: &TerrainMeshHeader| h.mesh_id;
        let paired = match &*pending {
            (Some(v), Some(t)) => id(v.header()) == id(t.header()) && id(v.header()) > after,
            _ => false,
        };
        if !paired {
            return Ok(None);
        }
        let (vertices, triangles) = std::mem::take(&mut *pending);
        Ok(vertices
            .zip(triangles)
            .map(|(vertices, triangles)| WireMesh {
                vertices,
                triangles,
            }))
    }

    /// Waits up to `timeout` for both halves of one mesh (the newest of each).
    pub fn receive(&self, ctx: &NodeContext, timeout: Duration) -> Result<WireMesh, SdkError> {
        let deadline = Instant::now() + timeout;
        let (mut verts, mut tris, mut mesh) = (None, None, None);
        let inputs: [&dyn Wakeable; 2] = [&self.vertices, &self.triangles];
        ctx.events(&inputs, Some(timeout), |event| {
            match event {
                Event::Stop => return Err(SdkError::StopRequested),
                Event::Data(_) | Event::Timeout => {}
            }
            while let Some(v) = self.vertices.try_borrow()? {
                verts = Some(v);
            }
            while let Some(t) = self.triangles.try_borrow()? {
                tris = Some(t);
            }
            match (verts.take(), tris.take()) {
                (Some(vertices), Some(triangles))
                    if vertices.header().mesh_id == triangles.header().mesh_id =>
                {
                    mesh = Some(WireMesh {
                        vertices,
                        triangles,
                    });
                    return Ok(Flow::Break);
                }
                (v, t) => (verts, tris) = (v, t),
            }
            if Instant::now() >= deadline {
                return Err(SdkError::Timeout {
                    port: format!("{VERTICES_PORT}/{TRIANGLES_PORT}"),
                    seconds: timeout.as_secs_f64(),
                });
            }
            Ok(Flow::Continue)
        })?;
        mesh.ok_or(SdkError::StopRequested)
    }

    /// [`Self::receive`], the mesh then rebuilt in place by `build` (for example a ground
    /// model's `from_wire`); a mesh `build` refuses is [`SdkError::BadMessage`] with its
    /// reason.
    pub fn receive_as<T, E: std::fmt::Display>(
        &self,
        ctx: &NodeContext,
        timeout: Duration,
        build: impl FnOnce(&TerrainMeshHeader, &[TerrainVertex], &[TerrainTriangle]) -> Result<T, E>,
    ) -> Result<T, SdkError> {
        self.receive(ctx, timeout)?.build(build)
    }
}

impl vtt_schemas::MeshSlices for WireMesh {
    fn header(&self) -> &TerrainMeshHeader {
        self.vertices.header()
    }
    fn vertices(&self) -> &[TerrainVertex] {
        self.vertices.items()
    }
    fn triangles(&self) -> &[TerrainTriangle] {
        self.triangles.items()
    }
}

/// Tiles a mesh reader keeps built unless its `tile_cache` param says otherwise.
pub const DEFAULT_TILE_CACHE: u32 = 64;

crate::params! {
    /// The params every node that reads the terrain mesh declares.
    pub struct MeshParams {
        /// tiles of a tiled map whose BVH this node keeps built at once (least recently used goes first)
        pub tile_cache: u32 = DEFAULT_TILE_CACHE, range(1, 4096);
    }
}

/// The node's `tile_cache`, or [`DEFAULT_TILE_CACHE`] for a plugin that does not declare
/// [`MeshParams`].
fn tile_cache(params: &crate::Params) -> Result<u32, SdkError> {
    match params.contains_key("tile_cache") {
        true => Ok(MeshParams::from_params(params)?.tile_cache),
        false => Ok(DEFAULT_TILE_CACHE),
    }
}

impl WireMesh {
    /// Its version ([`TerrainMeshHeader::mesh_id`]).
    pub fn version(&self) -> u32 {
        self.vertices.header().mesh_id
    }

    /// The mesh handed whole to `build`, which may keep it and read it in place for as long
    /// as it lives (a ground model's query over a tiled map); a mesh `build` refuses is
    /// [`SdkError::BadMessage`] with its reason.
    pub fn into_built<T, E: std::fmt::Display>(
        self,
        build: impl FnOnce(Box<dyn vtt_schemas::MeshSlices>) -> Result<T, E>,
    ) -> Result<T, SdkError> {
        build(Box::new(self)).map_err(|e| SdkError::BadMessage {
            port: format!("{VERTICES_PORT}/{TRIANGLES_PORT}"),
            reason: e.to_string(),
        })
    }

    /// The mesh rebuilt in place by `build` (a ground model's `from_wire`); a mesh `build`
    /// refuses is [`SdkError::BadMessage`] with its reason.
    pub fn build<T, E: std::fmt::Display>(
        &self,
        build: impl FnOnce(&TerrainMeshHeader, &[TerrainVertex], &[TerrainTriangle]) -> Result<T, E>,
    ) -> Result<T, SdkError> {
        let (header, verts, tris) = (
            self.vertices.header(),
            self.vertices.items(),
            self.triangles.items(),
        );
        build(header, verts, tris).map_err(|e| SdkError::BadMessage {
            port: format!("{VERTICES_PORT}/{TRIANGLES_PORT}"),
            reason: e.to_string(),
        })
    }
}
