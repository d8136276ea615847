//! Point clouds (LAS, LAZ, PLY) into a height grid at `resolution`, its samples on multiples
//! of the resolution in the cloud's own coordinates. Each point goes to its nearest sample; a sample's height is the `percentile` of its points' heights (nearest
//! rank: 100 is the highest, the default 95 drops the top 5 % of a dense cell, a sparse
//! cell's highest point stays). A sample no point fell near is no data (ground that was not
//! seen is not ground), unless [`Grid::fill`] reaches it from seen ground within
//! `fill_distance`. LAS classes 7 and 18 (low and high noise) are left out.

use std::path::Path;

use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{Property, PropertyAccess};

use crate::grid::{check_size, Grid};

/// Most points read from one cloud.
pub const MAX_POINTS: u64 = 50_000_000;

/// How a cloud becomes a grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointOptions {
    /// Grid spacing, metres.
    pub resolution: f64,
    /// Percentile of a sample's point heights taken as its height, in (0, 100].
    pub percentile: f64,
    /// Gaps within this distance of seen ground take the nearest seen height, metres (0: none).
    pub fill_distance: f64,
}

/// What became of a cloud's points, for the log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Binned {
    /// Points read.
    pub points: u64,
    /// Points left out as noise.
    pub noise: u64,
    /// Samples that got points.
    pub seen: usize,
    /// Gaps filled from seen ground.
    pub filled: usize,
    /// Samples left without data.
    pub empty: usize,
}

/// The grid of the LAS or LAZ file at `path`.
pub fn read_las(path: &Path, opts: &PointOptions) -> Result<(Grid, Binned), String> {
    check_laz_chunks(path)?;
    // `laz` panics on some corrupt files (a laszip record with no point fields): that is a
    // file it cannot read, not a broken program.
    std::panic::catch_unwind(|| read_cloud(path))
        .unwrap_or_else(|_| Err("corrupt LAZ: the decompressor gave up on it".into()))
        .and_then(|(points, noise)| {
            let (grid, mut binned) = bin(&points, opts)?;
            binned.points = points.len() as u64 + noise;
            binned.noise = noise;
            Ok((grid, binned))
        })
}

/// The points of a LAS or LAZ file, noise left out, and how many were noise.
fn read_cloud(path: &Path) -> Result<(Vec<[f64; 3]>, u64), String> {
    let mut reader =
        las::Reader::from_path(path).map_err(|e| format!("not a LAS/LAZ file: {e}"))?;
    let n = reader.header().number_of_points();
    if n > MAX_POINTS {
        return Err(format!("{n} points exceed the cap of {MAX_POINTS}"));
    }
    // The header's count is a claim: grow past a million only as points come.
    let mut points = Vec::with_capacity(n.min(1 << 20) as usize);
    let mut noise = 0;
    let mut chunk = reader
        .read_points(0)
        .map_err(|e| format!("corrupt LAS/LAZ: {e}"))?;
    loop {
        let got = reader
            .fill_points(1 << 16, &mut chunk)
            .map_err(|e| format!("truncated or corrupt LAS/LAZ: {e}"))?;
        if got == 0 {
            break;
        }
        for p in chunk.points() {
            let p = p.map_err(|e| format!("corrupt LAS/LAZ point: {e}"))?;
            if matches!(u8::from(p.classification), 7 | 18) {
                noise += 1;
            } else {
                points.push([p.x, p.y, p.z]);
            }
        }
    }
    Ok((points, noise))
}

/// Refuses a LAZ file whose chunk table claims more chunks than the file has bytes (every
/// chunk takes at least one). The `laz` crate reserves memory for the claimed count before it
/// reads a chunk, so a corrupt count would abort the process instead of failing the load.
/// Anything else it cannot read here is left for `las` to report.
fn check_laz_chunks(path: &Path) -> Result<(), String> {
    use std::io::{Read, Seek, SeekFrom};
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let len = file.metadata().map_err(|e| e.to_string())?.len();
    let mut f = std::io::BufReader::new(file);
    let Ok(header) = las::raw::Header::read_from(&mut f) else {
        return Ok(());
    };
    if header.point_data_record_format & 0x80 == 0 {
        return Ok(());
    }
    let mut word = [0u8; 8];
    let start = u64::from(header.offset_to_point_data);
    let mut table_at = |from: SeekFrom| -> Option<u64> {
        f.seek(from).ok()?;
        f.read_exact(&mut word).ok()?;
        let at = i64::from_le_bytes(word);
        (at > start as i64).then_some(at as u64)
    };
    // Like laz: a writer that could not go back leaves the table's offset at the very end.
    let Some(at) = table_at(SeekFrom::Start(start)).or_else(|| table_at(SeekFrom::End(-8))) else {
        return Ok(());
    };
    if f.seek(SeekFrom::Start(at + 4)).is_err() || f.read_exact(&mut word[..4]).is_err() {
        return Ok(());
    }
    let chunks = u32::from_le_bytes([word[0], word[1], word[2], word[3]]);
    if u64::from(chunks) > len {
        return Err(format!(
            "corrupt LAZ: its chunk table claims {chunks} chunks in a file of {len} bytes"
        ));
    }
    Ok(())
}

/// A PLY vertex: its x, y, z (any numeric type), NaN until read.
struct Vertex([f64; 3]);

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex([f64::NAN; 3])
    }

    fn set_property(&mut self, name: &str, p: Property) {
        let axis = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return,
        };
        self.0[axis] = match p {
            Property::Float(v) => v as f64,
            Property::Double(v) => v,
            Property::Int(v) => v as f64,
            Property::UInt(v) => v as f64,
            Property::Short(v) => v as f64,
            Property::UShort(v) => v as f64,
            Property::Char(v) => v as f64,
            Property::UChar(v) => v as f64,
            _ => f64::NAN,
        };
    }
}

/// The grid of the PLY file at `path` (its `vertex` element; faces are ignored).
pub fn read_ply(path: &Path, opts: &PointOptions) -> Result<(Grid, Binned), String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let len = file.metadata().map_err(|e| e.to_string())?.len();
    let mut reader = std::io::BufReader::new(file);
    let parser = Parser::<Vertex>::new();
    let header = parser
        .read_header(&mut reader)
        .map_err(|e| format!("not a PLY file: {e}"))?;
    let mut points = Vec::new();
    for (name, def) in &header.elements {
        // An element takes at least one byte; a count past the file is a corrupt header.
        if def.count as u64 > MAX_POINTS.min(len) {
            return Err(format!(
                "element {name:?} claims {} entries, more than the file ({len} bytes) or the cap ({MAX_POINTS}) can hold",
                def.count
            ));
        }
        let elements = parser
            .read_payload_for_element(&mut reader, def, &header)
            .map_err(|e| format!("truncated or corrupt PLY ({name:?}): {e}"))?;
        if name == "vertex" {
            points = elements.into_iter().map(|v| v.0).collect();
            break;
        }
    }
    if points.iter().any(|p| p.iter().any(|c| !c.is_finite())) {
        return Err("a vertex lacks a finite x, y or z".into());
    }
    let (grid, mut binned) = bin(&points, opts)?;
    binned.points = points.len() as u64;
    Ok((grid, binned))
}

/// The grid of `points` (map frame, metres): column 0 at the multiple of the resolution
/// nearest the smallest x, row 0 likewise in y.
pub fn bin(points: &[[f64; 3]], opts: &PointOptions) -> Result<(Grid, Binned), String> {
    let res = opts.resolution;
    if points.is_empty() {
        return Err("no points".into());
    }
    if let Some(p) = points.iter().find(|p| p.iter().any(|c| !c.is_finite())) {
        return Err(format!("point {p:?} is not finite"));
    }
    let lo = |k: usize| points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
    let hi = |k: usize| {
        points
            .iter()
            .map(|p| p[k])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    // Samples on multiples of the resolution, so that clouds of one place share a grid.
    let (x0, y0) = ((lo(0) / res).round() * res, (lo(1) / res).round() * res);
    let index = |v: f64, v0: f64, n: usize| (((v - v0) / res).round().max(0.0) as usize).min(n - 1);
    let count = |span: f64| (span / res).round().max(0.0) as u64 + 1;
    let (nx, ny) = check_size(count(hi(0) - x0), count(hi(1) - y0))?;
    let mut cells: Vec<(u32, f64)> = points
        .iter()
        .map(|p| {
            let (i, j) = (index(p[0], x0, nx), index(p[1], y0, ny));
            ((j * nx + i) as u32, p[2])
        })
        .collect();
    cells.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut z = vec![f64::NAN; nx * ny];
    let mut seen = 0;
    for run in cells.chunk_by(|a, b| a.0 == b.0) {
        let rank =
            ((opts.percentile / 100.0 * run.len() as f64).ceil() as usize).clamp(1, run.len());
        z[run[0].0 as usize] = run[rank - 1].1;
        seen += 1;
    }
    let mut grid = Grid {
        nx,
        ny,
        x0,
        y0,
        dx: res,
        dy: res,
        z,
    };
    let filled = grid.fill(opts.fill_distance);
    let binned = Binned {
        seen,
        filled,
        empty: grid.gaps(),
        ..Binned::default()
    };
    Ok((grid, binned))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(percentile: f64, fill_distance: f64) -> PointOptions {
        PointOptions {
            resolution: 1.0,
            percentile,
            fill_distance,
        }
    }

    #[test]
    fn a_sample_takes_the_percentile_of_its_points() {
        // Ten points near (0, 0) at z = 1..=10 and one at (2, 1): a 3 x 2 grid.
        let mut pts: Vec<[f64; 3]> = (1..=10).map(|k| [0.1, -0.2, k as f64]).collect();
        pts.push([2.0, 1.0, 5.0]);
        let (g, b) = bin(&pts, &opts(100.0, 0.0)).unwrap();
        assert_eq!((g.nx, g.ny, g.x0, g.y0), (3, 2, 0.0, 0.0));
        assert_eq!(g.z[0], 10.0);
        assert_eq!(g.z[5], 5.0);
        assert_eq!((b.seen, b.empty), (2, 4));
        let (g, _) = bin(&pts, &opts(95.0, 0.0)).unwrap();
        assert_eq!(g.z[0], 10.0, "rank ceil(9.5) = 10 of 10");
        let (g, _) = bin(&pts, &opts(50.0, 0.0)).unwrap();
        assert_eq!(g.z[0], 5.0);
    }

    #[test]
    fn unseen_ground_stays_a_gap_unless_filled() {
        let pts = [
            [0.0, 0.0, 1.0],
            [3.0, 0.0, 2.0],
            [0.0, 1.0, 1.0],
            [3.0, 1.0, 2.0],
        ];
        let (g, b) = bin(&pts, &opts(100.0, 0.0)).unwrap();
        assert_eq!((b.seen, b.empty), (4, 4));
        assert!(g.z[1].is_nan() && g.z[2].is_nan());
        let (g, b) = bin(&pts, &opts(100.0, 1.0)).unwrap();
        assert_eq!((b.filled, b.empty), (4, 0));
        assert_eq!(&g.z[..4], &[1.0, 1.0, 2.0, 2.0]);
    }
}
