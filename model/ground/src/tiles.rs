//! A large map in tiles. The terrain node sorts the triangles by the square tile of the xy
//! plane their centroid lies in (header `tile_mm`); a consumer reads the mesh in place in
//! shared memory and builds the BVH of only the tiles it asks about, each grown by a halo of
//! its neighbours' triangles, keeping at most a set number (least recently used goes first).

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use parry3d::math::Vector;
use parry3d::shape::TriMesh;
use vtt_schemas::{MeshSlices, TerrainMeshHeader, TriangleClass};

use crate::mesh::{check_header, cross_of, degenerate, unit_normal};
use crate::{TerrainError, TerrainMesh};

/// Ground around a tile's square that its BVH holds too, metres. A query at a point of the
/// tile, or along a segment whose middle is in it and whose ends are within
/// `HALO_M - EXACT_WITHIN_M` of the middle, sees every triangle the whole mesh would.
pub const HALO_M: f64 = 4.0;
/// Widest a triangle of a tiled mesh may be along x or y, metres (so that a tile's halo
/// holds every triangle that reaches into it from the tiles next to it).
pub const MAX_TRIANGLE_M: f64 = HALO_M;
/// Smallest tile side, metres (a tile's neighbours hold every triangle its halo meets).
pub const MIN_TILE_M: f64 = HALO_M + MAX_TRIANGLE_M;

/// Square tiles over a map's xy bounds: tile (ix, iy) covers
/// [origin + (ix, iy) side, origin + (ix + 1, iy + 1) side); points past the edge belong to
/// the nearest tile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileLayout {
    /// Lower xy corner of tile (0, 0), metres.
    pub origin: [f64; 2],
    /// Side, metres.
    pub side: f64,
    /// Tiles along x and along y.
    pub count: [usize; 2],
}

impl TileLayout {
    /// Tiles of `side` metres over the bounds (min, max) of a map.
    pub fn new(lo: [f64; 3], hi: [f64; 3], side: f64) -> Self {
        let n = |k: usize| (((hi[k] - lo[k]) / side).ceil() as usize).max(1);
        Self {
            origin: [lo[0], lo[1]],
            side,
            count: [n(0), n(1)],
        }
    }

    /// The layout a mesh header gives (`None`: not tiled).
    pub fn of_header(h: &TerrainMeshHeader) -> Option<Self> {
        (h.tile_mm > 0).then(|| Self::new(h.bounds_min, h.bounds_max, h.tile_mm as f64 / 1e3))
    }

    /// The tile holding (x, y), clamped to the map.
    pub fn tile(&self, x: f64, y: f64) -> [usize; 2] {
        let at = |v: f64, k: usize| {
            let i = ((v - self.origin[k]) / self.side).floor().max(0.0) as usize;
            i.min(self.count[k] - 1)
        };
        [at(x, 0), at(y, 1)]
    }

    /// The sort key of tile `t`: row-major, y outer.
    pub fn key(&self, t: [usize; 2]) -> usize {
        t[1] * self.count[0] + t[0]
    }

    /// The key of the tile a triangle's centroid lies in.
    pub fn key_of(&self, corners: &[[f64; 3]; 3]) -> usize {
        let c = |k: usize| (corners[0][k] + corners[1][k] + corners[2][k]) / 3.0;
        self.key(self.tile(c(0), c(1)))
    }

    /// The xy square (min, max) of tile `t` grown by `margin` metres.
    pub fn square(&self, t: [usize; 2], margin: f64) -> ([f64; 2], [f64; 2]) {
        let lo = |k: usize| self.origin[k] + t[k] as f64 * self.side - margin;
        (
            [lo(0), lo(1)],
            [
                lo(0) + self.side + 2.0 * margin,
                lo(1) + self.side + 2.0 * margin,
            ],
        )
    }
}

/// Sorts `mesh`'s triangles (with their classes) stably by the tile of their centroid, the
/// order a tiled header promises; refuses a mesh with a triangle wider than
/// [`MAX_TRIANGLE_M`] or tiles narrower than [`MIN_TILE_M`].
pub fn order_by_tile(mesh: &mut TerrainMesh, layout: &TileLayout) -> Result<(), TerrainError> {
    if layout.side < MIN_TILE_M {
        return Err(TerrainError::Mesh(format!(
            "tiles of {} m are narrower than {MIN_TILE_M} m",
            layout.side
        )));
    }
    if let Some(t) = (0..mesh.triangles.len()).find(|&t| width(&mesh.corners(t)) > MAX_TRIANGLE_M) {
        return Err(TerrainError::Mesh(format!(
            "triangle {t} is {:.2} m wide, more than the {MAX_TRIANGLE_M} m a tiled mesh holds: send it whole (raise tile_above)",
            width(&mesh.corners(t))
        )));
    }
    let mut order: Vec<(usize, u32)> = (0..mesh.triangles.len())
        .map(|t| (layout.key_of(&mesh.corners(t)), t as u32))
        .collect();
    order.sort_by_key(|&(key, _)| key);
    let pick = |t: &(usize, u32)| t.1 as usize;
    mesh.triangles = order.iter().map(|t| mesh.triangles[pick(t)]).collect();
    mesh.classes = order.iter().map(|t| mesh.classes[pick(t)]).collect();
    Ok(())
}

/// One tile's BVH: its triangles and those of the halo.
pub(crate) struct Piece {
    /// The triangles, counter-clockwise seen from above (`None`: the tile and its halo hold
    /// none, a gap in the map).
    pub shape: Option<TriMesh>,
    /// Index in the whole mesh of each of `shape`'s triangles; empty: the same index.
    pub global: Vec<u32>,
}

impl Piece {
    /// Index in the whole mesh of triangle `local`.
    pub fn global(&self, local: u32) -> usize {
        if self.global.is_empty() {
            local as usize
        } else {
            self.global[local as usize] as usize
        }
    }
}

/// The built pieces, each with the tick it was last used at.
#[derive(Default)]
struct Cache {
    pieces: HashMap<usize, (Rc<Piece>, u64)>,
    tick: u64,
    built: u64,
    /// Seconds spent building pieces.
    seconds: f64,
}

/// A tiled mesh read in place, its pieces built on demand. Nothing is read until a tile is
/// asked about: each triangle is checked as a piece reads it, and the first one that
/// breaks the contract is kept as the mesh's fault (it is left out: no ground there).
pub(crate) struct Tiles {
    layout: TileLayout,
    wire: Box<dyn MeshSlices>,
    /// Tiles around a tile whose triangles may meet its halo.
    reach: usize,
    capacity: usize,
    cache: RefCell<Cache>,
    fault: RefCell<Option<String>>,
}

/// One triangle as read from the wire and checked.
struct Read {
    corners: [[f64; 3]; 3],
    /// Vertex indices, counter-clockwise seen from above.
    v: [u32; 3],
    class: TriangleClass,
}

impl Tiles {
    /// Checks the header (schema, counts, tile side); keeps at most `capacity` pieces.
    pub fn new(wire: Box<dyn MeshSlices>, capacity: usize) -> Result<Self, TerrainError> {
        let h = *wire.header();
        let layout = TileLayout::of_header(&h)
            .ok_or_else(|| TerrainError::Mesh("the mesh is not tiled (tile_mm 0)".into()))?;
        check_tiled(&h, wire.as_ref(), &layout)?;
        Ok(Self {
            reach: ((HALO_M + MAX_TRIANGLE_M) / layout.side).ceil() as usize,
            layout,
            wire,
            capacity: capacity.max(1),
            cache: RefCell::default(),
            fault: RefCell::default(),
        })
    }

    /// The header of the mesh.
    pub fn header(&self) -> &TerrainMeshHeader {
        self.wire.header()
    }

    /// The tile layout.
    pub fn layout(&self) -> &TileLayout {
        &self.layout
    }

    /// Pieces built so far (built again after eviction counts again) and the seconds spent.
    pub fn built(&self) -> (u64, f64) {
        let c = self.cache.borrow();
        (c.built, c.seconds)
    }

    /// Pieces held now.
    pub fn held(&self) -> usize {
        self.cache.borrow().pieces.len()
    }

    /// The first triangle read that breaks the contract, said in words.
    pub fn fault(&self) -> Option<String> {
        self.fault.borrow().clone()
    }

    fn note_fault(&self, why: String) {
        self.fault.borrow_mut().get_or_insert(why);
    }

    /// The class of triangle `t` of a built piece.
    pub fn class(&self, t: usize) -> TriangleClass {
        TriangleClass::from_u32(self.wire.triangles()[t].class).unwrap_or(TriangleClass::Usable)
    }

    /// The unit normal (pointing up) of triangle `t` of a built piece.
    pub fn normal(&self, t: usize) -> [f64; 3] {
        let v = self.wire.vertices();
        let n = unit_normal(self.wire.triangles()[t].v.map(|i| v[i as usize].p));
        if n[2] < 0.0 {
            n.map(|c| -c)
        } else {
            n
        }
    }

    /// Triangle `t`, checked: indices in range, finite corners, a known class, not
    /// degenerate, at most [`MAX_TRIANGLE_M`] wide.
    fn read(&self, t: usize) -> Result<Read, String> {
        let (verts, tri) = (self.wire.vertices(), self.wire.triangles()[t]);
        if let Some(&i) = tri.v.iter().find(|&&i| i as usize >= verts.len()) {
            let n = verts.len();
            return Err(format!(
                "triangle {t} refers to vertex {i}, but there are {n}"
            ));
        }
        let corners = tri.v.map(|i| verts[i as usize].p);
        if corners.iter().flatten().any(|c| !c.is_finite()) {
            return Err(format!(
                "triangle {t} has a vertex that is not finite: {corners:?}"
            ));
        }
        let class = TriangleClass::from_u32(tri.class)
            .ok_or_else(|| format!("triangle {t} has unknown class {}", tri.class))?;
        let n = cross_of(corners);
        degenerate(t, n).map_or(Ok(()), Err)?;
        if width(&corners) > MAX_TRIANGLE_M {
            return Err(format!(
                "triangle {t} is wider than {MAX_TRIANGLE_M} m, the most a tiled mesh holds"
            ));
        }
        let mut v = tri.v;
        if n[2] < 0.0 {
            v.swap(1, 2);
        }
        Ok(Read { corners, v, class })
    }

    /// The piece of the tile holding (x, y), built if it is not held.
    pub fn piece_at(&self, x: f64, y: f64) -> Rc<Piece> {
        let tile = self.layout.tile(x, y);
        let key = self.layout.key(tile);
        let mut cache = self.cache.borrow_mut();
        cache.tick += 1;
        let tick = cache.tick;
        if let Some(held) = cache.pieces.get_mut(&key) {
            held.1 = tick;
            return held.0.clone();
        }
        if cache.pieces.len() >= self.capacity {
            let oldest = cache
                .pieces
                .iter()
                .min_by_key(|(_, p)| p.1)
                .map(|(k, _)| *k);
            oldest.map(|k| cache.pieces.remove(&k));
        }
        let clock = std::time::Instant::now();
        let piece = Rc::new(self.build(tile));
        cache.built += 1;
        cache.seconds += clock.elapsed().as_secs_f64();
        cache.pieces.insert(key, (piece.clone(), tick));
        piece
    }

    /// The triangles whose centroid lies in the tile holding (x, y), as a mesh of their own
    /// (full resolution, no halo), with the tile's key.
    pub fn tile_mesh(&self, x: f64, y: f64) -> Result<(usize, TerrainMesh), TerrainError> {
        let key = self.layout.key(self.layout.tile(x, y));
        let (mut points, mut index, mut classes) = (Renumber::default(), Vec::new(), Vec::new());
        for (_, r) in self.run(key) {
            index.push(r.v.map(|i| points.index(i, || self.wire.vertices()[i as usize].p)));
            classes.push(r.class);
        }
        let mut mesh = TerrainMesh::new(points.points, index)?;
        mesh.classes = classes;
        Ok((key, mesh))
    }

    /// A coarse picture of the whole map on a grid of `cell` metres (reads all of it).
    pub fn overview(&self, cell: f64) -> Overview {
        let h = self.wire.header();
        let count = |k: usize| ((h.bounds_max[k] - h.bounds_min[k]) / cell).floor() as usize + 1;
        let (nx, ny) = (count(0), count(1));
        let at = |p: [f64; 3]| {
            let i = |k: usize| {
                let i = ((p[k] - h.bounds_min[k]) / cell).round().max(0.0) as usize;
                i.min([nx, ny][k] - 1)
            };
            i(1) * nx + i(0)
        };
        let mut z = vec![f64::NAN; nx * ny];
        let mut class = vec![TriangleClass::Usable; nx * ny];
        for t in 0..self.wire.triangles().len() {
            let Ok(r) = self.read(t).map_err(|e| self.note_fault(e)) else {
                continue;
            };
            for p in r.corners {
                let k = at(p);
                z[k] = if z[k].is_nan() { p[2] } else { z[k].max(p[2]) };
            }
            let c = r.corners;
            let k = at([0, 1, 2].map(|a| (c[0][a] + c[1][a] + c[2][a]) / 3.0));
            class[k] = worse(class[k], r.class);
        }
        Overview {
            count: [nx, ny],
            origin: [h.bounds_min[0], h.bounds_min[1]],
            cell,
            z,
            class,
        }
    }

    /// The triangles of the tile with key `key` (a run of the sorted slice), read and
    /// checked, with their index; one that breaks the contract or lies in another tile is
    /// the fault, left out.
    fn run(&self, key: usize) -> impl Iterator<Item = (usize, Read)> + '_ {
        let n = self.wire.triangles().len();
        let key_at = |t: usize| match self.read(t) {
            Ok(r) => self.layout.key_of(&r.corners),
            Err(_) => usize::MAX,
        };
        let start = partition(n, |t| key_at(t) < key);
        let end = start + partition(n - start, |t| key_at(start + t) <= key);
        (start..end).filter_map(move |t| match self.read(t) {
            Ok(r) if self.layout.key_of(&r.corners) == key => Some((t, r)),
            Ok(r) => {
                let at = self.layout.key_of(&r.corners);
                self.note_fault(format!(
                    "triangle {t} lies in tile {at} among the triangles of tile {key}: the mesh is not in tile order"
                ));
                None
            }
            Err(e) => {
                self.note_fault(e);
                None
            }
        })
    }

    /// The BVH of tile `tile`'s square grown by [`HALO_M`]: every triangle whose bounds meet
    /// it, from the tiles around as far as the widest triangle may reach.
    fn build(&self, tile: [usize; 2]) -> Piece {
        let (lo, hi) = self.layout.square(tile, HALO_M);
        let r = self.reach;
        let (mut points, mut index, mut global) = (Renumber::default(), Vec::new(), Vec::new());
        let verts = self.wire.vertices();
        for iy in tile[1].saturating_sub(r)..=(tile[1] + r).min(self.layout.count[1] - 1) {
            for ix in tile[0].saturating_sub(r)..=(tile[0] + r).min(self.layout.count[0] - 1) {
                for (t, read) in self.run(self.layout.key([ix, iy])) {
                    if !meets(&read.corners, lo, hi) {
                        continue;
                    }
                    index.push(read.v.map(|i| {
                        points.index(i, || {
                            let p = verts[i as usize].p;
                            Vector::new(p[0], p[1], p[2])
                        })
                    }));
                    global.push(t as u32);
                }
            }
        }
        Piece {
            shape: TriMesh::new(points.points, index).ok(),
            global,
        }
    }
}

/// Vertices of the whole mesh numbered anew in the order a piece first uses them.
struct Renumber<P> {
    local: HashMap<u32, u32>,
    points: Vec<P>,
}

impl<P> Default for Renumber<P> {
    fn default() -> Self {
        Self {
            local: HashMap::new(),
            points: Vec::new(),
        }
    }
}

impl<P> Renumber<P> {
    /// The new index of vertex `i`, its point (`point`) added when it is first seen.
    fn index(&mut self, i: u32, point: impl FnOnce() -> P) -> u32 {
        let points = &mut self.points;
        *self.local.entry(i).or_insert_with(|| {
            points.push(point());
            points.len() as u32 - 1
        })
    }
}

/// A coarse picture of a tiled map for the viewer: sample (i, j) at origin + (i, j) cell,
/// the highest vertex nearest it (NaN where there is none: a gap) and the worst class of the
/// triangles whose centroid is nearest it (excluded over kept over usable).
#[derive(Debug, Clone, PartialEq)]
pub struct Overview {
    /// Samples along x and y.
    pub count: [usize; 2],
    /// xy of sample (0, 0), metres.
    pub origin: [f64; 2],
    /// Spacing, metres.
    pub cell: f64,
    /// Heights `z[j * nx + i]`, metres; NaN: no ground.
    pub z: Vec<f64>,
    /// Classes, indexed as `z`.
    pub class: Vec<TriangleClass>,
}

/// The class a viewer shows for ground holding both: excluded over kept over usable.
fn worse(a: TriangleClass, b: TriangleClass) -> TriangleClass {
    let rank = |c: TriangleClass| match c {
        TriangleClass::Usable => 0,
        TriangleClass::KeptNearBase => 1,
        TriangleClass::ExcludedSteep => 2,
    };
    if rank(b) > rank(a) {
        b
    } else {
        a
    }
}

/// The first i in 0..n for which `below(i)` is false (`below` true then false along 0..n).
fn partition(n: usize, below: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if below(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// True when the xy bounds of triangle `c` meet the square (lo, hi).
fn meets(c: &[[f64; 3]; 3], lo: [f64; 2], hi: [f64; 2]) -> bool {
    (0..2).all(|k| {
        let min = c[0][k].min(c[1][k]).min(c[2][k]);
        let max = c[0][k].max(c[1][k]).max(c[2][k]);
        max >= lo[k] && min <= hi[k]
    })
}

/// Checks a tiled mesh's header: schema, counts against the slices, tile side.
fn check_tiled(
    h: &TerrainMeshHeader,
    wire: &dyn MeshSlices,
    layout: &TileLayout,
) -> Result<(), TerrainError> {
    check_header(h, wire.vertices().len(), wire.triangles().len())?;
    if wire.triangles().is_empty() || layout.side < MIN_TILE_M {
        return Err(TerrainError::Mesh(format!(
            "a tiled mesh needs triangles and tiles of at least {MIN_TILE_M} m (side {} m)",
            layout.side
        )));
    }
    Ok(())
}

/// The larger of a triangle's x and y extents, metres.
fn width(c: &[[f64; 3]; 3]) -> f64 {
    let span = |k: usize| c[0][k].max(c[1][k]).max(c[2][k]) - c[0][k].min(c[1][k]).min(c[2][k]);
    span(0).max(span(1))
}
