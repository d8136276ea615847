use thiserror::Error;

/// Errors of the node SDK.
#[derive(Debug, Error)]
pub enum SdkError {
    /// `VTT_NODE_SPEC` is not set: the binary was started outside a graph.
    #[error("{NODE_SPEC_ENV} is not set: plugins are started by `vtt launch` (or pass --describe)", NODE_SPEC_ENV = crate::NODE_SPEC_ENV)]
    NoSpec,
    /// The spec file could not be read or parsed.
    #[error("node spec {path}: {reason}")]
    BadSpec {
        /// Path of the spec file.
        path: String,
        /// What went wrong.
        reason: String,
    },
    /// A parameter is missing or has the wrong type.
    #[error("param `{name}`: {reason}")]
    Param {
        /// Parameter name.
        name: String,
        /// What went wrong.
        reason: String,
    },
    /// The node has no port of that name in its spec.
    #[error("port `{0}` is not connected in this graph")]
    UnknownPort(String),
    /// An iceoryx2 operation failed.
    #[error("transport: {0}")]
    Transport(String),
    /// A message broke the wire contract (bad version, counts, values).
    #[error("bad message on `{port}`: {reason}")]
    BadMessage {
        /// Port name.
        port: String,
        /// What was wrong with it.
        reason: String,
    },
    /// The launcher (or a signal) asked the node to stop.
    #[error("stop requested")]
    StopRequested,
    /// No data arrived within the deadline.
    #[error("no data on `{port}` within {seconds} s")]
    Timeout {
        /// Port name(s) waited on.
        port: String,
        /// The deadline in seconds.
        seconds: f64,
    },
}

impl SdkError {
    /// Wraps any displayable transport failure.
    pub fn transport(what: &str, e: impl std::fmt::Debug) -> Self {
        Self::Transport(format!("{what}: {e:?}"))
    }
}
