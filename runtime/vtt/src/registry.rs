//! Plugin discovery. A plugin is an executable built on the node SDK: it carries the SDK's
//! mark (the ELF section [`vtt_node::PLUGIN_SECTION`]) and describes itself with
//! `--describe` (JSON). A node's `plugin = "NAME"` is the executable NAME in the plugin
//! directory (`vtt`'s own, or `$VTT_PLUGIN_DIR`); `exec = "path"` runs any program, in any
//! language, and only `--describe` is asked of it. The runtime keeps no list of plugins:
//! `vtt plugins` lists the marked executables it finds, and `vtt` and its verbs (`vtt-*`) are
//! never plugins. The mark is read without running the program, so a plugin directory shared
//! with other programs (an install prefix's `bin/`) is safe to list.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use object::{Object, ObjectSection};
use vtt_node::{PluginDescriptor, PLUGIN_MARK, PLUGIN_SECTION};

/// Environment variable that overrides where plugins named by `plugin` are looked for.
pub const PLUGIN_DIR_ENV: &str = "VTT_PLUGIN_DIR";

/// How long a plugin may take to answer `--describe`.
const DESCRIBE_TIMEOUT: Duration = Duration::from_secs(10);

/// The directory of plugin executables: `$VTT_PLUGIN_DIR`, else `vtt`'s own.
pub fn plugin_dir() -> PathBuf {
    if let Some(d) = std::env::var_os(PLUGIN_DIR_ENV) {
        return PathBuf::from(d);
    }
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The executable of a node: `exec` (relative to `graph_dir`) or the plugin `plugin`.
pub fn resolve(plugin: &str, exec: Option<&str>, graph_dir: &Path) -> Result<PathBuf, String> {
    let path = match exec {
        Some(e) => {
            let p = Path::new(e);
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                graph_dir.join(p)
            }
        }
        None => builtin(plugin)?,
    };
    if !is_executable(&path) {
        return Err(format!(
            "plugin executable {} does not exist or is not executable",
            path.display()
        ));
    }
    Ok(path)
}

/// The marked executable `name` in the plugin directory.
fn builtin(name: &str) -> Result<PathBuf, String> {
    let dir = plugin_dir();
    let path = dir.join(name);
    let names_a_file = !name.is_empty() && !name.contains('/') && name != "." && name != "..";
    if !names_a_file || !is_executable(&path) {
        return Err(format!(
            "unknown plugin {name:?}: no executable of that name in {} (plugins there: {}; \
             build the workspace with cargo build --release, or give `exec = \"path\"`)",
            dir.display(),
            list_or_none(&discover_names(&dir))
        ));
    }
    if !carries_mark(&path) {
        return Err(format!(
            "{} is not a vtt plugin: it carries no {PLUGIN_SECTION} mark of the node SDK \
             (a program of another kind runs with `exec = \"path\"`)",
            path.display()
        ));
    }
    Ok(path)
}

fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

/// True when the executable at `path` holds the SDK's mark (read from its section table,
/// not by running it).
pub fn carries_mark(path: &Path) -> bool {
    let Ok(f) = File::open(path) else {
        return false;
    };
    let cache = object::ReadCache::new(f);
    let Ok(obj) = object::File::parse(&cache) else {
        return false;
    };
    obj.section_by_name(PLUGIN_SECTION)
        .and_then(|s| s.data().ok())
        .is_some_and(|d| d == PLUGIN_MARK)
}

/// The names of the plugins in `dir`, sorted: marked executables other than `vtt` and its
/// verbs.
fn discover_names(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return vec![];
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n != "vtt" && !n.starts_with("vtt-"))
        .filter(|n| {
            let p = dir.join(n);
            is_executable(&p) && carries_mark(&p)
        })
        .collect();
    names.sort();
    names
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p)
        .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        .unwrap_or(false)
}

/// Runs `exe --describe` and parses its descriptor.
pub fn describe(exe: &Path) -> Result<PluginDescriptor, String> {
    let mut child = Command::new(exe)
        .arg("--describe")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run {} --describe: {e}", exe.display()))?;
    let start = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if start.elapsed() > DESCRIBE_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!(
                    "{} --describe did not answer within {} s",
                    exe.display(),
                    DESCRIBE_TIMEOUT.as_secs()
                ));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(format!("{} --describe: {e}", exe.display())),
        }
    }
    let out = child
        .wait_with_output()
        .map_err(|e| format!("{} --describe: {e}", exe.display()))?;
    if !out.status.success() {
        return Err(format!(
            "{} --describe failed ({}): {}",
            exe.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        format!(
            "{} --describe printed no valid descriptor: {e}",
            exe.display()
        )
    })
}

/// Every plugin in the plugin directory, with its descriptor or why it could not be
/// described.
pub fn discover() -> Vec<(String, Result<PluginDescriptor, String>)> {
    let dir = plugin_dir();
    discover_names(&dir)
        .into_iter()
        .map(|name| {
            let d = describe(&dir.join(&name));
            (name, d)
        })
        .collect()
}

/// The serde name of a unit enum value (`float`, `task`, ...).
fn serde_name<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|j| j.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Human-readable listing of one descriptor (for `vtt plugins`).
pub fn render(d: &PluginDescriptor) -> String {
    let mut s = format!(
        "{} ({}, {}): {}\n",
        d.name,
        d.kind,
        serde_name(&d.lifetime),
        d.summary
    );
    for (dir, ports) in [("in ", &d.inputs), ("out", &d.outputs)] {
        for p in ports {
            s += &format!(
                "  {dir} {:<12} {} [{}]: {}\n",
                p.name, p.message, p.pattern, p.doc
            );
        }
    }
    for p in &d.params {
        let range = match (p.min, p.max) {
            (Some(a), Some(b)) => format!(" in [{a}, {b}]"),
            _ if !p.choices.is_empty() => format!(" one of {:?}", p.choices),
            _ => String::new(),
        };
        s += &format!(
            "  param {} ({}, default {}{range}): {}\n",
            p.name,
            serde_name(&p.ty),
            p.default,
            p.doc
        );
    }
    s
}
