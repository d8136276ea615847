//! The terrain mesh: vertices, counter-clockwise triangles and a class per triangle.

use vtt_schemas::{
    TerrainMeshHeader, TerrainTriangle, TerrainVertex, TriangleClass, SCHEMA_VERSION,
};

use crate::TerrainError;

pub use vtt_schemas::config::{MAX_TRIANGLES, MAX_VERTICES};
/// Smallest triangle area accepted, m^2 (anything smaller is degenerate).
pub const MIN_TRIANGLE_AREA: f64 = 1e-10;

/// A terrain surface in the world frame (metres, z up). Every triangle's normal points up
/// (z >= 0); vertical walls have normal z = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainMesh {
    /// Vertex positions [x, y, z], metres.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices of each triangle, counter-clockwise seen from above.
    pub triangles: Vec<[u32; 3]>,
    /// Class of each triangle (all `Usable` until characterized).
    pub classes: Vec<TriangleClass>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// (b - a) x (c - a) of the corners [a, b, c]: twice the area along the normal.
pub(crate) fn cross_of([a, b, c]: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(b, a), sub(c, a))
}

/// Unit normal of the triangle with corners [a, b, c] in that order (counter-clockwise seen
/// from the side it points to).
pub(crate) fn unit_normal(corners: [[f64; 3]; 3]) -> [f64; 3] {
    let n = cross_of(corners);
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    [n[0] / l, n[1] / l, n[2] / l]
}

/// Why triangle `t`, of cross product `n` ([`cross_of`]), is degenerate: its area at most
/// [`MIN_TRIANGLE_AREA`] (a NaN area compares as nothing and is degenerate too).
pub(crate) fn degenerate(t: usize, n: [f64; 3]) -> Option<String> {
    let area = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    (area.partial_cmp(&MIN_TRIANGLE_AREA) != Some(std::cmp::Ordering::Greater))
        .then(|| format!("triangle {t} is degenerate (area {area:e} m^2)"))
}

/// A wire header checked against its sender's schema and the slices' lengths.
pub(crate) fn check_header(
    h: &TerrainMeshHeader,
    vertices: usize,
    triangles: usize,
) -> Result<(), TerrainError> {
    if h.schema_version != SCHEMA_VERSION {
        return Err(TerrainError::Mesh(format!(
            "schema version {} (expected {SCHEMA_VERSION})",
            h.schema_version
        )));
    }
    if h.vertex_count as usize != vertices || h.triangle_count as usize != triangles {
        return Err(TerrainError::Mesh(format!(
            "header says {} vertices / {} triangles, slices hold {vertices} / {triangles}",
            h.vertex_count, h.triangle_count
        )));
    }
    Ok(())
}

impl TerrainMesh {
    /// Builds and validates a mesh: finite coordinates, indices in range, no degenerate
    /// triangle, size caps. Triangles facing down are flipped to face up. All triangles start
    /// `Usable`.
    pub fn new(vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Result<Self, TerrainError> {
        if vertices.len() > MAX_VERTICES || triangles.len() > MAX_TRIANGLES {
            return Err(TerrainError::Mesh(format!(
                "{} vertices / {} triangles exceed the caps {MAX_VERTICES} / {MAX_TRIANGLES}",
                vertices.len(),
                triangles.len()
            )));
        }
        if triangles.is_empty() {
            return Err(TerrainError::Mesh("no triangles".into()));
        }
        if let Some(i) = vertices
            .iter()
            .position(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(TerrainError::Mesh(format!(
                "vertex {i} is not finite: {:?}",
                vertices[i]
            )));
        }
        let mut triangles = triangles;
        for (t, tri) in triangles.iter_mut().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&i| i as usize >= vertices.len()) {
                return Err(TerrainError::Mesh(format!(
                    "triangle {t} refers to vertex {bad}, but there are {}",
                    vertices.len()
                )));
            }
            let n = cross_of(tri.map(|i| vertices[i as usize]));
            degenerate(t, n).map_or(Ok(()), |why| Err(TerrainError::Mesh(why)))?;
            if n[2] < 0.0 {
                tri.swap(1, 2);
            }
        }
        let classes = vec![TriangleClass::Usable; triangles.len()];
        Ok(Self {
            vertices,
            triangles,
            classes,
        })
    }

    /// A mesh over a regular grid: `heights[j * nx + i]` is z at
    /// (origin_x + i * res, origin_y + j * res). Each cell becomes two triangles.
    pub fn from_heightmap(
        nx: usize,
        ny: usize,
        res: f64,
        origin: [f64; 2],
        heights: &[f64],
    ) -> Result<Self, TerrainError> {
        let xs: Vec<f64> = (0..nx).map(|i| origin[0] + i as f64 * res).collect();
        let ys: Vec<f64> = (0..ny).map(|j| origin[1] + j as f64 * res).collect();
        Self::from_grid(&xs, &ys, heights)
    }

    /// A mesh over a rectilinear grid (increasing `xs` and `ys`, metres): `heights[j * nx + i]`
    /// is z at (xs[i], ys[j]). Each cell becomes two triangles. Two grid lines a millimetre
    /// apart make a near-vertical step (a stair riser, a wall) that is still a heightfield.
    pub fn from_grid(xs: &[f64], ys: &[f64], heights: &[f64]) -> Result<Self, TerrainError> {
        let (nx, ny) = (xs.len(), ys.len());
        if nx < 2 || ny < 2 || heights.len() != nx * ny {
            return Err(TerrainError::Mesh(format!(
                "a heightmap needs at least 2 x 2 samples and nx * ny heights (nx {nx}, ny {ny}, {} heights)",
                heights.len()
            )));
        }
        if (nx - 1) * (ny - 1) * 2 > MAX_TRIANGLES {
            return Err(TerrainError::Mesh(format!(
                "a {nx} x {ny} heightmap exceeds the cap of {MAX_TRIANGLES} triangles"
            )));
        }
        let mut vertices = Vec::with_capacity(nx * ny);
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                vertices.push([x, y, heights[j * nx + i]]);
            }
        }
        let mut triangles = Vec::with_capacity((nx - 1) * (ny - 1) * 2);
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let a = (j * nx + i) as u32;
                let b = a + 1;
                let c = a + nx as u32;
                let d = c + 1;
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            }
        }
        Self::new(vertices, triangles)
    }

    /// The three corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f64; 3]; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// Unit normal of triangle `t` (pointing up).
    pub fn normal(&self, t: usize) -> [f64; 3] {
        unit_normal(self.corners(t))
    }

    /// Incline of triangle `t` against the horizontal, radians in [0, pi/2].
    pub fn incline(&self, t: usize) -> f64 {
        self.normal(t)[2].clamp(-1.0, 1.0).acos()
    }

    /// Axis-aligned bounds (min, max), metres.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }

    /// Number of triangles of each class: (usable, excluded, kept).
    pub fn class_counts(&self) -> (usize, usize, usize) {
        let count = |c| self.classes.iter().filter(|&&x| x == c).count();
        (
            count(TriangleClass::Usable),
            count(TriangleClass::ExcludedSteep),
            count(TriangleClass::KeptNearBase),
        )
    }

    /// The mesh as Wavefront OBJ text (metres, z up), with one group per triangle class.
    pub fn to_obj(&self) -> String {
        let mut w = Vec::new();
        self.write_obj(&mut w)
            .expect("writing to memory does not fail");
        String::from_utf8(w).expect("OBJ text is ASCII")
    }

    /// [`Self::to_obj`] written to `w` as it is made (a square kilometre's is 1.4 GB).
    pub fn write_obj(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        writeln!(w, "# vtt terrain: metres, z up")?;
        for v in &self.vertices {
            writeln!(w, "v {} {} {}", v[0], v[1], v[2])?;
        }
        for (class, name) in [
            (TriangleClass::Usable, "usable"),
            (TriangleClass::ExcludedSteep, "excluded_steep"),
            (TriangleClass::KeptNearBase, "kept_near_base"),
        ] {
            writeln!(w, "g {name}")?;
            for (t, tri) in self.triangles.iter().enumerate() {
                if self.classes[t] == class {
                    writeln!(w, "f {} {} {}", tri[0] + 1, tri[1] + 1, tri[2] + 1)?;
                }
            }
        }
        Ok(())
    }

    /// The header of this mesh on the wire.
    pub fn wire_header(&self, mesh_id: u32, mu: f64, characterized: bool) -> TerrainMeshHeader {
        let (lo, hi) = self.bounds();
        TerrainMeshHeader {
            schema_version: SCHEMA_VERSION,
            mesh_id,
            vertex_count: self.vertices.len() as u32,
            triangle_count: self.triangles.len() as u32,
            bounds_min: lo,
            bounds_max: hi,
            mu,
            characterized: characterized as u32,
            tile_mm: 0,
        }
    }

    /// Vertex `i` on the wire.
    pub fn wire_vertex(&self, i: usize) -> TerrainVertex {
        TerrainVertex {
            p: self.vertices[i],
        }
    }

    /// Triangle `t` on the wire, with its class.
    pub fn wire_triangle(&self, t: usize) -> TerrainTriangle {
        TerrainTriangle {
            v: self.triangles[t],
            class: self.classes[t] as u32,
        }
    }

    /// Rebuilds a mesh from its wire form, refusing anything that breaks the contract.
    pub fn from_wire(
        header: &TerrainMeshHeader,
        verts: &[TerrainVertex],
        tris: &[TerrainTriangle],
    ) -> Result<Self, TerrainError> {
        check_header(header, verts.len(), tris.len())?;
        let mut classes = Vec::with_capacity(tris.len());
        for (t, tri) in tris.iter().enumerate() {
            classes.push(TriangleClass::from_u32(tri.class).ok_or_else(|| {
                TerrainError::Mesh(format!("triangle {t} has unknown class {}", tri.class))
            })?);
        }
        let mut mesh = Self::new(
            verts.iter().map(|v| v.p).collect(),
            tris.iter().map(|t| t.v).collect(),
        )?;
        mesh.classes = classes;
        Ok(mesh)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heightmap_triangles_face_up_and_cover_the_grid() {
        let m = TerrainMesh::from_heightmap(3, 2, 0.5, [1.0, 2.0], &[0.0; 6]).unwrap();
        assert_eq!(m.triangles.len(), 4);
        for t in 0..4 {
            assert!((m.normal(t)[2] - 1.0).abs() < 1e-12);
        }
        assert_eq!(m.bounds(), ([1.0, 2.0, 0.0], [2.0, 2.5, 0.0]));
    }

    #[test]
    fn refuses_bad_meshes() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(TerrainMesh::new(v.clone(), vec![[0, 1, 3]]).is_err());
        assert!(TerrainMesh::new(v.clone(), vec![[0, 1, 1]]).is_err());
        assert!(TerrainMesh::new(v.clone(), vec![]).is_err());
        let mut nan = v.clone();
        nan[1][2] = f64::NAN;
        assert!(TerrainMesh::new(nan, vec![[0, 1, 2]]).is_err());
        // A downward triangle is flipped, not refused.
        let m = TerrainMesh::new(v, vec![[0, 2, 1]]).unwrap();
        assert!(m.normal(0)[2] > 0.99);
    }

    #[test]
    fn wire_round_trip_and_rejects_garbage() {
        let mut m = TerrainMesh::from_heightmap(3, 3, 1.0, [0.0, 0.0], &[0.0; 9]).unwrap();
        m.classes[1] = TriangleClass::ExcludedSteep;
        let h = m.wire_header(7, 0.5, true);
        let v: Vec<_> = (0..m.vertices.len()).map(|i| m.wire_vertex(i)).collect();
        let t: Vec<_> = (0..m.triangles.len()).map(|i| m.wire_triangle(i)).collect();
        assert_eq!(TerrainMesh::from_wire(&h, &v, &t).unwrap(), m);
        let mut bad = t.clone();
        bad[0].class = 9;
        assert!(TerrainMesh::from_wire(&h, &v, &bad).is_err());
        let mut bad = t.clone();
        bad[0].v[0] = 1000;
        assert!(TerrainMesh::from_wire(&h, &v, &bad).is_err());
        assert!(TerrainMesh::from_wire(&h, &v[1..], &t).is_err());
    }
}
