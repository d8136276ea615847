//! The executor: the process that makes the robot move along the trajectory MPT publishes.
//!
//! - [`timeline`] files trajectory frames by step as they arrive: a newer sequence version
//!   replaces the steps from its first one on.
//! - [`player`] plays them in time: it starts a step only when it holds the whole step,
//!   checked against the newest terrain version, and it takes a new version only at a step
//!   boundary (the robot standing on a support polygon); a step a new terrain version
//!   breaks while it rolls is rolled back.
//! - [`ground`] judges a frame on a terrain version (what the ground decides of it).
//! - [`record`] writes `executed.csv` and `executed.json`.
//! - [`plugin`] is the `executor-sim` process: a simulated robot that is where it is
//!   commanded. A real robot's driver is another plugin with the same ports
//!   (`docs/node-protocol.md`, "The executor").
//!
//! Metres, seconds; world frame, z up.

pub mod ground;
pub mod player;
pub mod plugin;
pub mod record;
pub mod timeline;
