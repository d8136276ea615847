//! The truss robot model shared by every planner stage and by `vtt verify`.
//!
//! - The graph sections `[robot]`, `[constraints]` (paper Table I) and `[plan]`, and the
//!   topology (nodes, members, faces as data; the octahedron is the default, not a special
//!   case) are part of the contract, `vtt_schemas::config`, and re-exported here.
//! - [`kinematics`]: the node vector x of eq. (1), member lengths, centre of mass, the
//!   centre-of-mass Jacobian M (eq. 2) and the inverse-kinematics Jacobian R (eq. 3).
//! - [`constraints`]: every constraint of Table I as a signed margin (>= 0 when satisfied) with
//!   its gradient in x.
//! - [`shape`]: the nominal shape of any triangulated truss, and that shape standing on a face.
//! - [`polygon`]: the support polygon (three feet and the nodes on them) and FindPose, its
//!   nominal pose.
//! - [`rolls`]: the rolls of a truss, their classes by symmetry, and whether it can roll at
//!   all within Table I.
//! - [`wire`]: poses and force answers on the wire, and the statics service as an oracle.
//!
//! Frames and units: world frame, z up, metres, kilograms, newtons, radians.

pub mod constraints;
pub mod kinematics;
pub mod polygon;
pub mod rolls;
pub mod shape;
pub mod wire;

pub use kinematics::Robot;
pub use vtt_schemas::config::Topology;
pub use vtt_schemas::config::{topology, ConstraintsConfig, PlanConfig, RobotConfig};
