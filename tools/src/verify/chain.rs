//! The trajectory tied to the sequence: frame 0 stands in S_0's pose, every polygon's feet
//! are stood on in order, consecutive polygons share an edge, the last frame stands on the
//! last polygon.

use vtt_mpt::plan_file::{PlanFrame, PlanPolygon};

/// Two positions are the same point within this, metres (the plan is written in full
/// precision; MPT places ground nodes on the feet exactly).
const SAME_M: f64 = 1e-6;

fn same(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= SAME_M)
}

/// The frame stands on the polygon: its ground nodes are the polygon's, each on its foot.
pub fn stands_on(f: &PlanFrame, p: &PlanPolygon) -> bool {
    let mut g = f.ground_nodes.clone();
    let mut q = p.ground_nodes.clone();
    g.sort_unstable();
    q.sort_unstable();
    g == q
        && p.ground_nodes
            .iter()
            .zip(&p.feet)
            .all(|(&n, &foot)| f.nodes.get(n).is_some_and(|&x| same(x, foot)))
}

/// The two polygons share an edge: two nodes on the same two feet.
pub fn share_edge(a: &PlanPolygon, b: &PlanPolygon) -> bool {
    let common = a
        .ground_nodes
        .iter()
        .zip(&a.feet)
        .filter(|(n, foot)| {
            b.ground_nodes
                .iter()
                .zip(&b.feet)
                .any(|(m, other)| m == *n && same(**foot, *other))
        })
        .count();
    common == 2
}

/// Findings (kind, detail) of the chain from `seq` to `frames`.
pub fn check(seq: &[PlanPolygon], frames: &[PlanFrame]) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
        return out;
    };
    if let Some(s0) = seq.first() {
        let posed = s0.pose.len() == first.nodes.len()
            && s0.pose.iter().zip(&first.nodes).all(|(a, b)| same(*a, *b));
        if !posed {
            out.push((
                "first_frame_not_first_pose",
                "frame 0 is not S_0's pose".into(),
            ));
        }
    }
    for (i, w) in seq.windows(2).enumerate() {
        if !share_edge(&w[0], &w[1]) {
            out.push(("polygons_share_no_edge", format!("S_{i} and S_{}", i + 1)));
        }
    }
    // Each polygon stood on, in order: the frames are scanned once.
    let mut k = 0;
    for (i, p) in seq.iter().enumerate() {
        match frames[k..].iter().position(|f| stands_on(f, p)) {
            Some(j) => k += j,
            None => {
                out.push(("polygon_not_stood_on", format!("S_{i} after frame {k}")));
            }
        }
    }
    if let Some(sn) = seq.last() {
        if !stands_on(last, sn) {
            out.push((
                "last_frame_not_on_last_polygon",
                format!(
                    "frame {} does not stand on S_{}",
                    frames.len() - 1,
                    seq.len() - 1
                ),
            ));
        }
    }
    out
}
