//! Terrain files: the first byte picks the format (OBJ, STL, ASC, PNG, GeoTIFF, LAS, LAZ,
//! PLY), the rest is the file.
//! Loading must never panic, and whatever loads must be a valid mesh.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, bytes)) = data.split_first() else {
        return;
    };
    let ext = ["obj", "stl", "asc", "png", "tif", "las", "laz", "ply"][kind as usize % 8];
    let path = std::env::temp_dir().join(format!("vtt-fuzz-{}.{ext}", std::process::id()));
    if std::fs::write(&path, bytes).is_err() {
        return;
    }
    let opts = vtt_terrain::load::MapOptions {
        resolution: 0.5,
        z_scale: 2.0,
        ..Default::default()
    };
    if let Ok(m) = vtt_terrain::load::load(&path, &opts) {
        let n = m.vertices.len() as u32;
        assert!(m.vertices.iter().flatten().all(|x| x.is_finite()));
        assert!(m.triangles.iter().flatten().all(|&i| i < n));
    }
});
