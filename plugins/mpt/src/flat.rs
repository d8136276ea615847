//! Each class's primitive revised on flat ground before any step is made.
//!
//! The octahedron's primitive holds every Table I bound on flat ground, so its steps on
//! terrain start inside them and need a revision on about one step in four. Other trusses'
//! primitives already break a bound on flat ground (the pentagonal bipyramid's equator roll
//! bends an angle past `theta_max`), and every step of such a class inherits the break: MPT
//! revised it again on each step. Here eq. (10) revises each class's frames once, on a flat
//! plane at z = 0 with the statics of the run; a primitive that already holds is left exactly
//! as it is (the octahedron's plans do not change). Param `flat_revisions` of `mpt-primitive`
//! (revisions allowed per class; 0: none).

use vtt_ground::{TerrainMesh, TerrainQuery};
use vtt_robot::constraints::StaticsOracle;
use vtt_robot::{ConstraintsConfig, Robot};

use crate::mpt::{revised, Checker, MptError, MptParams};
use crate::primitive::Frame;
use crate::rolls::Primitives;

/// Half the side of the flat square the primitives are checked on, metres (a primitive
/// stays within a few member lengths of the origin).
const HALF_SIDE: f64 = 100.0;

/// A flat square at z = 0 around the origin, two triangles.
pub fn flat_ground() -> TerrainQuery {
    let h = HALF_SIDE;
    let vertices = vec![[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]];
    let mesh = TerrainMesh::new(vertices, vec![[0, 1, 2], [0, 2, 3]]);
    TerrainQuery::new(mesh.expect("a square of two triangles is a mesh"))
        .expect("parry3d takes a square of two triangles")
}

/// What revising the classes on flat ground did, one line per class that needed it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FlatRevision {
    /// Per class revised: the roll, the revisions it took, or why it could not be.
    pub notes: Vec<String>,
    /// Statics questions asked.
    pub statics_calls: u64,
}

impl Primitives {
    /// Revises every class's primitive on flat ground (eq. 10 with `statics`) until each
    /// frame holds; a class that cannot be revised keeps its primitive and is named.
    pub fn revise_on_flat(
        &mut self,
        robot: &Robot,
        cons: &ConstraintsConfig,
        statics: &mut dyn StaticsOracle,
        params: &MptParams,
    ) -> Result<FlatRevision, MptError> {
        let ground = flat_ground();
        let mut checker = Checker {
            robot,
            cons,
            terrain: &ground,
            statics,
            statics_calls: 0,
        };
        let mut out = FlatRevision::default();
        for class in &mut self.classes {
            let Ok(prim) = &mut class.primitive else {
                continue;
            };
            match revised(&mut checker, prim.frames.clone(), 0, params) {
                Ok((_, _, 0)) => {}
                Ok((mut frames, _, n)) => {
                    let note = format!("{}: revised {n} times on flat ground", class.roll);
                    out.notes.push(note);
                    pin_feet(&mut frames, &prim.frames);
                    prim.frames = frames;
                }
                Err(MptError::Revision { constraints, .. }) => out.notes.push(format!(
                    "{}: kept as generated, not revisable on flat ground ({constraints})",
                    class.roll
                )),
                Err(e) => return Err(e),
            }
        }
        out.statics_calls = checker.statics_calls;
        Ok(out)
    }
}

/// Puts back what the blends of eq. (8) moved by rounding alone (about 1e-11 m, which the
/// transform onto terrain can raise past `vtt verify`'s 1e-9 m): the first and last frames
/// exactly as `generated` (primitives chain), and every foot where it stood in the frame
/// before (forward from the first frame), then in the frame after (backward from the last),
/// while it stays on the ground.
fn pin_feet(frames: &mut [Frame], generated: &[Frame]) {
    let last = frames.len() - 1;
    frames[0] = generated[0].clone();
    frames[last] = generated[generated.len() - 1].clone();
    for k in 1..last {
        pin_from(frames, k - 1, k);
    }
    for k in (0..last).rev() {
        pin_from(frames, k + 1, k);
    }
}

/// Each node on the ground in both frame `from` and frame `to` takes its place in `from`.
fn pin_from(frames: &mut [Frame], from: usize, to: usize) {
    let (feet, nodes) = (frames[from].ground.clone(), frames[from].nodes.clone());
    let f = &mut frames[to];
    for g in feet.iter().filter(|g| f.ground.contains(g)) {
        f.nodes[*g] = nodes[*g];
    }
}
