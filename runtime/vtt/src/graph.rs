//! The graph file (TOML): shared sections plus a list of nodes, with `--set` overrides.
//!
//! Loading is two-phase so that every error has a place: the file as written is parsed and
//! deserialised first (errors carry file, line and column); then the `--set key=value`
//! overrides are applied to the parsed table and it is deserialised again (errors name the
//! override). Unknown keys are errors in both phases.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;
use vtt_schemas::config::{ConstraintsConfig, PlanConfig, RobotConfig, TerrainConfig};

/// The whole graph file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphFile {
    /// `[robot]`.
    #[serde(default)]
    pub robot: RobotConfig,
    /// `[constraints]` (paper Table I defaults).
    #[serde(default)]
    pub constraints: ConstraintsConfig,
    /// `[terrain]`.
    #[serde(default)]
    pub terrain: TerrainConfig,
    /// `[plan]`.
    #[serde(default)]
    pub plan: PlanConfig,
    /// `[record]`: the launcher's recording of the graph's messages.
    #[serde(default)]
    pub record: RecordConfig,
    /// `[plugins]`: the executables of plugins outside the plugin directory (a Python node,
    /// a plugin of another project), by plugin name, paths relative to the graph file. A node
    /// then names such a plugin by `plugin` alone, so swapping it for another is one `--set`.
    #[serde(default)]
    pub plugins: BTreeMap<String, String>,
    /// `[hosts.<name>]`: the machines a graph is split across ([`crate::hosts`]); empty for
    /// a graph on one machine.
    #[serde(default)]
    pub hosts: BTreeMap<String, HostConfig>,
    /// `[[node]]` entries.
    #[serde(default)]
    pub node: Vec<NodeEntry>,
}

/// `[hosts.<name>]`: one machine of a graph split across hosts, and its Zenoh endpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HostConfig {
    /// Zenoh endpoints this host listens on (`tcp/127.0.0.1:7447`).
    #[serde(default)]
    pub listen: Vec<String>,
    /// Zenoh endpoints of other hosts this host connects to.
    #[serde(default)]
    pub connect: Vec<String>,
    /// This host runs the nodes that name no host.
    #[serde(default)]
    pub default: bool,
    /// How long this host's launch waits for every other host to come, seconds.
    #[serde(default = "default_host_wait_s")]
    pub wait_s: f64,
    /// `[hosts.<name>.tls]`: this host's TLS files, needed by its `tls/` endpoints.
    #[serde(default)]
    pub tls: Option<TlsFiles>,
}

/// `[hosts.<name>.tls]`: PEM files of a mutual-TLS link, paths relative to the graph file.
/// The host presents `cert` when it listens and when it connects, and accepts a peer only
/// if the peer's certificate is signed by `ca` (and, when it connects, names the address).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsFiles {
    /// Certificate of the authority that signed every host's certificate.
    pub ca: String,
    /// This host's certificate (chain).
    pub cert: String,
    /// This host's private key.
    pub key: String,
}

fn default_host_wait_s() -> f64 {
    30.0
}

impl GraphFile {
    /// The program node `n` runs when it is not a plugin of the plugin directory: its own
    /// `exec`, else the `[plugins]` entry of its plugin.
    pub fn exec_of<'a>(&'a self, n: &'a NodeEntry) -> Option<&'a str> {
        n.exec
            .as_deref()
            .or_else(|| self.plugins.get(&n.plugin).map(String::as_str))
    }
}

/// `[record]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordConfig {
    /// Record every topic message into `messages.mcap` in the out dir (as `--record`).
    #[serde(default)]
    pub enabled: bool,
}

/// When the launcher restarts a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Restart {
    /// Never: a failed node fails the launch.
    #[default]
    Never,
    /// Restart after a crash or non-zero exit, up to `max_restarts` times.
    OnFailure,
}

/// One `[[node]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeEntry {
    /// Node id, unique in the graph (`terrain`, `statics`, `planner`, `mpt`, `viz`).
    pub id: String,
    /// Plugin name (a built-in executable beside `vtt`, or the name `exec` declares).
    pub plugin: String,
    /// Plugin parameters.
    #[serde(default)]
    pub params: toml::Table,
    /// Path of an external plugin executable (relative to the graph file).
    #[serde(default)]
    pub exec: Option<String>,
    /// Input remaps: input port -> `node_id.output_port`. Unmapped inputs connect to the one
    /// output of the same message type (of several, the one whose port has the input's name).
    #[serde(default)]
    pub inputs: BTreeMap<String, String>,
    /// Restart policy.
    #[serde(default)]
    pub restart: Restart,
    /// Most restarts with `restart = "on-failure"`.
    #[serde(default = "default_max_restarts")]
    pub max_restarts: u32,
    /// Wall-clock limit for this node, seconds; exceeding it fails the launch.
    #[serde(default)]
    pub timeout: Option<f64>,
    /// The `[hosts.<name>]` that runs it (default: the host marked `default`).
    #[serde(default)]
    pub host: Option<String>,
}

fn default_max_restarts() -> u32 {
    3
}

/// A place in the graph: file, line, column (1-based), or the `--set` that put a value there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A position in the file.
    File {
        /// The graph file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// A command-line override.
    Override(String),
    /// The file as a whole.
    Whole(PathBuf),
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Location::File { path, line, column } => {
                write!(f, "{}:{line}:{column}", path.display())
            }
            Location::Override(s) => write!(f, "--set {s}"),
            Location::Whole(p) => write!(f, "{}", p.display()),
        }
    }
}

/// A graph error with its place and the field it concerns.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{location}: {field}: {message}")]
pub struct GraphError {
    /// Where.
    pub location: Location,
    /// Dotted path of the field (`node.planner.params.mixing_factor`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// A loaded graph: the typed file, its source for locating fields, and where it lives.
#[derive(Debug, Clone)]
pub struct Graph {
    /// The graph file's path.
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// The typed content, overrides applied.
    pub file: GraphFile,
    /// Dotted keys set by `--set` (their errors name the override).
    pub overridden: BTreeMap<String, String>,
}

/// One path step in a TOML document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

impl Graph {
    /// Reads and parses `path`, then applies `overrides` (`key=value`, value as TOML).
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, GraphError> {
        let whole = || Location::Whole(path.to_path_buf());
        let text = std::fs::read_to_string(path).map_err(|e| GraphError {
            location: whole(),
            field: "(file)".into(),
            message: format!("cannot read: {e}"),
        })?;
        Self::parse(path, text, overrides)
    }

    /// Parses graph `text` (named `path` in messages), then applies `overrides`.
    pub fn parse(path: &Path, text: String, overrides: &[String]) -> Result<Self, GraphError> {
        let at_span = |span: Option<std::ops::Range<usize>>| match span {
            Some(s) => {
                let (line, column) = line_col(&text, s.start);
                Location::File {
                    path: path.to_path_buf(),
                    line,
                    column,
                }
            }
            None => Location::Whole(path.to_path_buf()),
        };
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| GraphError {
            location: at_span(e.span()),
            field: "(syntax)".into(),
            message: e.message().trim().to_string(),
        })?;
        let file: GraphFile = toml::from_str(&text).map_err(|e| GraphError {
            location: at_span(e.span()),
            field: field_of_message(e.message()),
            message: e.message().trim().to_string(),
        })?;
        let mut overridden = BTreeMap::new();
        if overrides.is_empty() {
            return Ok(Self {
                path: path.to_path_buf(),
                text,
                file,
                overridden,
            });
        }
        for o in overrides {
            let (key, value) = apply_override(&mut table, o)?;
            overridden.insert(key, value);
        }
        let file: GraphFile =
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| GraphError {
                    location: Location::Override(overrides.join(" --set ")),
                    field: field_of_message(e.message()),
                    message: e.message().trim().to_string(),
                })?;
        Ok(Self {
            path: path.to_path_buf(),
            text,
            file,
            overridden,
        })
    }

    /// Where the value at `steps` is: the override that set it, else its place in the file
    /// (the nearest enclosing entry that exists), else the whole file.
    pub fn locate(&self, steps: &[Step]) -> Location {
        let dotted = self.dotted(steps);
        for (k, v) in &self.overridden {
            if dotted == *k || dotted.starts_with(&format!("{k}.")) {
                return Location::Override(format!("{k}={v}"));
            }
        }
        let Ok(doc) = toml::de::DeTable::parse(&self.text) else {
            return Location::Whole(self.path.clone());
        };
        let mut span = doc.span();
        let mut table = Some(doc.get_ref());
        let mut array: Option<&toml::de::DeArray> = None;
        for step in steps {
            let next = match (step, table, array) {
                (Step::Key(k), Some(t), _) => t
                    .iter()
                    .find(|(key, _)| key.get_ref().as_ref() == k.as_str())
                    .map(|(key, v)| (key.span(), v)),
                (Step::Index(i), _, Some(a)) => a.get(*i).map(|v| (v.span(), v)),
                _ => None,
            };
            let Some((s, v)) = next else { break };
            span = s;
            table = None;
            array = None;
            match v.get_ref() {
                toml::de::DeValue::Table(t) => table = Some(t),
                toml::de::DeValue::Array(a) => array = Some(a),
                _ => span = v.span(),
            }
        }
        let (line, column) = line_col(&self.text, span.start);
        Location::File {
            path: self.path.clone(),
            line,
            column,
        }
    }

    /// The user-facing dotted name of `steps` (`node.<id>...` for node entries).
    pub fn dotted(&self, steps: &[Step]) -> String {
        let mut parts = Vec::new();
        let mut it = steps.iter().peekable();
        while let Some(s) = it.next() {
            match s {
                Step::Key(k) if k == "node" => {
                    parts.push("node".to_string());
                    if let Some(Step::Index(i)) = it.peek() {
                        it.next();
                        parts.push(
                            self.file
                                .node
                                .get(*i)
                                .map_or(i.to_string(), |n| n.id.clone()),
                        );
                    }
                }
                Step::Key(k) => parts.push(k.clone()),
                Step::Index(i) => parts.push(i.to_string()),
            }
        }
        parts.join(".")
    }

    /// An error at `steps`.
    pub fn error(&self, steps: &[Step], message: impl Into<String>) -> GraphError {
        GraphError {
            location: self.locate(steps),
            field: self.dotted(steps),
            message: message.into(),
        }
    }

    /// The graph as it runs (after `--set` and `--viewer`), as TOML that runs the same from
    /// any directory: its relative paths (`[terrain] file`, each node's `exec`, `[plugins]`,
    /// TLS files) made absolute.
    pub fn effective_toml(&self) -> Result<String, toml::ser::Error> {
        let dir = std::fs::canonicalize(self.dir()).unwrap_or_else(|_| self.dir());
        let absolute = |p: &str| dir.join(p).to_string_lossy().into_owned();
        let mut file = self.file.clone();
        file.terrain.file = file.terrain.file.as_deref().map(absolute);
        for n in &mut file.node {
            n.exec = n.exec.as_deref().map(absolute);
        }
        for path in file.plugins.values_mut() {
            *path = absolute(path);
        }
        for tls in file.hosts.values_mut().filter_map(|h| h.tls.as_mut()) {
            for path in [&mut tls.ca, &mut tls.cert, &mut tls.key] {
                *path = absolute(path);
            }
        }
        toml::to_string(&file)
    }

    /// The directory relative paths in the graph are resolved against.
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or_else(|| PathBuf::from("."))
    }
}

/// Pulls the field name out of serde's "unknown field `x`" style messages.
fn field_of_message(msg: &str) -> String {
    msg.split('`')
        .nth(1)
        .map(str::to_string)
        .unwrap_or_else(|| "(value)".into())
}

/// Applies one `key=value` override; nodes are addressed by id (`node.planner.params.x`).
/// Returns the key and value as written.
fn apply_override(table: &mut toml::Table, o: &str) -> Result<(String, String), GraphError> {
    let err = |field: &str, message: String| GraphError {
        location: Location::Override(o.to_string()),
        field: field.to_string(),
        message,
    };
    let (key, value) = o
        .split_once('=')
        .ok_or_else(|| err(o, "expected key=value".into()))?;
    let key = key.trim();
    let value_text = value.trim();
    let value: toml::Value = parse_value(value_text).map_err(|m| {
        err(
            key,
            format!("value {value_text:?} is not a TOML value: {m}"),
        )
    })?;
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err(key, "empty key segment".into()));
    }
    let mut cur: &mut toml::Table = table;
    let mut i = 0;
    while i + 1 < parts.len() {
        let p = parts[i];
        if p == "node" && i == 0 {
            let id = parts[1];
            if parts.len() < 3 {
                return Err(err(key, "address a node field: node.<id>.<field>".into()));
            }
            let nodes = cur
                .get_mut("node")
                .and_then(|v| v.as_array_mut())
                .ok_or_else(|| err(key, "the graph has no [[node]] entries".into()))?;
            let entry = nodes
                .iter_mut()
                .find(|n| n.get("id").and_then(|v| v.as_str()) == Some(id))
                .and_then(|n| n.as_table_mut())
                .ok_or_else(|| err(key, format!("no node with id {id:?}")))?;
            cur = entry;
            i += 2;
            continue;
        }
        let next = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        cur = next
            .as_table_mut()
            .ok_or_else(|| err(key, format!("`{p}` is not a table")))?;
        i += 1;
    }
    cur.insert(parts[parts.len() - 1].to_string(), value);
    // A terrain source set from the command line replaces the file's other source.
    match parts.as_slice() {
        ["terrain", "file"] => cur.remove("generator"),
        ["terrain", "generator"] => cur.remove("file"),
        _ => None,
    };
    Ok((key.to_string(), value_text.to_string()))
}

/// Parses a TOML value; a bare word that is not TOML is taken as a string (`--set a=foo`).
fn parse_value(text: &str) -> Result<toml::Value, String> {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").ok_or_else(|| "no value".to_string()),
        Err(e) => {
            if !text.is_empty()
                && text
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./".contains(c))
                && !text.starts_with(|c: char| c.is_ascii_digit())
            {
                Ok(toml::Value::String(text.to_string()))
            } else {
                Err(e.message().trim().to_string())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: &str = r#"
[terrain]
generator = "flat"

[[node]]
id = "terrain"
plugin = "terrain-slope"
params = { keep_band_fraction = 0.3 }
"#;

    fn parse(text: &str, o: &[&str]) -> Result<Graph, GraphError> {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        Graph::parse(Path::new("g.toml"), text.to_string(), &o)
    }

    #[test]
    fn the_graph_as_run_keeps_overrides_and_makes_paths_absolute() {
        let text = "[terrain]\nfile = \"ground/site.asc\"\n\n[plugins]\nplanner-y = \"py/y.py\"\n\n[[node]]\nid = \"p\"\nplugin = \"planner-x\"\nexec = \"bin/x\"\n";
        let g = Graph::parse(
            Path::new("/data/g.toml"),
            text.into(),
            &["terrain.seed=7".into()],
        );
        let again: GraphFile = toml::from_str(&g.unwrap().effective_toml().unwrap()).unwrap();
        assert_eq!(again.terrain.seed, 7);
        assert_eq!(again.terrain.file.as_deref(), Some("/data/ground/site.asc"));
        assert_eq!(again.node[0].exec.as_deref(), Some("/data/bin/x"));
        assert_eq!(again.plugins["planner-y"], "/data/py/y.py");
    }

    #[test]
    fn overrides_reach_sections_and_nodes_by_id() {
        let g = parse(
            G,
            &[
                "terrain.seed=3",
                "node.terrain.plugin=terrain-none",
                "plan.start=[1.0, 2.0]",
                "node.terrain.params.keep_band_fraction=0.5",
            ],
        )
        .unwrap();
        assert_eq!(g.file.terrain.seed, 3);
        assert_eq!(g.file.node[0].plugin, "terrain-none");
        assert_eq!(g.file.plan.start, [1.0, 2.0]);
        assert_eq!(
            g.file.node[0].params["keep_band_fraction"].as_float(),
            Some(0.5)
        );
    }

    #[test]
    fn a_terrain_source_from_the_command_line_replaces_the_files() {
        let g = parse(G, &["terrain.file=\"my.tif\""]).unwrap();
        assert_eq!(g.file.terrain.file.as_deref(), Some("my.tif"));
        assert_eq!(g.file.terrain.generator, None);
        assert!(g.file.terrain.validate().is_ok());
        let back = parse(G, &["terrain.file=a.asc", "terrain.generator=hills"]).unwrap();
        assert_eq!(back.file.terrain.file, None);
        assert_eq!(back.file.terrain.generator.as_deref(), Some("hills"));
    }

    #[test]
    fn unknown_keys_are_errors_with_line_and_column() {
        let e = parse(&G.replace("[terrain]", "[terrain]\nsedd = 4"), &[]).unwrap_err();
        assert_eq!(e.field, "sedd");
        assert_eq!(
            e.location,
            Location::File {
                path: "g.toml".into(),
                line: 3,
                column: 1
            }
        );
        let e = parse(G, &["terrain.sedd=4"]).unwrap_err();
        assert!(matches!(e.location, Location::Override(_)), "{e}");
        assert_eq!(e.field, "sedd");
        assert!(parse(G, &["node.nope.plugin=x"]).is_err());
        assert!(parse(G, &["terrain.seed"]).is_err());
    }

    #[test]
    fn syntax_errors_have_a_place() {
        let e = parse("[terrain\n", &[]).unwrap_err();
        assert!(matches!(e.location, Location::File { line: 1, .. }), "{e}");
    }

    #[test]
    fn locate_finds_node_params() {
        let g = parse(G, &[]).unwrap();
        let steps = [
            Step::Key("node".into()),
            Step::Index(0),
            Step::Key("params".into()),
            Step::Key("keep_band_fraction".into()),
        ];
        assert_eq!(g.dotted(&steps), "node.terrain.params.keep_band_fraction");
        match g.locate(&steps) {
            Location::File { line, .. } => assert_eq!(line, 8),
            l => panic!("{l:?}"),
        }
    }
}
