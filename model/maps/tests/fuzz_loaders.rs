//! The terrain loaders on arbitrary and mutated files (property tests in place of a fuzzer):
//! no input may panic or hang, and whatever loads is a valid mesh (finite vertices, indices in
//! range). Failing inputs proptest finds are kept in `proptest-regressions/` and replayed.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use proptest::prelude::*;
use vtt_maps::load::{load, MapOptions};

static CASE: AtomicUsize = AtomicUsize::new(0);

/// PNG heightmaps at 0.5 m per pixel, 2 m at full scale.
const PNG: MapOptions = MapOptions {
    resolution: 0.5,
    z_scale: 2.0,
    point_percentile: 95.0,
    fill_distance: 0.0,
};

/// A case's file, removed when the case is done.
struct CaseFile(PathBuf);

impl Drop for CaseFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

impl std::ops::Deref for CaseFile {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for CaseFile {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

/// Writes `bytes` to a file of its own (tests run in parallel) with extension `ext`, in
/// Cargo's scratch directory for this test (under `target/`).
fn write(ext: &str, bytes: &[u8]) -> CaseFile {
    let case = CASE.fetch_add(1, Ordering::Relaxed);
    let name = format!("fuzz-{}-case{case}.{ext}", std::process::id());
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::write(&p, bytes).unwrap();
    CaseFile(p)
}

const OBJ: &[u8] = b"v 0 0 0\nv 2 0 0\nv 2 2 1\nv 0 2 1\nf 1 2 3\nf 1 3 4\n";
const ASC: &[u8] =
    b"ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n0 0 0\n0 1 0\n0 0 0\n";

fn stl() -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&2u32.to_le_bytes());
    for tri in [
        [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]],
        [[1., 0., 0.], [1., 1., 0.], [0., 1., 0.]],
    ] {
        b.extend_from_slice(&[0u8; 12]);
        for v in tri {
            for x in v {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn png() -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut e = png::Encoder::new(&mut out, 4, 4);
        e.set_color(png::ColorType::Grayscale);
        e.set_depth(png::BitDepth::Sixteen);
        let mut w = e.write_header().unwrap();
        let data: Vec<u8> = (0..16u16).flat_map(|v| (v * 1000).to_be_bytes()).collect();
        w.write_image_data(&data).unwrap();
    }
    out
}

/// A small GeoTIFF (float64, a gap), written by the library's own writer.
fn tif() -> Vec<u8> {
    let grid = vtt_maps::Grid::from_north_first(
        (3, 2),
        (500.0, 900.0),
        (0.5, 0.5),
        &[0.0, 1.0, f64::NAN, 0.5, 0.25, 0.0],
    );
    let p = write("tif", b"");
    vtt_maps::geotiff::write(&p, &grid).unwrap();
    std::fs::read(&p).unwrap()
}

/// A small LAS (uncompressed, or LAZ) cloud of a 3 x 3 grid of points.
fn las(compressed: bool) -> Vec<u8> {
    let mut b = las::Builder::from((1, 4));
    b.point_format.is_compressed = compressed;
    let p = write(if compressed { "laz" } else { "las" }, b"");
    let mut w = las::Writer::from_path(&p, b.into_header().unwrap()).unwrap();
    for k in 0..9 {
        let (x, y) = ((k % 3) as f64 * 0.5, (k / 3) as f64 * 0.5);
        let point = las::Point {
            x,
            y,
            z: 0.1 * x,
            ..Default::default()
        };
        w.write_point(point).unwrap();
    }
    w.close().unwrap();
    drop(w);
    std::fs::read(&p).unwrap()
}

const PLY: &[u8] = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n0.5 0 0\n0 0.5 0\n0.5 0.5 1\n";

/// A valid file with bytes flipped, inserted, removed or cut off.
fn mutated(seed: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let len = seed.len();
    proptest::collection::vec((0..len, any::<u8>(), 0..4u8), 1..8).prop_map(move |edits| {
        let mut b = seed.clone();
        for (at, byte, op) in edits {
            let at = at.min(b.len().saturating_sub(1));
            match op {
                0 if !b.is_empty() => b[at] = byte,
                1 => b.insert(at, byte),
                2 if !b.is_empty() => {
                    b.remove(at);
                }
                _ => b.truncate(at),
            }
        }
        b
    })
}

fn loads_or_refuses(ext: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    let p = write(ext, bytes);
    if let Ok(m) = load(&p, &PNG) {
        prop_assert!(m.vertices.iter().flatten().all(|x| x.is_finite()));
        let n = m.vertices.len() as u32;
        prop_assert!(m.triangles.iter().flatten().all(|&i| i < n));
        prop_assert_eq!(m.classes.len(), m.triangles.len());
    }
    Ok(())
}

#[test]
fn the_seeds_of_the_mutations_are_valid_files() {
    for (ext, bytes) in [
        ("obj", OBJ.to_vec()),
        ("stl", stl()),
        ("asc", ASC.to_vec()),
        ("png", png()),
        ("tif", tif()),
        ("las", las(false)),
        ("laz", las(true)),
        ("ply", PLY.to_vec()),
    ] {
        let m = load(&write(ext, &bytes), &PNG).unwrap_or_else(|e| panic!("{ext}: {e}"));
        assert!(!m.triangles.is_empty(), "{ext}");
    }
}

/// A chunk count the file cannot hold would make `laz` reserve it (here 64 GiB) and abort.
#[test]
fn a_laz_chunk_table_past_the_file_is_refused() {
    let mut b = las(true);
    let word = |b: &[u8], at: usize, n: usize| -> usize {
        let mut w = [0u8; 8];
        w[..n].copy_from_slice(&b[at..at + n]);
        u64::from_le_bytes(w) as usize
    };
    let table = word(&b, word(&b, 96, 4), 8);
    b[table + 4..table + 8].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = load(&write("laz", &b), &PNG).unwrap_err();
    assert!(
        err.to_string()
            .contains("chunk table claims 4294967295 chunks"),
        "{err}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn arbitrary_bytes(ext in prop_oneof![Just("obj"), Just("stl"), Just("asc"), Just("png"),
                                          Just("tif"), Just("las"), Just("laz"), Just("ply")],
                       bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        loads_or_refuses(ext, &bytes)?;
    }

    #[test]
    fn mutated_obj(bytes in mutated(OBJ.to_vec())) { loads_or_refuses("obj", &bytes)?; }

    #[test]
    fn mutated_stl(bytes in mutated(stl())) { loads_or_refuses("stl", &bytes)?; }

    #[test]
    fn mutated_asc(bytes in mutated(ASC.to_vec())) { loads_or_refuses("asc", &bytes)?; }

    #[test]
    fn mutated_png(bytes in mutated(png())) { loads_or_refuses("png", &bytes)?; }

    #[test]
    fn mutated_tif(bytes in mutated(tif())) { loads_or_refuses("tif", &bytes)?; }

    #[test]
    fn mutated_las(bytes in mutated(las(false))) { loads_or_refuses("las", &bytes)?; }

    #[test]
    fn mutated_laz(bytes in mutated(las(true))) { loads_or_refuses("laz", &bytes)?; }

    #[test]
    fn mutated_ply(bytes in mutated(PLY.to_vec())) { loads_or_refuses("ply", &bytes)?; }
}
