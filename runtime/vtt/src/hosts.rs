//! A graph split across machines (`[hosts.<name>]`, a node's `host`): which host runs each
//! node, which topics cross between hosts, and the checks that make a split sound.
//!
//! Rules (checked by `vtt check`, so a split graph that checks runs on every host):
//! - every node runs on one declared host: its own `host`, else the host marked
//!   `default = true` (at most one is);
//! - a topic crosses hosts when its writer runs on one host and a reader on another; only
//!   the graph's standard wire types cross (the types a [`vtt_node::tap::Tap`] reads);
//! - request-response (statics) does not cross: a node's statics server runs on its host;
//! - endpoints are Zenoh TCP or TLS locators (`tcp/<address>:<port>`, `tls/...`); a `tls/`
//!   endpoint needs the host's `[hosts.<name>.tls]` files, readable PEM; a `tcp/` one that
//!   listens beyond loopback is a warning, since it carries the graph's topics unencrypted.
//!
//! Without `--host` the whole graph runs on one machine and `[hosts]` is ignored.

use std::collections::{BTreeMap, BTreeSet};

use vtt_node::tap::Tap;

use crate::check::{CheckedGraph, CheckedNode};
use crate::graph::{Graph, GraphError, HostConfig, Step, TlsFiles};

/// Messaging pattern of a statics port.
const REQUEST_RESPONSE: &str = "request-response";
/// Messaging pattern of a topic port.
const TOPIC: &str = "publish-subscribe";

/// One topic whose writer and readers run on different hosts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Crossing {
    /// Service name (`<node>/<port>`).
    pub service: String,
    /// Wire type name (a slice topic's item type).
    pub message: String,
    /// The host of its writer.
    pub from: String,
    /// The other hosts that read it.
    pub to: BTreeSet<String>,
}

/// The host that runs node `n` of a graph with `[hosts]`: its own, else the default one.
pub fn host_of<'a>(hosts: &'a BTreeMap<String, HostConfig>, n: &'a CheckedNode) -> Option<&'a str> {
    n.entry.host.as_deref().or_else(|| {
        (hosts.iter())
            .find(|(_, h)| h.default)
            .map(|(name, _)| name.as_str())
    })
}

/// The node that writes service `svc` (`<node>/<port>`).
fn writer_of<'a>(cg: &'a CheckedGraph, svc: &str) -> Option<&'a CheckedNode> {
    let (id, _) = svc.split_once('/')?;
    cg.nodes.iter().find(|n| n.entry.id == id)
}

/// Every topic that crosses hosts, in graph order (none without `[hosts]`).
pub fn crossings(cg: &CheckedGraph) -> Vec<Crossing> {
    let hosts = &cg.graph.file.hosts;
    let mut out: Vec<Crossing> = Vec::new();
    for reader in &cg.nodes {
        for p in (reader.descriptor.inputs.iter()).filter(|p| p.pattern == TOPIC) {
            let Some(svc) = reader.inputs.get(&p.name) else {
                continue;
            };
            let Some(writer) = writer_of(cg, svc) else {
                continue;
            };
            let (Some(from), Some(to)) = (host_of(hosts, writer), host_of(hosts, reader)) else {
                continue;
            };
            if from == to {
                continue;
            }
            match out.iter_mut().find(|c| c.service == *svc) {
                Some(c) => {
                    c.to.insert(to.to_string());
                }
                None => out.push(Crossing {
                    service: svc.clone(),
                    message: p.message.clone(),
                    from: from.to_string(),
                    to: BTreeSet::from([to.to_string()]),
                }),
            }
        }
    }
    out
}

/// The checks of a split graph, on nodes that were described.
pub(crate) fn check_hosts(graph: &Graph, nodes: &[CheckedNode], errors: &mut Vec<GraphError>) {
    let hosts = &graph.file.hosts;
    check_host_entries(graph, errors);
    for (i, n) in graph.file.node.iter().enumerate() {
        let steps = [
            Step::Key("node".into()),
            Step::Index(i),
            Step::Key("host".into()),
        ];
        match &n.host {
            Some(h) if !hosts.contains_key(h) => {
                let known: Vec<&str> = hosts.keys().map(String::as_str).collect();
                let m = match known.is_empty() {
                    true => format!("no [hosts.{h}]: the graph declares no hosts"),
                    false => format!("no [hosts.{h}] (hosts: {})", known.join(", ")),
                };
                errors.push(graph.error(&steps, m));
            }
            None if !hosts.is_empty() && !hosts.values().any(|h| h.default) => {
                let m = format!(
                    "node `{}` names no host and no [hosts.<name>] has `default = true`",
                    n.id
                );
                errors.push(graph.error(&steps, m));
            }
            _ => {}
        }
    }
    if hosts.is_empty() {
        return;
    }
    for (i, n) in nodes.iter().enumerate() {
        check_node_links(graph, i, n, nodes, errors);
    }
}

/// Each `[hosts.<name>]`: TCP or TLS endpoints, its TLS files, a positive wait, at most one
/// default.
fn check_host_entries(graph: &Graph, errors: &mut Vec<GraphError>) {
    let defaults: Vec<&String> = (graph.file.hosts.iter())
        .filter(|(_, h)| h.default)
        .map(|(name, _)| name)
        .collect();
    for (name, h) in &graph.file.hosts {
        let at = |field: &str| {
            [
                Step::Key("hosts".into()),
                Step::Key(name.clone()),
                Step::Key(field.into()),
            ]
        };
        for (field, list) in [("listen", &h.listen), ("connect", &h.connect)] {
            for e in list {
                let m = match endpoint_of(e) {
                    None => format!(
                        "{e:?} is not a Zenoh endpoint (tcp/<address>:<port> or tls/<address>:<port>)"
                    ),
                    Some(("tls", ..)) if h.tls.is_none() => {
                        format!("{e}: a tls/ endpoint needs [hosts.{name}.tls] (ca, cert, key)")
                    }
                    Some(_) => continue,
                };
                errors.push(graph.error(&at(field), m));
            }
        }
        if let Some(tls) = &h.tls {
            check_tls_files(graph, name, tls, errors);
        }
        if !(h.wait_s.is_finite() && h.wait_s > 0.0) {
            errors.push(graph.error(&at("wait_s"), format!("must be > 0 s, not {}", h.wait_s)));
        }
        if h.default && defaults.len() > 1 {
            let m = format!("more than one default host: {defaults:?}");
            errors.push(graph.error(&at("default"), m));
        }
    }
}

/// Each TLS file of host `name` is readable PEM (relative to the graph file).
fn check_tls_files(graph: &Graph, name: &str, tls: &TlsFiles, errors: &mut Vec<GraphError>) {
    for (field, path) in [("ca", &tls.ca), ("cert", &tls.cert), ("key", &tls.key)] {
        let full = graph.dir().join(path);
        let m = match std::fs::read_to_string(&full) {
            Ok(text) if text.contains("-----BEGIN ") => continue,
            Ok(_) => format!("{} is not a PEM file (no -----BEGIN line)", full.display()),
            Err(e) => format!("cannot read {}: {e}", full.display()),
        };
        let at = ["hosts", name, "tls", field].map(|k| Step::Key(k.into()));
        errors.push(graph.error(&at, m));
    }
}

/// Node `n`'s statics on its own host, and the topics it reads from others of a type that
/// can cross.
fn check_node_links(
    graph: &Graph,
    i: usize,
    n: &CheckedNode,
    nodes: &[CheckedNode],
    errors: &mut Vec<GraphError>,
) {
    let hosts = &graph.file.hosts;
    let here = host_of(hosts, n);
    for p in &n.descriptor.inputs {
        let Some(svc) = n.inputs.get(&p.name) else {
            continue;
        };
        let writer =
            (svc.split_once('/')).and_then(|(id, _)| nodes.iter().find(|w| w.entry.id == id));
        let Some(there) = writer.and_then(|w| host_of(hosts, w)) else {
            continue;
        };
        if Some(there) == here {
            continue;
        }
        let here = here.unwrap_or("?");
        let steps = [
            Step::Key("node".into()),
            Step::Index(i),
            Step::Key("inputs".into()),
            Step::Key(p.name.clone()),
        ];
        if p.pattern == REQUEST_RESPONSE {
            let m = format!(
                "node `{}` on host {here} asks {svc} on host {there}: request-response does not \
                 cross hosts; run a statics node on {here} and connect this input to it",
                n.entry.id
            );
            errors.push(graph.error(&steps, m));
        } else if !Tap::reads(&p.message) {
            let m = format!(
                "{svc} ({}) would cross from host {there} to {here}, and only the standard wire \
                 types cross",
                p.message
            );
            errors.push(graph.error(&steps, m));
        }
    }
}

/// The protocol (`tcp`, `tls`) and socket address of a Zenoh endpoint
/// (`tcp/127.0.0.1:7447`), if it is one of those.
fn endpoint_of(endpoint: &str) -> Option<(&str, &str, u16)> {
    let (proto, addr) = endpoint.split_once('/')?;
    if proto != "tcp" && proto != "tls" {
        return None;
    }
    let addr = addr.split('#').next()?;
    let (host, port) = addr.rsplit_once(':')?;
    Some((
        proto,
        host.trim_start_matches('[').trim_end_matches(']'),
        port.parse().ok()?,
    ))
}

/// True for a loopback address (`127.x`, `::1`, `localhost`).
fn is_loopback(host: &str) -> bool {
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// What `vtt check` says of a split graph: per host its nodes and the topics it sends and
/// receives, then a warning per endpoint that listens beyond loopback.
pub fn describe(cg: &CheckedGraph) -> Vec<String> {
    let hosts = &cg.graph.file.hosts;
    let cross = crossings(cg);
    let mut lines = Vec::new();
    for (name, h) in hosts {
        let nodes: Vec<&str> = (cg.nodes.iter())
            .filter(|n| host_of(hosts, n) == Some(name))
            .map(|n| n.entry.id.as_str())
            .collect();
        let sends: Vec<String> = (cross.iter().filter(|c| c.from == *name))
            .map(|c| format!("{} -> {}", c.service, join(&c.to)))
            .collect();
        let receives: Vec<String> = (cross.iter().filter(|c| c.to.contains(name)))
            .map(|c| format!("{} <- {}", c.service, c.from))
            .collect();
        lines.push(format!(
            "host {name}{}: nodes {}; sends {}; receives {}; listens {}; connects {}{}",
            if h.default { " (default)" } else { "" },
            or_none(&nodes.join(", ")),
            or_none(&sends.join(", ")),
            or_none(&receives.join(", ")),
            or_none(&h.listen.join(", ")),
            or_none(&h.connect.join(", ")),
            if h.tls.is_some() { "; mutual TLS" } else { "" },
        ));
    }
    lines.extend(warnings(cg));
    lines
}

fn join(set: &BTreeSet<String>) -> String {
    set.iter().cloned().collect::<Vec<_>>().join(", ")
}

fn or_none(s: &str) -> &str {
    if s.is_empty() {
        "none"
    } else {
        s
    }
}

/// A warning per plain TCP endpoint that listens beyond loopback.
pub fn warnings(cg: &CheckedGraph) -> Vec<String> {
    let mut out = Vec::new();
    for (name, h) in &cg.graph.file.hosts {
        for e in &h.listen {
            if endpoint_of(e).is_some_and(|(proto, host, _)| proto == "tcp" && !is_loopback(host)) {
                out.push(format!(
                    "warning: hosts.{name}.listen: {e} is beyond loopback and the link is plain \
                     TCP (no TLS): whoever reaches it can read and write the graph's topics; use a tls/ \
                     endpoint and [hosts.{name}.tls]"
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{endpoint_of, is_loopback};

    #[test]
    fn endpoints_are_tcp_or_tls_locators() {
        let tcp = endpoint_of("tcp/127.0.0.1:7447");
        assert_eq!(tcp, Some(("tcp", "127.0.0.1", 7447)));
        assert_eq!(endpoint_of("tls/[::1]:7447"), Some(("tls", "::1", 7447)));
        assert_eq!(endpoint_of("udp/127.0.0.1:7447"), None);
        assert_eq!(endpoint_of("tcp/127.0.0.1"), None);
        assert!(is_loopback("127.0.0.2") && is_loopback("::1") && is_loopback("localhost"));
        assert!(!is_loopback("0.0.0.0") && !is_loopback("192.168.1.2"));
    }
}
