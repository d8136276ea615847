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
    /// Host a gRPC server that viewers connect to (`rerun --connect`).
    Serve(Server),
}

/// A gRPC server of the recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Server {
    /// Address it listens on.
    pub bind: String,
    /// TCP port.
    pub port: u16,
    /// How much it keeps for late viewers ("2GB", "25%" of the machine's memory).
    pub memory_limit: String,
}

impl Server {
    /// The URL a viewer connects to.
    pub fn url(&self) -> String {
        format!("rerun+http://{}:{}/proxy", self.bind, self.port)
    }
}

/// Why no recording stream could be opened.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// `mode` is not one of the four.
    #[error("unknown viz mode {0:?}: expected save, connect, spawn or serve")]
    UnknownMode(String),
    /// The server memory limit does not parse.
    #[error("memory_limit {0:?}: {1}")]
    MemoryLimit(String, String),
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
        server: Server,
        out_dir: &Path,
    ) -> Result<Self, SinkError> {
        Ok(match mode {
            "save" => Mode::Save(out_dir.join(file)),
            "connect" => Mode::Connect(url.into()),
            "spawn" => Mode::Spawn,
            "serve" => {
                rerun::MemoryLimit::parse(&server.memory_limit)
                    .map_err(|e| SinkError::MemoryLimit(server.memory_limit.clone(), e))?;
                Mode::Serve(server)
            }
            other => return Err(SinkError::UnknownMode(other.into())),
        })
    }

    /// Opens a recording stream for this mode.
    pub fn open(&self, recording_id: &str) -> Result<RecordingStream, SinkError> {
        let builder = RecordingStreamBuilder::new(APPLICATION_ID)
            .recording_id(recording_id)
            .with_blueprint(crate::layout::blueprint());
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
            Mode::Serve(server) => {
                let options = rerun::ServerOptions {
                    memory_limit: rerun::MemoryLimit::parse(&server.memory_limit)
                        .map_err(|e| SinkError::MemoryLimit(server.memory_limit.clone(), e))?,
                    ..Default::default()
                };
                builder
                    .serve_grpc_opts(&server.bind, server.port, options)
                    .map_err(err("serve"))
            }
        }
    }

    /// True for a server reachable from other machines (bound beyond loopback).
    pub fn exposed(&self) -> bool {
        match self {
            Mode::Serve(server) => !server
                .bind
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
            Mode::Serve(server) => format!(
                "serving on {} (keeping up to {})",
                server.url(),
                server.memory_limit
            ),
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
