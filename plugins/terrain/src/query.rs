//! Geometric questions about a terrain, answered with a parry3d TriMesh and its BVH.

use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;
use vtt_schemas::TriangleClass;

use crate::{TerrainError, TerrainMesh};

/// Where a vertical line meets the terrain's top surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The point [x, y, z], metres.
    pub p: [f64; 3],
    /// Unit normal of the triangle hit (pointing up).
    pub normal: [f64; 3],
    /// Index of the triangle hit.
    pub triangle: usize,
    /// Class of the triangle hit.
    pub class: TriangleClass,
}

/// A terrain prepared for queries. World frame, metres, z up.
pub struct TerrainQuery {
    mesh: TerrainMesh,
    shape: TriMesh,
    top: f64,
    bottom: f64,
}

impl TerrainQuery {
    /// Builds the BVH over `mesh`.
    pub fn new(mesh: TerrainMesh) -> Result<Self, TerrainError> {
        let verts = mesh
            .vertices
            .iter()
            .map(|v| Vector::new(v[0], v[1], v[2]))
            .collect();
        let shape = TriMesh::new(verts, mesh.triangles.clone())
            .map_err(|e| TerrainError::Mesh(format!("parry3d refused the mesh: {e:?}")))?;
        let (lo, hi) = mesh.bounds();
        Ok(Self {
            mesh,
            shape,
            top: hi[2] + 1.0,
            bottom: lo[2] - 1.0,
        })
    }

    /// The mesh queried.
    pub fn mesh(&self) -> &TerrainMesh {
        &self.mesh
    }

    /// The parry3d shape (for distance and contact queries).
    pub fn shape(&self) -> &TriMesh {
        &self.shape
    }

    /// The highest surface point above (x, y), or `None` outside the terrain.
    pub fn surface_at(&self, x: f64, y: f64) -> Option<SurfacePoint> {
        let ray = Ray::new(Vector::new(x, y, self.top), Vector::new(0.0, 0.0, -1.0));
        let hit = self
            .shape
            .cast_local_ray_and_get_normal(&ray, self.top - self.bottom, true)?;
        let triangle = hit.subshape as usize;
        let z = self.top - hit.time_of_impact;
        Some(SurfacePoint {
            p: [x, y, z],
            normal: self.mesh.normal(triangle),
            triangle,
            class: self.mesh.classes[triangle],
        })
    }

    /// Unit terrain normals under the nodes `ground` of `nodes`; `None` if one is off the
    /// terrain.
    pub fn normals_under(
        &self,
        nodes: &[glam::DVec3],
        ground: &[usize],
    ) -> Option<Vec<glam::DVec3>> {
        ground
            .iter()
            .map(|&g| {
                self.surface_at(nodes[g].x, nodes[g].y)
                    .map(|s| glam::DVec3::from_array(s.normal))
            })
            .collect()
    }

    /// Signed height of `p` above the top surface (negative below it); `None` outside.
    pub fn height_above(&self, p: [f64; 3]) -> Option<f64> {
        self.surface_at(p[0], p[1]).map(|s| p[2] - s.p[2])
    }
}

impl vtt_robot::constraints::Ground for TerrainQuery {
    fn surface(&self, x: f64, y: f64) -> Option<(f64, glam::DVec3)> {
        self.surface_at(x, y)
            .map(|s| (s.p[2], glam::DVec3::from_array(s.normal)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_of_a_plane_is_exact() {
        // z = 0.5 x over [0, 4] x [0, 4].
        let n = 5;
        let h: Vec<f64> = (0..n * n).map(|k| 0.5 * (k % n) as f64).collect();
        let q = TerrainQuery::new(TerrainMesh::from_heightmap(n, n, 1.0, [0.0, 0.0], &h).unwrap())
            .unwrap();
        let s = q.surface_at(1.3, 2.7).unwrap();
        assert!((s.p[2] - 0.65).abs() < 1e-12);
        let expect = [-0.5 / 1.25f64.sqrt(), 0.0, 1.0 / 1.25f64.sqrt()];
        for k in 0..3 {
            assert!((s.normal[k] - expect[k]).abs() < 1e-12);
        }
        assert!(q.surface_at(5.0, 1.0).is_none());
        assert!((q.height_above([2.0, 2.0, 2.0]).unwrap() - 1.0).abs() < 1e-12);
    }
}
