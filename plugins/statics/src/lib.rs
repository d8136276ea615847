//! Statics of the truss (paper Sec. II-B, eq. 4) and the statics plugins.
//!
//! - [`solve`]: the cone program of eq. (4), built from the robot model and solved with
//!   Clarabel, with the friction cone exact ([`FrictionModel::Cone`], `statics-socp`) or
//!   replaced by an inscribed pyramid ([`FrictionModel::Pyramid`], `statics-pyramid`).
//! - [`closed_form`]: the same program without its cones, solved exactly; its answer is
//!   used whenever it lies inside every friction cone (then it is the cone program's optimum).
//! - [`wire`]: conversion between [`solve::StaticsResult`] and the wire messages.
//! - [`plugin`]: the server process shared by both plugins (single and batched questions).
//! - [`pool`]: the worker threads that solve a batch's poses in parallel.

pub mod closed_form;
pub mod plugin;
pub mod pool;
pub mod solve;
pub mod wire;

pub use solve::{
    Formulation, FrictionModel, StaticsError, StaticsProblem, StaticsResult, StaticsSolver,
};
