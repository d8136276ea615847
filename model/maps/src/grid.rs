//! A regular height grid with gaps, the form every raster and point cloud takes before it
//! becomes a mesh. A gap (no data: a nodata sample, a cell no point fell in) is not ground:
//! no triangle touches it, so no foot can stand there.

use vtt_ground::mesh::MAX_VERTICES;
use vtt_ground::{TerrainError, TerrainMesh};

/// Heights on a regular grid, map frame (metres, z up): sample (i, j) lies at
/// (x0 + i dx, y0 + j dy), row j = 0 southmost; `z[j * nx + i]`, NaN where there is no data.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// x of column 0, metres.
    pub x0: f64,
    /// y of row 0, metres.
    pub y0: f64,
    /// Spacing along x, metres (> 0).
    pub dx: f64,
    /// Spacing along y, metres (> 0).
    pub dy: f64,
    /// Heights, metres; NaN: no data.
    pub z: Vec<f64>,
}

impl Grid {
    /// A grid from samples in raster order (row 0 northmost, the file order of ASC grids,
    /// GeoTIFFs and images), `x0`, `y0` the centre of the south-west sample.
    pub fn from_north_first(
        (nx, ny): (usize, usize),
        (x0, y0): (f64, f64),
        (dx, dy): (f64, f64),
        samples: &[f64],
    ) -> Self {
        let mut z = Vec::with_capacity(samples.len());
        for r in (0..ny).rev() {
            z.extend_from_slice(&samples[r * nx..(r + 1) * nx]);
        }
        Self {
            nx,
            ny,
            x0,
            y0,
            dx,
            dy,
            z,
        }
    }

    /// Samples without data.
    pub fn gaps(&self) -> usize {
        self.z.iter().filter(|v| v.is_nan()).count()
    }

    /// The mesh of the grid: two triangles per cell, a triangle only where its three samples
    /// have data (so a gap's neighbourhood is no ground either). A grid without gaps gives
    /// exactly [`TerrainMesh::from_grid`]'s mesh.
    pub fn to_mesh(&self) -> Result<TerrainMesh, TerrainError> {
        let xs: Vec<f64> = (0..self.nx).map(|i| self.x0 + i as f64 * self.dx).collect();
        let ys: Vec<f64> = (0..self.ny).map(|j| self.y0 + j as f64 * self.dy).collect();
        if self.gaps() == 0 {
            return TerrainMesh::from_grid(&xs, &ys, &self.z);
        }
        let mut index = vec![u32::MAX; self.z.len()];
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        self.each_triangle(|tri| {
            triangles.push(tri.map(|k| {
                if index[k] == u32::MAX {
                    index[k] = vertices.len() as u32;
                    vertices.push([xs[k % self.nx], ys[k / self.nx], self.z[k]]);
                }
                index[k]
            }));
        });
        if triangles.is_empty() {
            return Err(self.no_ground());
        }
        TerrainMesh::new(vertices, triangles)
    }

    fn no_ground(&self) -> TerrainError {
        TerrainError::Mesh(format!(
            "no ground: {} of {} samples have no data, and no three neighbours all have data",
            self.gaps(),
            self.z.len()
        ))
    }

    /// Each triangle [`Self::to_mesh`] makes, as its three sample indices in its order: two
    /// per cell, where all three samples have data.
    fn each_triangle(&self, mut f: impl FnMut([usize; 3])) {
        let nx = self.nx;
        for j in 0..self.ny - 1 {
            for i in 0..nx - 1 {
                let a = j * nx + i;
                let (b, c, d) = (a + 1, a + nx, a + nx + 1);
                for tri in [[a, b, d], [a, d, c]] {
                    if tri.iter().all(|&k| !self.z[k].is_nan()) {
                        f(tri);
                    }
                }
            }
        }
    }

    /// Position of sample `k`, metres.
    fn sample(&self, k: usize) -> [f64; 3] {
        let (i, j) = (k % self.nx, k / self.nx);
        [
            self.x0 + i as f64 * self.dx,
            self.y0 + j as f64 * self.dy,
            self.z[k],
        ]
    }

    /// The bounds (min, max) and triangle count of [`Self::to_mesh`]'s mesh, without making it;
    /// the same error when it would have no triangle.
    pub fn extent(&self) -> Result<([f64; 3], [f64; 3], usize), TerrainError> {
        if let Some(k) = self.z.iter().position(|z| z.is_infinite()) {
            let why = format!("sample {k} is not finite: {}", self.z[k]);
            return Err(TerrainError::Mesh(why));
        }
        let (mut lo, mut hi, mut count) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0);
        self.each_triangle(|tri| {
            count += 1;
            for p in tri.map(|k| self.sample(k)) {
                for a in 0..3 {
                    (lo[a], hi[a]) = (lo[a].min(p[a]), hi[a].max(p[a]));
                }
            }
        });
        match count {
            0 => Err(self.no_ground()),
            n => Ok((lo, hi, n)),
        }
    }

    /// True when a triangle of [`Self::to_mesh`]'s mesh lies under `p` (x, y, metres),
    /// answered from the cells around it.
    pub fn ground_under(&self, p: [f64; 2]) -> bool {
        let cell = |v: f64, o: f64, d: f64, n: usize| {
            ((v - o) / d).floor().clamp(0.0, n as f64 - 2.0) as usize
        };
        let (ci, cj) = (
            cell(p[0], self.x0, self.dx, self.nx),
            cell(p[1], self.y0, self.dy, self.ny),
        );
        let nx = self.nx;
        for j in cj.saturating_sub(1)..=(cj + 1).min(self.ny - 2) {
            for i in ci.saturating_sub(1)..=(ci + 1).min(nx - 2) {
                let a = j * nx + i;
                let (b, c, d) = (a + 1, a + nx, a + nx + 1);
                for tri in [[a, b, d], [a, d, c]] {
                    let has_data = tri.iter().all(|&k| !self.z[k].is_nan());
                    if has_data && crate::ground::contains(tri.map(|k| self.sample(k)), p) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Fills each gap within `distance` (metres) of a sample with data with the height of the
    /// nearest such sample (ties: the first in row order); farther gaps stay. Returns how
    /// many were filled.
    pub fn fill(&mut self, distance: f64) -> usize {
        if distance.is_nan() || distance <= 0.0 {
            return 0;
        }
        let (ri, rj) = (
            (distance / self.dx).floor() as isize,
            (distance / self.dy).floor() as isize,
        );
        let source = self.z.clone();
        let mut filled = 0;
        for j in 0..self.ny as isize {
            for i in 0..self.nx as isize {
                if !source[self.at(i, j)].is_nan() {
                    continue;
                }
                if let Some(z) = self.nearest(&source, (i, j), (ri, rj), distance) {
                    let k = self.at(i, j);
                    self.z[k] = z;
                    filled += 1;
                }
            }
        }
        filled
    }

    fn at(&self, i: isize, j: isize) -> usize {
        j as usize * self.nx + i as usize
    }

    /// The height of the sample with data nearest to (i, j) within `distance`, in `source`.
    fn nearest(
        &self,
        source: &[f64],
        (i, j): (isize, isize),
        (ri, rj): (isize, isize),
        distance: f64,
    ) -> Option<f64> {
        let mut best: Option<(f64, f64)> = None;
        for v in (j - rj).max(0)..=(j + rj).min(self.ny as isize - 1) {
            for u in (i - ri).max(0)..=(i + ri).min(self.nx as isize - 1) {
                let z = source[self.at(u, v)];
                let d = ((u - i) as f64 * self.dx).hypot((v - j) as f64 * self.dy);
                if !z.is_nan() && d <= distance && best.is_none_or(|(bd, _)| d < bd) {
                    best = Some((d, z));
                }
            }
        }
        best.map(|(_, z)| z)
    }
}

/// Largest decoded raster, bytes (the sample cap at 8 bytes a sample).
pub const MAX_SAMPLE_BYTES: usize = MAX_VERTICES * 8;

/// `nx` x `ny` samples, refused before allocating when past [`MAX_VERTICES`] or under 2 x 2.
pub fn check_size(nx: u64, ny: u64) -> Result<(usize, usize), String> {
    if nx < 2 || ny < 2 {
        return Err(format!("a {nx} x {ny} grid is smaller than 2 x 2 samples"));
    }
    if nx.saturating_mul(ny) > MAX_VERTICES as u64 {
        return Err(format!(
            "a {nx} x {ny} grid exceeds the cap of {MAX_VERTICES} samples; crop it or coarsen it"
        ));
    }
    Ok((nx as usize, ny as usize))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(z: Vec<f64>, nx: usize) -> Grid {
        Grid {
            nx,
            ny: z.len() / nx,
            x0: 10.0,
            y0: -5.0,
            dx: 0.5,
            dy: 0.25,
            z,
        }
    }

    #[test]
    fn a_full_grid_is_the_mesh_of_from_grid() {
        let g = grid(vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0], 3);
        let m = g.to_mesh().unwrap();
        let direct = TerrainMesh::from_grid(&[10.0, 10.5, 11.0], &[-5.0, -4.75], &g.z).unwrap();
        assert_eq!(m, direct);
    }

    #[test]
    fn a_gap_takes_the_triangles_that_touch_it() {
        // 3 x 3 samples, the centre missing: 6 of the 8 triangles touch it (the diagonals
        // run south-west to north-east, so two corners' triangles miss it).
        let mut z = vec![0.0; 9];
        z[4] = f64::NAN;
        assert_eq!(grid(z, 3).to_mesh().unwrap().triangles.len(), 2);
        assert!(
            grid(vec![f64::NAN; 9], 3).to_mesh().is_err(),
            "no ground at all"
        );
        // The south-east corner missing: 1 of the 2 triangles of its cell goes.
        let mut z = vec![0.0; 9];
        z[2] = f64::NAN;
        let m = grid(z, 3).to_mesh().unwrap();
        assert_eq!(m.triangles.len(), 7);
        assert_eq!(m.vertices.len(), 8);
        assert!(m.vertices.iter().all(|v| v[2] == 0.0));
    }

    #[test]
    fn fill_reaches_as_far_as_asked_and_no_farther() {
        // Row 0: data at x = 10, gaps at 10.5, 11, 11.5; row 1 (0.25 m north) all data.
        let mut g = grid(
            vec![7.0, f64::NAN, f64::NAN, f64::NAN, 1.0, 1.0, 1.0, 1.0],
            4,
        );
        assert_eq!(g.fill(0.0), 0);
        // The row above is nearer (0.25 m) than x = 10 (0.5 m and more).
        assert_eq!(g.fill(0.5), 3);
        assert_eq!(&g.z[..4], &[7.0, 1.0, 1.0, 1.0]);
        let mut g = grid(vec![7.0, f64::NAN, f64::NAN, 2.0], 4);
        assert_eq!(g.fill(0.4), 0, "0.5 m to the nearest data");
        assert_eq!(g.fill(0.5), 2);
        assert_eq!(g.z, vec![7.0, 7.0, 2.0, 2.0]);
    }
}
