//! Where the recording goes: an .rrd file, a running viewer, a spawned viewer or a gRPC server.

use std::path::{Path, PathBuf};

use rerun::{RecordingStream, RecordingStreamBuilder};

/// Application id of every vtt recording.
pub const APPLICATION_ID: &str = "vtt";

/// Where the recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    /// Write an .rrd file.
    Save(PathBuf),
    /// Stream to a running viewer or server at this gRPC URL
    /// (`rerun+http://127.0.0.1:9876/proxy`).
    Connect(String),
    /// Start the `rerun` viewer found on PATH and stream to it.
    Spawn,
    /// Host a gRPC server that viewers connect to (`rerun --connect`): address, port.
    Serve(String, u16),
}

/// Why no recording stream could be opened.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// `mode` is not one of the four.
    #[error("unknown viz mode {0:?}: expected save, connect, spawn or serve")]
    UnknownMode(String),
    /// Rerun refused.
    #[error("rerun ({what}): {source}")]
    Rerun {
        /// Which mode.
        what: String,
        /// Rerun's error.
        source: rerun::RecordingStreamError,
    },
    /// The viewer executable is missing.
    #[error("spawn: no `rerun` viewer on PATH; install it with `pip install rerun-sdk=={}` or use mode = \"save\"", crate::RERUN_VERSION)]
    NoViewer,
}

impl Mode {
    /// The mode named `mode`, completed from the other params; a relative `file` is taken
    /// inside `out_dir`.
    pub fn from_params(
        mode: &str,
        file: &str,
        url: &str,
        (bind, port): (&str, u16),
        out_dir: &Path,
    ) -> Result<Self, SinkError> {
        Ok(match mode {
            "save" => Mode::Save(out_dir.join(file)),
            "connect" => Mode::Connect(url.into()),
            "spawn" => Mode::Spawn,
            "serve" => Mode::Serve(bind.into(), port),
            other => return Err(SinkError::UnknownMode(other.into())),
        })
    }

    /// Opens a recording stream for this mode.
    pub fn open(&self, recording_id: &str) -> Result<RecordingStream, SinkError> {
        let builder = RecordingStreamBuilder::new(APPLICATION_ID).recording_id(recording_id);
        let err = |what: &str| {
            let what = what.to_string();
            move |source| SinkError::Rerun { what, source }
        };
        match self {
            Mode::Save(path) => builder.save(path).map_err(err("save")),
            Mode::Connect(url) => builder
                .connect_grpc_opts(url.clone())
                .map_err(err("connect")),
            Mode::Spawn => {
                if !on_path("rerun") {
                    return Err(SinkError::NoViewer);
                }
                builder.spawn().map_err(err("spawn"))
            }
            Mode::Serve(bind, port) => builder
                .serve_grpc_opts(bind, *port, rerun::ServerOptions::default())
                .map_err(err("serve")),
        }
    }

    /// True for a server reachable from other machines (bound beyond loopback).
    pub fn exposed(&self) -> bool {
        match self {
            Mode::Serve(bind, _) => !bind
                .parse::<std::net::IpAddr>()
                .is_ok_and(|a| a.is_loopback()),
            _ => false,
        }
    }

    /// A one-line description for logs.
    pub fn describe(&self) -> String {
        match self {
            Mode::Save(p) => format!("saving to {}", p.display()),
            Mode::Connect(u) => format!("streaming to {u}"),
            Mode::Spawn => "streaming to a spawned viewer".into(),
            Mode::Serve(bind, p) => format!("serving on rerun+http://{bind}:{p}/proxy"),
        }
    }
}

/// True when an executable called `name` is on PATH.
fn on_path(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|d| {
            let p = d.join(name);
            std::fs::metadata(&p).is_ok_and(|m| m.is_file())
        })
    })
}
