//! Plugin discovery: built-in plugins are executables beside `vtt`; an `exec = "path"` node
//! runs any other program. Either way the plugin describes itself with `--describe` (JSON).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use vtt_node::PluginDescriptor;

/// The plugins this workspace builds, in the order `vtt plugins` lists them.
pub const BUILTIN_PLUGINS: &[&str] = &[
    "terrain-slope",
    "terrain-none",
    "statics-socp",
    "statics-pyramid",
    "planner-prt",
    "planner-astar",
    "mpt-primitive",
    "viz-rerun",
];

/// Environment variable that overrides where built-in plugins are looked for.
pub const PLUGIN_DIR_ENV: &str = "VTT_PLUGIN_DIR";

/// How long a plugin may take to answer `--describe`.
const DESCRIBE_TIMEOUT: Duration = Duration::from_secs(10);

/// The directory of built-in plugin executables: `$VTT_PLUGIN_DIR`, else `vtt`'s own.
pub fn plugin_dir() -> PathBuf {
    if let Some(d) = std::env::var_os(PLUGIN_DIR_ENV) {
        return PathBuf::from(d);
    }
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The executable of a node: `exec` (relative to `graph_dir`) or the built-in `plugin`.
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
        None => {
            if !BUILTIN_PLUGINS.contains(&plugin) {
                return Err(format!(
                    "unknown plugin {plugin:?}; built-in plugins are {BUILTIN_PLUGINS:?} (or give `exec = \"path\"`)"
                ));
            }
            plugin_dir().join(plugin)
        }
    };
    if !is_executable(&path) {
        return Err(format!(
            "plugin executable {} does not exist or is not executable{}",
            path.display(),
            if exec.is_none() {
                " (build the workspace: cargo build --release)"
            } else {
                ""
            }
        ));
    }
    Ok(path)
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

/// Every built-in plugin found, with its descriptor or why it could not be described.
pub fn builtins() -> Vec<(String, Result<PluginDescriptor, String>)> {
    BUILTIN_PLUGINS
        .iter()
        .map(|name| {
            let d = resolve(name, None, Path::new(".")).and_then(|exe| describe(&exe));
            (name.to_string(), d)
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
