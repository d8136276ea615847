//! Maps people bring, made here with the formats' own writers (the `tiff`, `las` and
//! `ply-rs-bw` crates; a tiled TIFF laid out by hand): GeoTIFF rasters land where their
//! georeferencing says, match the ASC loader on the same grid, refuse what vtt cannot plan
//! on; point clouds give the expected grid and leave unseen ground out.

use std::io::Cursor;
use std::path::PathBuf;

use tiff::encoder::colortype::{Gray16, Gray32Float, GrayI16, RGB8};
use tiff::encoder::TiffEncoder;
use tiff::tags::Tag;
use vtt_ground::TerrainMesh;
use vtt_maps::load::{load, load_map, MapOptions};

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vtt-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

const W: u32 = 5;
const H: u32 = 4;
/// UTM-like corner of the raster (metres) and its pixel size.
const EAST: f64 = 500_000.0;
const NORTH: f64 = 4_100_000.0;
const CELL: f64 = 0.5;

/// Heights in raster order (row 0 north), exact in float32 and int16; -9999 at (row 1, col 2).
fn samples() -> Vec<f64> {
    (0..W * H)
        .map(|k| {
            if k == 7 {
                -9999.0
            } else {
                (k % 7) as f64 * 0.25
            }
        })
        .collect()
}

/// GeoKey directory: model type (1 projected, 2 geographic), raster type (1 area, 2 point).
fn keys(model: u16, raster: u16) -> Vec<u16> {
    vec![1, 1, 0, 2, 1024, 0, 1, model, 1025, 0, 1, raster]
}

/// A striped GeoTIFF of `samples()` with `GDAL_NODATA` -9999, pixel-is-area, tie point at
/// the north-west corner.
fn geotiff<C>(data: &[C::Inner], model: u16) -> Vec<u8>
where
    C: tiff::encoder::colortype::ColorType,
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut img = enc.new_image::<C>(W, H).unwrap();
    img.rows_per_strip(1).unwrap();
    let d = img.encoder();
    d.write_tag(Tag::ModelPixelScaleTag, &[CELL, CELL, 0.0][..])
        .unwrap();
    d.write_tag(
        Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, EAST, NORTH, 0.0][..],
    )
    .unwrap();
    d.write_tag(Tag::GeoKeyDirectoryTag, &keys(model, 1)[..])
        .unwrap();
    d.write_tag(Tag::GdalNodata, "-9999").unwrap();
    img.write_data(data).unwrap();
    buf.into_inner()
}

/// The same grid as an ESRI ASCII file (lower-left corner, NODATA -9999).
fn asc() -> String {
    let mut s = format!(
        "ncols {W}\nnrows {H}\nxllcorner {EAST}\nyllcorner {}\ncellsize {CELL}\nNODATA_value -9999\n",
        NORTH - H as f64 * CELL
    );
    for row in samples().chunks(W as usize) {
        let words: Vec<String> = row.iter().map(|v| v.to_string()).collect();
        s += &(words.join(" ") + "\n");
    }
    s
}

fn opts() -> MapOptions {
    MapOptions::default()
}

#[test]
fn float32_and_int16_geotiffs_match_the_asc_grid_of_the_same_ground() {
    let from_asc = load(&tmp("same.asc", asc().as_bytes()), &opts()).unwrap();
    let f32s: Vec<f32> = samples().iter().map(|&v| v as f32).collect();
    let i16s: Vec<i16> = samples()
        .iter()
        .map(|&v| {
            if v == -9999.0 {
                -9999
            } else {
                (v * 4.0) as i16
            }
        })
        .collect();
    let float = load(&tmp("f32.tif", &geotiff::<Gray32Float>(&f32s, 1)), &opts()).unwrap();
    assert_eq!(float, from_asc);
    // Integer heights (here quarter metres) are read as they are: z in file units.
    let int = load(&tmp("i16.tif", &geotiff::<GrayI16>(&i16s, 1)), &opts()).unwrap();
    assert_eq!(int.triangles, from_asc.triangles);
    let (lo, hi) = int.bounds();
    // Sample centres: half a pixel in from the corner; row 0 is the highest y.
    assert_eq!([lo[0], hi[1]], [EAST + 0.25, NORTH - 0.25]);
    assert_eq!([hi[0], lo[1]], [EAST + 2.25, NORTH - 1.75]);
    let north_west = int
        .vertices
        .iter()
        .find(|v| v[0] == EAST + 0.25 && v[1] == NORTH - 0.25);
    assert_eq!(north_west.map(|v| v[2]), Some(0.0));
    // The nodata sample is not ground: it is no vertex, and triangles around it are gone.
    assert!(int.vertices.iter().all(|v| v[2] > -9999.0));
    assert!(float.triangles.len() < 2 * (W as usize - 1) * (H as usize - 1));
}

#[test]
fn the_writer_and_the_reader_agree_and_say_where_the_map_lies() {
    let grid = vtt_maps::Grid::from_north_first(
        (W as usize, H as usize),
        (EAST + 0.25, NORTH - 1.75),
        (CELL, CELL),
        &samples()
            .iter()
            .map(|&v| if v < -1.0 { f64::NAN } else { v })
            .collect::<Vec<_>>(),
    );
    let path = std::env::temp_dir().join(format!("vtt-maps-w-{}.tif", std::process::id()));
    vtt_maps::geotiff::write(&path, &grid).unwrap();
    let back = vtt_maps::geotiff::read(&path).unwrap();
    assert_eq!(
        (back.nx, back.ny, back.x0, back.y0),
        (grid.nx, grid.ny, grid.x0, grid.y0)
    );
    assert_eq!(back.gaps(), 1);
    let map = load_map(&path, &opts()).unwrap();
    assert_eq!(map.mesh, grid.to_mesh().unwrap());
    assert!(
        map.about.contains("GeoTIFF of 5 x 4 samples"),
        "{}",
        map.about
    );
    assert!(
        map.about.contains("x 500000.250 .. 500002.250"),
        "{}",
        map.about
    );
}

/// A tiled, uncompressed float32 GeoTIFF laid out by hand: 16 x 16 tiles, padded.
fn tiled(w: u32, h: u32, z: impl Fn(u32, u32) -> f32) -> Vec<u8> {
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut d = enc.image_directory().unwrap();
    let (tw, th) = (16u32, 16u32);
    let (mut offsets, mut counts) = (Vec::new(), Vec::new());
    for ty in 0..h.div_ceil(th) {
        for tx in 0..w.div_ceil(tw) {
            let tile: Vec<f32> = (0..tw * th)
                .map(|k| z((tx * tw + k % tw).min(w - 1), (ty * th + k / tw).min(h - 1)))
                .collect();
            offsets.push(d.write_data(&tile[..]).unwrap() as u32);
            counts.push(tile.len() as u32 * 4);
        }
    }
    let u16s = [
        (Tag::BitsPerSample, 32u16),
        (Tag::SampleFormat, 3),
        (Tag::SamplesPerPixel, 1),
        (Tag::Compression, 1),
        (Tag::PhotometricInterpretation, 1),
    ];
    for (tag, v) in u16s {
        d.write_tag(tag, v).unwrap();
    }
    for (tag, v) in [
        (Tag::ImageWidth, w),
        (Tag::ImageLength, h),
        (Tag::TileWidth, tw),
        (Tag::TileLength, th),
    ] {
        d.write_tag(tag, v).unwrap();
    }
    d.write_tag(Tag::TileOffsets, &offsets[..]).unwrap();
    d.write_tag(Tag::TileByteCounts, &counts[..]).unwrap();
    d.write_tag(Tag::ModelPixelScaleTag, &[1.0, 1.0, 0.0][..])
        .unwrap();
    d.write_tag(
        Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, 100.0, 200.0, 0.0][..],
    )
    .unwrap();
    // Pixel-is-point: the tie point is sample (0, 0) itself.
    d.write_tag(Tag::GeoKeyDirectoryTag, &keys(1, 2)[..])
        .unwrap();
    d.finish().unwrap();
    buf.into_inner()
}

#[test]
fn a_tiled_pixel_is_point_raster_is_read_tile_by_tile() {
    let (w, h) = (37, 21);
    let z = |c: u32, r: u32| c as f32 * 0.5 + r as f32 * 0.25;
    let m = load(&tmp("tiled.tif", &tiled(w, h, z)), &opts()).unwrap();
    assert_eq!(m.vertices.len(), (w * h) as usize);
    let (lo, hi) = m.bounds();
    assert_eq!([lo[0], hi[0], lo[1], hi[1]], [100.0, 136.0, 180.0, 200.0]);
    for v in &m.vertices {
        let (c, r) = ((v[0] - 100.0) as u32, (200.0 - v[1]) as u32);
        assert_eq!(v[2], z(c, r) as f64, "sample at column {c}, row {r}");
    }
}

#[test]
fn a_transformation_matrix_south_up_is_read_the_other_way_round() {
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut img = enc.new_image::<Gray16>(2, 3).unwrap();
    // x = 10 + 2 col, y = 50 + 1 row: row 0 is the southmost.
    let m = [
        2.0, 0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 50.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    img.encoder()
        .write_tag(Tag::ModelTransformationTag, &m[..])
        .unwrap();
    img.write_data(&[0, 0, 1, 1, 2, 2]).unwrap();
    let mesh = load(&tmp("south.tif", &buf.into_inner()), &opts()).unwrap();
    let z_at = |y: f64| mesh.vertices.iter().find(|v| v[1] == y).map(|v| v[2]);
    // Pixel-is-area: centres at y = 50.5, 51.5, 52.5; row 0 (z 0) southmost.
    assert_eq!((z_at(50.5), z_at(52.5)), (Some(0.0), Some(2.0)));
}

fn err(name: &str, bytes: &[u8]) -> String {
    let e = load(&tmp(name, bytes), &opts())
        .expect_err(name)
        .to_string();
    assert!(e.contains(name), "the error names the file: {e}");
    e
}

#[test]
fn what_cannot_be_planned_on_is_refused_by_name() {
    let f32s: Vec<f32> = samples().iter().map(|&v| v as f32).collect();
    let geo = err("geo.tif", &geotiff::<Gray32Float>(&f32s, 2));
    assert!(
        geo.contains("geographic CRS") && geo.contains("metres"),
        "{geo}"
    );
    assert!(err("text.tif", b"not a tiff at all").contains("not a TIFF"));
    let good = geotiff::<Gray32Float>(&f32s, 1);
    let cut = err("cut.tif", &good[..good.len() / 2]);
    assert!(cut.contains("TIFF") || cut.contains("raster"), "{cut}");
    let mut buf = Cursor::new(Vec::new());
    TiffEncoder::new(&mut buf)
        .unwrap()
        .write_image::<RGB8>(2, 2, &[0; 12])
        .unwrap();
    assert!(err("rgb.tif", &buf.into_inner()).contains("3 bands"));
    let mut buf = Cursor::new(Vec::new());
    TiffEncoder::new(&mut buf)
        .unwrap()
        .write_image::<Gray32Float>(2, 2, &[0.0; 4])
        .unwrap();
    assert!(err("plain.tif", &buf.into_inner()).contains("no GeoTIFF georeferencing"));
}

/// Points on z = 0.1 x + 0.2 y over [0, 4] x [0, 3] at 0.25 m, each sample hit by a low and
/// a high return (the high one 0.05 m up), none in the square [1, 2] x [1, 2).
fn surface() -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    for j in 0..=12 {
        for i in 0..=16 {
            let (x, y) = (i as f64 * 0.25, j as f64 * 0.25);
            if (1.0..=2.0).contains(&x) && (1.0..2.0).contains(&y) {
                continue;
            }
            let z = 0.1 * x + 0.2 * y;
            pts.extend([[x + 0.01, y - 0.01, z], [x - 0.01, y + 0.01, z + 0.05]]);
        }
    }
    pts
}

fn check_surface(mesh: &TerrainMesh) {
    assert!(
        mesh.vertices.len() < 17 * 13,
        "the unseen square is left out"
    );
    for v in &mesh.vertices {
        let z = 0.1 * v[0] + 0.2 * v[1] + 0.05;
        assert!((v[2] - z).abs() < 1e-9, "the highest return: {v:?} vs {z}");
        let inside = v[0] > 1.1 && v[0] < 1.9 && v[1] > 1.1 && v[1] < 1.9;
        assert!(!inside, "no vertex in the unseen square: {v:?}");
    }
}

fn cloud_opts(fill_distance: f64) -> MapOptions {
    MapOptions {
        resolution: 0.25,
        point_percentile: 100.0,
        fill_distance,
        ..MapOptions::default()
    }
}

#[test]
fn las_and_laz_clouds_give_the_surface_and_leave_the_gap_out() {
    for ext in ["las", "laz"] {
        let path = std::env::temp_dir().join(format!("vtt-maps-{}.{ext}", std::process::id()));
        let mut b = las::Builder::from((1, 4));
        b.transforms = las::Vector {
            x: las::Transform {
                scale: 0.001,
                offset: 0.0,
            },
            y: las::Transform {
                scale: 0.001,
                offset: 0.0,
            },
            z: las::Transform {
                scale: 0.001,
                offset: 0.0,
            },
        };
        b.point_format.is_compressed = ext == "laz";
        let mut w = las::Writer::from_path(&path, b.into_header().unwrap()).unwrap();
        for p in surface() {
            w.write_point(las::Point {
                x: p[0],
                y: p[1],
                z: p[2],
                ..Default::default()
            })
            .unwrap();
        }
        // A noise return high above is left out.
        let noise = las::point::Classification::new(7).unwrap();
        w.write_point(las::Point {
            x: 3.0,
            y: 3.0,
            z: 99.0,
            classification: noise,
            ..Default::default()
        })
        .unwrap();
        w.close().unwrap();
        let map = load_map(&path, &cloud_opts(0.0)).unwrap();
        let grid_z = |v: &[f64; 3]| 0.1 * v[0] + 0.2 * v[1] + 0.05;
        for v in &map.mesh.vertices {
            assert!(
                (v[2] - grid_z(v)).abs() < 1.5e-3,
                "{ext}: millimetre quantisation: {v:?}"
            );
        }
        assert!(map.about.contains("1 left out as noise"), "{}", map.about);
        assert!(
            map.mesh.vertices.len() < 17 * 13,
            "{ext}: the gap stays out"
        );
        // Filling 0.5 m reaches every unseen sample of the 1 m square.
        let filled = load(&path, &cloud_opts(0.5)).unwrap();
        assert_eq!(filled.vertices.len(), 17 * 13, "{ext}");
    }
}

/// An ASCII PLY of `pts` with x of type `x_type` (`float` or `double`) and no faces.
fn ply(pts: &[[f64; 3]], x_type: &str) -> String {
    let mut s = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty {x_type} x\nproperty double y\nproperty double z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
        pts.len()
    );
    for p in pts {
        let x = if x_type == "float" {
            (p[0] as f32) as f64
        } else {
            p[0]
        };
        s += &format!("{x} {} {}\n", p[1], p[2]);
    }
    s
}

#[test]
fn a_ply_cloud_gives_the_surface_and_leaves_the_gap_out() {
    let pts = surface();
    check_surface(
        &load(
            &tmp("exact.ply", ply(&pts, "double").as_bytes()),
            &cloud_opts(0.0),
        )
        .unwrap(),
    );
    // x as float32 moves the returns by its rounding only: the same grid.
    let single = ply(&pts, "float");
    check_surface(&load(&tmp("single.ply", single.as_bytes()), &cloud_opts(0.0)).unwrap());
    let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\nproperty float x\nend_header\n";
    assert!(err("huge.ply", huge.as_bytes()).contains("claims"));
    assert!(err("junk.ply", b"plyx\n").contains("not a PLY"));
    let cut = &single[..single.len() - 30];
    assert!(err("cut.ply", cut.as_bytes()).contains("PLY"));
}

/// `vtt check`'s survey of a raster answers as the mesh would, without making it: the same
/// line, and the same answer at 3 000 points over, between and off the samples of a grid with
/// a hole, a ragged edge and an island of one triangle.
#[test]
fn a_survey_of_a_raster_says_what_its_mesh_would() {
    let (nx, ny) = (23, 17);
    let z: Vec<f64> = (0..nx * ny)
        .map(|k| {
            let (i, j) = (k % nx, k / nx);
            let hole = (i as f64 - 8.0).hypot(j as f64 - 7.0) < 3.2;
            let ragged = i + j / 3 > 24 || (j == 0 && i % 4 == 1);
            let island = (i, j) == (2, 13) || (i, j) == (3, 13) || (i, j) == (3, 14);
            let around_island = (1..=4).contains(&i) && (12..=15).contains(&j) && !island;
            match hole || ragged || around_island {
                true => f64::NAN,
                false => 0.1 * i as f64 - 0.05 * j as f64,
            }
        })
        .collect();
    let grid = vtt_maps::Grid {
        nx,
        ny,
        x0: EAST,
        y0: NORTH,
        dx: CELL,
        dy: 0.75,
        z,
    };
    let path = std::env::temp_dir().join(format!("vtt-maps-s-{}.tif", std::process::id()));
    vtt_maps::geotiff::write(&path, &grid).unwrap();
    let (map, survey) = (
        load_map(&path, &opts()).unwrap(),
        vtt_maps::survey(&path, &opts()).unwrap(),
    );
    assert_eq!(survey.about, map.about);
    let mut k = 0u64;
    let mut unit = || {
        k = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (k >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut gaps, mut ground) = (0, 0);
    for _ in 0..3000 {
        let p = [EAST - 1.0 + 13.0 * unit(), NORTH - 1.0 + 14.5 * unit()];
        let want = vtt_maps::ground::off_ground(&map.mesh, p);
        assert_eq!(survey.off_ground(p), want, "at {p:?}");
        gaps += want.as_deref().is_some_and(|w| w.contains("gap")) as usize;
        ground += want.is_none() as usize;
    }
    assert!(
        gaps > 100 && ground > 1000,
        "{gaps} over gaps, {ground} on ground"
    );
    // Exactly on samples and cell edges too.
    for j in 0..ny {
        for i in 0..nx {
            let p = [EAST + i as f64 * CELL, NORTH + j as f64 * 0.75];
            assert_eq!(
                survey.off_ground(p),
                vtt_maps::ground::off_ground(&map.mesh, p),
                "at {p:?}"
            );
        }
    }
}
