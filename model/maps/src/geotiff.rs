//! GeoTIFF elevation rasters: one band of integer or float heights (metres), striped or
//! tiled, any compression the `tiff` crate decodes (none, LZW, Deflate, PackBits), placed by
//! their GeoTIFF georeferencing read by hand from the tags:
//! - `ModelPixelScale` + `ModelTiepoint`, or an axis-aligned `ModelTransformation`;
//! - `GTRasterTypeGeoKey`: pixel-is-area (the default: the tie point is a pixel's corner) or
//!   pixel-is-point (the tie point is a sample);
//! - `GTModelTypeGeoKey` geographic (degrees) is refused: project the raster to metres first;
//!   a projected CRS whose linear unit is not the metre is refused too;
//! - `GDAL_NODATA`, and NaN samples, are no data: not ground, never zero.
//!
//! Row 0 of the raster is northmost when the y scale is positive (north up); a
//! transformation with a positive y step (south up) is read the other way round.

use std::path::Path;

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;

use crate::grid::{check_size, Grid};

/// `GTModelTypeGeoKey`, `GTRasterTypeGeoKey`, `ProjLinearUnitsGeoKey`.
const MODEL_TYPE: u16 = 1024;
const RASTER_TYPE: u16 = 1025;
const LINEAR_UNITS: u16 = 3076;
/// `ModelTypeGeographic`, `RasterPixelIsPoint`, `Linear_Meter`.
const GEOGRAPHIC: u16 = 2;
const PIXEL_IS_POINT: u16 = 2;
const METRE: u16 = 9001;

/// The height grid of the GeoTIFF at `path`.
pub fn read(path: &Path) -> Result<Grid, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut d = Decoder::new(std::io::BufReader::new(file))
        .map_err(|e| format!("not a TIFF: {e}"))?
        .with_limits(limits());
    let (w, h) = d.dimensions().map_err(|e| format!("corrupt TIFF: {e}"))?;
    let (nx, ny) = check_size(w as u64, h as u64)?;
    let bands: u16 = d
        .find_tag_unsigned(Tag::SamplesPerPixel)
        .map_err(|e| format!("corrupt TIFF: {e}"))?
        .unwrap_or(1);
    if bands != 1 {
        return Err(format!(
            "{bands} bands: an elevation raster has one (extract the height band first)"
        ));
    }
    let keys = geo_keys(&mut d)?;
    check_crs(&keys)?;
    let place = placement(&mut d, &keys, ny)?;
    let nodata = nodata(&mut d)?;
    let image = d
        .read_image()
        .map_err(|e| format!("truncated or corrupt raster: {e}"))?;
    let mut samples = heights(image)?;
    if samples.len() != nx * ny {
        return Err(format!(
            "expected {} samples ({nx} x {ny}), decoded {}",
            nx * ny,
            samples.len()
        ));
    }
    for v in &mut samples {
        if Some(*v) == nodata || !v.is_finite() {
            *v = f64::NAN;
        }
    }
    let (origin, spacing) = ((place.x0, place.y0), (place.dx, place.dy));
    if !place.south_up {
        return Ok(Grid::from_north_first((nx, ny), origin, spacing, &samples));
    }
    // Rows already run south to north, the grid's own order.
    Ok(Grid {
        nx,
        ny,
        x0: origin.0,
        y0: origin.1,
        dx: spacing.0,
        dy: spacing.1,
        z: samples,
    })
}

/// Decoding limits sized to the grid cap (8-byte samples), so that no header can make the
/// decoder allocate more.
fn limits() -> Limits {
    let mut l = Limits::default();
    l.decoding_buffer_size = crate::grid::MAX_SAMPLE_BYTES;
    l.intermediate_buffer_size = crate::grid::MAX_SAMPLE_BYTES;
    l
}

/// The GeoKey directory as (key, value) pairs of its SHORT-valued keys (empty when absent).
fn geo_keys<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
) -> Result<Vec<(u16, u16)>, String> {
    let Some(v) = d
        .find_tag_unsigned_vec::<u16>(Tag::GeoKeyDirectoryTag)
        .map_err(|e| format!("corrupt GeoKeyDirectory: {e}"))?
    else {
        return Ok(Vec::new());
    };
    if v.len() < 4 {
        return Err("corrupt GeoKeyDirectory: shorter than its header".into());
    }
    let n = v[3] as usize;
    let entries = v
        .get(4..4 + 4 * n)
        .ok_or("corrupt GeoKeyDirectory: truncated")?;
    // An entry is (key, location, count, value); location 0: the value is the short itself.
    Ok(entries
        .chunks_exact(4)
        .filter(|e| e[1] == 0)
        .map(|e| (e[0], e[3]))
        .collect())
}

fn key(keys: &[(u16, u16)], k: u16) -> Option<u16> {
    keys.iter().find(|(kk, _)| *kk == k).map(|(_, v)| *v)
}

/// Refuses a geographic CRS (degrees) and linear units other than the metre.
fn check_crs(keys: &[(u16, u16)]) -> Result<(), String> {
    if key(keys, MODEL_TYPE) == Some(GEOGRAPHIC) {
        return Err("the raster is in a geographic CRS (degrees of latitude and longitude); vtt plans in metres: project it first (for example `gdalwarp -t_srs EPSG:<your UTM zone> in.tif out.tif`)".into());
    }
    match key(keys, LINEAR_UNITS) {
        Some(u) if u != METRE => Err(format!(
            "the CRS's linear unit is EPSG unit {u}, not the metre (9001): reproject or rescale the raster to metres"
        )),
        _ => Ok(()),
    }
}

/// Where the samples lie: the south-west sample's centre, the spacing, the row order.
struct Placement {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    /// Row 0 is southmost (a transformation with a positive y step).
    south_up: bool,
}

/// The placement from `ModelPixelScale` + `ModelTiepoint` or `ModelTransformation`.
fn placement<R: std::io::Read + std::io::Seek>(
    d: &mut Decoder<R>,
    keys: &[(u16, u16)],
    ny: usize,
) -> Result<Placement, String> {
    let tag = |d: &mut Decoder<R>, t: Tag| -> Result<Option<Vec<f64>>, String> {
        match d.find_tag(t).map_err(|e| format!("corrupt {t:?}: {e}"))? {
            None => Ok(None),
            Some(v) => v
                .into_f64_vec()
                .map(Some)
                .map_err(|e| format!("{t:?} is not numbers: {e}")),
        }
    };
    let scale = tag(d, Tag::ModelPixelScaleTag)?;
    let tie = tag(d, Tag::ModelTiepointTag)?;
    let matrix = tag(d, Tag::ModelTransformationTag)?;
    // (x, y) of the corner of pixel (0, 0), the step per column and per row.
    let (corner, step_x, step_y) = match (scale, tie, matrix) {
        (Some(s), Some(t), _) if s.len() >= 2 && t.len() >= 6 => {
            ((t[3] - t[0] * s[0], t[4] + t[1] * s[1]), s[0], -s[1])
        }
        (_, _, Some(m)) if m.len() == 16 => {
            if m[1] != 0.0 || m[4] != 0.0 {
                return Err("the raster is rotated (ModelTransformation has shear terms); warp it north-up first".into());
            }
            ((m[3], m[7]), m[0], m[5])
        }
        _ => return Err("no GeoTIFF georeferencing (ModelPixelScale with ModelTiepoint, or ModelTransformation): vtt would not know where the ground lies".into()),
    };
    if !(step_x.is_finite() && step_x > 0.0 && step_y.is_finite() && step_y != 0.0) {
        return Err(format!(
            "pixel size {step_x} x {} m must be positive and finite",
            step_y.abs()
        ));
    }
    // Pixel-is-area: the corner is half a pixel off the first sample.
    let half = if key(keys, RASTER_TYPE) == Some(PIXEL_IS_POINT) {
        0.0
    } else {
        0.5
    };
    let x0 = corner.0 + half * step_x;
    let first_row_y = corner.1 + half * step_y;
    let south_up = step_y > 0.0;
    let y0 = if south_up {
        first_row_y
    } else {
        first_row_y + (ny - 1) as f64 * step_y
    };
    Ok(Placement {
        x0,
        y0,
        dx: step_x,
        dy: step_y.abs(),
        south_up,
    })
}

/// `GDAL_NODATA` (ASCII), when set and a number.
fn nodata<R: std::io::Read + std::io::Seek>(d: &mut Decoder<R>) -> Result<Option<f64>, String> {
    match d.find_tag(Tag::GdalNodata) {
        Ok(Some(v)) => {
            let s = v
                .into_string()
                .map_err(|e| format!("GDAL_NODATA is not text: {e}"))?;
            let s = s.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            match s.parse::<f64>() {
                Ok(x) => Ok(Some(x)),
                Err(_) if s.eq_ignore_ascii_case("nan") => Ok(None),
                Err(_) => Err(format!("GDAL_NODATA {s:?} is not a number")),
            }
        }
        Ok(None) => Ok(None),
        Err(e) => Err(format!("corrupt GDAL_NODATA: {e}")),
    }
}

/// The decoded samples as heights, metres.
fn heights(image: DecodingResult) -> Result<Vec<f64>, String> {
    Ok(match image {
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
        _ => {
            return Err(
                "64-bit integer samples are not heights vtt reads (use float32 or int32)".into(),
            )
        }
    })
}

/// Writes `grid` as a float64, north-up, pixel-is-area GeoTIFF in a projected CRS in metres
/// (gaps as NaN, `GDAL_NODATA` "nan"): the form a user's DEM takes, for the suite and the
/// bench to feed the same loader a user's file goes through.
pub fn write(path: &Path, grid: &Grid) -> Result<(), String> {
    use tiff::encoder::{colortype::Gray64Float, TiffEncoder};
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut enc = TiffEncoder::new(std::io::BufWriter::new(file)).map_err(|e| e.to_string())?;
    let (nx, ny) = (grid.nx as u32, grid.ny as u32);
    let mut image = enc
        .new_image::<Gray64Float>(nx, ny)
        .map_err(|e| e.to_string())?;
    let corner = [
        grid.x0 - 0.5 * grid.dx,
        grid.y0 + (grid.ny as f64 - 0.5) * grid.dy,
    ];
    let dir = image.encoder();
    let tags: [(Tag, &[f64]); 2] = [
        (Tag::ModelPixelScaleTag, &[grid.dx, grid.dy, 0.0]),
        (
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, corner[0], corner[1], 0.0],
        ),
    ];
    for (tag, v) in tags {
        dir.write_tag(tag, v).map_err(|e| e.to_string())?;
    }
    // Version 1.1.0, 3 keys: projected, pixel-is-area, linear unit metre.
    let keys: [u16; 16] = [
        1,
        1,
        0,
        3,
        MODEL_TYPE,
        0,
        1,
        1,
        RASTER_TYPE,
        0,
        1,
        1,
        LINEAR_UNITS,
        0,
        1,
        METRE,
    ];
    dir.write_tag(Tag::GeoKeyDirectoryTag, &keys[..])
        .map_err(|e| e.to_string())?;
    dir.write_tag(Tag::GdalNodata, "nan")
        .map_err(|e| e.to_string())?;
    let rows: Vec<f64> = grid.z.chunks(grid.nx).rev().flatten().copied().collect();
    image.write_data(&rows).map_err(|e| e.to_string())
}
