//! The graph's shared sections, `[robot]`, `[constraints]`, `[terrain]` and `[plan]`, as
//! every node receives them in its spec (JSON of these structs), with the paper's defaults and
//! the checks `vtt check` runs on them. They belong to the contract because a plugin in any
//! language reads them; the truss topology is here too because its member order is the order
//! of every per-member array on the wire.

pub mod change;
pub mod robot;
pub mod terrain;
pub mod topology;

pub use change::{ChangeKind, TerrainChange};
pub use robot::{ConstraintsConfig, PlanConfig, RobotConfig};
pub use terrain::{TerrainConfig, GENERATORS, MAX_TRIANGLES, MAX_VERTICES};
pub use topology::Topology;
