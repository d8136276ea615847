//! Where the recording goes: an .rrd file, a running viewer, a spawned viewer, a gRPC server,
//! or a gRPC server with Rerun's web viewer beside it for a browser.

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
    /// Host a gRPC server and, on `web_port` of the same address, Rerun's web viewer pointed
    /// at it ([`crate::web::WebViewer`]).
    Web {
        /// The gRPC server.
        server: Server,
        /// TCP port of the web viewer's HTTP server.
        web_port: u16,
    },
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
        format!("rerun+http://{}:{}/proxy", self.host(), self.port)
    }

    /// The bind address as a URL host (an IPv6 address in brackets).
    pub fn host(&self) -> String {
        if self.bind.contains(':') {
            format!("[{}]", self.bind)
        } else {
            self.bind.clone()
        }
    }

    fn options(&self) -> Result<rerun::ServerOptions, SinkError> {
        Ok(rerun::ServerOptions {
            memory_limit: rerun::MemoryLimit::parse(&self.memory_limit)
                .map_err(|e| SinkError::MemoryLimit(self.memory_limit.clone(), e))?,
            ..Default::default()
        })
    }
}

/// Why no recording stream could be opened.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// `mode` is not one of the five.
    #[error("unknown viz mode {0:?}: expected save, connect, spawn, serve or web")]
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
    /// The web viewer did not start.
    #[error("web: {0}")]
    Web(String),
}

impl Mode {
    /// The mode named `mode`, completed from the other params; a relative `file` is taken
    /// inside `out_dir`.
    pub fn from_params(
        mode: &str,
        file: &str,
        url: &str,
        server: Server,
        web_port: u16,
        out_dir: &Path,
    ) -> Result<Self, SinkError> {
        if matches!(mode, "serve" | "web") {
            server.options()?;
        }
        Ok(match mode {
            "save" => Mode::Save(out_dir.join(file)),
            "connect" => Mode::Connect(url.into()),
            "spawn" => Mode::Spawn,
            "serve" => Mode::Serve(server),
            "web" => Mode::Web { server, web_port },
            other => return Err(SinkError::UnknownMode(other.into())),
        })
    }

    /// The gRPC server this mode hosts, if it hosts one.
    pub fn server(&self) -> Option<&Server> {
        match self {
            Mode::Serve(server) | Mode::Web { server, .. } => Some(server),
            _ => None,
        }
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
            Mode::Serve(server) | Mode::Web { server, .. } => builder
                .serve_grpc_opts(&server.bind, server.port, server.options()?)
                .map_err(err("serve")),
        }
    }

    /// True for a server reachable from other machines (bound beyond loopback).
    pub fn exposed(&self) -> bool {
        self.server().is_some_and(|server| {
            !server
                .bind
                .parse::<std::net::IpAddr>()
                .is_ok_and(|a| a.is_loopback())
        })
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
            Mode::Web { server, web_port } => format!(
                "serving on {} (keeping up to {}), web viewer on port {web_port}",
                server.url(),
                server.memory_limit
            ),
        }
    }
}

/// True when an executable called `name` is on PATH.
pub(crate) fn on_path(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|d| {
            let p = d.join(name);
            std::fs::metadata(&p).is_ok_and(|m| m.is_file())
        })
    })
}
