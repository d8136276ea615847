//! Terrain files: Wavefront OBJ and STL meshes, ESRI ASCII grids (`.asc`) and grayscale PNG
//! heightmaps (16-bit preferred), chosen by extension. Every loader refuses oversized input
//! before allocating for it and returns a [`TerrainError`] naming the file, never panics.

use std::io::{BufRead, Read, Seek};
use std::path::Path;

use vtt_ground::mesh::{MAX_TRIANGLES, MAX_VERTICES};
use vtt_ground::{TerrainError, TerrainMesh};

/// Largest terrain file accepted, bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Loads a terrain file; `resolution` (metres per pixel) and `z_scale` (metres at full scale)
/// apply to PNG heightmaps only.
pub fn load(path: &Path, resolution: f64, z_scale: f64) -> Result<TerrainMesh, TerrainError> {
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
    let mesh = match ext.as_str() {
        "obj" => load_obj(path),
        "stl" => load_stl(path),
        "asc" => load_asc(path),
        "png" => load_png(path, resolution, z_scale),
        _ => Err(format!(
            "unknown terrain format {ext:?} (use .obj, .stl, .asc or .png)"
        )),
    };
    match mesh {
        Ok(Ok(m)) => Ok(m),
        Ok(Err(TerrainError::Mesh(reason))) => Err(format_err(&name, reason)),
        Ok(Err(e)) => Err(e),
        Err(reason) => Err(format_err(&name, reason)),
    }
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
/// the first row northmost (largest y). Samples sit at cell centres.
fn load_asc(path: &Path) -> Loaded {
    let (header, values, (nc, nr)) = read_asc(path)?;
    asc_mesh(&header, &values, nc, nr)
}

/// An ASC grid's header keys (lower case) and values.
type AscHeader = std::collections::HashMap<String, f64>;

/// An ASC file as read: its header, its samples in file order (rows north to south) and its
/// size (columns, rows), checked against the header.
type AscGrid = (AscHeader, Vec<f64>, (usize, usize));

/// The grid of the ASC file at `path`.
fn read_asc(path: &Path) -> Result<AscGrid, String> {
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

/// The mesh of an ASC grid of `nc` x `nr` samples (file order) placed by its header.
fn asc_mesh(header: &AscHeader, values: &[f64], nc: usize, nr: usize) -> Loaded {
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
    if let Some(nodata) = header.get("nodata_value") {
        if let Some(i) = values.iter().position(|v| v == nodata) {
            return Err(format!(
                "sample {} (row {}, column {}) is NODATA; fill the grid first",
                i,
                i / nc + 1,
                i % nc + 1
            ));
        }
    }
    // File rows run north to south; the mesh wants row 0 at the smallest y.
    let mut heights = Vec::with_capacity(values.len());
    for r in (0..nr).rev() {
        heights.extend_from_slice(&values[r * nc..(r + 1) * nc]);
    }
    Ok(TerrainMesh::from_heightmap(
        nc,
        nr,
        cell,
        [x0, y0],
        &heights,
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
    let mut heights = Vec::with_capacity(w * h);
    for r in (0..h).rev() {
        heights.extend(
            samples[r * w..(r + 1) * w]
                .iter()
                .map(|v| v / max * z_scale),
        );
    }
    Ok(TerrainMesh::from_heightmap(
        w,
        h,
        resolution,
        [0.0, 0.0],
        &heights,
    ))
}
