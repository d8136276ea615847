//! The Python SDK's message classes (`runtime/python/vtt_node/messages.py`) are generated from
//! the Rust types, never edited, and lay every message out as the Rust types do: size,
//! alignment and each field's offset and size, read from Python's own `ctypes`.

use std::process::Command;

use vtt_tests::*;

fn messages_py() -> std::path::PathBuf {
    workspace().join("runtime/python/vtt_node/messages.py")
}

#[test]
fn the_shipped_python_messages_are_the_generated_ones() {
    let o = run_vtt(&["schemas", "--python"]);
    assert!(o.status.success());
    let shipped = std::fs::read_to_string(messages_py()).unwrap();
    assert!(
        String::from_utf8_lossy(&o.stdout) == shipped,
        "runtime/python/vtt_node/messages.py differs from the Rust types: run `vtt schemas --python > runtime/python/vtt_node/messages.py`"
    );
}

/// Every structure of the module as JSON: type name, size, alignment, fields.
const CTYPES_LAYOUTS: &str = r#"
import ctypes, importlib.util, json, sys
spec = importlib.util.spec_from_file_location("messages", sys.argv[1])
m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)
out = []
for c in vars(m).values():
    if isinstance(c, type) and issubclass(c, ctypes.Structure) and c is not ctypes.Structure:
        fields = [{"name": n, "offset": getattr(c, n).offset, "size": getattr(c, n).size}
                  for n, _ in c._fields_]
        out.append({"type_name": c.type_name(), "size": ctypes.sizeof(c),
                    "align": ctypes.alignment(c), "fields": fields})
print(json.dumps(out))
"#;

#[test]
fn python_ctypes_lay_every_message_out_as_rust_does() {
    let o = Command::new("python3")
        .args(["-c", CTYPES_LAYOUTS])
        .arg(messages_py())
        .output()
        .expect("python3 (its standard library has ctypes)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let python: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rust = run_vtt(&["schemas"]);
    let mut rust: serde_json::Value = serde_json::from_slice(&rust.stdout).unwrap();
    for layout in rust.as_array_mut().unwrap() {
        for f in layout["fields"].as_array_mut().unwrap() {
            f.as_object_mut().unwrap().remove("ty");
        }
    }
    assert_eq!(python, rust);
    assert_eq!(rust.as_array().unwrap().len(), 12, "every wire type");
}

/// The directory of a Python that has iceoryx2's bindings (`VTT_IOX_PYTHON`, else `python3`
/// on PATH), or `None` after saying why the Python-node part does not run (a failure with
/// `VTT_REQUIRE_IOX_PYTHON`, as .ci/run sets).
fn iceoryx2_python() -> Option<String> {
    let python = std::env::var("VTT_IOX_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&python)
        .args(["-c", "import iceoryx2, sys; print(sys.executable)"])
        .output()
        .ok()
        .filter(|o| o.status.success());
    match ok {
        Some(o) => {
            let exe = String::from_utf8_lossy(&o.stdout).trim().to_string();
            Some(std::path::Path::new(&exe).parent()?.display().to_string())
        }
        None => {
            let why = format!("{python} cannot import iceoryx2 (pip install iceoryx2==0.10.0)");
            assert!(
                std::env::var_os("VTT_REQUIRE_IOX_PYTHON").is_none(),
                "{why}"
            );
            eprintln!("{why}: the Python node tests were NOT run");
            None
        }
    }
}

/// `vtt launch GRAPH` with `bin` first on PATH (a script's `#!/usr/bin/env python3` finds
/// that Python).
fn python_launch(bin: &str, graph: &std::path::Path, out: &std::path::Path) -> Command {
    let mut cmd = launch_command(graph, out, &[]);
    let path = std::env::var("PATH").unwrap_or_default();
    cmd.env("PATH", format!("{bin}:{path}"));
    cmd
}

/// [`python_launch`] of the Python-listener graph.
fn listener_launch(bin: &str, out: &std::path::Path) -> Command {
    python_launch(
        bin,
        &workspace().join("graphs/holes-listener-python.toml"),
        out,
    )
}

#[test]
fn a_python_listener_hears_the_whole_plan() {
    let Some(bin) = iceoryx2_python() else { return };
    let out = scratch("python-listener");
    let o = listener_launch(&bin, &out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let heard = read_json(&out.join("listener-python.json"));
    let plan = read_json(&out.join("plan.json"));
    let frames = plan["trajectory"]["frames"].as_array().unwrap();
    assert_eq!(heard["trajectory"].as_u64(), Some(frames.len() as u64));
    assert_eq!(heard["last_t"], frames.last().unwrap()["t"]);
    let sequence = plan["sequence"].as_array().unwrap().len() as u64;
    assert_eq!(heard["sequence"].as_u64(), Some(sequence));
    assert_eq!(heard["tree"], plan["stats"]["tree_size"]);
    let summary = read_json(&out.join("summary.json"));
    let node = &summary["nodes"]["listen"];
    assert_eq!(node["exit_code"], 0);
    let total = frames.len() as u64 + sequence + plan["stats"]["tree_size"].as_u64().unwrap();
    assert_eq!(
        node["msgs_in"].as_u64(),
        Some(total),
        "its counters reached the launcher"
    );
    assert_clean(&out);
}

#[test]
fn a_killed_python_node_is_named_like_any_other() {
    let Some(bin) = iceoryx2_python() else { return };
    let out = scratch("python-killed");
    let mut launcher = listener_launch(&bin, &out).spawn().unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let pid = loop {
        if let Some(p) = node_pid(launcher.id(), "listen") {
            break p;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the listener never started"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    assert!(!launcher.wait().unwrap().success(), "the launch failed");
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["failed_node"], "listen");
    let error = summary["error"].as_str().unwrap();
    assert!(
        error.contains("node `listen` (listener-python) failed"),
        "{error}"
    );
    assert_clean(&out);
}

#[test]
fn a_python_client_asks_the_real_statics_server() {
    let Some(bin) = iceoryx2_python() else { return };
    let dir = scratch("python-statics");
    let graph = dir.join("graph.toml");
    let probe = workspace().join("examples/python/statics_probe.py");
    let text = format!(
        "[terrain]\ngenerator = \"flat\"\n\n[[node]]\nid = \"statics\"\nplugin = \"statics-socp\"\n\n[[node]]\nid = \"probe\"\nplugin = \"statics-probe-python\"\nexec = \"{}\"\nparams = {{ burst = 200 }}\n",
        probe.display()
    );
    std::fs::write(&graph, text).unwrap();
    let out = dir.join("out");
    let o = python_launch(&bin, &graph, &out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = read_json(&out.join("statics-probe-python.json"));
    assert_eq!(r["status"], 0, "the nominal pose stands");
    // REFERENCE.md: W = 30 kg x 9.81 m/s^2; three vertical reactions of W/3, the six side
    // members at -30.037 N and the top face's three at +10.012 N.
    let weight = 30.0 * 9.81;
    for reaction in r["reactions"].as_array().unwrap().iter().take(3) {
        let z = reaction[2].as_f64().unwrap();
        assert!(
            (z - weight / 3.0).abs() < 1e-4 * weight,
            "normal reaction {z} N"
        );
    }
    let mut forces: Vec<f64> = (r["member_forces"].as_array().unwrap().iter())
        .map(|f| f.as_f64().unwrap())
        .collect();
    forces.sort_by(f64::total_cmp);
    assert!(
        forces[..6].iter().all(|f| (f + 30.037).abs() < 1e-3),
        "{forces:?}"
    );
    assert!(
        forces[9..].iter().all(|f| (f - 10.012).abs() < 1e-3),
        "{forces:?}"
    );
    assert_eq!(r["round_trip_us"]["n"], 200);
    assert_clean(&out);
}

#[test]
fn the_python_page_shows_the_tested_example() {
    let page = std::fs::read_to_string(workspace().join("docs/python-nodes.md")).unwrap();
    let example = std::fs::read_to_string(workspace().join("examples/python/listener.py")).unwrap();
    let block = format!("```python\n{example}```\n");
    assert!(
        page.contains(&block),
        "docs/python-nodes.md must show examples/python/listener.py as it is"
    );
}
