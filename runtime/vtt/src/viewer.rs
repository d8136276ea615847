//! `vtt launch --viewer MODE`: points the graph's viewer nodes (nodes whose plugin is of kind
//! `viz`) at a viewer, adding one (id `viz`, the one viewer plugin in the plugin directory)
//! when the graph has none.
//!
//! MODE is `spawn`, `connect` or `connect=URL`, `save` or `save=FILE` (relative to the out
//! dir), `serve`, `serve=PORT` or `serve=ADDR:PORT` (the server binds 127.0.0.1 unless ADDR
//! says otherwise), `web`, `web=PORT` or `web=ADDR:PORT` (serve, plus Rerun's web viewer on
//! PORT, 9090 by default: a page for a browser).

use std::path::Path;

use vtt_node::PluginDescriptor;

use crate::graph::{GraphFile, NodeEntry};
use crate::registry;

/// The plugin kind of a viewer: `--viewer` configures nodes of this kind.
pub const VIEWER_KIND: &str = "viz";

/// True when `d` is a viewer plugin.
pub fn is_viewer(d: &PluginDescriptor) -> bool {
    d.kind == VIEWER_KIND
}

/// The viewer params a `--viewer` value stands for.
pub fn viewer_params(spec: &str) -> Result<toml::Table, String> {
    let (mode, arg) = match spec.split_once('=') {
        Some((m, a)) => (m, Some(a)),
        None => (spec, None),
    };
    let mut t = toml::Table::new();
    t.insert("mode".into(), mode.into());
    match (mode, arg) {
        ("spawn", None) => {}
        ("connect" | "save" | "serve" | "web", None) => {}
        ("connect", Some(url)) => {
            t.insert("url".into(), url.into());
        }
        ("save", Some(file)) => {
            t.insert("file".into(), file.into());
        }
        ("serve", Some(arg)) => bind_port(&mut t, "port", spec, arg)?,
        ("web", Some(arg)) => bind_port(&mut t, "web_port", spec, arg)?,
        _ => {
            return Err(format!(
            "--viewer {spec:?}: expected spawn, connect[=URL], save[=FILE], serve[=[ADDR:]PORT] or web[=[ADDR:]PORT]"
        ))
        }
    }
    Ok(t)
}

/// `[ADDR:]PORT` of `--viewer spec` into `t`: the port as `port_param`, ADDR as `bind`.
fn bind_port(t: &mut toml::Table, port_param: &str, spec: &str, arg: &str) -> Result<(), String> {
    let (bind, port) = match arg.rsplit_once(':') {
        Some((b, p)) => (Some(b), p),
        None => (None, arg),
    };
    let p: u16 = port
        .parse()
        .ok()
        .filter(|&p| p > 0)
        .ok_or_else(|| format!("--viewer {spec}: the port must be 1-65535"))?;
    t.insert(port_param.into(), i64::from(p).into());
    if let Some(b) = bind {
        let b = b.trim_start_matches('[').trim_end_matches(']');
        b.parse::<std::net::IpAddr>()
            .map_err(|_| format!("--viewer {spec}: {b:?} is not an IP address"))?;
        t.insert("bind".into(), b.into());
    }
    Ok(())
}

/// Sets the viewer of every viewer node of `file` (adding node `viz` if there is none),
/// describing each node's plugin to learn its kind (`graph_dir` resolves `exec` and
/// `[plugins]` paths).
pub fn apply(file: &mut GraphFile, spec: &str, graph_dir: &Path) -> Result<(), String> {
    // What resolves a node's program besides the node itself (`[plugins]`), apart from the
    // nodes that `apply_with` changes.
    let resolving = GraphFile {
        node: vec![],
        ..file.clone()
    };
    apply_with(
        file,
        spec,
        |n| kind_of(&resolving, n, graph_dir),
        the_viewer_plugin,
    )
}

/// The kind of node `n` of `file`, from its plugin's descriptor (`None` when it cannot be
/// described).
pub fn kind_of(file: &GraphFile, n: &NodeEntry, graph_dir: &Path) -> Option<String> {
    registry::resolve(&n.plugin, file.exec_of(n), graph_dir)
        .and_then(|exe| registry::describe(&exe))
        .map(|d| d.kind)
        .ok()
}

/// [`apply`] with the kind of a node and the plugin to add given by the caller.
fn apply_with(
    file: &mut GraphFile,
    spec: &str,
    kind_of: impl Fn(&NodeEntry) -> Option<String>,
    viewer_plugin: impl FnOnce() -> Result<String, String>,
) -> Result<(), String> {
    let params = viewer_params(spec)?;
    let mut viewers: Vec<usize> = (0..file.node.len())
        .filter(|&i| kind_of(&file.node[i]).as_deref() == Some(VIEWER_KIND))
        .collect();
    if viewers.is_empty() {
        if file.node.iter().any(|n| n.id == "viz") {
            return Err("--viewer: the graph has a node `viz` that is not a viewer".into());
        }
        let plugin = viewer_plugin()?;
        let entry: NodeEntry = toml::from_str(&format!("id = \"viz\"\nplugin = \"{plugin}\""))
            .map_err(|e| e.to_string())?;
        file.node.push(entry);
        viewers.push(file.node.len() - 1);
    }
    for i in viewers {
        file.node[i].params.extend(params.clone());
    }
    Ok(())
}

/// The one viewer plugin in the plugin directory.
fn the_viewer_plugin() -> Result<String, String> {
    let found: Vec<String> = registry::discover()
        .into_iter()
        .filter(|(_, d)| d.as_ref().is_ok_and(is_viewer))
        .map(|(name, _)| name)
        .collect();
    match found.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(format!(
            "--viewer: the graph has no viewer node and {} holds no plugin of kind `{VIEWER_KIND}`",
            registry::plugin_dir().display()
        )),
        many => Err(format!(
            "--viewer: the graph has no viewer node and several viewer plugins are installed ({}); add a node for the one you want",
            many.join(", ")
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewer_values() {
        let p = viewer_params("connect=rerun+http://10.0.0.2:9876/proxy").unwrap();
        assert_eq!(p["mode"].as_str(), Some("connect"));
        assert_eq!(p["url"].as_str(), Some("rerun+http://10.0.0.2:9876/proxy"));
        assert_eq!(
            viewer_params("serve=9000").unwrap()["port"].as_integer(),
            Some(9000)
        );
        assert_eq!(
            viewer_params("save=a.rrd").unwrap()["file"].as_str(),
            Some("a.rrd")
        );
        assert_eq!(viewer_params("spawn").unwrap().len(), 1);
        assert!(viewer_params("serve=0").is_err());
        let t = viewer_params("serve=0.0.0.0:9000").unwrap();
        assert_eq!(t["bind"].as_str(), Some("0.0.0.0"));
        assert_eq!(t["port"].as_integer(), Some(9000));
        assert!(viewer_params("serve").unwrap().get("bind").is_none());
        assert!(viewer_params("serve=here:9000").is_err());
        assert!(viewer_params("serve=x").is_err());
        assert!(viewer_params("spawn=1").is_err());
        assert_eq!(viewer_params("web").unwrap()["mode"].as_str(), Some("web"));
        let t = viewer_params("web=[::1]:8080").unwrap();
        assert_eq!(t["web_port"].as_integer(), Some(8080));
        assert_eq!(t["bind"].as_str(), Some("::1"));
        assert!(t.get("port").is_none());
        assert!(viewer_params("web=0").is_err());
        assert!(viewer_params("browser").is_err());
    }

    #[test]
    fn a_graph_without_viz_gets_one() {
        let mut f: GraphFile =
            toml::from_str("[[node]]\nid = \"a\"\nplugin = \"terrain-slope\"").unwrap();
        let kind_of = |n: &NodeEntry| Some(n.plugin.split('-').next().unwrap().to_string());
        let add = || Ok("viz-x".to_string());
        apply_with(&mut f, "save=x.rrd", kind_of, add).unwrap();
        assert_eq!(f.node.len(), 2);
        assert_eq!(f.node[1].plugin, "viz-x");
        assert_eq!(f.node[1].params["file"].as_str(), Some("x.rrd"));
        let never = || Err("not asked".to_string());
        apply_with(&mut f, "spawn", kind_of, never).unwrap();
        assert_eq!(f.node.len(), 2);
        assert_eq!(f.node[1].params["mode"].as_str(), Some("spawn"));
        let none = || Err("no viewer plugin".to_string());
        let mut g: GraphFile =
            toml::from_str("[[node]]\nid = \"viz\"\nplugin = \"terrain-slope\"").unwrap();
        assert!(apply_with(&mut g, "spawn", kind_of, none)
            .unwrap_err()
            .contains("not a viewer"));
    }
}
