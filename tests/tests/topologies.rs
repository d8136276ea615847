//! Trusses other than the octahedron, end to end through real processes on holes: each named
//! topology that rolls plans and its plan verifies against the graph it was made with; the
//! ones that cannot roll are refused before any search, with the reason.

use std::path::Path;
use vtt_tests::*;

/// Launches holes with `set` overrides; the output directory.
fn holes(name: &str, graph: &str, set: &[String]) -> (std::process::Output, std::path::PathBuf) {
    let out = scratch(&format!("truss_{name}")).join("out");
    let extra: Vec<&str> = set.iter().flat_map(|s| ["--set", s.as_str()]).collect();
    (launch(Path::new(graph), &out, &extra), out)
}

/// `vtt verify` of `out` judged by `graph` ([robot], [constraints], terrain): clean.
fn verifies(out: &Path, graph: &Path, members: usize) {
    let v = run_vtt(&[
        "verify",
        out.to_str().unwrap(),
        "--graph",
        graph.to_str().unwrap(),
        "--json",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
    assert!(v.status.success() && report["total"] == 0, "{report}");
    let csv = std::fs::read_to_string(out.join("lengths.csv")).unwrap();
    let header: Vec<String> = (1..=members).map(|m| format!("L{m}")).collect();
    assert_eq!(
        csv.lines().next(),
        Some(format!("t,{}", header.join(",")).as_str())
    );
    let plan = read_json(&out.join("plan.json"));
    for f in plan["trajectory"]["frames"].as_array().unwrap() {
        assert_eq!(f["lengths"].as_array().unwrap().len(), members);
        assert_eq!(f["member_forces"].as_array().unwrap().len(), members);
    }
}

#[test]
fn the_trusses_that_roll_plan_on_holes_and_verify() {
    for (name, members) in [
        ("pentagonal-bipyramid", 15),
        ("snub-disphenoid", 18),
        ("triaugmented-triangular-prism", 21),
        ("gyroelongated-square-bipyramid", 24),
    ] {
        let (o, out) = holes(
            name,
            "graphs/holes.toml",
            &[format!("robot.topology=\"{name}\"")],
        );
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let graph = out.join("graph.toml");
        let written = std::fs::read_to_string(&graph).unwrap();
        assert!(
            written.contains(&format!("topology = \"{name}\"")),
            "{written}"
        );
        verifies(&out, &graph, members);
        assert_eq!(read_json(&out.join("plan.json"))["robot"]["topology"], name);
    }
}

/// The shipped icosahedron graph plans and verifies, and its recording draws the 30 members
/// in every frame.
#[test]
fn the_icosahedron_plans_and_its_recording_shows_thirty_members() {
    let graph = "graphs/holes-icosahedron.toml";
    let (o, out) = holes("icosahedron", graph, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    verifies(&out, &workspace().join(graph), 30);
    let frames = read_json(&out.join("plan.json"))["trajectory"]["frames"]
        .as_array()
        .unwrap()
        .len();
    let r = vtt_viz::inspect::Recording::read_rrd(&out.join("recording.rrd")).unwrap();
    assert_eq!(r.strips("robot/members"), vec![30; frames]);
}

#[test]
fn the_trusses_that_cannot_roll_are_refused_before_any_search() {
    for (name, reason) in [
        (
            "tetrahedron",
            "tetrahedron: no roll keeps Table I without tipping: from face (0, 1, 2) over edge \
             (1, 2): while node 3 lands no free node is left to hold the centre of mass",
        ),
        (
            "triangular-bipyramid",
            "triangular-bipyramid: cannot travel: every face it can reach rolls over one edge \
             only",
        ),
    ] {
        let (o, out) = holes(
            name,
            "graphs/holes.toml",
            &[format!("robot.topology=\"{name}\"")],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name} planned");
        // The planner and MPT refuse it alike, whichever is first.
        assert!(
            err.contains("node `mpt` (mpt-primitive) failed")
                || err.contains("node `planner` (planner-prt) failed"),
            "{name}: {err}"
        );
        assert!(!err.contains("exhausted"), "{name}: {err}");
        assert!(err.contains(reason), "{name}: {err}");
        assert!(!out.join("plan.json").exists());
    }
}
