//! The `vtt` command's library: graph files, plugin discovery, static checks and the launcher.
//!
//! The `vtt` binary only parses arguments and calls into here (see `main.rs`).

pub mod check;
pub mod cleanup;
pub mod graph;
pub mod launch;
pub mod registry;
mod supervise;
pub mod viewer;
