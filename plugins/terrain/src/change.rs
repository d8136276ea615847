//! `[[terrain.change]]` applied to the mesh: the vertices under a change's footprint move,
//! the mesh is checked again (a triangle that would turn over is flipped, as on loading) and
//! characterization runs again on the triangles the change can reach.

use vtt_schemas::config::{ChangeKind, TerrainChange};

use crate::classify::{characterize_where, SlopeRule};
use crate::{TerrainError, TerrainMesh};

/// What a change did: vertices moved and triangles classified again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Applied {
    /// Vertices under the footprint, moved.
    pub moved: usize,
    /// Triangles whose class was decided again.
    pub reclassified: usize,
}

/// The new heights of the vertices of `mesh` under `c`'s footprint (indices, heights).
fn moved_heights(mesh: &TerrainMesh, c: &TerrainChange) -> Vec<(usize, f64)> {
    let under: Vec<usize> = (0..mesh.vertices.len())
        .filter(|&i| c.covers(mesh.vertices[i][0], mesh.vertices[i][1]))
        .collect();
    let z = |i: &usize| mesh.vertices[*i][2];
    let top = under.iter().map(z).fold(f64::MIN, f64::max);
    let bottom = under.iter().map(z).fold(f64::MAX, f64::min);
    let height = |i: &usize| match c.kind {
        ChangeKind::Box => top + c.height,
        ChangeKind::Pit => bottom - c.height,
        ChangeKind::Raise => z(i) + c.height,
    };
    under.iter().map(|i| (*i, height(i))).collect()
}

/// Applies `c` to `mesh`; with `rule`, the triangles within the rule's reach of the footprint
/// are characterized again (the rest keep their class).
pub fn apply(
    mesh: &mut TerrainMesh,
    c: &TerrainChange,
    rule: Option<&SlopeRule>,
) -> Result<Applied, TerrainError> {
    let moved = moved_heights(mesh, c);
    let mut vertices = mesh.vertices.clone();
    for &(i, z) in &moved {
        vertices[i][2] = z;
    }
    let classes = std::mem::take(&mut mesh.classes);
    *mesh = TerrainMesh::new(vertices, std::mem::take(&mut mesh.triangles))?;
    mesh.classes = classes;
    let reclassified = match rule {
        None => 0,
        Some(rule) => {
            // A triangle's class depends on usable ground within the rule's radius.
            let reach = rule.keep_radius_fraction * rule.h + 1e-9;
            let near = TerrainChange {
                size: [c.size[0] + 2.0 * reach, c.size[1] + 2.0 * reach],
                ..c.clone()
            };
            characterize_where(mesh, rule, &|p: [f64; 3]| near.covers(p[0], p[1]))
        }
    };
    Ok(Applied {
        moved: moved.len(),
        reclassified,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classify::characterize;
    use vtt_schemas::TriangleClass;

    fn flat() -> TerrainMesh {
        let xs: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25).collect();
        let heights = vec![0.0; xs.len() * xs.len()];
        TerrainMesh::from_grid(&xs, &xs, &heights).unwrap()
    }

    fn change(kind: ChangeKind, height: f64) -> TerrainChange {
        TerrainChange {
            at_s: 0.0,
            kind,
            center: [5.0, 5.0],
            size: [1.0, 2.0],
            height,
        }
    }

    fn rule() -> SlopeRule {
        SlopeRule {
            mu: 0.5,
            h: 3f64.sqrt(),
            keep_band_fraction: 0.25,
            keep_radius_fraction: 1.0,
        }
    }

    #[test]
    fn a_box_raises_its_footprint_flat_and_nothing_else() {
        let mut m = flat();
        let a = apply(&mut m, &change(ChangeKind::Box, 0.6), None).unwrap();
        // 1 m x 2 m at 0.25 m spacing, edges included: 5 x 9 vertices.
        assert_eq!(a.moved, 45);
        for v in &m.vertices {
            let inside = (v[0] - 5.0).abs() <= 0.5 && (v[1] - 5.0).abs() <= 1.0;
            assert_eq!(v[2], if inside { 0.6 } else { 0.0 }, "{v:?}");
        }
    }

    #[test]
    fn a_pit_sinks_below_the_lowest_ground_and_a_raise_keeps_the_shape() {
        let mut m = flat();
        m.vertices.iter_mut().for_each(|v| v[2] = 0.1 * v[0]);
        let mut pit = m.clone();
        apply(&mut pit, &change(ChangeKind::Pit, 2.0), None).unwrap();
        let lowest = 0.1 * 4.5 - 2.0;
        assert!(pit.vertices.iter().any(|v| (v[2] - lowest).abs() < 1e-12));
        let mut raised = m.clone();
        apply(&mut raised, &change(ChangeKind::Raise, -0.3), None).unwrap();
        for (a, b) in raised.vertices.iter().zip(&m.vertices) {
            let inside = (b[0] - 5.0).abs() <= 0.5 && (b[1] - 5.0).abs() <= 1.0;
            let dz = if inside { -0.3 } else { 0.0 };
            assert!((a[2] - (b[2] + dz)).abs() < 1e-12);
        }
    }

    #[test]
    fn characterizing_the_reach_of_a_change_equals_characterizing_everything() {
        let rule = rule();
        let mut local = flat();
        characterize(&mut local, &rule);
        let c = change(ChangeKind::Box, 0.6);
        let a = apply(&mut local, &c, Some(&rule)).unwrap();
        let mut whole = local.clone();
        characterize(&mut whole, &rule);
        assert_eq!(local.classes, whole.classes);
        assert!(a.reclassified > 0 && a.reclassified < local.triangles.len());
        // The box's walls are steep and taller than the band: excluded.
        assert!(local.classes.contains(&TriangleClass::ExcludedSteep));
    }
}
