//! Terrain file loaders on small files made here, good and broken: a good file gives the
//! expected geometry, a bad one a clear error naming the file, never a panic.

use std::path::PathBuf;

use vtt_ground::{TerrainError, TerrainQuery};
use vtt_maps::load::{load, MapOptions};

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vtt-loaders-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// PNG heightmaps at 0.5 m per pixel, 2 m at full scale.
const PNG: MapOptions = MapOptions {
    resolution: 0.5,
    z_scale: 2.0,
    point_percentile: 95.0,
    fill_distance: 0.0,
};

fn err_of(name: &str, bytes: &[u8]) -> String {
    let p = tmp(name, bytes);
    let e = load(&p, &MapOptions::default()).expect_err(name);
    let s = e.to_string();
    assert!(s.contains(name), "error must name the file: {s}");
    s
}

const OBJ: &str = "v 0 0 0\nv 2 0 0\nv 2 2 1\nv 0 2 1\nf 1 2 3\nf 1 3 4\n";

#[test]
fn obj_is_loaded_and_queried() {
    let m = load(&tmp("ramp.obj", OBJ.as_bytes()), &MapOptions::default()).unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len()), (4, 2));
    let q = TerrainQuery::new(m).unwrap();
    let s = q.surface_at(1.0, 1.0).unwrap();
    assert!((s.p[2] - 0.5).abs() < 1e-6);
}

#[test]
fn broken_obj_files_are_refused() {
    assert!(err_of("nan.obj", b"v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").contains("not finite"));
    assert!(!err_of("index.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").is_empty());
    assert!(
        err_of("degenerate.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").contains("degenerate")
    );
    assert!(err_of("empty.obj", b"").contains("no triangles"));
}

fn binary_stl(tris: &[[[f32; 3]; 3]], claim: u32) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&claim.to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

#[test]
fn stl_ascii_and_binary_are_loaded() {
    let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    let m = load(&tmp("a.stl", ascii.as_bytes()), &MapOptions::default()).unwrap();
    assert_eq!(m.triangles.len(), 1);
    let tris = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ];
    let m = load(&tmp("b.stl", &binary_stl(&tris, 2)), &MapOptions::default()).unwrap();
    assert_eq!(m.triangles.len(), 2);
    assert_eq!(m.vertices.len(), 4, "shared vertices are merged");
}

#[test]
fn broken_stl_files_are_refused_without_allocating() {
    let tri = [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]];
    // A header claiming 4 billion triangles in a 134-byte file.
    assert!(err_of("huge.stl", &binary_stl(&tri, u32::MAX)).contains("truncated or corrupt"));
    let mut cut = binary_stl(&tri, 1);
    cut.truncate(100);
    assert!(err_of("cut.stl", &cut).contains("truncated"));
    assert!(err_of("tiny.stl", b"abc").contains("truncated"));
    let nan = [[[f32::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]];
    assert!(err_of("nan.stl", &binary_stl(&nan, 1)).contains("not finite"));
}

const ASC: &str = "ncols 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 0.5\nNODATA_value -9999\n1 1 1\n0 0 0\n";

#[test]
fn ascii_grid_is_loaded_north_row_first() {
    let m = load(&tmp("g.asc", ASC.as_bytes()), &MapOptions::default()).unwrap();
    assert_eq!(m.vertices.len(), 6);
    let (lo, hi) = m.bounds();
    assert_eq!(lo, [10.25, 20.25, 0.0]);
    assert_eq!(hi, [11.25, 20.75, 1.0]);
    // The first row of the file is the northmost (largest y): z = 1 there.
    let north = m
        .vertices
        .iter()
        .filter(|v| v[1] == 20.75)
        .all(|v| v[2] == 1.0);
    assert!(north);
}

#[test]
fn broken_ascii_grids_are_refused() {
    assert!(
        err_of("short.asc", ASC.replace("0 0 0\n", "0 0\n").as_bytes()).contains("truncated grid")
    );
    // NODATA is not ground: the three triangles that touch the gap go, the samples stay put.
    let gap = ASC.replace("0 0 0", "0 -9999 0");
    let m = load(&tmp("nodata.asc", gap.as_bytes()), &MapOptions::default()).unwrap();
    assert_eq!(m.triangles.len(), 1);
    assert!(m.vertices.iter().all(|v| v[2] != -9999.0));
    let all_gaps =
        "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -1\n-1 -1\n-1 0\n";
    assert!(err_of("allgap.asc", all_gaps.as_bytes()).contains("no ground"));
    assert!(err_of("word.asc", ASC.replace("0 0 0", "0 x 0").as_bytes()).contains("not a number"));
    let huge = "ncols 100000000\nnrows 100000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n";
    assert!(err_of("huge.asc", huge.as_bytes()).contains("exceeds the cap"));
    assert!(err_of("nohead.asc", b"1 2 3\n").contains("lacks `ncols`"));
}

fn png16(w: u32, h: u32, f: impl Fn(u32, u32) -> u16) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Sixteen);
        let mut wr = enc.write_header().unwrap();
        let mut data = Vec::new();
        for y in 0..h {
            for x in 0..w {
                data.extend_from_slice(&f(x, y).to_be_bytes());
            }
        }
        wr.write_image_data(&data).unwrap();
    }
    out
}

#[test]
fn png_heightmap_is_scaled() {
    let bytes = png16(4, 3, |x, _| (x * 20000) as u16);
    let m = load(&tmp("h.png", &bytes), &PNG).unwrap();
    assert_eq!(m.vertices.len(), 12);
    let (lo, hi) = m.bounds();
    assert_eq!((lo[0], hi[0], hi[1]), (0.0, 1.5, 1.0));
    assert!((hi[2] - 60000.0 / 65535.0 * 2.0).abs() < 1e-12);
}

#[test]
fn broken_pngs_are_refused() {
    let mut bytes = png16(8, 8, |x, y| (x * y) as u16);
    bytes.truncate(bytes.len() / 2);
    err_of("cut.png", &bytes);
    err_of("garbage.png", b"\x89PNG\r\n\x1a\nnot really");
}

#[test]
fn unknown_extension_and_missing_file() {
    assert!(err_of("t.xyz", b"1").contains("unknown terrain format"));
    let e = load(
        std::path::Path::new("/nonexistent/t.obj"),
        &MapOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, TerrainError::Io { .. }));
}
