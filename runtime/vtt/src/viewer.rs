//! `vtt launch --viewer MODE`: points the graph's `viz-rerun` nodes at a viewer, adding one
//! (id `viz`) when the graph has none.
//!
//! MODE is `spawn`, `connect` or `connect=URL`, `save` or `save=FILE` (relative to the out
//! dir), `serve`, `serve=PORT` or `serve=ADDR:PORT` (the server binds 127.0.0.1 unless ADDR
//! says otherwise), `web`, `web=PORT` or `web=ADDR:PORT` (serve, plus Rerun's web viewer on
//! PORT, 9090 by default: a page for a browser).

use crate::graph::{GraphFile, NodeEntry};

/// The plugin `--viewer` configures.
pub const VIZ_PLUGIN: &str = "viz-rerun";

/// The `viz-rerun` params a `--viewer` value stands for.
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

/// Sets the viewer of every `viz-rerun` node of `file` (adding node `viz` if there is none).
pub fn apply(file: &mut GraphFile, spec: &str) -> Result<(), String> {
    let params = viewer_params(spec)?;
    if !file.node.iter().any(|n| n.plugin == VIZ_PLUGIN) {
        if file.node.iter().any(|n| n.id == "viz") {
            return Err("--viewer: the graph has a node `viz` that is not viz-rerun".into());
        }
        let entry: NodeEntry = toml::from_str(&format!("id = \"viz\"\nplugin = \"{VIZ_PLUGIN}\""))
            .map_err(|e| e.to_string())?;
        file.node.push(entry);
    }
    for n in file.node.iter_mut().filter(|n| n.plugin == VIZ_PLUGIN) {
        n.params.extend(params.clone());
    }
    Ok(())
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
        apply(&mut f, "save=x.rrd").unwrap();
        assert_eq!(f.node.len(), 2);
        assert_eq!(f.node[1].plugin, VIZ_PLUGIN);
        assert_eq!(f.node[1].params["file"].as_str(), Some("x.rrd"));
        apply(&mut f, "spawn").unwrap();
        assert_eq!(f.node.len(), 2);
        assert_eq!(f.node[1].params["mode"].as_str(), Some("spawn"));
    }
}
