//! Node status and log events, sent by every node to the launcher on the graph's `status`
//! service.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// Bytes of UTF-8 text carried by one [`NodeEvent`].
pub const EVENT_TEXT_CAPACITY: usize = 1016;
/// Bytes of the node id carried by one [`NodeEvent`].
pub const EVENT_NODE_ID_CAPACITY: usize = 32;

/// What a [`NodeEvent`] reports.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeEventKind {
    /// A log line (`text`).
    Log = 0,
    /// The node has published what later nodes need and serves until stopped.
    Ready = 1,
    /// The node finished its work; `msgs_in`/`msgs_out` are final.
    Done = 2,
    /// The node failed; `text` says why. It exits non-zero next.
    Failed = 3,
    /// The node finished its work (as [`Self::Done`]) and stays up to serve people, not
    /// nodes (a viewer's server): the graph is complete, and the launcher keeps it up until
    /// the node exits or the launcher is interrupted, which then ends the launch normally.
    Linger = 4,
}

impl NodeEventKind {
    /// Decodes the wire value; `None` for an unknown code.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Log),
            1 => Some(Self::Ready),
            2 => Some(Self::Done),
            3 => Some(Self::Failed),
            4 => Some(Self::Linger),
            _ => None,
        }
    }
}

/// Severity of a [`NodeEvent`].
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LogLevel {
    /// Detail for debugging.
    Debug = 0,
    /// Normal progress.
    Info = 1,
    /// Something unexpected that the node survived.
    Warn = 2,
    /// A failure.
    Error = 3,
}

impl LogLevel {
    /// Decodes the wire value; unknown codes read as `Error`.
    pub fn from_u32(v: u32) -> Self {
        match v {
            0 => Self::Debug,
            1 => Self::Info,
            2 => Self::Warn,
            _ => Self::Error,
        }
    }

    /// Upper-case name used in logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Debug => "DEBUG",
            Self::Info => "INFO",
            Self::Warn => "WARN",
            Self::Error => "ERROR",
        }
    }
}

/// A status or log event of one node.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("vtt::NodeEvent")]
pub struct NodeEvent {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// [`NodeEventKind`] code.
    pub kind: u32,
    /// [`LogLevel`] code.
    pub level: u32,
    /// Bytes used in `node_id`.
    pub node_id_len: u32,
    /// Id of the sending node in the graph (UTF-8).
    pub node_id: [u8; EVENT_NODE_ID_CAPACITY],
    /// Messages this node has received so far.
    pub msgs_in: u64,
    /// Messages this node has sent so far.
    pub msgs_out: u64,
    /// Bytes used in `text`.
    pub text_len: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Event text (UTF-8).
    pub text: [u8; EVENT_TEXT_CAPACITY],
}

impl NodeEvent {
    /// An event of `kind` with `text`, truncated to [`EVENT_TEXT_CAPACITY`] bytes on a
    /// character boundary. The node id and counters are filled by the sender.
    pub fn new(kind: NodeEventKind, level: LogLevel, text: &str) -> Self {
        let mut e = Self {
            schema_version: crate::SCHEMA_VERSION,
            kind: kind as u32,
            level: level as u32,
            node_id_len: 0,
            node_id: [0; EVENT_NODE_ID_CAPACITY],
            msgs_in: 0,
            msgs_out: 0,
            text_len: 0,
            reserved: 0,
            text: [0; EVENT_TEXT_CAPACITY],
        };
        e.text_len = copy_truncated(text, &mut e.text) as u32;
        e
    }

    /// Sets the node id (truncated on a character boundary).
    pub fn with_node_id(mut self, id: &str) -> Self {
        self.node_id_len = copy_truncated(id, &mut self.node_id) as u32;
        self
    }

    /// The event text; invalid UTF-8 from a foreign sender is replaced, never trusted.
    pub fn text(&self) -> String {
        let n = (self.text_len as usize).min(EVENT_TEXT_CAPACITY);
        String::from_utf8_lossy(&self.text[..n]).into_owned()
    }

    /// The sender's node id.
    pub fn node_id(&self) -> String {
        let n = (self.node_id_len as usize).min(EVENT_NODE_ID_CAPACITY);
        String::from_utf8_lossy(&self.node_id[..n]).into_owned()
    }
}

pub(crate) fn copy_truncated(s: &str, dst: &mut [u8]) -> usize {
    let mut n = s.len().min(dst.len());
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    dst[..n].copy_from_slice(&s.as_bytes()[..n]);
    n
}
