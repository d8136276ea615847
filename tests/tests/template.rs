//! The plugin template (`examples/planner-greedy`) as a user meets it: the page that teaches
//! it shows the tested code, and the executable plans a shipped graph whose plan the judge
//! accepts.

use std::path::Path;

use vtt_tests::*;

/// The ```rust blocks of a markdown page, in order.
fn rust_blocks(page: &str) -> Vec<String> {
    page.split("```rust\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap_or_default().to_string())
        .collect()
}

#[test]
fn the_write_a_planner_page_shows_the_tested_code() {
    let root = workspace();
    let page = std::fs::read_to_string(root.join("docs/write-a-planner.md")).unwrap();
    let blocks = rust_blocks(&page);
    for (i, file) in ["src/lib.rs", "src/main.rs"].iter().enumerate() {
        let code = std::fs::read_to_string(root.join("examples/planner-greedy").join(file));
        assert_eq!(
            blocks.get(i),
            Some(&code.unwrap()),
            "{file} as the page shows it"
        );
    }
    let lines = |f: &str| {
        let p = root.join("examples/planner-greedy").join(f);
        std::fs::read_to_string(p).unwrap().lines().count()
    };
    assert!(
        lines("src/lib.rs") + lines("src/main.rs") < 80,
        "the template stays short"
    );
}

#[test]
fn the_template_planner_plans_a_shipped_graph_and_the_judge_accepts_it() {
    let out = scratch("template-greedy");
    // Found by name beside `vtt`: no list in the runtime names it.
    let graph = Path::new("graphs/holes.toml");
    let o = launch(
        graph,
        &out,
        &["--set", "node.planner.plugin=planner-greedy"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let seq = read_json(&out.join("sequence.json"));
    assert_eq!(seq["planner"], "planner-greedy");
    assert!(
        seq["sequence"].as_array().is_some_and(|s| s.len() > 5),
        "{seq}"
    );
    let out_s = out.to_str().unwrap();
    let v = run_vtt(&["verify", out_s, "--graph", "graphs/holes.toml", "--json"]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
    assert_eq!(report["total"], 0, "{report}");
    assert!(report["frames"].as_u64().unwrap() > 100, "{report}");
    assert_clean(&out);
}
