//! The node trajectory: the one-step rolling motion primitive and its transformation along
//! the support polygon sequence (paper Sec. III-A, III-D, Algorithm 2).
//!
//! - [`primitive`]: generates a primitive on flat ground by differential kinematics (eq. 5)
//!   in four phases.
//! - [`rolls`]: one primitive per class of symmetric rolls (one for the octahedron).
//! - [`flat`]: each class's primitive revised once on flat ground (eq. 10).
//! - [`transform`]: MatchNode, the rigid pre-alignment and the per-node maps of eqs. (8)-(9).
//! - [`back_roll`]: a roll back over an edge rolled forward, from the forward frames.
//! - [`mpt`]: Algorithm 2 with the constraint check of every frame and the Revision of
//!   eq. (10).
//! - [`plan_file`]: `plan.json` and `lengths.csv`, the product a robot consumes.
//! - [`plugin`]: the `mpt-primitive` process.

pub mod back_roll;
pub mod flat;
pub mod mpt;
pub mod plan_file;
pub mod plugin;
pub mod primitive;
pub mod rolls;
pub mod transform;

pub use primitive::{Frame, Primitive, PrimitiveParams};
pub use rolls::Primitives;
pub use vtt_robot::rolls::Roll;
