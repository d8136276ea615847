//! The truss robot model shared by every planner stage and by `vtt verify`.
//!
//! [`config`] holds the graph sections that configure it: `[robot]`, `[constraints]` (paper
//! Table I) and `[plan]`.

pub mod config;

pub use config::{ConstraintsConfig, PlanConfig, RobotConfig};
