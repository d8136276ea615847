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
                let exec = graph.file.plugins.get(k).map(String::as_str);
                if registry::resolve(k, exec, &graph.dir()).is_err() {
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
    /// Where the graph's map file lies and what it holds (`None` for a generator).
    pub map: Option<String>,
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
    check_sections(&graph, &mut errors);
    let map = check_map(&graph, &mut errors);
    let described = describe_nodes(&graph, &mut errors);
    let outputs = all_outputs(&graph, &described);
    let mut nodes = Vec::new();
    for (i, (n, d)) in graph.file.node.iter().zip(described).enumerate() {
        let Some((exe, d)) = d else { continue };
        let params = node_params(&graph, i, n, &d, &mut errors);
        let inputs = wire_inputs(&graph, i, n, &d, &outputs, &mut errors);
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
    crate::hosts::check_hosts(&graph, &nodes, &mut errors);
    if errors.is_empty() {
        Ok(CheckedGraph { graph, nodes, map })
    } else {
        Err(errors)
    }
}

/// The `[robot]`, `[constraints]`, `[terrain]` and `[plan]` sections, and at least one node.
fn check_sections(graph: &Graph, errors: &mut Vec<GraphError>) {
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
}

/// The `[terrain] file`, read as the terrain node will read it: errors name the file, and a
/// `[plan]` start or goal outside the map or over a gap (nodata, unseen ground) is refused.
/// Returns the line on where the map lies.
fn check_map(graph: &Graph, errors: &mut Vec<GraphError>) -> Option<String> {
    let t = &graph.file.terrain;
    let file = t.file.as_ref().filter(|_| t.validate().is_ok())?;
    let opts = vtt_maps::MapOptions::of(t);
    let map = match vtt_maps::survey(&graph.dir().join(file), &opts) {
        Ok(m) => m,
        Err(e) => {
            let steps = [Step::Key("terrain".into()), Step::Key("file".into())];
            errors.push(graph.error(&steps, e.to_string()));
            return None;
        }
    };
    let plan = &graph.file.plan;
    for (name, p) in [("start", plan.start), ("goal", plan.goal)] {
        if let Some(why) = map.off_ground(p) {
            let steps = [Step::Key("plan".into()), Step::Key(name.into())];
            errors.push(graph.error(&steps, format!("{p:?} is {why}")));
        }
    }
    Some(map.about)
}

/// Each node's entry checked and its plugin found and described (`None` where it cannot be).
fn describe_nodes(
    graph: &Graph,
    errors: &mut Vec<GraphError>,
) -> Vec<Option<(PathBuf, PluginDescriptor)>> {
    let mut ids = BTreeSet::new();
    let mut described = Vec::new();
    for (i, n) in graph.file.node.iter().enumerate() {
        check_entry(graph, i, n, &mut ids, errors);
        let d = registry::resolve(&n.plugin, graph.file.exec_of(n), &graph.dir())
            .and_then(|exe| registry::describe(&exe).map(|d| (exe, d)));
        described.push(match d {
            Ok((exe, d)) if d.name != n.plugin => {
                let m = format!(
                    "{} describes itself as {:?}, not {:?}",
                    exe.display(),
                    d.name,
                    n.plugin
                );
                errors.push(graph.error(&node_steps(i, &["plugin"]), m));
                None
            }
            Ok(x) => Some(x),
            Err(m) => {
                let steps = match (&n.exec, graph.file.plugins.contains_key(&n.plugin)) {
                    (Some(_), _) => node_steps(i, &["exec"]),
                    (None, true) => vec![Step::Key("plugins".into()), Step::Key(n.plugin.clone())],
                    (None, false) => node_steps(i, &["plugin"]),
                };
                errors.push(graph.error(&steps, m));
                None
            }
        });
    }
    described
}

/// Node `i`'s id (well-formed, unique so far in `ids`) and timeout.
fn check_entry(
    graph: &Graph,
    i: usize,
    n: &NodeEntry,
    ids: &mut BTreeSet<String>,
    errors: &mut Vec<GraphError>,
) {
    let valid_id = !n.id.is_empty()
        && n.id.len() <= MAX_NODE_ID_LEN
        && n.id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-');
    if !valid_id {
        let m = format!(
            "node id {:?} must be 1-{MAX_NODE_ID_LEN} characters of a-z, 0-9, _ or -",
            n.id
        );
        errors.push(graph.error(&node_steps(i, &["id"]), m));
    }
    if !ids.insert(n.id.clone()) {
        let m = format!("duplicate node id {:?}", n.id);
        errors.push(graph.error(&node_steps(i, &["id"]), m));
    }
    if let Some(t) = n.timeout {
        if !(t.is_finite() && t > 0.0) {
            errors.push(graph.error(
                &node_steps(i, &["timeout"]),
                "must be a positive number of seconds",
            ));
        }
    }
}

/// One output port of one node of the graph.
struct OutputPort {
    node: String,
    port: String,
    message: String,
    pattern: String,
    /// Its service name, `node/port`.
    service: String,
}

fn all_outputs(
    graph: &Graph,
    described: &[Option<(PathBuf, PluginDescriptor)>],
) -> Vec<OutputPort> {
    let mut outputs = Vec::new();
    for (n, d) in graph.file.node.iter().zip(described) {
        let Some((_, d)) = d else { continue };
        outputs.extend(d.outputs.iter().map(|p| OutputPort {
            node: n.id.clone(),
            port: p.name.clone(),
            message: p.message.clone(),
            pattern: p.pattern.clone(),
            service: format!("{}/{}", n.id, p.name),
        }));
    }
    outputs
}

/// Node `i`'s inputs, each to the service of its one producer: the remapped output, or the
/// one output of its message type (of several, the one whose port has the input's name).
fn wire_inputs(
    graph: &Graph,
    i: usize,
    n: &NodeEntry,
    d: &PluginDescriptor,
    outputs: &[OutputPort],
    errors: &mut Vec<GraphError>,
) -> BTreeMap<String, String> {
    for port in n.inputs.keys() {
        if !d.inputs.iter().any(|p| &p.name == port) {
            let m = format!("plugin {} has no input `{port}`", d.name);
            errors.push(graph.error(&node_steps(i, &["inputs", port]), m));
        }
    }
    let mut inputs = BTreeMap::new();
    for p in &d.inputs {
        let found = match n.inputs.get(&p.name) {
            Some(target) => remapped(n, p, target, outputs),
            None => Ok(typed_producers(n, p, outputs)),
        };
        let candidates = match found {
            Ok(c) => c,
            Err(m) => {
                errors.push(graph.error(&node_steps(i, &["inputs", &p.name]), m));
                continue;
            }
        };
        let m = match candidates.as_slice() {
            [one] => {
                inputs.insert(p.name.clone(), one.service.clone());
                continue;
            }
            [] if p.optional => continue,
            [] => format!(
                "input `{}` of node `{}` ({}) has no producer in the graph",
                p.name, n.id, p.message
            ),
            several => format!(
                "input `{}` of node `{}` ({}) has several producers ({}); choose one with inputs = {{ {} = \"node.port\" }}",
                p.name,
                n.id,
                p.message,
                several
                    .iter()
                    .map(|c| format!("{}.{}", c.node, c.port))
                    .collect::<Vec<_>>()
                    .join(", "),
                p.name
            ),
        };
        errors.push(graph.error(&node_steps(i, &["plugin"]), m));
    }
    inputs
}

/// The output `target` (`node_id.port`) that input `p` of node `n` is remapped to.
fn remapped<'a>(
    n: &NodeEntry,
    p: &vtt_node::PortDecl,
    target: &str,
    outputs: &'a [OutputPort],
) -> Result<Vec<&'a OutputPort>, String> {
    let Some((tn, tp)) = target.split_once('.') else {
        return Err(format!("remap {target:?} must be node_id.port"));
    };
    let found: Vec<_> = outputs
        .iter()
        .filter(|o| o.node == tn && o.port == tp)
        .collect();
    match found.first() {
        None => Err(format!(
            "input `{}` of node `{}` maps to {target:?}, which no node outputs",
            p.name, n.id
        )),
        Some(o) if o.message != p.message || o.pattern != p.pattern => Err(format!(
            "input `{}` of node `{}` takes {}, but {target} carries {}",
            p.name, n.id, p.message, o.message
        )),
        Some(_) => Ok(found),
    }
}

/// The other nodes' outputs of input `p`'s message type; of several, the one whose port has
/// the input's name if exactly one has.
fn typed_producers<'a>(
    n: &NodeEntry,
    p: &vtt_node::PortDecl,
    outputs: &'a [OutputPort],
) -> Vec<&'a OutputPort> {
    let typed: Vec<_> = outputs
        .iter()
        .filter(|o| o.message == p.message && o.pattern == p.pattern && o.node != n.id)
        .collect();
    let named: Vec<_> = typed.iter().copied().filter(|o| o.port == p.name).collect();
    if typed.len() > 1 && named.len() == 1 {
        named
    } else {
        typed
    }
}
