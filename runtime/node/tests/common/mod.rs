//! Two nodes of one private iceoryx2 namespace in this process, without the launcher: a
//! writer with output `port` and a reader with input `port` on the same service.

#![allow(dead_code)]

use vtt_node::{NodeContext, NodeSpec};

/// The writer, the reader, and the namespace (removed on drop, after both nodes).
pub struct Pair {
    pub writer: NodeContext,
    pub reader: NodeContext,
    pub namespace: Namespace,
}

/// A launch's prefix and root, removed with everything in them on drop.
pub struct Namespace {
    pub prefix: String,
    pub root: String,
}

impl Drop for Namespace {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
        for e in std::fs::read_dir("/dev/shm")
            .into_iter()
            .flatten()
            .flatten()
        {
            if e.file_name().to_string_lossy().starts_with(&self.prefix) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn spec(
    ns: &Namespace,
    id: &str,
    inputs: serde_json::Value,
    outputs: serde_json::Value,
) -> NodeSpec {
    serde_json::from_value(serde_json::json!({
        "id": id, "plugin": "sdk-test", "iox_prefix": ns.prefix, "iox_root": ns.root,
        "out_dir": std::env::temp_dir(), "params": {}, "graph": {}, "graph_dir": ".",
        "inputs": inputs, "outputs": outputs, "readers": { "mesh": 1 },
    }))
    .expect("spec")
}

/// A fresh pair; `tag` keeps concurrent tests apart.
pub fn pair(tag: &str, port: &str) -> Pair {
    let nonce = format!("{}_{tag}", std::process::id());
    let ns = Namespace {
        prefix: format!("vttsdk{nonce}_"),
        root: format!("{}/sdk-{nonce}", vtt_node::transport::ROOT_PARENT),
    };
    std::fs::create_dir_all(&ns.root).expect("iceoryx2 root");
    let service = serde_json::json!({ port: format!("test/{port}") });
    let reader = NodeContext::new(spec(&ns, "reader", service.clone(), serde_json::json!({})));
    let writer = NodeContext::new(spec(&ns, "writer", serde_json::json!({}), service));
    Pair {
        writer: writer.expect("writer node"),
        reader: reader.expect("reader node"),
        namespace: ns,
    }
}
