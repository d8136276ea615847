//! Shared helpers of the end-to-end tests: where the built binaries are, running `vtt`, and
//! reading what a launch left.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use vtt_node::transport::ROOT_PARENT;

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// The directory holding `vtt` and every plugin, built once per test process with the same
/// profile as the tests (so `cargo test --release` tests release binaries).
pub fn bin_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().expect("test exe");
        // target/<profile>/deps/<test>
        let dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("target/<profile>")
            .to_path_buf();
        let release = dir.file_name().is_some_and(|n| n == "release");
        let mut cmd = Command::new(env!("CARGO"));
        cmd.current_dir(workspace())
            .args(["build", "--workspace", "--bins"]);
        // Without the variables cargo sets for this test (`CARGO_PKG_NAME`, ...): `ring`'s build
        // script watches them, and with them this build and a `cargo build` from the shell
        // rebuilt ring and Rerun in turn.
        for (k, _) in std::env::vars_os() {
            let k = k.to_string_lossy();
            let per_test = [
                "CARGO_PKG_",
                "CARGO_MANIFEST_",
                "CARGO_BIN_",
                "CARGO_CRATE_",
            ];
            if per_test.iter().any(|p| k.starts_with(p))
                || ["CARGO_PRIMARY_PACKAGE", "CARGO_TARGET_TMPDIR"].contains(&&*k)
            {
                cmd.env_remove(&*k);
            }
        }
        if release {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build");
        assert!(
            status.success(),
            "cargo build of the workspace binaries failed"
        );
        dir
    })
}

/// A `vtt` command.
pub fn vtt() -> Command {
    Command::new(bin_dir().join("vtt"))
}

/// Runs `vtt args...` in the workspace and returns its output.
pub fn run_vtt(args: &[&str]) -> Output {
    vtt()
        .current_dir(workspace())
        .args(args)
        .output()
        .expect("run vtt")
}

/// `vtt launch GRAPH --out OUT --quiet EXTRA...`, run from the workspace root.
pub fn launch(graph: &Path, out: &Path, extra: &[&str]) -> Output {
    launch_command(graph, out, extra).output().expect("run vtt")
}

/// The command of [`launch`], for callers that spawn it or change its environment.
pub fn launch_command(graph: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut cmd = vtt();
    cmd.current_dir(workspace())
        .arg("launch")
        .arg(graph)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(extra);
    cmd
}

/// A fresh empty directory under the target dir for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = workspace().join("target").join("test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// Parses a JSON file; a `plan.json` must also conform to the shipped schema.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.file_name().is_some_and(|n| n == "plan.json") {
        let wrong = plan_schema_errors(&value);
        assert!(wrong.is_empty(), "{}: {}", path.display(), wrong.join("; "));
    }
    value
}

/// Where `plan` departs from the shipped JSON Schema of `plan.json`
/// (`docs/plan.schema.json`), one message per departure; empty when it conforms.
pub fn plan_schema_errors(plan: &serde_json::Value) -> Vec<String> {
    static VALIDATOR: std::sync::OnceLock<jsonschema::Validator> = std::sync::OnceLock::new();
    let validator = VALIDATOR.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/plan.schema.json");
        jsonschema::validator_for(&read_json(Path::new(path)))
            .unwrap_or_else(|e| panic!("{path} is not a JSON Schema: {e}"))
    });
    validator
        .iter_errors(plan)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect()
}

/// Entries of /dev/shm and of the iceoryx2 root parent that belong to vtt launches.
pub fn vtt_files() -> Vec<String> {
    let mut out = Vec::new();
    for dir in ["/dev/shm", ROOT_PARENT] {
        if let Ok(rd) = std::fs::read_dir(dir) {
            for e in rd.flatten() {
                let path = e.path();
                let n = e.file_name().to_string_lossy().to_string();
                if path != std::path::Path::new(ROOT_PARENT)
                    && (dir != "/dev/shm" || n.starts_with("vtt"))
                {
                    out.push(format!("{dir}/{n}"));
                }
            }
        }
    }
    out
}

/// Files of the launch with iceoryx2 `prefix` (read from its summary.json).
pub fn files_of_prefix(prefix: &str) -> Vec<String> {
    let pid_nonce = prefix.trim_start_matches("vtt").trim_end_matches('_');
    vtt_files()
        .into_iter()
        .filter(|f| f.contains(prefix) || f.ends_with(pid_nonce))
        .collect()
}

/// Live (not zombie) pids whose environment contains `needle`.
fn pids_with_env(needle: &str) -> Vec<u32> {
    let mut out = Vec::new();
    let me = std::process::id();
    let Ok(rd) = std::fs::read_dir("/proc") else {
        return out;
    };
    for e in rd.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if pid == me {
            continue;
        }
        let Ok(env) = std::fs::read(e.path().join("environ")) else {
            continue;
        };
        if String::from_utf8_lossy(&env).contains(needle) && is_alive(pid) {
            out.push(pid);
        }
    }
    out
}

/// Node processes of the launch whose iceoryx2 prefix is `prefix` (their spec files live in
/// that launch's root directory).
pub fn processes_of_prefix(prefix: &str) -> Vec<u32> {
    let pid_nonce = prefix.trim_start_matches("vtt").trim_end_matches('_');
    pids_with_env(&format!("{ROOT_PARENT}/{pid_nonce}/"))
}

/// The pid of node `id` of the launch run by launcher `launcher`, if it is alive.
pub fn node_pid(launcher: u32, id: &str) -> Option<u32> {
    pids_with_env(&format!("{ROOT_PARENT}/{launcher}_"))
        .into_iter()
        .find(|&p| {
            std::fs::read(format!("/proc/{p}/environ"))
                .map(|e| String::from_utf8_lossy(&e).contains(&format!("/specs/{id}.json")))
                .unwrap_or(false)
        })
}

/// True while `pid` exists and is not a zombie.
pub fn is_alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            !s.rsplit(')')
                .next()
                .is_some_and(|r| r.trim_start().starts_with('Z'))
        })
        .unwrap_or(false)
}

/// Asserts that the launch whose `summary.json` is in `out` left nothing behind: no leftovers
/// reported, no file of its iceoryx2 prefix, no process of it alive.
pub fn assert_clean(out: &Path) {
    let summary = read_json(&out.join("summary.json"));
    let prefix = summary["iox_prefix"]
        .as_str()
        .expect("iox_prefix in summary");
    assert_eq!(summary["leftovers"], serde_json::json!([]));
    assert!(
        files_of_prefix(prefix).is_empty(),
        "{:?}",
        files_of_prefix(prefix)
    );
    assert!(processes_of_prefix(prefix).is_empty());
}

/// The numbers of a JSON array.
pub fn f64s(v: &serde_json::Value) -> Vec<f64> {
    let items = v.as_array().expect("a JSON array");
    items
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// True when the tool that `var` (`VTT_REQUIRE_RERUN`, `VTT_REQUIRE_OMPL`, ...) stands for
/// must be there: `var` is set (.ci/run sets it once the tool is installed), or the suite
/// runs in CI (`CI=true`), where a test gated on a tool must never pass by skipping.
pub fn required(var: &str) -> bool {
    std::env::var_os(var).is_some() || std::env::var("CI").is_ok_and(|v| v == "true")
}

/// True when a `python3` runs here; else says which test does not run (a failure with
/// `VTT_REQUIRE_IOX_PYTHON`, as .ci/run sets). The Python examples are scripts run by
/// `#!/usr/bin/env python3`; a machine with only the Rust toolchain may have none.
pub fn python3_runs(what: &str) -> bool {
    let runs = std::process::Command::new("python3")
        .args(["-c", "pass"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !runs {
        let why = format!("no python3 on PATH: {what} NOT run");
        assert!(!required("VTT_REQUIRE_IOX_PYTHON"), "{why}");
        eprintln!("{why}");
    }
    runs
}

/// The directory of a Python that imports every one of `modules` (`VTT_IOX_PYTHON`, else
/// `python3` on PATH), or `None` after saying why the Python-node tests do not run (a failure
/// with `VTT_REQUIRE_IOX_PYTHON`, as .ci/run sets).
pub fn python_with(modules: &[&str]) -> Option<String> {
    let python = std::env::var("VTT_IOX_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = format!("import sys, {}; print(sys.executable)", modules.join(", "));
    let ok = std::process::Command::new(&python)
        .args(["-c", &script])
        .output()
        .ok()
        .filter(|o| o.status.success());
    match ok {
        Some(o) => {
            let exe = String::from_utf8_lossy(&o.stdout).trim().to_string();
            Some(Path::new(&exe).parent()?.display().to_string())
        }
        None => {
            let why = format!(
                "{python} cannot import {} (pip install iceoryx2==0.10.0 numpy==2.4.6)",
                modules.join(", ")
            );
            assert!(!required("VTT_REQUIRE_IOX_PYTHON"), "{why}");
            eprintln!("{why}: the Python node tests were NOT run");
            None
        }
    }
}

/// `cmd` with the directory `bin` first on its PATH (a script's `#!/usr/bin/env python3`
/// then finds that Python).
pub fn with_python(mut cmd: Command, bin: &str) -> Command {
    let path = std::env::var("PATH").unwrap_or_default();
    cmd.env("PATH", format!("{bin}:{path}"));
    cmd
}

/// Busy-loop processes (`sh` spinning), running until dropped: the load of a robot's shared
/// computer, for the reliability runs (`VTT_SOAK_LOAD=N`).
pub struct BusyLoad(Vec<std::process::Child>);

impl BusyLoad {
    /// `VTT_SOAK_LOAD` spinning processes (none when unset or 0).
    pub fn from_env() -> Self {
        let n: usize = std::env::var("VTT_SOAK_LOAD")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        let spin = || {
            std::process::Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .expect("spawn a busy loop")
        };
        Self((0..n).map(|_| spin()).collect())
    }

    /// Busy processes running.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True when there is no load.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl Drop for BusyLoad {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
