//! The node spec: what the launcher tells one node process (written as JSON, path in
//! [`NODE_SPEC_ENV`]).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A node's parameters: name -> JSON value (declaration defaults filled in).
pub type Params = BTreeMap<String, serde_json::Value>;

/// Environment variable holding the path of the node's spec file.
pub const NODE_SPEC_ENV: &str = "VTT_NODE_SPEC";

/// Everything one node needs to run in a launch.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NodeSpec {
    /// Node id in the graph (`terrain`, `statics`, ...).
    pub id: String,
    /// Plugin name.
    pub plugin: String,
    /// iceoryx2 file prefix of this launch (isolates concurrent launches).
    pub iox_prefix: String,
    /// iceoryx2 root directory of this launch.
    pub iox_root: String,
    /// Output directory of the launch; a node writes its products here.
    pub out_dir: String,
    /// The node's parameters, declaration defaults filled in.
    pub params: Params,
    /// The graph's shared sections (`robot`, `constraints`, `terrain`, `plan`) as JSON.
    pub graph: BTreeMap<String, serde_json::Value>,
    /// Input port name -> service name.
    pub inputs: BTreeMap<String, String>,
    /// Output port name -> service name.
    pub outputs: BTreeMap<String, String>,
    /// Output port name -> number of inputs in the graph reading it.
    #[serde(default)]
    pub readers: BTreeMap<String, usize>,
    /// Directory that relative file paths in the graph are resolved against.
    pub graph_dir: String,
    /// Position of the node in the graph (below [`crate::transport::MAX_GRAPH_NODES`]): the
    /// event id with which the launcher acknowledges the node's final status event.
    #[serde(default)]
    pub index: usize,
}
