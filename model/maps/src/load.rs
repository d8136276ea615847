//! Terrain files, chosen by extension: Wavefront OBJ and STL meshes, ESRI ASCII grids
//! (`.asc`), grayscale PNG heightmaps (16-bit preferred), GeoTIFF elevation rasters
//! (`.tif`, `.tiff`) and point clouds (`.las`, `.laz`, `.ply`). Every loader refuses
//! oversized input before allocating for it and returns a [`TerrainError`] naming the file,
//! never panics. Samples without data (ASC and GeoTIFF nodata, cells no point fell in) are
//! not ground: no triangle touches them.

use std::io::{BufRead, Read, Seek};
use std::path::Path;

use vtt_ground::mesh::{MAX_TRIANGLES, MAX_VERTICES};
use vtt_ground::{TerrainError, TerrainMesh};
use vtt_schemas::config::TerrainConfig;

use crate::grid::Grid;
use crate::points::{Binned, PointOptions};

/// Largest terrain file accepted, bytes (a square kilometre's `terrain.obj` at 0.25 m is
/// 1.4 GB).
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// What the loaders need besides the file: `[terrain]`'s `resolution` (PNG metres per pixel,
/// point-cloud grid spacing), `z_scale` (PNG), `point_percentile` and `fill_distance`
/// (point clouds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapOptions {
    /// Metres per PNG pixel; spacing of a point cloud's grid.
    pub resolution: f64,
    /// PNG: height of full scale, metres.
    pub z_scale: f64,
    /// Point clouds: how points become a sample's height ([`PointOptions`]).
    pub point_percentile: f64,
    /// Point clouds: gaps filled within this distance of seen ground, metres.
    pub fill_distance: f64,
}

impl MapOptions {
    /// The options of a graph's `[terrain]` section.
    pub fn of(cfg: &TerrainConfig) -> Self {
        Self {
            resolution: cfg.resolution,
            z_scale: cfg.z_scale,
            point_percentile: cfg.point_percentile,
            fill_distance: cfg.fill_distance,
        }
    }
}

impl Default for MapOptions {
    /// `[terrain]`'s defaults.
    fn default() -> Self {
        Self::of(&TerrainConfig::default())
    }
}

/// A loaded map: its mesh and one line on where it lies and what became of its samples.
#[derive(Debug, Clone)]
pub struct Map {
    /// The ground, map frame (metres, z up).
    pub mesh: TerrainMesh,
    /// For the log and `vtt check`: format, extent, gaps.
    pub about: String,
}

/// Loads a terrain file's mesh.
pub fn load(path: &Path, opts: &MapOptions) -> Result<TerrainMesh, TerrainError> {
    load_map(path, opts).map(|m| m.mesh)
}

/// Loads a terrain file, with a line about it.
pub fn load_map(path: &Path, opts: &MapOptions) -> Result<Map, TerrainError> {
    let name = path.display().to_string();
    let (ground, kind) = read(path, opts)?;
    let mesh = match ground {
        Surveyed::Mesh(m) => m,
        Surveyed::Grid(g) => g.to_mesh().map_err(|e| mesh_err(&name, e))?,
    };
    let (lo, hi) = mesh.bounds();
    let about = format!("{kind}; {}", extent(lo, hi, mesh.triangles.len()));
    Ok(Map { mesh, about })
}

/// A map read as `vtt check` needs it: where it lies and whether a point has ground under
/// it, a raster's or a cloud's without its mesh (a square kilometre's is 0.8 GB).
#[derive(Debug, Clone)]
pub struct Survey {
    /// The line [`load_map`] gives.
    pub about: String,
    /// The mesh's bounds (min, max), metres.
    bounds: ([f64; 3], [f64; 3]),
    ground: Surveyed,
}

/// A file as read: a grid (rasters, clouds) or a mesh.
#[derive(Debug, Clone)]
enum Surveyed {
    Grid(Grid),
    Mesh(TerrainMesh),
}

impl Survey {
    /// `None` when the map's mesh has ground under `p` (x, y, metres); else why not
    /// ([`crate::ground::off_ground`]).
    pub fn off_ground(&self, p: [f64; 2]) -> Option<String> {
        let (lo, hi) = self.bounds;
        crate::ground::outside(lo, hi, p).or_else(|| {
            let under = match &self.ground {
                Surveyed::Mesh(m) => crate::ground::under(m, p),
                Surveyed::Grid(g) => g.ground_under(p),
            };
            (!under).then(|| crate::ground::GAP.into())
        })
    }
}

/// Reads a terrain file for [`Survey::off_ground`] and its line, as [`load_map`] would.
pub fn survey(path: &Path, opts: &MapOptions) -> Result<Survey, TerrainError> {
    let name = path.display().to_string();
    let (ground, kind) = read(path, opts)?;
    let (lo, hi, triangles) = match &ground {
        Surveyed::Mesh(m) => {
            let (lo, hi) = m.bounds();
            (lo, hi, m.triangles.len())
        }
        Surveyed::Grid(g) => g.extent().map_err(|e| mesh_err(&name, e))?,
    };
    let about = format!("{kind}; {}", extent(lo, hi, triangles));
    Ok(Survey {
        about,
        bounds: (lo, hi),
        ground,
    })
}

/// A mesh that cannot be made, as the file's error.
fn mesh_err(name: &str, e: TerrainError) -> TerrainError {
    match e {
        TerrainError::Mesh(reason) => format_err(name, reason),
        e => e,
    }
}

/// Reads a terrain file: a grid or a mesh, and what it was.
fn read(path: &Path, opts: &MapOptions) -> Result<(Surveyed, String), TerrainError> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| TerrainError::Io {
        path: name.clone(),
        source: e,
    })?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(format_err(
            &name,
            format!("{} bytes exceed the cap of {MAX_FILE_BYTES}", meta.len()),
        ));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let mesh = |m: Result<TerrainMesh, TerrainError>, kind: &str| {
        m.map(|m| (Surveyed::Mesh(m), kind.to_string()))
    };
    let loaded = match ext.as_str() {
        "obj" => load_obj(path).map(|m| mesh(m, "OBJ mesh")),
        "stl" => load_stl(path).map(|m| mesh(m, "STL mesh")),
        "asc" => read_asc(path).map(|g| gridded("ESRI ASCII grid", g)),
        "png" => load_png(path, opts.resolution, opts.z_scale).map(|m| mesh(m, "PNG heightmap")),
        "tif" | "tiff" => crate::geotiff::read(path).map(|g| gridded("GeoTIFF", g)),
        "las" | "laz" => crate::points::read_las(path, &points(opts))
            .map(|(g, b)| cloud(&ext.to_ascii_uppercase(), g, b, opts)),
        "ply" => {
            crate::points::read_ply(path, &points(opts)).map(|(g, b)| cloud("PLY", g, b, opts))
        }
        _ => Err(format!(
            "unknown terrain format {ext:?} (use .obj, .stl, .asc, .png, .tif, .las, .laz or .ply)"
        )),
    };
    match loaded {
        Ok(Ok(read)) => Ok(read),
        Ok(Err(e)) => Err(mesh_err(&name, e)),
        Err(reason) => Err(format_err(&name, reason)),
    }
}

fn points(opts: &MapOptions) -> PointOptions {
    PointOptions {
        resolution: opts.resolution,
        percentile: opts.point_percentile,
        fill_distance: opts.fill_distance,
    }
}

/// A raster's grid, described: samples, spacing, gaps.
fn gridded(kind: &str, g: Grid) -> Result<(Surveyed, String), TerrainError> {
    let about = format!(
        "{kind} of {} x {} samples at {} x {} m, {} without data (not ground)",
        g.nx,
        g.ny,
        g.dx,
        g.dy,
        g.gaps()
    );
    Ok((Surveyed::Grid(g), about))
}

/// A point cloud's grid, described: points, samples seen, filled and empty.
fn cloud(
    kind: &str,
    g: Grid,
    b: Binned,
    opts: &MapOptions,
) -> Result<(Surveyed, String), TerrainError> {
    let about = format!(
        "{kind} point cloud of {} points ({} left out as noise) on {} x {} samples at {} m, height the {}th percentile per sample: {} seen, {} filled within {} m, {} unseen (not ground)",
        b.points, b.noise, g.nx, g.ny, g.dx, opts.point_percentile, b.seen, b.filled, opts.fill_distance, b.empty
    );
    Ok((Surveyed::Grid(g), about))
}

/// Where a mesh lies: its bounds (min, max) and size.
fn extent(lo: [f64; 3], hi: [f64; 3], triangles: usize) -> String {
    format!(
        "x {:.3} .. {:.3}, y {:.3} .. {:.3}, z {:.3} .. {:.3} m; {} triangles",
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], triangles
    )
}

fn format_err(path: &str, reason: String) -> TerrainError {
    TerrainError::Format {
        path: path.into(),
        reason,
    }
}

type Loaded = Result<Result<TerrainMesh, TerrainError>, String>;

fn open(path: &Path) -> Result<std::fs::File, String> {
    std::fs::File::open(path).map_err(|e| e.to_string())
}

fn load_obj(path: &Path) -> Loaded {
    let mut reader = std::io::BufReader::new(open(path)?);
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::GenericFailure))
            .map_err(|e| format!("not a valid OBJ file: {e}"))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for m in &models {
        let base = vertices.len() as u32;
        let p = &m.mesh.positions;
        if vertices.len() + p.len() / 3 > MAX_VERTICES {
            return Err(format!("more than {MAX_VERTICES} vertices"));
        }
        vertices.extend(p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        for t in m.mesh.indices.chunks_exact(3) {
            triangles.push([base + t[0], base + t[1], base + t[2]]);
        }
    }
    Ok(TerrainMesh::new(vertices, triangles))
}

fn load_stl(path: &Path) -> Loaded {
    let mut file = open(path)?;
    let len = file.metadata().map_err(|e| e.to_string())?.len();
    let mut head = [0u8; 84];
    let n = read_up_to(&mut file, &mut head)?;
    let is_ascii = head[..n.min(5)].eq_ignore_ascii_case(b"solid");
    if n == 84 {
        let count = u32::from_le_bytes([head[80], head[81], head[82], head[83]]) as u64;
        let binary_len = 84 + 50 * count;
        if binary_len == len {
            if count as usize > MAX_TRIANGLES {
                return Err(format!(
                    "{count} triangles exceed the cap of {MAX_TRIANGLES}"
                ));
            }
        } else if !is_ascii {
            return Err(format!(
                "truncated or corrupt binary STL: the header says {count} triangles ({binary_len} bytes), the file has {len} bytes"
            ));
        }
    } else if !is_ascii {
        return Err(format!("truncated STL: only {n} bytes"));
    }
    file.rewind().map_err(|e| e.to_string())?;
    let mut reader = std::io::BufReader::new(file);
    let mesh = stl_io::read_stl(&mut reader).map_err(|e| format!("not a valid STL file: {e}"))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| [v.0[0] as f64, v.0[1] as f64, v.0[2] as f64])
        .collect();
    let mut triangles = Vec::with_capacity(mesh.faces.len());
    for f in &mesh.faces {
        let [a, b, c] = f.vertices;
        if [a, b, c].iter().any(|&i| i > u32::MAX as usize) {
            return Err("vertex index out of range".into());
        }
        triangles.push([a as u32, b as u32, c as u32]);
    }
    Ok(TerrainMesh::new(vertices, triangles))
}

fn read_up_to(r: &mut impl Read, buf: &mut [u8]) -> Result<usize, String> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(n)
}

/// ESRI ASCII grid: a header (`ncols`, `nrows`, `xllcorner`|`xllcenter`,
/// `yllcorner`|`yllcenter`, `cellsize`, optional `nodata_value`) then `nrows` rows of heights,
/// the first row northmost (largest y). Samples sit at cell centres; nodata samples are gaps.
fn read_asc(path: &Path) -> Result<Grid, String> {
    let (header, values, (nc, nr)) = read_asc_samples(path)?;
    asc_grid(&header, values, nc, nr)
}

/// An ASC grid's header keys (lower case) and values.
type AscHeader = std::collections::HashMap<String, f64>;

/// An ASC file as read: its header, its samples in file order (rows north to south) and its
/// size (columns, rows), checked against the header.
type AscGrid = (AscHeader, Vec<f64>, (usize, usize));

/// The samples of the ASC file at `path`.
fn read_asc_samples(path: &Path) -> Result<AscGrid, String> {
    let reader = std::io::BufReader::new(open(path)?);
    let mut header = std::collections::HashMap::new();
    let mut values: Vec<f64> = Vec::new();
    let mut expected = None;
    for (lineno, line) in reader.lines().enumerate() {
        let line = line.map_err(|e| format!("line {}: {e}", lineno + 1))?;
        let mut words = line.split_whitespace().peekable();
        let Some(first) = words.peek().copied() else {
            continue;
        };
        if expected.is_none()
            && first
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic())
        {
            let key = first.to_ascii_lowercase();
            words.next();
            let v: f64 = words
                .next()
                .and_then(|w| w.parse().ok())
                .ok_or_else(|| format!("line {}: `{key}` needs a number", lineno + 1))?;
            header.insert(key, v);
            continue;
        }
        if expected.is_none() {
            let (nc, nr) = asc_size(&header)?;
            expected = Some((nc, nr));
            values.reserve(nc * nr);
        }
        for w in words {
            let v: f64 = w
                .parse()
                .map_err(|_| format!("line {}: {w:?} is not a number", lineno + 1))?;
            values.push(v);
            if values.len() > MAX_VERTICES {
                return Err("more samples than the header declares".into());
            }
        }
    }
    let (nc, nr) = expected.ok_or("no height rows after the header")?;
    if values.len() != nc * nr {
        return Err(format!(
            "truncated grid: {} of {} samples ({} x {})",
            values.len(),
            nc * nr,
            nc,
            nr
        ));
    }
    Ok((header, values, (nc, nr)))
}

/// `ncols` and `nrows` of an ASC header: integers >= 2 within [`MAX_VERTICES`] samples.
fn asc_size(header: &AscHeader) -> Result<(usize, usize), String> {
    let get = |k: &str| {
        header
            .get(k)
            .copied()
            .ok_or_else(|| format!("header lacks `{k}`"))
    };
    let (nc, nr) = (get("ncols")?, get("nrows")?);
    if !(nc >= 2.0 && nr >= 2.0 && nc.fract() == 0.0 && nr.fract() == 0.0) {
        return Err(format!("ncols {nc} and nrows {nr} must be integers >= 2"));
    }
    if nc * nr > MAX_VERTICES as f64 {
        return Err(format!(
            "a {nc} x {nr} grid exceeds the cap of {MAX_VERTICES} samples"
        ));
    }
    Ok((nc as usize, nr as usize))
}

/// The grid of an ASC file's `nc` x `nr` samples (file order) placed by its header.
fn asc_grid(
    header: &AscHeader,
    mut values: Vec<f64>,
    nc: usize,
    nr: usize,
) -> Result<Grid, String> {
    let cell = header
        .get("cellsize")
        .copied()
        .ok_or("header lacks `cellsize`")?;
    if !(cell.is_finite() && cell > 0.0) {
        return Err(format!("cellsize must be positive, got {cell}"));
    }
    let centre_offset = |k_corner: &str, k_center: &str| match header.get(k_corner) {
        Some(&v) => Ok(v + 0.5 * cell),
        None => header
            .get(k_center)
            .copied()
            .ok_or(format!("header lacks `{k_corner}` or `{k_center}`")),
    };
    let x0 = centre_offset("xllcorner", "xllcenter")?;
    let y0 = centre_offset("yllcorner", "yllcenter")?;
    if let Some(&nodata) = header.get("nodata_value") {
        for v in values.iter_mut().filter(|v| **v == nodata) {
            *v = f64::NAN;
        }
    }
    Ok(Grid::from_north_first(
        (nc, nr),
        (x0, y0),
        (cell, cell),
        &values,
    ))
}

/// Grayscale PNG heightmap: z = value / max * `z_scale`, `resolution` metres per pixel, image
/// top row northmost, pixel (0, last row) at the origin.
fn load_png(path: &Path, resolution: f64, z_scale: f64) -> Loaded {
    let decoder = png::Decoder::new(std::io::BufReader::new(open(path)?));
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("not a valid PNG: {e}"))?;
    let (w, h) = (reader.info().width as usize, reader.info().height as usize);
    if w < 2 || h < 2 || w.saturating_mul(h) > MAX_VERTICES {
        return Err(format!(
            "a {w} x {h} heightmap is outside 2 x 2 .. {MAX_VERTICES} pixels"
        ));
    }
    let color = reader.info().color_type;
    if color != png::ColorType::Grayscale {
        return Err(format!("heightmaps must be grayscale, got {color:?}"));
    }
    let size = reader
        .output_buffer_size()
        .ok_or("PNG output size overflows")?;
    let mut buf = vec![0; size];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("truncated or corrupt PNG: {e}"))?;
    let (max, samples): (f64, Vec<f64>) = match frame.bit_depth {
        png::BitDepth::Sixteen => (
            65535.0,
            buf[..frame.buffer_size()]
                .chunks_exact(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]) as f64)
                .collect(),
        ),
        png::BitDepth::Eight => (
            255.0,
            buf[..frame.buffer_size()]
                .iter()
                .map(|&b| b as f64)
                .collect(),
        ),
        d => return Err(format!("unsupported bit depth {d:?} (use 16 or 8)")),
    };
    if samples.len() != w * h {
        return Err(format!(
            "expected {} samples, decoded {}",
            w * h,
            samples.len()
        ));
    }
    let heights: Vec<f64> = samples.iter().map(|v| v / max * z_scale).collect();
    let grid = Grid::from_north_first((w, h), (0.0, 0.0), (resolution, resolution), &heights);
    Ok(grid.to_mesh())
}
