//! A tiled map answers every query as the whole mesh does: heights, normals, classes and
//! member clearances on rough ground, across tile edges, with a cache smaller than the map.

use glam::DVec3;
use vtt_ground::tiles::{order_by_tile, TileLayout, HALO_M};
use vtt_ground::{TerrainMesh, TerrainQuery};
use vtt_robot::constraints::{Clearance, Ground};
use vtt_schemas::{MeshSlices, TerrainMeshHeader, TerrainTriangle, TerrainVertex, TriangleClass};

/// A mesh with its header, owned (what the SDK reads in place in shared memory).
struct Owned {
    header: TerrainMeshHeader,
    vertices: Vec<TerrainVertex>,
    triangles: Vec<TerrainTriangle>,
}

impl MeshSlices for Owned {
    fn header(&self) -> &TerrainMeshHeader {
        &self.header
    }
    fn vertices(&self) -> &[TerrainVertex] {
        &self.vertices
    }
    fn triangles(&self) -> &[TerrainTriangle] {
        &self.triangles
    }
}

fn wire(mesh: &TerrainMesh, tile_m: f64) -> Owned {
    let mut header = mesh.wire_header(1, 0.5, true);
    header.tile_mm = (tile_m * 1e3) as u32;
    Owned {
        header,
        vertices: (0..mesh.vertices.len())
            .map(|i| mesh.wire_vertex(i))
            .collect(),
        triangles: (0..mesh.triangles.len())
            .map(|t| mesh.wire_triangle(t))
            .collect(),
    }
}

/// Uniform in [0, 1) from a counter (splitmix64), so the test needs no generator crate.
fn uniform(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / u64::MAX as f64
}

/// Rough ground 61 m x 47 m at 0.25 m, not placed at the origin: three octaves of ridges,
/// a bump field and a 0.4 m step, with a class per triangle from its incline.
fn rough() -> TerrainMesh {
    let (nx, ny, res) = (245, 189, 0.25);
    let h: Vec<f64> = (0..nx * ny)
        .map(|k| {
            let (x, y) = ((k % nx) as f64 * res, (k / nx) as f64 * res);
            let ridges = 0.8 * (0.21 * x + 0.3).sin() * (0.17 * y).cos()
                + 0.3 * (0.9 * x - 0.4 * y).sin()
                + 0.08 * (3.1 * x + 2.3 * y).sin();
            let step = if x > 33.3 { 0.4 } else { 0.0 };
            ridges + step + 0.05 * uniform(k as u64)
        })
        .collect();
    let mut m = TerrainMesh::from_heightmap(nx, ny, res, [512.3, -80.1], &h).unwrap();
    for t in 0..m.triangles.len() {
        if m.incline(t) > 0.6 {
            m.classes[t] = TriangleClass::ExcludedSteep;
        }
    }
    m
}

/// The same rough ground, ordered by 16 m tiles: held whole, and tiled with room for 3.
fn both() -> (TerrainQuery, TerrainQuery) {
    let mut mesh = rough();
    let (lo, hi) = mesh.bounds();
    order_by_tile(&mut mesh, &TileLayout::new(lo, hi, 16.0)).unwrap();
    let tiled = TerrainQuery::from_slices(Box::new(wire(&mesh, 16.0)), 3).unwrap();
    (TerrainQuery::new(mesh).unwrap(), tiled)
}

#[test]
fn heights_normals_and_classes_are_the_whole_meshs() {
    let (whole, tiled) = both();
    let (lo, hi) = whole.bounds();
    assert_eq!(tiled.bounds(), (lo, hi));
    assert_eq!(tiled.tiles().unwrap().layout.count, [4, 3]);
    let mut steep = 0;
    for k in 0..4000u64 {
        // Past the edges too (1 m), where both say there is no ground.
        let x = lo[0] - 1.0 + (hi[0] - lo[0] + 2.0) * uniform(2 * k);
        let y = lo[1] - 1.0 + (hi[1] - lo[1] + 2.0) * uniform(2 * k + 1);
        let (a, b) = (whole.surface_at(x, y), tiled.surface_at(x, y));
        assert_eq!(a, b, "at ({x}, {y})");
        steep += a.is_some_and(|s| s.class == TriangleClass::ExcludedSteep) as usize;
    }
    assert!(steep > 10, "the test ground has steep triangles: {steep}");
    let s = tiled.tiles().unwrap();
    assert!(s.held <= 3 && s.built > 12, "{s:?}");
    assert_eq!(tiled.fault(), None);
}

/// Equal to rounding: where the nearest point lies on an edge or corner two triangles share,
/// the whole mesh's BVH and a tile's may meet a different one of them first.
fn same(a: Option<Clearance>, b: Option<Clearance>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => {
            (a.distance - b.distance).abs() < 1e-12
                && (a.s - b.s).abs() < 1e-9
                && a.normal.distance(b.normal) < 1e-9
        }
        _ => false,
    }
}

#[test]
fn member_clearances_across_tile_edges_are_the_whole_meshs() {
    let (whole, tiled) = both();
    let (lo, hi) = whole.bounds();
    let mut buried = 0;
    for k in 0..3000u64 {
        let u = |i: u64| uniform(10 * k + i);
        // Segments up to 3 m long, most of them near a tile edge (x = lo + 16 m), from 0.3 m
        // below the ground to 0.6 m above it.
        let x = lo[0] + 16.0 + 6.0 * (u(0) - 0.5) + if k % 3 == 0 { 20.0 } else { 0.0 };
        let y = lo[1] + 2.0 + (hi[1] - lo[1] - 4.0) * u(1);
        let (len, heading) = (3.0 * u(2), std::f64::consts::TAU * u(3));
        let half = DVec3::new(heading.cos(), heading.sin(), 0.0) * (0.5 * len);
        let lift = |s: f64| {
            let p = DVec3::new(x, y, 0.0) + half * s;
            let z = whole.surface(p.x, p.y).unwrap().0;
            DVec3::new(p.x, p.y, z - 0.3 + 0.9 * u(4 + (s > 0.0) as u64))
        };
        let (a, b) = (lift(-1.0), lift(1.0));
        let (cw, ct) = (whole.segment_clearance(a, b), tiled.segment_clearance(a, b));
        assert!(same(cw, ct), "{a} - {b}: {cw:?} {ct:?}");
        buried += cw.is_some_and(|c| c.distance < 0.0) as usize;
    }
    assert!(buried > 300, "the test buries members: {buried}");
    const { assert!(2.0 * (HALO_M - vtt_ground::query::EXACT_WITHIN_M) > 3.0) };
}

/// A fault is found where a query reads it, said by triangle, and that ground is left out.
#[test]
fn a_mesh_out_of_tile_order_or_with_a_bad_index_has_its_fault_named() {
    let mut mesh = rough();
    let (lo, hi) = mesh.bounds();
    order_by_tile(&mut mesh, &TileLayout::new(lo, hi, 16.0)).unwrap();
    let first = mesh.corners(0)[0];
    let mut w = wire(&mesh, 16.0);
    let last = w.triangles.len() - 1;
    w.triangles.swap(0, last);
    let t = TerrainQuery::from_slices(Box::new(w), 3).unwrap();
    assert_eq!(t.fault(), None, "nothing is read before a query");
    t.surface_at(first[0] + 0.1, first[1] + 0.1);
    let fault = t.fault().unwrap();
    assert!(fault.contains("not in tile order"), "{fault}");
    let mut w = wire(&mesh, 16.0);
    w.triangles[7].v[1] = 10_000_000;
    let t = TerrainQuery::from_slices(Box::new(w), 3).unwrap();
    assert!(t.surface_at(first[0] + 0.1, first[1] + 0.1).is_some());
    let fault = t.fault().unwrap();
    assert!(
        fault.contains("triangle 7 refers to vertex 10000000"),
        "{fault}"
    );
    let mut w = wire(&mesh, 16.0);
    w.header.triangle_count += 1;
    let err = TerrainQuery::from_slices(Box::new(w), 3).err().unwrap();
    assert!(err.to_string().contains("slices hold"), "{err}");
}

#[test]
fn ordering_keeps_every_triangle_and_its_class() {
    let whole = rough();
    let mut ordered = whole.clone();
    let (lo, hi) = whole.bounds();
    let layout = TileLayout::new(lo, hi, 16.0);
    order_by_tile(&mut ordered, &layout).unwrap();
    let pairs = |m: &TerrainMesh| {
        let mut p: Vec<_> = m
            .triangles
            .iter()
            .zip(&m.classes)
            .map(|(t, c)| (*t, *c as u32))
            .collect();
        p.sort();
        p
    };
    assert_eq!(pairs(&whole), pairs(&ordered));
    let keys: Vec<usize> = (0..ordered.triangles.len())
        .map(|t| layout.key_of(&ordered.corners(t)))
        .collect();
    assert!(keys.windows(2).all(|w| w[0] <= w[1]));
    assert_ne!(whole.triangles, ordered.triangles);
}
