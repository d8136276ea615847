//! The shipped graphs, launched end to end as real processes.

use vtt_tests::*;

fn launch_with(graph: &str, out: &std::path::Path, set: &[&str]) -> std::process::Output {
    let extra: Vec<&str> = set.iter().flat_map(|s| ["--set", s]).collect();
    launch(std::path::Path::new(graph), out, &extra)
}

fn check_sequence(out: &std::path::Path, goal: [f64; 2]) -> serde_json::Value {
    let seq = read_json(&out.join("sequence.json"));
    let s = seq["sequence"].as_array().unwrap();
    assert!(s.len() >= 12, "a dozen or more rolling steps: {}", s.len());
    let feet =
        |i: usize| -> Vec<[f64; 3]> { serde_json::from_value(s[i]["feet"].clone()).unwrap() };
    let nodes =
        |i: usize| -> Vec<u64> { serde_json::from_value(s[i]["ground_nodes"].clone()).unwrap() };
    for i in 1..s.len() {
        let shared = (0..3)
            .filter(|&k| {
                (0..3).any(|j| feet(i)[j] == feet(i - 1)[k] && nodes(i)[j] == nodes(i - 1)[k])
            })
            .count();
        assert_eq!(shared, 2, "polygon {i} shares an edge with the one before");
    }
    // The last polygon holds the goal.
    let f = feet(s.len() - 1);
    let inside = (0..3).all(|k| {
        let (a, b) = (f[k], f[(k + 1) % 3]);
        (b[0] - a[0]) * (goal[1] - a[1]) - (b[1] - a[1]) * (goal[0] - a[0]) >= -1e-9
    });
    assert!(inside, "goal in the last polygon");
    seq
}

#[test]
fn every_shipped_graph_plans_through_real_processes() {
    for g in PLANNED_IN_DETAIL {
        let dir = scratch(&format!("graph_{g}"));
        let out = dir.join("out");
        let o = launch_with(&format!("graphs/{g}.toml"), &out, &[]);
        assert!(
            o.status.success(),
            "{g}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let seq = check_sequence(&out, [27.0, 10.0]);
        let s = read_json(&out.join("summary.json"));
        assert_eq!(s["success"], true);
        // Every tree polygon and every sequence polygon went out over iceoryx2, and the
        // planner's statics questions all reached the statics process.
        let tree = seq["tree_size"].as_u64().unwrap();
        let len = seq["sequence"].as_array().unwrap().len() as u64;
        let planner_trips = seq["statics_round_trips"].as_u64().unwrap();
        assert_eq!(
            s["nodes"]["planner"]["msgs_out"].as_u64().unwrap(),
            tree + len + planner_trips,
            "{g}"
        );
        // The statics process answered the planner's and the trajectory's questions, the
        // trajectory's mostly in batches.
        let plan = read_json(&out.join("plan.json"));
        assert_eq!(plan["format"], "vtt-plan/1");
        // The plan says what made it: this build and the graph's generator and seed.
        let source = &plan["source"];
        assert_eq!(source["vtt_version"], env!("CARGO_PKG_VERSION"));
        let graph = std::fs::read_to_string(out.join("graph.toml")).unwrap();
        let graph: toml::Table = toml::from_str(&graph).unwrap();
        let generator = graph["terrain"]["generator"].as_str().unwrap();
        assert_eq!(source["terrain"]["generator"], generator, "{g}");
        let seed = graph["terrain"]
            .get("seed")
            .and_then(|s| s.as_integer())
            .unwrap_or(0);
        assert_eq!(source["terrain"]["seed"], seed, "{g}");
        if let Some(rev) = source.get("git_revision") {
            assert_eq!(rev.as_str().map(str::len), Some(40), "{g}: {rev}");
        }
        let mpt_trips = plan["stats"]["statics_round_trips"].as_u64().unwrap();
        assert_eq!(
            s["nodes"]["statics"]["msgs_in"].as_u64().unwrap(),
            planner_trips + mpt_trips,
            "{g}"
        );
        let mpt_calls = plan["stats"]["statics_calls"].as_u64().unwrap();
        assert!(
            mpt_trips * 10 < mpt_calls,
            "{g}: {mpt_trips} round trips for {mpt_calls} questions"
        );
        // Every trajectory frame went out over iceoryx2.
        let frames = plan["trajectory"]["frames"].as_array().unwrap().len() as u64;
        assert_eq!(
            s["nodes"]["mpt"]["msgs_out"].as_u64().unwrap(),
            frames + mpt_trips
        );
        assert_eq!(plan["stats"]["steps"].as_u64().unwrap() + 1, len);
        // lengths.csv: t,L1..L12, one row per frame.
        let csv = std::fs::read_to_string(out.join("lengths.csv")).unwrap();
        assert!(csv.starts_with("t,L1,L2,L3,L4,L5,L6,L7,L8,L9,L10,L11,L12\n"));
        assert_eq!(csv.lines().count() as u64, frames + 1);
        // The independent check finds nothing.
        let v = run_vtt(&["verify", out.to_str().unwrap(), "--json"]);
        let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
        assert!(v.status.success() && report["total"] == 0, "{g}: {report}");
    }
}

#[test]
fn swapping_the_planner_is_one_override() {
    let dir = scratch("graph_astar");
    let out = dir.join("out");
    let o = launch_with(
        "graphs/holes.toml",
        &out,
        &[
            "node.planner.plugin=planner-astar",
            "node.statics.plugin=statics-pyramid",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let seq = check_sequence(&out, [27.0, 10.0]);
    assert_eq!(seq["planner"], "planner-astar");
}

/// The paper's PRT is one override too, and its plan verifies.
#[test]
fn the_papers_prt_is_one_override() {
    let out = scratch("graph_paper_prt").join("out");
    let mode = "node.planner.params.planner-prt.mode=\"paper\"";
    let o = launch_with("graphs/holes.toml", &out, &[mode]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    check_sequence(&out, [27.0, 10.0]);
    let graph = std::fs::read_to_string(out.join("graph.toml")).unwrap();
    assert!(graph.contains("mode = \"paper\""), "{graph}");
    let v = run_vtt(&["verify", out.to_str().unwrap(), "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
    assert!(v.status.success() && report["total"] == 0, "{report}");
}

#[test]
fn an_unreachable_goal_fails_the_launch_with_the_reason() {
    let dir = scratch("graph_unreachable");
    let out = dir.join("out");
    let o = launch_with("graphs/holes.toml", &out, &["plan.goal=[45.0, 10.0]"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("node `planner` (planner-prt) failed") && err.contains("outside the terrain"),
        "{err}"
    );
}

#[test]
fn a_killed_statics_server_is_restarted_and_the_plan_still_verifies() {
    let dir = scratch("graph_statics_restart");
    let out = dir.join("out");
    let child = vtt()
        .current_dir(workspace())
        .args([
            "launch",
            "graphs/holes.toml",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .args([
            "--set",
            "node.statics.restart=\"on-failure\"",
            "--set",
            "node.mpt.params.statics_timeout_s=1.0",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let launcher = child.id();
    // Kill the statics server while the trajectory is being made (the planner is done).
    let t = std::time::Instant::now();
    while !out.join("sequence.json").exists() {
        assert!(t.elapsed().as_secs() < 30, "planner did not finish");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let pid = node_pid(launcher, "statics").expect("statics runs");
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["nodes"]["statics"]["restarts"], 1);
    let v = run_vtt(&["verify", out.to_str().unwrap(), "--json"]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
}

/// The shipped graphs launched by `every_shipped_graph_plans_through_real_processes`.
const PLANNED_IN_DETAIL: [&str; 6] = [
    "holes",
    "spikes",
    "hills",
    "holes-no-tc",
    "spikes-no-tc",
    "hills-no-tc",
];

/// The shipped graphs that plan and verify with either statics plugin.
const PLANNED: [&str; 11] = [
    "holes",
    "spikes",
    "hills",
    "fbm-smooth",
    "fbm-medium",
    "fbm-rough",
    "stairs",
    "stairs-15",
    "stairs-35",
    "rubble",
    "wall-gap",
];

/// The shipped graphs with no way across, and what the launch must say.
const REFUSED: [(&str, &str); 2] = [
    (
        "trench",
        "exhausted: every polygon reachable from the start was tried",
    ),
    ("ditch", "the planner found no other sequence: exhausted"),
];

/// The shipped graphs launched by other test files: the Python ones (`python.rs`), the
/// icosahedron's (`topologies.rs`), the online one (`online.rs`), the two-host one (`hosts.rs`).
const LAUNCHED_ELSEWHERE: [&str; 5] = [
    "holes-python",
    "holes-listener-python",
    "holes-icosahedron",
    "holes-online",
    "holes-two-hosts",
];

#[test]
fn every_shipped_graph_is_launched_by_the_suite() {
    let mut shipped: Vec<String> = std::fs::read_dir(workspace().join("graphs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    shipped.sort();
    let launched: Vec<&str> = (PLANNED_IN_DETAIL.iter().chain(&PLANNED))
        .chain(REFUSED.iter().map(|(g, _)| g))
        .chain(&LAUNCHED_ELSEWHERE)
        .copied()
        .collect();
    let missing: Vec<&String> = shipped
        .iter()
        .filter(|g| !launched.contains(&g.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "shipped graphs no test launches: {missing:?}"
    );
    let unknown: Vec<&&str> = launched
        .iter()
        .filter(|g| !shipped.iter().any(|s| s == *g))
        .collect();
    assert!(unknown.is_empty(), "listed but not shipped: {unknown:?}");
}

/// Ground with no way across is refused as exhausted, with the refused steps named where
/// MPT refused some, and the launch leaves no plan.
#[test]
fn every_graph_with_no_way_across_is_refused_for_its_reason() {
    for (g, reason) in REFUSED {
        let out = scratch(&format!("graph_refused_{g}")).join("out");
        let o = launch_with(&format!("graphs/{g}.toml"), &out, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{g} planned");
        assert!(err.contains(reason), "{g}: {err}");
        assert!(!out.join("plan.json").exists(), "{g} left a plan.json");
    }
}

/// `vtt verify` judges any valid equilibrium: every shipped graph that plans, with either statics
/// plugin, verifies clean.
#[test]
fn every_graph_verifies_with_either_statics_plugin() {
    for plugin in ["statics-socp", "statics-pyramid"] {
        for g in PLANNED {
            let out = scratch(&format!("graph_{plugin}_{g}")).join("out");
            let set = format!("node.statics.plugin={plugin}");
            let o = launch_with(&format!("graphs/{g}.toml"), &out, &[&set]);
            assert!(
                o.status.success(),
                "{g}, {plugin}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let v = run_vtt(&["verify", out.to_str().unwrap(), "--json"]);
            let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
            assert!(
                v.status.success() && report["total"] == 0,
                "{g}, {plugin}: {report}"
            );
        }
    }
}
