//! The planning loop through real processes: a step MPT refuses goes back to the planner, which
//! plans around it; when nothing is left, the launch fails with the true reason.

use std::time::{Duration, Instant};

use vtt_tests::*;

fn launch_with(graph: &str, out: &std::path::Path, set: &[&str]) -> std::process::Output {
    let extra: Vec<&str> = set.iter().flat_map(|s| ["--set", s]).collect();
    launch(std::path::Path::new(graph), out, &extra)
}

/// Stairs whose first sequence MPT refuses (seed 2: four of its steps cannot be revised):
/// the planner replans and the final plan passes `vtt verify`. Shortcuts off, so that the
/// routes after refusals roll back over steps made (with shortcuts, seed 2's go on from the
/// stance instead).
#[test]
fn a_refused_step_is_planned_around() {
    let out = scratch("replan_stairs").join("out");
    let o = launch_with(
        "graphs/stairs.toml",
        &out,
        &[
            "terrain.seed=2",
            "plan.seed=2",
            "record.enabled=true",
            "node.planner.params.shortcut=false",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan = read_json(&out.join("plan.json"));
    let replans = plan["stats"]["replans"].as_u64().unwrap();
    let refusals = plan["refusals"].as_array().unwrap();
    assert!(replans >= 1, "no refusal: {}", plan["stats"]);
    assert_eq!(refusals.len() as u64, replans);
    for r in refusals {
        assert!(!r["kinds"].as_array().unwrap().is_empty(), "{r}");
        let margin = r["kinds"][0]["margin"].as_f64().unwrap();
        assert!(margin < 0.0, "a refused step violates: {r}");
    }
    // Each side counts the loop in summary.json.
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(
        summary["nodes"]["mpt"]["counts"]["refusals"], replans,
        "{summary}"
    );
    assert_eq!(summary["nodes"]["planner"]["counts"]["replans"], replans);
    // The final sequence keeps the accepted part of the refused one.
    let seq = read_json(&out.join("sequence.json"));
    assert_eq!(seq["sequence_version"].as_u64(), Some(replans + 1));
    assert!(back_rolls_reverse_their_forward_step(&plan) >= 1);
    let v = run_vtt(&["verify", out.to_str().unwrap(), "--json"]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    assert!(
        plan_schema_errors(&plan).is_empty(),
        "{:?}",
        plan_schema_errors(&plan)
    );
    assert_clean(&out);
}

/// Every step i of `plan` that rolls straight back onto the polygon of step i - 1's start
/// (the same feet) is that step's frames in reverse order, from where the robot stands; how
/// many there are.
fn back_rolls_reverse_their_forward_step(plan: &serde_json::Value) -> usize {
    let frames = plan["trajectory"]["frames"].as_array().unwrap();
    let of_step = |k: usize| -> Vec<&serde_json::Value> {
        (frames.iter())
            .filter(|f| f["step"].as_u64() == Some(k as u64))
            .map(|f| &f["nodes"])
            .collect()
    };
    // A step's frames from its start pose: the step before's last frame, then its own.
    let whole = |k: usize| match k {
        0 => of_step(0),
        _ => [vec![*of_step(k - 1).last().unwrap()], of_step(k)].concat(),
    };
    let feet = |k: usize| &plan["sequence"][k]["feet"];
    let steps = plan["sequence"].as_array().unwrap().len() - 1;
    let mut back_rolls = 0;
    for i in (1..steps).filter(|&i| feet(i + 1) == feet(i - 1)) {
        let mut forward = whole(i - 1);
        forward.reverse();
        assert_eq!(
            of_step(i),
            forward[1..],
            "step {i} rolls back step {}",
            i - 1
        );
        back_rolls += 1;
    }
    back_rolls
}

/// No revision allowed on rough ground: every step with a violating frame is refused, until
/// MPT's `max_replans` or the planner's tree runs out; bounded, named, nothing left behind.
#[test]
fn a_graph_where_every_step_is_refused_fails_with_the_reason() {
    let out = scratch("replan_all_refused").join("out");
    let t = Instant::now();
    let o = launch_with(
        "graphs/stairs.toml",
        &out,
        &[
            "node.mpt.params.max_revisions=0",
            "node.mpt.params.max_replans=5",
        ],
    );
    assert!(t.elapsed() < Duration::from_secs(120));
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    // Whichever ends first: MPT's bound, or the planner's tree from where the robot stands.
    let bounded = err.contains("max_replans (5) reached")
        || err.contains("the planner found no other sequence");
    assert!(err.contains("MPT refused") && bounded, "{err}");
    assert!(!out.join("plan.json").exists());
    assert_clean(&out);
}

/// The planner killed while the loop runs (after its second sequence, with MPT still making
/// steps or waiting for the next): the launch fails naming the planner, nothing left behind.
#[test]
fn a_planner_killed_in_the_loop_is_named() {
    let out = scratch("replan_kill").join("out");
    let child = launch_command(
        std::path::Path::new("graphs/stairs.toml"),
        &out,
        &["--set", "terrain.seed=2", "--set", "plan.seed=2"],
    )
    .stdout(std::process::Stdio::piped())
    .stderr(std::process::Stdio::piped())
    .spawn()
    .unwrap();
    let launcher = child.id();
    let t = Instant::now();
    let version = || {
        let text = std::fs::read_to_string(out.join("sequence.json")).unwrap_or_default();
        let doc: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
        doc["sequence_version"].as_u64().unwrap_or(0)
    };
    while version() < 2 {
        assert!(t.elapsed() < Duration::from_secs(60), "no second sequence");
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = node_pid(launcher, "planner").expect("the planner runs");
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    let o = child.wait_with_output().unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("node `planner` (planner-prt) failed"), "{err}");
    assert_clean(&out);
}
