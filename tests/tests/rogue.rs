//! A rogue process publishes garbage where the planner's tree and sequence should come from:
//! the trajectory stage and the viewer refuse it by name, nothing panics, and the launch fails
//! cleanly naming the node that refused.

use vtt_tests::*;

#[test]
fn garbage_on_the_graph_is_refused_not_crashed_on() {
    for (garbage, reason) in [
        ("nan", "non-finite"),
        ("index", "out of range"),
        ("version", "schema version"),
    ] {
        let dir = scratch(&format!("rogue_{garbage}"));
        let out = dir.join("out");
        let graph = dir.join("graph.toml");
        std::fs::write(
            &graph,
            format!(
                r#"
[terrain]
generator = "flat"

[[node]]
id = "terrain"
plugin = "terrain-slope"

[[node]]
id = "statics"
plugin = "statics-socp"

[[node]]
id = "rogue"
plugin = "rogue-publisher"
exec = "{}"
params = {{ garbage = "{garbage}" }}

[[node]]
id = "mpt"
plugin = "mpt-primitive"

[[node]]
id = "viz"
plugin = "viz-rerun"
"#,
                bin_dir().join("rogue-publisher").display()
            ),
        )
        .unwrap();
        let o = launch(&graph, &out, &[]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{garbage}: the launch must fail");
        assert!(stderr.contains("mpt"), "{garbage}: {stderr}");
        assert!(
            stderr.contains(reason),
            "{garbage}: expected {reason:?} in {stderr}"
        );
        let s = read_json(&out.join("summary.json"));
        assert_eq!(
            s["nodes"]["mpt"]["exit_code"], 1,
            "{garbage}: a refusal, not a crash: {s}"
        );
        let viz = std::fs::read_to_string(out.join("logs/viz.log")).unwrap();
        assert!(viz.contains("refused a message"), "{garbage}: {viz}");
        for entry in std::fs::read_dir(out.join("logs")).unwrap() {
            let log = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            assert!(!log.contains("panicked"), "{garbage}: {log}");
        }
    }
}
