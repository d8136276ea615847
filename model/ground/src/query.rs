//! Geometric questions about a terrain, answered with a parry3d TriMesh and its BVH: one
//! over the whole mesh, or one per tile of a tiled map ([`crate::tiles`]).

use std::rc::Rc;

use glam::DVec3;
use parry3d::math::{Pose, Vector};
use parry3d::query::{closest_points, ClosestPoints, PointQuery, Ray, RayCast};
use parry3d::shape::{Segment, TriMesh};
use vtt_robot::constraints::{golden_min, Clearance};
use vtt_schemas::{MeshSlices, TriangleClass};

use crate::memo::ClearanceMemo;
use crate::tiles::{Overview, Piece, TileLayout, Tiles};
use crate::{TerrainError, TerrainMesh};

/// Where a vertical line meets the terrain's top surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The point [x, y, z], metres.
    pub p: [f64; 3],
    /// Unit normal of the triangle hit (pointing up).
    pub normal: [f64; 3],
    /// Index of the triangle hit.
    pub triangle: usize,
    /// Class of the triangle hit.
    pub class: TriangleClass,
}

/// A terrain prepared for queries. World frame, metres, z up.
pub struct TerrainQuery {
    ground: Backing,
    top: f64,
    bottom: f64,
    clearances: ClearanceMemo,
}

/// What a tiled map's queries have cost so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TileStats {
    /// The tiles.
    pub layout: TileLayout,
    /// BVHs held now.
    pub held: usize,
    /// BVHs built so far (one built again after it was dropped counts again).
    pub built: u64,
    /// Seconds spent building them.
    pub build_s: f64,
}

/// What the queries are answered on.
enum Backing {
    /// One mesh and one BVH over all of it.
    Whole {
        mesh: TerrainMesh,
        piece: Box<Piece>,
    },
    /// A tiled mesh read in place, a BVH per tile built when asked.
    Tiled(Tiles),
}

/// The piece a query is answered on: the whole mesh's, or a tile's held in the cache.
enum PieceRef<'a> {
    Whole(&'a Piece),
    Tile(Rc<Piece>),
}

impl std::ops::Deref for PieceRef<'_> {
    type Target = Piece;
    fn deref(&self) -> &Piece {
        match self {
            Self::Whole(p) => p,
            Self::Tile(p) => p,
        }
    }
}

impl TerrainQuery {
    /// Builds the BVH over `mesh`.
    pub fn new(mesh: TerrainMesh) -> Result<Self, TerrainError> {
        let verts = mesh
            .vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect();
        let shape = TriMesh::new(verts, mesh.triangles.clone())
            .map_err(|e| TerrainError::Mesh(format!("parry3d refused the mesh: {e:?}")))?;
        let (lo, hi) = mesh.bounds();
        let piece = Box::new(Piece {
            shape: Some(shape),
            global: Vec::new(),
        });
        Ok(Self::on(Backing::Whole { mesh, piece }, lo, hi))
    }

    /// The query for a mesh as it arrived: a tiled one (header `tile_mm` > 0) is read in place
    /// and a BVH built per tile asked about, at most `tiles` held at once; any other is
    /// rebuilt whole ([`TerrainMesh::from_wire`], then [`Self::new`]).
    pub fn from_slices(wire: Box<dyn MeshSlices>, tiles: usize) -> Result<Self, TerrainError> {
        let h = *wire.header();
        if h.tile_mm == 0 {
            let mesh = TerrainMesh::from_wire(&h, wire.vertices(), wire.triangles())?;
            return Self::new(mesh);
        }
        let tiled = Tiles::new(wire, tiles)?;
        Ok(Self::on(Backing::Tiled(tiled), h.bounds_min, h.bounds_max))
    }

    fn on(ground: Backing, lo: [f64; 3], hi: [f64; 3]) -> Self {
        Self {
            ground,
            top: hi[2] + 1.0,
            bottom: lo[2] - 1.0,
            clearances: ClearanceMemo::default(),
        }
    }

    /// The whole mesh, when it is held whole (`None` for a tiled map).
    pub fn mesh(&self) -> Option<&TerrainMesh> {
        match &self.ground {
            Backing::Whole { mesh, .. } => Some(mesh),
            Backing::Tiled(_) => None,
        }
    }

    /// Axis-aligned bounds of the map (min, max), metres.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        match &self.ground {
            Backing::Whole { mesh, .. } => mesh.bounds(),
            Backing::Tiled(t) => {
                let h = t.header();
                (h.bounds_min, h.bounds_max)
            }
        }
    }

    /// Of a tiled map: its layout and what was built; `None` for a whole mesh.
    pub fn tiles(&self) -> Option<TileStats> {
        match &self.ground {
            Backing::Whole { .. } => None,
            Backing::Tiled(t) => {
                let (built, build_s) = t.built();
                Some(TileStats {
                    layout: *t.layout(),
                    held: t.held(),
                    built,
                    build_s,
                })
            }
        }
    }

    /// Of a tiled map, the first triangle read that broke the wire contract (left out of
    /// the ground), said in words.
    pub fn fault(&self) -> Option<String> {
        match &self.ground {
            Backing::Whole { .. } => None,
            Backing::Tiled(t) => t.fault(),
        }
    }

    /// [`Self::fault`] as an error: `Ok` while every triangle read kept the contract.
    pub fn check(&self) -> Result<(), TerrainError> {
        self.fault()
            .map_or(Ok(()), |f| Err(TerrainError::Mesh(format!("terrain: {f}"))))
    }

    /// Of a tiled map, a line on its tiles: how many, how many BVHs built and held.
    pub fn tiles_note(&self) -> Option<String> {
        let s = self.tiles()?;
        let [nx, ny] = s.layout.count;
        Some(format!(
            "terrain in {} tiles of {} m: {} built in {:.3} s, {} held",
            nx * ny,
            s.layout.side,
            s.built,
            s.build_s,
            s.held
        ))
    }

    /// Of a tiled map: the tile holding (x, y) at full resolution (its key and mesh).
    pub fn tile_mesh(&self, x: f64, y: f64) -> Option<Result<(usize, TerrainMesh), TerrainError>> {
        match &self.ground {
            Backing::Whole { .. } => None,
            Backing::Tiled(t) => Some(t.tile_mesh(x, y)),
        }
    }

    /// Of a tiled map: a coarse picture on a grid of `cell` metres ([`Overview`]).
    pub fn overview(&self, cell: f64) -> Option<Overview> {
        match &self.ground {
            Backing::Whole { .. } => None,
            Backing::Tiled(t) => Some(t.overview(cell)),
        }
    }

    /// The piece that answers queries at (x, y).
    fn piece_at(&self, x: f64, y: f64) -> PieceRef<'_> {
        match &self.ground {
            Backing::Whole { piece, .. } => PieceRef::Whole(piece),
            Backing::Tiled(t) => PieceRef::Tile(t.piece_at(x, y)),
        }
    }

    /// Unit normal (pointing up) and class of triangle `t` of the whole mesh.
    fn facet(&self, t: usize) -> ([f64; 3], TriangleClass) {
        match &self.ground {
            Backing::Whole { mesh, .. } => (mesh.normal(t), mesh.classes[t]),
            Backing::Tiled(tiles) => (tiles.normal(t), tiles.class(t)),
        }
    }

    /// The highest surface point above (x, y), or `None` outside the terrain.
    pub fn surface_at(&self, x: f64, y: f64) -> Option<SurfacePoint> {
        let ray = Ray::new(Vector::new(x, y, self.top), Vector::new(0.0, 0.0, -1.0));
        let piece = self.piece_at(x, y);
        let hit = piece.shape.as_ref()?.cast_local_ray_and_get_normal(
            &ray,
            self.top - self.bottom,
            true,
        )?;
        let triangle = piece.global(hit.subshape);
        let z = self.top - hit.time_of_impact;
        let (normal, class) = self.facet(triangle);
        Some(SurfacePoint {
            p: [x, y, z],
            normal,
            triangle,
            class,
        })
    }

    /// Unit terrain normals under the nodes `ground` of `nodes`; `None` if one is off the
    /// terrain.
    pub fn normals_under(
        &self,
        nodes: &[glam::DVec3],
        ground: &[usize],
    ) -> Option<Vec<glam::DVec3>> {
        ground
            .iter()
            .map(|&g| {
                self.surface_at(nodes[g].x, nodes[g].y)
                    .map(|s| glam::DVec3::from_array(s.normal))
            })
            .collect()
    }

    /// Signed height of `p` above the top surface (negative below it); `None` outside.
    pub fn height_above(&self, p: [f64; 3]) -> Option<f64> {
        self.surface_at(p[0], p[1]).map(|s| p[2] - s.p[2])
    }
}

/// Most surface crossings followed along one segment.
const MAX_CROSSINGS: usize = 16;
/// Distance from the terrain within which a clear segment's distance is exact, metres.
pub const EXACT_WITHIN_M: f64 = 0.2;
/// Samples of the vertical height of a segment farther than [`EXACT_WITHIN_M`].
const FAR_SAMPLES: usize = 9;
/// Precision of the deepest point along a segment, as a fraction of its length.
const GOLDEN_TOLERANCE: f64 = 1e-5;
/// Spacing of the samples of a piece below the surface before the deepest is refined,
/// metres. Under uneven ground the depth along a member dips more than once: it is piecewise
/// linear between the triangle edges the member passes under, and a quarter of the shipped
/// terrains' 0.25 m grid sees each piece (at 25 cm, an fBm-rough plan passed the planner
/// with a member 0.2 mm deeper than its radius).
const PIECE_SPACING_M: f64 = 0.0625;
/// Fewest and most samples of one piece.
const PIECE_SAMPLES: (usize, usize) = (8, 64);
/// A piece below the surface shorter than this fraction of the segment is measured at its
/// middle.
const SHORT_PIECE: f64 = 0.02;
/// A clear segment with an end this close to the surface takes that end's clearance, metres.
pub const TOUCH_M: f64 = 0.01;

fn vector(p: DVec3) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

fn dvec(v: Vector) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

/// Normal distance of `q` from the facet at height `z` with unit normal `n` under it, and `n`.
fn normal_height(q: DVec3, (z, n): (f64, DVec3)) -> (f64, DVec3) {
    ((q.z - z) * n.z, n)
}

impl TerrainQuery {
    /// Normal distance of `q` from the surface under it (height x n_z, exact on the facet
    /// below) and that facet's normal; `None` outside.
    fn normal_height(&self, q: DVec3) -> Option<(f64, DVec3)> {
        let s = self.surface_at(q.x, q.y)?;
        Some(normal_height(q, (s.p[2], DVec3::from_array(s.normal))))
    }

    /// Signed distance of `q` from the surface, with the unit vector along which it grows:
    /// above, [`Self::normal_height`]; below, minus the distance to the nearest surface point
    /// (parry3d's projection, never farther than the surface straight above), which is the
    /// true depth at a stair's nosing where the facet under `q` is not the nearest one.
    fn signed_distance(&self, q: DVec3) -> Option<(f64, DVec3)> {
        let (h, n) = self.normal_height(q)?;
        if h >= 0.0 {
            return Some((h, n));
        }
        let above = -h / n.z.max(1e-6) + 1e-9;
        let proj = self
            .piece_at(q.x, q.y)
            .shape
            .as_ref()?
            .project_local_point_with_max_dist(vector(q), false, above)?;
        let out = dvec(proj.point) - q;
        let d = out.length();
        Some(if d > 1e-12 { (-d, out / d) } else { (h, n) })
    }

    /// Segment parameters in (0, 1) where `a`-`b` crosses the surface, in order.
    fn crossings(&self, a: DVec3, b: DVec3) -> Vec<f64> {
        let d = b - a;
        let mut out = Vec::new();
        let mid = a.lerp(b, 0.5);
        let piece = self.piece_at(mid.x, mid.y);
        let Some(shape) = piece.shape.as_ref() else {
            return out;
        };
        let mut from = 0.0;
        while out.len() < MAX_CROSSINGS {
            let ray = Ray::new(vector(a + d * from), vector(d));
            match shape.cast_local_ray(&ray, 1.0 - from, false) {
                Some(t) if from + t < 1.0 => {
                    out.push(from + t);
                    from += t + 1e-9;
                }
                _ => break,
            }
        }
        out
    }

    /// The distance of a segment that lies wholly above the surface, with the unit normal
    /// from the terrain's closest point to the segment's: exact (parry3d's closest points)
    /// within [`EXACT_WITHIN_M`] of the terrain; beyond it, the smallest vertical height at
    /// [`FAR_SAMPLES`] points, which is at least the true distance and so also beyond it.
    fn clear_distance(&self, a: DVec3, b: DVec3) -> Option<Clearance> {
        let seg = Segment::new(vector(a), vector(b));
        let id = Pose::identity();
        let mid = a.lerp(b, 0.5);
        let piece = self.piece_at(mid.x, mid.y);
        match closest_points(&id, piece.shape.as_ref()?, &id, &seg, EXACT_WITHIN_M).ok()? {
            ClosestPoints::WithinMargin(on_terrain, on_segment) => {
                let (pt, ps) = (dvec(on_terrain), dvec(on_segment));
                let gap = ps - pt;
                let len2 = (b - a).length_squared().max(1e-24);
                let s = ((ps - a).dot(b - a) / len2).clamp(0.0, 1.0);
                let normal = if gap.length() > 1e-12 {
                    gap.normalize()
                } else {
                    self.normal_height(ps)?.1
                };
                Some(Clearance {
                    distance: gap.length(),
                    normal,
                    s,
                })
            }
            ClosestPoints::Disjoint => self.lowest_sample(a, b),
            ClosestPoints::Intersecting => None,
        }
    }
}

impl TerrainQuery {
    /// The lowest vertical height of `a`-`b` at [`FAR_SAMPLES`] points, with its gradient.
    fn lowest_sample(&self, a: DVec3, b: DVec3) -> Option<Clearance> {
        let mut best: Option<Clearance> = None;
        for k in 0..FAR_SAMPLES {
            let s = k as f64 / (FAR_SAMPLES - 1) as f64;
            let q = a.lerp(b, s);
            let surf = self.surface_at(q.x, q.y)?;
            let n = DVec3::from_array(surf.normal);
            let nz = n.z.max(1e-6);
            let distance = q.z - surf.p[2];
            if best.is_none_or(|c| distance < c.distance) {
                best = Some(Clearance {
                    distance,
                    normal: DVec3::new(n.x / nz, n.y / nz, 1.0),
                    s,
                });
            }
        }
        best
    }
}

/// Where `depth` is least on [lo, hi] of a segment `len` metres long: the least of inner
/// samples about [`PIECE_SPACING_M`] apart, refined by golden-section search between its
/// neighbours (to [`GOLDEN_TOLERANCE`]).
fn deepest(depth: &dyn Fn(f64) -> f64, lo: f64, hi: f64, len: f64) -> f64 {
    let n = ((hi - lo) * len / PIECE_SPACING_M).ceil() as usize;
    let n = n.clamp(PIECE_SAMPLES.0, PIECE_SAMPLES.1);
    let step = (hi - lo) / n as f64;
    let (k, _) = (1..n)
        .map(|k| (k, depth(lo + step * k as f64)))
        .fold((1, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    let at = lo + step * k as f64;
    golden_min(depth, at - step, at + step, GOLDEN_TOLERANCE)
}

impl vtt_robot::constraints::Ground for TerrainQuery {
    fn surface(&self, x: f64, y: f64) -> Option<(f64, DVec3)> {
        self.surface_at(x, y)
            .map(|s| (s.p[2], DVec3::from_array(s.normal)))
    }

    fn segment_clearance(&self, a: DVec3, b: DVec3) -> Option<Clearance> {
        let under = |q: DVec3| self.surface(q.x, q.y);
        self.segment_clearance_over(a, b, [under(a)?, under(b)?])
    }

    /// On the mesh: a segment above the surface (no crossing inside, its start above, and
    /// not buried between two resting ends) gets the clearance of an end resting on the
    /// surface (within [`TOUCH_M`]), else parry's closest points (within [`EXACT_WITHIN_M`];
    /// farther, a sampled vertical height that is farther too); otherwise the surface
    /// crossings (ray casts along it) split it into pieces, and the deepest point of each
    /// piece below the surface is found by [`deepest`] on its distance to the nearest
    /// surface point (to 1e-5 of the length; pieces under 2 % of it at their middle).
    /// Recent answers are remembered (a step's members between its still feet recur).
    fn segment_clearance_over(
        &self,
        a: DVec3,
        b: DVec3,
        under: [(f64, DVec3); 2],
    ) -> Option<Clearance> {
        self.clearances
            .get_or(a, b, || self.clearance_over(a, b, under))
    }
}

impl TerrainQuery {
    /// [`vtt_robot::constraints::Ground::segment_clearance_over`], computed.
    fn clearance_over(&self, a: DVec3, b: DVec3, under: [(f64, DVec3); 2]) -> Option<Clearance> {
        let (ha, na) = normal_height(a, under[0]);
        let (hb, nb) = normal_height(b, under[1]);
        let cuts = self.crossings(a, b);
        let at = |s: f64| self.signed_distance(a.lerp(b, s));
        let depth = |s: f64| at(s).map_or(f64::INFINITY, |v| v.0);
        // No crossing inside: the segment is on one side throughout; above unless both ends
        // rest on the surface with it under a bump between them, which its middle tells.
        let resting = ha.max(hb) < TOUCH_M;
        if cuts.is_empty() && ha >= 0.0 && !(resting && depth(0.5) < 0.0) {
            // An end resting on the surface (a member at a ground node): the clearance is that
            // end's, to within TOUCH_M.
            if ha.min(hb) < TOUCH_M {
                let (distance, normal, s) = if ha <= hb {
                    (ha, na, 0.0)
                } else {
                    (hb, nb, 1.0)
                };
                return Some(Clearance {
                    distance,
                    normal,
                    s,
                });
            }
            if let Some(c) = self.clear_distance(a, b) {
                return Some(c);
            }
        }
        let bounds: Vec<f64> = std::iter::once(0.0)
            .chain(cuts.iter().copied())
            .chain(std::iter::once(1.0))
            .collect();
        let mut best: Option<Clearance> = None;
        for w in bounds.windows(2) {
            let mid = 0.5 * (w[0] + w[1]);
            if depth(mid) >= 0.0 {
                continue;
            }
            // A short piece dips at most its length times the slope: its middle will do.
            let s = if w[1] - w[0] < SHORT_PIECE {
                mid
            } else {
                deepest(&depth, w[0], w[1], a.distance(b))
            };
            let (distance, normal) = at(s)?;
            if best.is_none_or(|c| distance < c.distance) {
                best = Some(Clearance {
                    distance,
                    normal,
                    s,
                });
            }
        }
        // Only touching: the clearance is zero where it first meets the surface.
        if best.is_none() {
            let s = cuts.first().copied().unwrap_or(0.0);
            best = Some(Clearance {
                distance: 0.0,
                normal: at(s)?.1,
                s,
            });
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use vtt_robot::constraints::Ground;

    /// A cone 1 m high with a 0.5 m base radius at (2, 2) on flat ground, 5 cm grid.
    fn spike() -> TerrainQuery {
        let (n, res) = (81, 0.05);
        let h: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64 * res - 2.0, (k / n) as f64 * res - 2.0);
                (1.0 - x.hypot(y) / 0.5).max(0.0)
            })
            .collect();
        TerrainQuery::new(TerrainMesh::from_heightmap(n, n, res, [0.0, 0.0], &h).unwrap()).unwrap()
    }

    /// A member wholly under ground that rises in two bumps: a wide low one where the
    /// golden-section search looks first and a narrow high one near the far end. The member's
    /// deepest point is under the high one (0.12 m bump, member 1 cm below the base).
    #[test]
    fn the_deepest_of_two_dips_is_found() {
        let (nx, ny, res) = (201, 51, 0.02);
        let bump = |x: f64, c: f64, h: f64, s: f64| h * (-0.5 * ((x - c) / s).powi(2)).exp();
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| {
                let x = (k % nx) as f64 * res;
                bump(x, 1.65, 0.06, 0.4) + bump(x, 3.05, 0.12, 0.12)
            })
            .collect();
        let t =
            TerrainQuery::new(TerrainMesh::from_heightmap(nx, ny, res, [0.0, 0.0], &h).unwrap())
                .unwrap();
        let (a, b) = (DVec3::new(0.5, 0.5, -0.01), DVec3::new(3.5, 0.5, -0.01));
        let c = t.segment_clearance(a, b).unwrap();
        assert!(c.distance < -0.11 && c.distance > -0.135, "{c:?}");
        assert!((a.lerp(b, c.s).x - 3.05).abs() < 0.1, "{c:?}");
    }

    #[test]
    fn a_member_between_feet_through_a_bump_is_buried() {
        let t = spike();
        let foot = |x: f64, y: f64| DVec3::new(x, y, t.surface(x, y).unwrap().0);
        // Both ends on the cone's flanks, about 0.4 m up, where the planner puts feet: no
        // crossing inside, the axis under the tip 0.6 m below it and nearer than that to a
        // flank (0.6 m x 0.45 on the true cone; the 5 cm grid's facets vary).
        let (a, b) = (foot(1.72, 2.01), foot(2.31, 2.01));
        let c = t.segment_clearance(a, b).unwrap();
        assert!(c.distance < -0.15 && c.distance > -0.45, "{c:?}");
        assert!((a.lerp(b, c.s).x - 2.0).abs() < 0.1, "{c:?}");
        // Beside the cone a member lies on the ground.
        let (a, b) = (foot(1.2, 3.0), foot(2.8, 3.0));
        assert!(t.segment_clearance(a, b).unwrap().distance.abs() < 1e-9);
    }

    #[test]
    fn a_member_across_a_stair_nosing_is_as_deep_as_the_nosing_is_near() {
        // A 0.25 m step at x = 2 (riser 1 mm wide); a member from the lower tread at x = 1.5
        // to the upper at x = 2.5 rises 0.25 m over 1 m and passes 0.125 m under the nosing.
        // Inside the step at x = 2 + u its depth is min(u, 0.125 - 0.25 u) (riser, tread),
        // deepest at u = 0.1: 0.1 m, 1 cm from the riser. The tread above (0.125 - 0.25 u)
        // and the riser facet (0) both give other answers.
        let xs = [0.0, 2.0, 2.001, 4.0];
        let ys = [0.0, 4.0];
        let h = [0.0, 0.0, 0.25, 0.25, 0.0, 0.0, 0.25, 0.25];
        let t = TerrainQuery::new(TerrainMesh::from_grid(&xs, &ys, &h).unwrap()).unwrap();
        let c = t
            .segment_clearance(DVec3::new(1.5, 2.0, 0.0), DVec3::new(2.5, 2.0, 0.25))
            .unwrap();
        assert!((c.distance + 0.1).abs() < 2e-3, "{c:?}");
        assert!((c.s - 0.6).abs() < 0.01, "{c:?}");
        // Its gradient points out of the step through a nearest face: the riser or the tread
        // (equally near at the deepest point).
        assert!(c.normal.x < -0.99 || c.normal.z > 0.99, "{c:?}");
    }

    #[test]
    fn a_spike_tip_between_samples_is_found() {
        let t = spike();
        // A member 0.9 m up over the tip: the tip pierces it by 0.1 m over 0.1 m of its
        // length, between two of 7 samples 0.225 m apart. The axis point under the tip is
        // 0.1 m below it vertically and 0.1 cos(63.4 deg) = 0.045 m from the 63 degree flanks.
        let (a, b) = (DVec3::new(1.1, 2.0, 0.9), DVec3::new(2.9, 2.0, 0.9));
        let c = t.segment_clearance(a, b).unwrap();
        assert!(c.distance < -0.025 && c.distance > -0.05, "{c:?}");
        assert!((a.lerp(b, c.s).x - 2.0).abs() < 0.1, "{c:?}");
        // Raised to 1.1 m, it clears the tip by 0.1 m straight above it.
        let up = DVec3::Z * 0.2;
        let c = t.segment_clearance(a + up, b + up).unwrap();
        assert!((c.distance - 0.1).abs() < 1e-3, "{c:?}");
        assert!(c.normal.z > 0.99 && (c.s - 0.5).abs() < 0.05, "{c:?}");
    }

    #[test]
    fn clearance_on_a_slope_is_normal_distance_and_its_gradient_is_the_normal() {
        // z = 0.5 x: a member 0.15 m above it vertically is 0.15 cos(atan 0.5) = 0.134 m away.
        let n = 9;
        let h: Vec<f64> = (0..n * n).map(|k| 0.5 * (k % n) as f64).collect();
        let t = TerrainQuery::new(TerrainMesh::from_heightmap(n, n, 1.0, [0.0, 0.0], &h).unwrap())
            .unwrap();
        let lift = |x: f64| DVec3::new(x, 4.0, 0.5 * x + 0.15);
        let rising = (lift(2.0), lift(5.0) + DVec3::Z * 0.3);
        for (a, b) in [rising, (lift(3.0) - DVec3::Z * 1.5, lift(5.0))] {
            let c = t.segment_clearance(a, b).unwrap();
            // Finite differences of the distance in each coordinate of the point at s.
            let f = |da: DVec3, db: DVec3| t.segment_clearance(a + da, b + db).unwrap().distance;
            for k in 0..3 {
                let e = DVec3::from_array(std::array::from_fn(|i| if i == k { 1e-6 } else { 0.0 }));
                let fd_a = (f(e, DVec3::ZERO) - f(-e, DVec3::ZERO)) / 2e-6;
                let fd_b = (f(DVec3::ZERO, e) - f(DVec3::ZERO, -e)) / 2e-6;
                assert!(
                    (fd_a - c.normal[k] * (1.0 - c.s)).abs() < 1e-3,
                    "{k}: {fd_a} {c:?}"
                );
                assert!((fd_b - c.normal[k] * c.s).abs() < 1e-3, "{k}: {fd_b} {c:?}");
            }
        }
        let c = t.segment_clearance(rising.0, rising.1).unwrap();
        assert!((c.distance - 0.15 / 1.25f64.sqrt()).abs() < 1e-9, "{c:?}");
        // Farther than EXACT_WITHIN_M the sampled vertical height stands in: never nearer.
        let far = t
            .segment_clearance(rising.0 + DVec3::Z, rising.1 + DVec3::Z)
            .unwrap();
        assert!(
            far.distance >= 1.15 / 1.25f64.sqrt() && far.distance > EXACT_WITHIN_M,
            "{far:?}"
        );
    }

    #[test]
    fn surface_of_a_plane_is_exact() {
        // z = 0.5 x over [0, 4] x [0, 4].
        let n = 5;
        let h: Vec<f64> = (0..n * n).map(|k| 0.5 * (k % n) as f64).collect();
        let q = TerrainQuery::new(TerrainMesh::from_heightmap(n, n, 1.0, [0.0, 0.0], &h).unwrap())
            .unwrap();
        let s = q.surface_at(1.3, 2.7).unwrap();
        assert!((s.p[2] - 0.65).abs() < 1e-12);
        let expect = [-0.5 / 1.25f64.sqrt(), 0.0, 1.0 / 1.25f64.sqrt()];
        for (got, want) in s.normal.iter().zip(expect) {
            assert!((got - want).abs() < 1e-12);
        }
        assert!(q.surface_at(5.0, 1.0).is_none());
        assert!((q.height_above([2.0, 2.0, 2.0]).unwrap() - 1.0).abs() < 1e-12);
    }
}
