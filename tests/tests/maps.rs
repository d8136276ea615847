//! One piece of ground brought three ways — an ESRI ASCII grid, a GeoTIFF and a LAZ cloud —
//! at a projected map's own coordinates (UTM-like, northings past 5e6 m), with a nodata hole:
//! the three loaders give the same mesh, and through real processes the three launches
//! (`vtt launch --terrain FILE`) plan the same sequence, which verifies. `vtt check` says
//! where the map lies and refuses a goal over the hole or off the map.

use std::path::{Path, PathBuf};

use vtt_maps::{load, Grid, MapOptions};
use vtt_tests::*;

const EAST: f64 = 600_000.0;
const NORTH: f64 = 5_200_000.0;
const CELL: f64 = 0.25;
/// Heights are multiples of 2^-10 m, so that every format holds them exactly.
const Q: f64 = 1.0 / 1024.0;

/// Rolling ground 30 m x 20 m, a round nodata hole of 1.5 m radius at (15, 4) from the corner.
fn ground() -> Grid {
    let (nx, ny) = (121, 81);
    let mut z = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (i as f64 * CELL, j as f64 * CELL);
            let h = 0.35 * (x / 3.1).sin() + 0.25 * (y / 2.3 + 0.4 * x / 5.0).cos();
            let hole = (x - 15.0).hypot(y - 4.0) < 1.5;
            z.push(if hole { f64::NAN } else { (h / Q).round() * Q });
        }
    }
    Grid {
        nx,
        ny,
        x0: EAST,
        y0: NORTH,
        dx: CELL,
        dy: CELL,
        z,
    }
}

fn write_asc(path: &Path, g: &Grid) {
    let mut s = format!(
        "ncols {}\nnrows {}\nxllcenter {}\nyllcenter {}\ncellsize {}\nNODATA_value -9999\n",
        g.nx, g.ny, g.x0, g.y0, g.dx
    );
    for j in (0..g.ny).rev() {
        let row: Vec<String> = g.z[j * g.nx..(j + 1) * g.nx]
            .iter()
            .map(|v| {
                if v.is_nan() {
                    "-9999".into()
                } else {
                    v.to_string()
                }
            })
            .collect();
        s += &(row.join(" ") + "\n");
    }
    std::fs::write(path, s).unwrap();
}

/// One return per sample, at the sample, coordinates quantised at 2^-10 m (exact) from the
/// map's corner (LAS stores 32-bit integers: real files carry such offsets).
fn write_laz(path: &Path, g: &Grid) {
    let mut b = las::Builder::from((1, 4));
    let t = |offset| las::Transform { scale: Q, offset };
    b.transforms = las::Vector {
        x: t(EAST),
        y: t(NORTH),
        z: t(0.0),
    };
    b.point_format.is_compressed = true;
    let mut w = las::Writer::from_path(path, b.into_header().unwrap()).unwrap();
    for (k, &z) in g.z.iter().enumerate().filter(|(_, z)| !z.is_nan()) {
        let (x, y) = (
            g.x0 + (k % g.nx) as f64 * g.dx,
            g.y0 + (k / g.nx) as f64 * g.dy,
        );
        w.write_point(las::Point {
            x,
            y,
            z,
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

fn maps(dir: &Path) -> Vec<PathBuf> {
    let g = ground();
    let files = ["ground.asc", "ground.tif", "ground.laz"].map(|f| dir.join(f));
    write_asc(&files[0], &g);
    vtt_maps::geotiff::write(&files[1], &g).unwrap();
    write_laz(&files[2], &g);
    files.to_vec()
}

fn at(dx: f64, dy: f64) -> String {
    format!("[{}, {}]", EAST + dx, NORTH + dy)
}

#[test]
fn an_asc_a_geotiff_and_a_laz_of_the_same_ground_are_the_same_mesh() {
    let dir = scratch("maps_same_mesh");
    let opts = MapOptions {
        resolution: CELL,
        point_percentile: 100.0,
        ..MapOptions::default()
    };
    let meshes: Vec<_> = maps(&dir).iter().map(|f| load(f, &opts).unwrap()).collect();
    assert_eq!(meshes[0], ground().to_mesh().unwrap());
    assert_eq!(meshes[1], meshes[0], "GeoTIFF");
    assert_eq!(meshes[2], meshes[0], "LAZ");
    assert!(
        meshes[0].triangles.len() < 2 * 120 * 80,
        "the hole is no ground"
    );
}

#[test]
fn the_three_formats_plan_the_same_sequence_and_it_verifies() {
    let dir = scratch("maps_same_plan");
    let plan = [
        format!("plan.start={}", at(3.0, 10.0)),
        format!("plan.goal={}", at(27.0, 13.0)),
        "terrain.resolution=0.25".to_string(),
        "terrain.point_percentile=100".to_string(),
    ];
    let mut sequences = Vec::new();
    for file in maps(&dir) {
        let out = dir.join(file.extension().unwrap());
        let mut extra = vec!["--terrain", file.to_str().unwrap()];
        extra.extend(plan.iter().flat_map(|s| ["--set", s.as_str()]));
        let o = launch(Path::new("graphs/holes.toml"), &out, &extra);
        assert!(
            o.status.success(),
            "{}: {}",
            file.display(),
            String::from_utf8_lossy(&o.stderr)
        );
        let p = read_json(&out.join("plan.json"));
        sequences.push(p["sequence"].clone());
        let log = std::fs::read_to_string(out.join("logs/terrain.log")).unwrap();
        assert!(log.contains("x 600000.000 .. 600030.000"), "{log}");
        assert_clean(&out);
    }
    assert_eq!(sequences[1], sequences[0], "GeoTIFF and ASC");
    assert_eq!(sequences[2], sequences[0], "LAZ and ASC");
    let v = run_vtt(&["verify", dir.join("tif").to_str().unwrap()]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
}

#[test]
fn check_says_where_the_map_lies_and_refuses_a_goal_off_it_or_over_the_hole() {
    let dir = scratch("maps_check");
    let tif = maps(&dir)[1].clone();
    let check = |goal: String| {
        let goal = format!("plan.goal={goal}");
        let start = format!("plan.start={}", at(3.0, 10.0));
        let args = [
            "check",
            "graphs/holes.toml",
            "--terrain",
            tif.to_str().unwrap(),
        ];
        let o = run_vtt(&[&args[..], &["--set", &start, "--set", &goal]].concat());
        let text =
            String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
        (o.status.success(), text)
    };
    let (ok, text) = check(at(27.0, 13.0));
    assert!(
        ok && text.contains("terrain: GeoTIFF of 121 x 81 samples"),
        "{text}"
    );
    assert!(text.contains("y 5200000.000 .. 5200020.000"), "{text}");
    let (ok, text) = check(at(15.0, 4.0));
    assert!(
        !ok && text.contains("plan.goal") && text.contains("over no ground"),
        "{text}"
    );
    let (ok, text) = check("[27.0, 13.0]".into());
    assert!(!ok && text.contains("outside the map"), "{text}");
    // A file vtt cannot plan on is a check error naming it.
    std::fs::write(dir.join("bad.tif"), b"II*\0garbage").unwrap();
    let o = run_vtt(&[
        "check",
        "graphs/holes.toml",
        "--terrain",
        dir.join("bad.tif").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("terrain.file") && err.contains("bad.tif"),
        "{err}"
    );
}
