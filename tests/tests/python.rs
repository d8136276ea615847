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
