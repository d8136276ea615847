//! `vtt check`: proves before launch that a graph can run. Every launch path runs it first.
//!
//! Static checks of the file (sections, ids, wiring, parameters) and checks against the
//! machine (each plugin executable exists and describes itself). All errors are collected,
//! each naming the file, line, column and field.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use vtt_node::{Lifetime, PluginDescriptor};

use crate::graph::{Graph, GraphError, NodeEntry, Step};
use crate::registry;

/// The params of node `i` for its plugin `d`: known and well-typed, defaults filled in.
/// A table-valued entry is a section for one plugin (`planner-astar = { ... }`): the node's
/// own plugin's section is applied over the shared entries; another plugin's is kept for a
/// swap (`--set node.ID.plugin=...`) and only checked to name a plugin that exists.
fn node_params(
    graph: &Graph,
    i: usize,
    n: &NodeEntry,
    d: &PluginDescriptor,
    errors: &mut Vec<GraphError>,
) -> BTreeMap<String, serde_json::Value> {
    let mut entries: Vec<(Vec<Step>, &String, &toml::Value)> = Vec::new();
    for (k, v) in &n.params {
        match v.as_table() {
            Some(section) if *k == d.name => entries.extend(
                section
                    .iter()
                    .map(|(sk, sv)| (node_steps(i, &["params", k, sk]), sk, sv)),
            ),
            Some(_) => {
                if registry::resolve(k, None, &graph.dir()).is_err() {
                    errors.push(graph.error(
                        &node_steps(i, &["params", k]),
                        format!("params section `{k}` names no plugin (a section holds the params of the plugin it is named for)"),
                    ));
                }
            }
            None => entries.push((node_steps(i, &["params", k]), k, v)),
        }
    }
    let mut params = BTreeMap::new();
    for (steps, k, v) in entries {
        match d.params.iter().find(|p| &p.name == k) {
            None => errors.push(graph.error(&steps, no_such_param(d, k))),
            Some(decl) => {
                let mut j = toml_to_json(v);
                // An integer literal is a fine float.
                if decl.ty == vtt_node::ParamType::Float {
                    if let Some(x) = v.as_integer() {
                        j = (x as f64).into();
                    }
                }
                match decl.check(&j) {
                    Ok(()) => {
                        params.insert(k.clone(), j);
                    }
                    Err(m) => errors.push(graph.error(&steps, m)),
                }
            }
        }
    }
    for p in &d.params {
        params
            .entry(p.name.clone())
            .or_insert_with(|| p.default.clone());
    }
    params
}

fn no_such_param(d: &PluginDescriptor, k: &str) -> String {
    let names: Vec<&str> = d.params.iter().map(|p| p.name.as_str()).collect();
    let has = if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    };
    format!(
        "plugin {} has no param `{k}` (it has: {has}; a param of another plugin goes in a section named for that plugin: `params.PLUGIN = {{ {k} = ... }}`)",
        d.name
    )
}

/// One node, ready to start.
#[derive(Debug, Clone)]
pub struct CheckedNode {
    /// The graph entry.
    pub entry: NodeEntry,
    /// The executable.
    pub exe: PathBuf,
    /// What the plugin declared.
    pub descriptor: PluginDescriptor,
    /// Parameters with declared defaults filled in.
    pub params: BTreeMap<String, serde_json::Value>,
    /// Input port -> service name.
    pub inputs: BTreeMap<String, String>,
    /// Output port -> service name.
    pub outputs: BTreeMap<String, String>,
}

impl CheckedNode {
    /// True for nodes that run until stopped.
    pub fn is_service(&self) -> bool {
        self.descriptor.lifetime == Lifetime::Service
    }
}

/// A graph that passed every check.
#[derive(Debug, Clone)]
pub struct CheckedGraph {
    /// The graph.
    pub graph: Graph,
    /// Its nodes in file order.
    pub nodes: Vec<CheckedNode>,
}

impl CheckedGraph {
    /// Number of inputs in the graph connected to service `svc`.
    pub fn readers_of(&self, svc: &str) -> usize {
        self.nodes
            .iter()
            .map(|n| n.inputs.values().filter(|v| *v == svc).count())
            .sum()
    }
}

/// Longest node id (it travels in status events).
pub const MAX_NODE_ID_LEN: usize = vtt_schemas::EVENT_NODE_ID_CAPACITY - 1;

fn node_steps(i: usize, rest: &[&str]) -> Vec<Step> {
    let mut v = vec![Step::Key("node".into()), Step::Index(i)];
    v.extend(rest.iter().map(|s| Step::Key(s.to_string())));
    v
}

/// Converts a TOML value to JSON (datetimes become strings).
pub fn toml_to_json(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::String(s) => s.clone().into(),
        toml::Value::Integer(i) => (*i).into(),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f)
            .map(serde_json::Value::Number)
            .unwrap_or(serde_json::Value::Null),
        toml::Value::Boolean(b) => (*b).into(),
        toml::Value::Datetime(d) => d.to_string().into(),
        toml::Value::Array(a) => a.iter().map(toml_to_json).collect(),
        toml::Value::Table(t) => t
            .iter()
            .map(|(k, v)| (k.clone(), toml_to_json(v)))
            .collect::<serde_json::Map<_, _>>()
            .into(),
    }
}

/// Runs every check; `Err` holds all the errors found.
pub fn check(graph: Graph) -> Result<CheckedGraph, Vec<GraphError>> {
    let mut errors = Vec::new();
    let f = &graph.file;
    let sections: [(&str, Result<(), String>); 4] = [
        ("robot", f.robot.validate()),
        ("constraints", f.constraints.validate()),
        ("terrain", f.terrain.validate()),
        ("plan", f.plan.validate()),
    ];
    for (name, r) in sections {
        if let Err(m) = r {
            errors.push(graph.error(&[Step::Key(name.into())], m));
        }
    }
    if f.node.is_empty() {
        errors.push(graph.error(&[Step::Key("node".into())], "the graph has no [[node]]"));
    }

    let mut ids = BTreeSet::new();
    let mut described: Vec<Option<(PathBuf, PluginDescriptor)>> = Vec::new();
    for (i, n) in f.node.iter().enumerate() {
        let valid_id = !n.id.is_empty()
            && n.id.len() <= MAX_NODE_ID_LEN
            && n.id
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-');
        if !valid_id {
            errors.push(graph.error(
                &node_steps(i, &["id"]),
                format!(
                    "node id {:?} must be 1-{MAX_NODE_ID_LEN} characters of a-z, 0-9, _ or -",
                    n.id
                ),
            ));
        }
        if !ids.insert(n.id.clone()) {
            errors.push(graph.error(
                &node_steps(i, &["id"]),
                format!("duplicate node id {:?}", n.id),
            ));
        }
        if let Some(t) = n.timeout {
            if !(t.is_finite() && t > 0.0) {
                errors.push(graph.error(
                    &node_steps(i, &["timeout"]),
                    "must be a positive number of seconds",
                ));
            }
        }
        let d = registry::resolve(&n.plugin, n.exec.as_deref(), &graph.dir())
            .and_then(|exe| registry::describe(&exe).map(|d| (exe, d)));
        match d {
            Ok((exe, d)) if d.name != n.plugin => {
                errors.push(graph.error(
                    &node_steps(i, &["plugin"]),
                    format!(
                        "{} describes itself as {:?}, not {:?}",
                        exe.display(),
                        d.name,
                        n.plugin
                    ),
                ));
                described.push(None);
            }
            Ok(x) => described.push(Some(x)),
            Err(m) => {
                let field = if n.exec.is_some() { "exec" } else { "plugin" };
                errors.push(graph.error(&node_steps(i, &[field]), m));
                described.push(None);
            }
        }
    }

    // Outputs of every node: (node, port) -> (message, pattern, service name).
    let mut outputs: Vec<(String, String, String, String, String)> = Vec::new();
    for (n, d) in f.node.iter().zip(&described) {
        if let Some((_, d)) = d {
            for p in &d.outputs {
                outputs.push((
                    n.id.clone(),
                    p.name.clone(),
                    p.message.clone(),
                    p.pattern.clone(),
                    format!("{}/{}", n.id, p.name),
                ));
            }
        }
    }

    let mut nodes = Vec::new();
    for (i, (n, d)) in f.node.iter().zip(described).enumerate() {
        let Some((exe, d)) = d else { continue };
        let params = node_params(&graph, i, n, &d, &mut errors);
        // Wiring: each input has exactly one producer of its message type.
        let mut inputs = BTreeMap::new();
        for port in n.inputs.keys() {
            if !d.inputs.iter().any(|p| &p.name == port) {
                errors.push(graph.error(
                    &node_steps(i, &["inputs", port]),
                    format!("plugin {} has no input `{port}`", d.name),
                ));
            }
        }
        for p in &d.inputs {
            let steps = node_steps(i, &["inputs", &p.name]);
            let candidates: Vec<_> = match n.inputs.get(&p.name) {
                Some(target) => {
                    let Some((tn, tp)) = target.split_once('.') else {
                        errors.push(
                            graph.error(&steps, format!("remap {target:?} must be node_id.port")),
                        );
                        continue;
                    };
                    let found: Vec<_> = outputs.iter().filter(|o| o.0 == tn && o.1 == tp).collect();
                    if found.is_empty() {
                        errors.push(graph.error(
                            &steps,
                            format!(
                                "input `{}` of node `{}` maps to {target:?}, which no node outputs",
                                p.name, n.id
                            ),
                        ));
                        continue;
                    }
                    if found[0].2 != p.message || found[0].3 != p.pattern {
                        errors.push(graph.error(
                            &steps,
                            format!(
                                "input `{}` of node `{}` takes {}, but {target} carries {}",
                                p.name, n.id, p.message, found[0].2
                            ),
                        ));
                        continue;
                    }
                    found
                }
                None => {
                    let typed: Vec<_> = outputs
                        .iter()
                        .filter(|o| o.2 == p.message && o.3 == p.pattern && o.0 != n.id)
                        .collect();
                    // Several of the type: the one whose port has the input's name wins.
                    let named: Vec<_> = typed.iter().copied().filter(|o| o.1 == p.name).collect();
                    if typed.len() > 1 && named.len() == 1 {
                        named
                    } else {
                        typed
                    }
                }
            };
            match candidates.len() {
                1 => {
                    inputs.insert(p.name.clone(), candidates[0].4.clone());
                }
                0 => errors.push(graph.error(
                    &node_steps(i, &["plugin"]),
                    format!("input `{}` of node `{}` ({}) has no producer in the graph", p.name, n.id, p.message),
                )),
                _ => errors.push(graph.error(
                    &node_steps(i, &["plugin"]),
                    format!(
                        "input `{}` of node `{}` ({}) has several producers ({}); choose one with inputs = {{ {} = \"node.port\" }}",
                        p.name,
                        n.id,
                        p.message,
                        candidates.iter().map(|c| format!("{}.{}", c.0, c.1)).collect::<Vec<_>>().join(", "),
                        p.name
                    ),
                )),
            }
        }
        let outputs = d
            .outputs
            .iter()
            .map(|p| (p.name.clone(), format!("{}/{}", n.id, p.name)))
            .collect();
        nodes.push(CheckedNode {
            entry: n.clone(),
            exe,
            descriptor: d,
            params,
            inputs,
            outputs,
        });
    }
    if errors.is_empty() {
        Ok(CheckedGraph { graph, nodes })
    } else {
        Err(errors)
    }
}
