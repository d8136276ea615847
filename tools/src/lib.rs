//! The verbs of `vtt` that need the planning algorithms, kept out of the runtime so that the
//! `vtt` command and the SDK link no plugin: `vtt` runs `vtt-bench` and `vtt-verify` (built
//! from `src/bin/`) for `vtt bench` and `vtt verify`.
//!
//! - [`bench`]: the paper's Table II on the real process graph, with the same work in-process.
//! - [`verify`]: the independent judge of a written plan.
//! - [`envs`]: the benchmark's environments and start-goal pairs.

pub mod bench;
pub mod envs;
pub mod verify;
