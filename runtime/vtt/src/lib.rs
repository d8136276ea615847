//! The `vtt` command's library: graph files, plugin discovery, static checks and the launcher.
//!
//! The `vtt` binary only parses arguments and calls into here (see `main.rs`).

mod background;
mod bridge;
pub mod check;
pub mod cleanup;
pub mod graph;
pub mod hosts;
pub mod inspect;
pub mod launch;
pub mod python;
pub mod record;
pub mod registry;
pub mod replay;
mod supervise;
pub mod viewer;
