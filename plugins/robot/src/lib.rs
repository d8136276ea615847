//! The truss robot model shared by every planner stage and by `vtt verify`.
//!
//! - [`config`]: the graph sections `[robot]`, `[constraints]` (paper Table I) and `[plan]`.
//! - [`topology`]: nodes, members, faces as data (the octahedron is the default, not a special
//!   case).
//! - [`kinematics`]: the node vector x of eq. (1), member lengths, centre of mass, the
//!   centre-of-mass Jacobian M (eq. 2) and the inverse-kinematics Jacobian R (eq. 3).
//! - [`constraints`]: every constraint of Table I as a signed margin (>= 0 when satisfied) with
//!   its gradient in x.
//!
//! Frames and units: world frame, z up, metres, kilograms, newtons, radians.

pub mod config;
pub mod constraints;
pub mod kinematics;
pub mod topology;

pub use config::{ConstraintsConfig, PlanConfig, RobotConfig};
pub use kinematics::Robot;
pub use topology::Topology;
