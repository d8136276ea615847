//! `vtt launch` end to end: real processes over iceoryx2, supervision, isolation, cleanup.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use vtt_tests::*;

fn probe_graph(dir: &Path, seed: u64, hold: f64, fail: bool, extra: &str) -> PathBuf {
    let probe = bin_dir().join("terrain-probe");
    let g = format!(
        r#"
[terrain]
generator = "holes"
seed = {seed}

[[node]]
id = "terrain"
plugin = "terrain-slope"

[[node]]
id = "probe"
plugin = "terrain-probe"
exec = "{}"
params = {{ hold_seconds = {hold:.1}, fail = {fail} }}
{extra}
"#,
        probe.display()
    );
    let path = dir.join("graph.toml");
    std::fs::write(&path, g).unwrap();
    path
}

/// Runs `vtt launch graph --out out` to its end.
fn launch_to_end(graph: &Path, out: &Path) -> std::process::Output {
    vtt()
        .args([
            "launch",
            graph.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap()
}

fn start_launch(graph: &Path, out: &Path) -> Child {
    vtt()
        .args([
            "launch",
            graph.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn wait_for(what: &str, limit: Duration, mut f: impl FnMut() -> bool) {
    let t = Instant::now();
    while !f() {
        assert!(t.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn terrain_reaches_a_consumer_process_over_iceoryx2() {
    let dir = scratch("launch_e2e");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 0.0, false, "");
    let o = launch_to_end(&g, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let probe = read_json(&out.join("probe.json"));
    let obj = std::fs::read_to_string(out.join("terrain.obj")).unwrap();
    // The consumer got exactly the mesh the terrain node wrote.
    let v = obj.lines().filter(|l| l.starts_with("v ")).count();
    let f = obj.lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(probe["vertices"], v);
    assert_eq!(probe["triangles"], f);
    assert!(
        probe["excluded"].as_u64().unwrap() > 0,
        "holes have steep walls"
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["success"], true);
    assert_eq!(summary["nodes"]["terrain"]["msgs_out"], 2);
    assert_eq!(summary["nodes"]["probe"]["msgs_in"], 2);
    assert_eq!(summary["nodes"]["probe"]["status"], "exited 0");
    assert!(out.join("logs/probe.log").exists());
    assert_clean(&out);
}

#[test]
fn two_launches_at_once_do_not_see_each_other() {
    let (d1, d2) = (scratch("launch_two_a"), scratch("launch_two_b"));
    let g1 = probe_graph(&d1, 1, 1.0, false, "");
    let g2 = probe_graph(&d2, 2, 1.0, false, "");
    let (o1, o2) = (d1.join("out"), d2.join("out"));
    let a = start_launch(&g1, &o1);
    let b = start_launch(&g2, &o2);
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let (p1, p2) = (
        read_json(&o1.join("probe.json")),
        read_json(&o2.join("probe.json")),
    );
    // Each consumer got its own launch's terrain (different seeds, different meshes).
    let obj1 = std::fs::read_to_string(o1.join("terrain.obj")).unwrap();
    let obj2 = std::fs::read_to_string(o2.join("terrain.obj")).unwrap();
    assert_ne!(obj1, obj2);
    assert_ne!(p1["bounds"], p2["bounds"]);
    let s1 = read_json(&o1.join("summary.json"));
    let s2 = read_json(&o2.join("summary.json"));
    assert_ne!(s1["iox_prefix"], s2["iox_prefix"]);
    assert_clean(&o1);
    assert_clean(&o2);
}

/// Waits until the probe of the launch run by `launcher` has received the terrain.
fn running_probe(launcher: u32, out: &Path) -> u32 {
    let mut pid = None;
    wait_for(
        "the probe to receive the terrain",
        Duration::from_secs(20),
        || {
            pid = node_pid(launcher, "probe");
            pid.is_some() && out.join("probe.json").exists()
        },
    );
    pid.unwrap()
}

#[test]
fn a_killed_node_is_named_and_the_graph_stops() {
    let dir = scratch("launch_kill");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 60.0, false, "");
    let child = start_launch(&g, &out);
    let pid = running_probe(child.id(), &out);
    let killed = Instant::now();
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    let o = child.wait_with_output().unwrap();
    assert!(
        killed.elapsed() < Duration::from_secs(5),
        "{:?}",
        killed.elapsed()
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("node `probe` (terrain-probe) failed: signal 9"),
        "{err}"
    );
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["failed_node"], "probe");
    assert_eq!(
        summary["nodes"]["terrain"]["status"], "exited 0",
        "stopped cleanly"
    );
    assert_clean(&out);
}

#[test]
fn a_failing_node_shows_its_last_log_lines() {
    let dir = scratch("launch_fail");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 0.0, true, "");
    let o = launch_to_end(&g, &out);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("node `probe` (terrain-probe) failed: exit code 1: probe asked to fail"),
        "{err}"
    );
    assert!(err.contains("| [ERROR] probe asked to fail"), "{err}");
    assert_clean(&out);
}

#[test]
fn restart_on_failure_is_bounded() {
    let dir = scratch("launch_restart");
    let out = dir.join("out");
    let g = probe_graph(
        &dir,
        1,
        0.0,
        true,
        "restart = \"on-failure\"\nmax_restarts = 2",
    );
    let o = launch_to_end(&g, &out);
    assert!(!o.status.success());
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["nodes"]["probe"]["restarts"], 2);
    assert_clean(&out);
}

#[test]
fn a_node_past_its_timeout_fails_the_launch() {
    let dir = scratch("launch_timeout");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 60.0, false, "timeout = 1.0");
    let t = Instant::now();
    let o = launch_to_end(&g, &out);
    assert!(t.elapsed() < Duration::from_secs(10));
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("node `probe` (terrain-probe) failed: exceeded its timeout of 1 s"),
        "{err}"
    );
    assert_clean(&out);
}

#[test]
fn ctrl_c_stops_the_whole_graph() {
    let dir = scratch("launch_sigint");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 60.0, false, "");
    let child = start_launch(&g, &out);
    running_probe(child.id(), &out);
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let t = Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(t.elapsed() < Duration::from_secs(5));
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("interrupted"));
    let summary = read_json(&out.join("summary.json"));
    // Both nodes honoured the stop request and exited cleanly.
    assert_eq!(summary["nodes"]["probe"]["status"], "exited 0");
    assert_eq!(summary["nodes"]["terrain"]["status"], "exited 0");
    assert_clean(&out);
}

#[test]
fn a_signal_outside_any_wait_is_a_clean_stop() {
    // A node busy computing before its first wait (here: asleep for 3 s) must take SIGINT as
    // a stop request, not die of it: the SDK installs the handler when the node starts.
    let dir = scratch("launch_sigint_busy");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 0.0, false, "");
    let text = std::fs::read_to_string(&g).unwrap();
    std::fs::write(
        &g,
        text.replace("fail = false }", "fail = false, busy_seconds = 3.0 }"),
    )
    .unwrap();
    let child = start_launch(&g, &out);
    let mut pid = None;
    wait_for("the probe to start", Duration::from_secs(10), || {
        pid = node_pid(child.id(), "probe");
        pid.is_some()
    });
    // Past the SDK's start-up (well inside the 3 s of work).
    std::thread::sleep(Duration::from_millis(800));
    unsafe { libc::kill(pid.unwrap() as i32, libc::SIGINT) };
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["nodes"]["probe"]["status"], "exited 0");
    assert_clean(&out);
}

#[test]
fn sigkill_of_the_launcher_takes_the_children_and_the_next_launch_cleans_up() {
    let dir = scratch("launch_sigkill");
    let out = dir.join("out");
    let g = probe_graph(&dir, 1, 60.0, false, "");
    let child = start_launch(&g, &out);
    let launcher = child.id();
    let probe = running_probe(launcher, &out);
    let terrain = node_pid(launcher, "terrain").expect("terrain node runs");
    let stale: Vec<String> = vtt_files()
        .into_iter()
        .filter(|f| f.contains(&format!("vtt{launcher}_")) || f.contains(&format!("/{launcher}_")))
        .collect();
    assert!(!stale.is_empty(), "a running launch has files");
    unsafe { libc::kill(launcher as i32, libc::SIGKILL) };
    let _ = child.wait_with_output();
    wait_for("children to die", Duration::from_secs(2), || {
        !is_alive(probe) && !is_alive(terrain)
    });
    // The next launch removes what the dead one left.
    let out2 = dir.join("out2");
    let g2 = probe_graph(&dir, 1, 0.0, false, "");
    let o = Command::new(bin_dir().join("vtt"))
        .args([
            "launch",
            g2.to_str().unwrap(),
            "--out",
            out2.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in stale {
        assert!(!Path::new(&f).exists(), "{f} left behind");
    }
}

#[test]
fn the_out_dir_holds_the_graph_as_run_and_it_plans_the_same_again() {
    let dir = scratch("graph_as_run");
    let (first, again) = (dir.join("first"), dir.join("again"));
    let seed = ["--set", "terrain.seed=3", "--set", "plan.seed=3"];
    let o = launch(Path::new("graphs/holes.toml"), &first, &seed);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = first.join("graph.toml");
    let text = std::fs::read_to_string(&written).unwrap();
    assert!(text.contains("seed = 3"), "the overrides are in it: {text}");
    // Run from another directory, the written graph alone makes the same plan.
    let o = vtt()
        .current_dir(&dir)
        .args(["launch", written.to_str().unwrap(), "--quiet", "--out"])
        .arg(&again)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan = |out: &Path| {
        let p = read_json(&out.join("plan.json"));
        format!("{}{}", p["sequence"], p["trajectory"])
    };
    assert_eq!(plan(&first), plan(&again));
    assert_clean(&again);
}
