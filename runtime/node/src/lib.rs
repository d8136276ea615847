//! The vtt node SDK: everything a plugin process needs to take part in a graph.
//!
//! A plugin binary is a thin `main` that calls [`run`] with its [`PluginDescriptor`] and a body.
//! [`run`] answers `--describe` (the launcher and `vtt plugins` read the descriptor as JSON),
//! reads the [`NodeSpec`] the launcher wrote (path in the `VTT_NODE_SPEC` environment
//! variable), connects to the launch's private iceoryx2 namespace and hands the body a
//! [`NodeContext`] with typed ports, parameters, logging and stop handling. A failing body is
//! reported to the launcher before the process exits non-zero.

mod context;
mod descriptor;
mod error;
mod events;
pub mod files;
pub mod mesh;
#[doc(hidden)]
pub mod params;
mod ports;
mod rpc;
mod spec;
pub mod statics;
pub mod tap;
pub mod topics;
pub mod transport;

pub use context::{param_from, NodeContext, Wake};
pub use descriptor::{Lifetime, ParamDecl, ParamType, PluginDescriptor, PortDecl};
pub use error::SdkError;
pub use events::{Event, Flow};
pub use params::ParamValue;
pub use ports::{Input, Output, Qos, Refresh, SliceInput, SliceOutput, SliceSample, Wakeable};
pub use rpc::{serve_all, Answering, Client, Handled, Server};
pub use spec::{NodeSpec, Params, NODE_SPEC_ENV};
pub use vtt_schemas as schemas;

use std::process::ExitCode;

/// The ELF section in which every plugin built on this SDK carries [`PLUGIN_MARK`]. `vtt`
/// reads it, without running the program, to tell plugins from other executables in its
/// plugin directory (so `vtt plugins` never runs a program that is not a plugin).
pub const PLUGIN_SECTION: &str = ".vtt_plugin";

/// The content of [`PLUGIN_SECTION`]: the node protocol's name and version.
pub const PLUGIN_MARK: [u8; 16] = *b"vtt-node-proto/1";

#[used]
#[unsafe(link_section = ".vtt_plugin")]
static MARK: [u8; 16] = PLUGIN_MARK;

/// Runs a plugin: `--describe` prints the descriptor as JSON; otherwise the node is built from
/// its spec and `body` runs. Errors are logged, reported as a `Failed` event and turn into exit
/// code 1; a stop request from the launcher is a clean exit (0).
///
/// The lifecycle is the SDK's, from the descriptor: a service is reported ready when it
/// starts serving; a task whose body returns is reported done, and if it opened outputs it
/// stays up with them (their samples readable by late or slow readers) until the launcher
/// stops the graph. The body only does the work.
pub fn run<F>(descriptor: PluginDescriptor, body: F) -> ExitCode
where
    F: FnOnce(&mut NodeContext) -> Result<(), Box<dyn std::error::Error>>,
{
    // Keeps the mark linked into every plugin, whatever the linker's section garbage collection.
    std::hint::black_box(&MARK);
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--describe") {
        match serde_json::to_string_pretty(&descriptor) {
            Ok(s) => {
                println!("{s}");
                return ExitCode::SUCCESS;
            }
            Err(e) => {
                eprintln!("{}: cannot serialise descriptor: {e}", descriptor.name);
                return ExitCode::FAILURE;
            }
        }
    }
    let mut ctx = match NodeContext::from_env(&descriptor) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("[ERROR] {}: {e}", descriptor.name);
            return ExitCode::FAILURE;
        }
    };
    let result = body(&mut ctx).and_then(|()| match descriptor.lifetime {
        Lifetime::Task => ctx.hold_outputs().map_err(Into::into),
        Lifetime::Service => Ok(()),
    });
    match result {
        Ok(()) => {
            ctx.finish(None);
            ExitCode::SUCCESS
        }
        Err(e) => match e.downcast_ref::<SdkError>() {
            Some(SdkError::StopRequested) => {
                ctx.finish(None);
                ExitCode::SUCCESS
            }
            _ => {
                ctx.finish(Some(&e.to_string()));
                ExitCode::FAILURE
            }
        },
    }
}
