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

/// A launch's iceoryx2 prefix and root.
#[derive(Clone)]
pub struct Names {
    pub prefix: String,
    pub root: String,
}

/// A launch's namespace, removed with everything in it on drop.
pub struct Namespace(pub Names);

impl Drop for Namespace {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0.root);
        for e in std::fs::read_dir("/dev/shm")
            .into_iter()
            .flatten()
            .flatten()
        {
            if e.file_name().to_string_lossy().starts_with(&self.0.prefix) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn spec(ns: &Names, id: &str, inputs: serde_json::Value, outputs: serde_json::Value) -> NodeSpec {
    serde_json::from_value(serde_json::json!({
        "id": id, "plugin": "sdk-test", "iox_prefix": ns.prefix, "iox_root": ns.root,
        "out_dir": std::env::temp_dir(), "params": {}, "graph": {}, "graph_dir": ".",
        "inputs": inputs, "outputs": outputs, "readers": { "mesh": 1 },
    }))
    .expect("spec")
}

/// A fresh namespace; `tag` keeps concurrent tests apart.
pub fn namespace(tag: &str) -> Namespace {
    let nonce = format!("{}_{tag}", std::process::id());
    let names = Names {
        prefix: format!("vttsdk{nonce}_"),
        root: format!("{}/sdk-{nonce}", vtt_node::transport::ROOT_PARENT),
    };
    std::fs::create_dir_all(&names.root).expect("iceoryx2 root");
    Namespace(names)
}

/// A node `id` of `ns` whose port `port` is an input (`input`) or an output, on service
/// `test/<port>`.
pub fn node(ns: &Names, id: &str, port: &str, input: bool) -> NodeContext {
    node_with(ns, id, &[port], input)
}

/// [`node`] with several ports, all inputs or all outputs.
pub fn node_with(ns: &Names, id: &str, ports: &[&str], input: bool) -> NodeContext {
    let service: serde_json::Map<String, serde_json::Value> = ports
        .iter()
        .map(|p| (p.to_string(), format!("test/{p}").into()))
        .collect();
    let service = serde_json::Value::Object(service);
    let none = serde_json::json!({});
    let (inputs, outputs) = if input {
        (service, none)
    } else {
        (none, service)
    };
    NodeContext::new(spec(ns, id, inputs, outputs)).expect("node")
}

/// A fresh pair; `tag` keeps concurrent tests apart.
pub fn pair(tag: &str, port: &str) -> Pair {
    let ns = namespace(tag);
    let reader = node(&ns.0, "reader", port, true);
    let writer = node(&ns.0, "writer", port, false);
    Pair {
        writer,
        reader,
        namespace: ns,
    }
}

/// Sends the launcher's stop event to every node of `ns`, as `vtt` does at the end of a launch.
pub fn request_stop(ns: &Names) {
    let launcher = vtt_node::transport::create_node(&ns.prefix, &ns.root, "launcher").unwrap();
    let stop = vtt_node::transport::open_event(&launcher, vtt_node::transport::CONTROL_SERVICE)
        .unwrap()
        .notifier_builder()
        .create()
        .unwrap();
    let id = iceoryx2::prelude::EventId::new(vtt_node::transport::STOP_EVENT);
    stop.notify_with_custom_event_id(id).unwrap();
}
