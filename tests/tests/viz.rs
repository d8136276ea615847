//! `viz-rerun` end to end: real launches whose recordings are read back and compared with the
//! plan they show, once saved to a file and once streamed live into a headless Rerun server.
//!
//! The Rerun CLI (`pip install rerun-sdk==0.36.3`) is needed for the server and for the
//! cross-check with Rerun's own `rrd verify` / `rrd stats`. Without it these parts are not
//! run and the test says so on stderr; with `VTT_REQUIRE_RERUN=1` (set by .ci/run) a missing
//! CLI fails the test instead.

use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use vtt_tests::*;
use vtt_viz::inspect::Recording;

/// The `rerun` CLI of the version the SDK links, or `None` (after saying why).
fn rerun_cli() -> Option<&'static str> {
    let ok = Command::new("rerun")
        .arg("--version")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).to_string());
    let why = match &ok {
        Some(v) if v.contains(vtt_viz::RERUN_VERSION) => return Some("rerun"),
        Some(v) => format!(
            "`rerun` on PATH is {}, not {}",
            v.trim(),
            vtt_viz::RERUN_VERSION
        ),
        None => "no `rerun` on PATH".to_string(),
    };
    let msg = format!(
        "{why}: the Rerun-CLI part of this test was NOT run (pip install rerun-sdk=={})",
        vtt_viz::RERUN_VERSION
    );
    if required("VTT_REQUIRE_RERUN") {
        panic!("{msg}");
    }
    eprintln!("NOTE: {msg}");
    None
}

/// A TCP port nothing listens on (the OS's pick, released at once).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Compares a recording with the plan, sequence and terrain a launch wrote into `out`.
fn assert_matches_plan(r: &Recording, out: &Path) {
    let plan = read_json(&out.join("plan.json"));
    let seq = read_json(&out.join("sequence.json"));
    let frames = plan["trajectory"]["frames"].as_array().unwrap();
    let triangles = std::fs::read_to_string(out.join("terrain.obj"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("f "))
        .count();
    assert_eq!(r.mesh_triangles("terrain"), vec![triangles]);
    assert!(r.is_static("terrain"));
    assert_eq!(
        r.entities_under("prt/tree").len() as u64,
        seq["tree_size"].as_u64().unwrap()
    );
    assert_eq!(
        r.strips("prt/sequence"),
        vec![seq["sequence"].as_array().unwrap().len()]
    );
    assert_eq!(r.rows("robot/members"), frames.len());
    assert_eq!(r.rows("robot/support"), frames.len());
    for m in [0usize, 7] {
        let s = r.series(&format!("plots/member_force/{m}"));
        assert_eq!(s.len(), frames.len());
        for ((t, v), f) in s.iter().zip(frames) {
            assert!((t - f["t"].as_f64().unwrap()).abs() < 1e-6);
            assert!((v - f["member_forces"][m].as_f64().unwrap()).abs() < 1e-9);
        }
    }
    // The vtt layout travels with the data, and the world is z up.
    let mut views: Vec<&str> = vtt_viz::layout::PLOT_VIEWS.to_vec();
    views.push(vtt_viz::layout::SCENE_VIEW);
    assert_eq!(
        r.blueprint_view_names(),
        views.into_iter().map(String::from).collect()
    );
    assert!(r.is_static(""), "view coordinates at the root");
    let margin = plan["constraints"]["stability_margin"].as_f64().unwrap();
    let st = r.series("plots/stability_margin");
    assert_eq!(st.len(), frames.len());
    assert!(st.iter().all(|(_, v)| *v >= margin - 1e-6));
}

/// Rerun's own tooling reads the file, and agrees with our reader on entities and rows.
fn rerun_reads(cli: &str, rrd: &Path, r: &Recording) {
    let verify = Command::new(cli)
        .args(["rrd", "verify"])
        .arg(rrd)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "rerun rrd verify: {}",
        String::from_utf8_lossy(&verify.stderr)
    );
    let stats = Command::new(cli)
        .args(["rrd", "stats"])
        .arg(rrd)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&stats.stdout).to_string();
    let field = |name: &str| -> usize {
        text.lines()
            .find_map(|l| l.strip_prefix(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("no {name} in rerun rrd stats:\n{text}"))
            .chars()
            .filter(char::is_ascii_digit) // thousands are grouped with a (thin) space
            .collect::<String>()
            .parse()
            .unwrap()
    };
    // Rerun counts the blueprint's entities and rows with the recording's.
    let (entities, rows) = r.counts();
    assert_eq!(field("num_entity_paths"), entities);
    assert_eq!(field("num_rows"), rows);
}

#[test]
fn save_mode_leaves_a_recording_of_the_plan() {
    let dir = scratch("viz_save");
    let out = dir.join("out");
    let o = launch(Path::new("graphs/holes.toml"), &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rrd = out.join("recording.rrd");
    let r = Recording::read_rrd(&rrd).unwrap();
    assert_matches_plan(&r, &out);
    if let Some(cli) = rerun_cli() {
        rerun_reads(cli, &rrd, &r);
    }
}

/// A `rerun` headless server that records to a file; killed when dropped.
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A headless Rerun server on `port` that saves what it receives to `live`, once it listens.
fn saving_server(cli: &str, port: u16, live: &Path) -> Server {
    let server = Server(
        Command::new(cli)
            .args(["--port", &port.to_string(), "--save"])
            .arg(live)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let t = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "rerun server did not listen"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    server
}

#[test]
fn connect_mode_streams_live_into_a_headless_server() {
    let Some(cli) = rerun_cli() else { return };
    let dir = scratch("viz_connect");
    let out = dir.join("out");
    let live = dir.join("live.rrd");
    let port = free_port();
    let mut server = saving_server(cli, port, &live);
    let url = format!("connect=rerun+http://127.0.0.1:{port}/proxy");
    let o = launch(Path::new("graphs/holes.toml"), &out, &["--viewer", &url]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !out.join("recording.rrd").exists(),
        "connect mode writes no file of its own"
    );
    // The viz node flushed before it exited; give the server a moment to write, then stop it.
    std::thread::sleep(Duration::from_secs(1));
    unsafe { libc::kill(server.0.id() as i32, libc::SIGINT) };
    let _ = server.0.wait();
    let r = Recording::read_rrd(&live).unwrap();
    assert_matches_plan(&r, &out);
}

/// No viewer at the `connect` URL: the plan is made all the same and the viz node says so.
#[test]
fn a_missing_viewer_never_holds_up_planning() {
    let dir = scratch("viz_no_viewer");
    let out = dir.join("out");
    let port = free_port();
    let url = format!("connect=rerun+http://127.0.0.1:{port}/proxy");
    let o = launch(
        Path::new("graphs/holes.toml"),
        &out,
        &[
            "--viewer",
            &url,
            "--set",
            "node.viz.params.flush_timeout_s=1.0",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("plan.json").exists());
    let log = std::fs::read_to_string(out.join("logs/viz.log")).unwrap();
    assert!(log.contains("no viewer answers"), "{log}");
    assert_clean(&out);
}

/// `spawn` with no `rerun` on PATH: a clear warning, and a recording is saved instead.
#[test]
fn spawn_without_a_viewer_falls_back_to_a_file() {
    let dir = scratch("viz_spawn_fallback");
    let out = dir.join("out");
    let o = launch_command(Path::new("graphs/holes.toml"), &out, &["--viewer", "spawn"])
        .env("PATH", "/usr/bin:/bin")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = std::fs::read_to_string(out.join("logs/viz.log")).unwrap();
    assert!(log.contains("no `rerun` viewer on PATH"), "{log}");
    let r = Recording::read_rrd(&out.join("recording.rrd")).unwrap();
    assert_matches_plan(&r, &out);
}

/// Local addresses (hex, as in /proc/net/tcp[6]) of the sockets listening on `port`.
fn listeners(port: u16) -> Vec<String> {
    let mut out = Vec::new();
    for table in ["/proc/net/tcp", "/proc/net/tcp6"] {
        let text = std::fs::read_to_string(table).unwrap_or_default();
        for line in text.lines().skip(1) {
            let cols: Vec<&str> = line.split_whitespace().collect();
            let Some((addr, p)) = cols.get(1).and_then(|a| a.split_once(':')) else {
                continue;
            };
            // State 0A is LISTEN.
            if cols.get(3) == Some(&"0A") && u16::from_str_radix(p, 16) == Ok(port) {
                out.push(addr.to_string());
            }
        }
    }
    out
}

/// A served recording not kept after the run (the default keeps it until Ctrl-C).
const LINGER_0: &str = "node.viz.params.linger_s=0";

#[test]
fn serve_listens_on_loopback_only_unless_told() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let out = scratch("viz_serve_loopback");
    let mut child = launch_command(
        Path::new("graphs/holes.toml"),
        &out,
        &["--viewer", &format!("serve={port}"), "--set", LINGER_0],
    )
    .spawn()
    .unwrap();
    let mut seen = Vec::new();
    while child.try_wait().unwrap().is_none() {
        seen.extend(listeners(port));
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(child.wait().unwrap().success());
    seen.sort();
    seen.dedup();
    // 127.0.0.1 in /proc's byte order; ::1 in tcp6.
    let loopback = ["0100007F", "00000000000000000000000001000000"];
    assert!(!seen.is_empty(), "the server never listened on {port}");
    assert!(
        seen.iter().all(|a| loopback.contains(&a.as_str())),
        "{seen:?}"
    );
    // Asked for every interface: it listens there, and the log says so.
    let out = scratch("viz_serve_exposed");
    let o = launch(
        Path::new("graphs/holes.toml"),
        &out,
        &[
            "--viewer",
            &format!("serve=0.0.0.0:{port}"),
            "--set",
            LINGER_0,
        ],
    );
    assert!(o.status.success());
    let log = std::fs::read_to_string(out.join("logs/viz.log")).unwrap();
    assert!(
        log.contains("0.0.0.0") && log.contains("reachable from other machines"),
        "{log}"
    );
}

/// A viewer that comes 10 s after the plan is done still gets the whole run: the launch stays
/// up holding the server until Ctrl-C, which then ends it as a success.
#[test]
fn serve_keeps_the_whole_run_for_a_viewer_that_comes_late() {
    let Some(cli) = rerun_cli() else { return };
    let dir = scratch("viz_linger");
    let out = dir.join("out");
    let port = free_port();
    // Killed when dropped, so that a failed assertion leaves no launch lingering.
    let mut launch = Server(
        launch_command(
            Path::new("graphs/holes.toml"),
            &out,
            &["--viewer", &format!("serve={port}")],
        )
        .spawn()
        .unwrap(),
    );
    let child = &mut launch.0;
    let log = out.join("logs/viz.log");
    let t = Instant::now();
    while !std::fs::read_to_string(&log).is_ok_and(|l| l.contains("the run is done")) {
        assert!(
            t.elapsed() < Duration::from_secs(180),
            "the run never finished"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the launch ended with the run"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(std::fs::read_to_string(&log)
        .unwrap()
        .contains("until Ctrl-C"));
    std::thread::sleep(Duration::from_secs(10));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the launch did not stay up"
    );
    // The download is live: it takes what the server holds, then follows it until it closes.
    let mut viewer = Server(
        Command::new(cli)
            .args([
                "download",
                &format!("rerun+http://127.0.0.1:{port}/proxy"),
                "-o",
            ])
            .arg(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let rrd = dir.join("output.rrd");
    let size = || std::fs::metadata(&rrd).map_or(0, |m| m.len());
    let mut last = (0, Instant::now());
    while last.0 == 0 || last.1.elapsed() < Duration::from_secs(3) {
        assert!(
            t.elapsed() < Duration::from_secs(300),
            "the download never settled"
        );
        if size() != last.0 {
            last = (size(), Instant::now());
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    assert!(
        child.wait().unwrap().success(),
        "Ctrl-C after the run is a normal end"
    );
    assert_eq!(read_json(&out.join("summary.json"))["success"], true);
    assert!(
        viewer.0.wait().unwrap().success(),
        "the download ends with the server"
    );
    let r = Recording::read_rrd(&dir.join("output.rrd")).unwrap();
    assert_matches_plan(&r, &out);
}

/// Python with Playwright (`VTT_BROWSER_PYTHON`) and Chromium (`/usr/bin/chromium` or
/// `$CHROMIUM`) for the browser test, or `None` after saying why; with
/// `VTT_REQUIRE_BROWSER=1` (set by .ci/run) their absence fails the test instead.
fn browser_python() -> Option<String> {
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    let python = std::env::var("VTT_BROWSER_PYTHON").ok();
    let playwright = python.as_ref().is_some_and(|py| {
        Command::new(py)
            .args(["-c", "import playwright.sync_api"])
            .status()
            .is_ok_and(|s| s.success())
    });
    let why = match (&python, playwright, Path::new(&chromium).exists()) {
        (Some(py), true, true) => return Some(py.clone()),
        (None, _, _) => "VTT_BROWSER_PYTHON is not set".to_string(),
        (Some(py), false, _) => format!("{py} has no playwright"),
        (_, _, false) => format!("no Chromium at {chromium}"),
    };
    let msg = format!(
        "{why}: the browser test was NOT run (apt install chromium; pip install playwright)"
    );
    if required("VTT_REQUIRE_BROWSER") {
        panic!("{msg}");
    }
    eprintln!("NOTE: {msg}");
    None
}

/// Waits (up to 60 s) for a line of `log` containing `marker`; returns that line.
fn wait_for_line(log: &Path, marker: &str, launch: &mut Child) -> String {
    let t = Instant::now();
    loop {
        let text = std::fs::read_to_string(log).unwrap_or_default();
        if let Some(l) = text.lines().find(|l| l.contains(marker)) {
            return l.to_string();
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no {marker:?} in {}",
            log.display()
        );
        assert!(
            launch.try_wait().unwrap().is_none(),
            "the launch ended: {text}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// `--viewer web`: the page the launch prints opens in a real headless Chromium during the
/// run, the recording streams into it from the gRPC server (counted by the browser's own
/// network events), both servers listen on loopback only, and Ctrl-C ends the launch and the
/// web viewer with it. The screenshot (docs/web-viewer.png is one) is left in the scratch dir.
#[test]
fn a_browser_opens_the_web_viewer_and_the_run_streams_in() {
    let Some(_) = rerun_cli() else { return };
    let Some(python) = browser_python() else {
        return;
    };
    let dir = scratch("viz_web");
    let out = dir.join("out");
    let (grpc, web) = (free_port(), free_port());
    let mut launch = Server(
        launch_command(
            Path::new("graphs/holes.toml"),
            &out,
            &[
                "--viewer",
                &format!("web={web}"),
                "--set",
                &format!("node.viz.params.port={grpc}"),
            ],
        )
        .spawn()
        .unwrap(),
    );
    let line = wait_for_line(&out.join("logs/viz.log"), "in a browser", &mut launch.0);
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap();
    assert!(
        url.starts_with(&format!("http://127.0.0.1:{web}/?url=")),
        "{line}"
    );
    let loopback = "0100007F";
    for port in [grpc, web] {
        let l = listeners(port);
        assert!(
            !l.is_empty() && l.iter().all(|a| a == loopback),
            "port {port}: {l:?}"
        );
    }
    // At least the terrain's vertex positions (3 x f32 per corner) must come through; the
    // terrain node writes its mesh whole (write, then rename) as the run begins.
    let obj = out.join("terrain.obj");
    let t = Instant::now();
    while !obj.exists() {
        assert!(t.elapsed() < Duration::from_secs(60), "no terrain.obj");
        std::thread::sleep(Duration::from_millis(50));
    }
    let triangles = std::fs::read_to_string(&obj)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("f "))
        .count() as u64;
    let shot = dir.join("web-viewer.png");
    let o = Command::new(&python)
        .arg(workspace().join("scripts/browser_watch.py"))
        .args([url, shot.to_str().unwrap(), "--min-bytes"])
        .arg((triangles * 36).to_string())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let seen: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let reads = seen["grpc_requests"].as_array().unwrap();
    assert!(
        reads.iter().any(|r| r
            .as_str()
            .unwrap()
            .ends_with("MessageProxyService/ReadMessages")),
        "{seen}"
    );
    assert!(
        seen["grpc_bytes"].as_u64().unwrap() >= triangles * 36,
        "{seen}"
    );
    assert!(std::fs::metadata(&shot).unwrap().len() > 10_000);
    let child = &mut launch.0;
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    assert!(child.wait().unwrap().success());
    assert!(
        listeners(web).is_empty(),
        "the web viewer outlived the launch"
    );
}

/// Live means live: tree polygons reach a connected viewer while the planner is still
/// searching, spread over the search, not in one batch at the end. The trench's search runs
/// for seconds (about 1 900 polygons, then exhausted); the viewer is a headless Rerun server
/// saving what it receives, and its file is copied whenever the planner has not yet said
/// that it is done.
#[test]
fn tree_polygons_reach_a_viewer_while_the_planner_searches() {
    let Some(cli) = rerun_cli() else { return };
    let dir = scratch("viz_live");
    let (out, live) = (dir.join("out"), dir.join("live.rrd"));
    let port = free_port();
    let mut server = saving_server(cli, port, &live);
    let url = format!("connect=rerun+http://127.0.0.1:{port}/proxy");
    let mut launch = Server(
        launch_command(Path::new("graphs/trench.toml"), &out, &["--viewer", &url])
            .spawn()
            .unwrap(),
    );
    let planner_log = out.join("logs/planner.log");
    let searching =
        || !std::fs::read_to_string(&planner_log).is_ok_and(|l| l.contains("exhausted"));
    // (seconds since the launch, copy of what the viewer had), taken while searching.
    let mut snaps = Vec::new();
    let mut search_end = None;
    let t = Instant::now();
    while launch.0.try_wait().unwrap().is_none() {
        let snap = dir.join(format!("snap-{}.rrd", snaps.len()));
        let before = searching();
        if before && std::fs::copy(&live, &snap).is_ok() && searching() {
            snaps.push((t.elapsed().as_secs_f64(), snap));
        } else if !before && search_end.is_none() {
            search_end = Some(t.elapsed().as_secs_f64());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    // The planner's last line may come with its exit, just before the launch ends.
    let search_end = search_end.unwrap_or(t.elapsed().as_secs_f64());
    assert!(!searching(), "the planner never said it was done");
    std::thread::sleep(Duration::from_secs(1));
    unsafe { libc::kill(server.0.id() as i32, libc::SIGINT) };
    let _ = server.0.wait();
    let total = Recording::read_rrd(&live)
        .unwrap()
        .entities_under("prt/tree")
        .len();
    assert!(total > 1000, "{total} tree polygons");
    // Polygons the viewer had at least half a second before the planner was done, in eight
    // copies spread over the search (each read decodes megabytes).
    let early: Vec<&(f64, PathBuf)> = snaps
        .iter()
        .filter(|(at, _)| *at < search_end - 0.5)
        .collect();
    let early: Vec<(f64, usize)> = (0..8)
        .filter_map(|k| early.get(k * early.len() / 8))
        .map(|(at, s)| {
            let r = Recording::read_rrd_prefix(s).unwrap();
            (*at, r.entities_under("prt/tree").len())
        })
        .collect();
    let mid: std::collections::BTreeSet<usize> = early
        .iter()
        .map(|&(_, k)| k)
        .filter(|&k| k > 0 && k < total)
        .collect();
    assert!(
        mid.len() >= 2,
        "(s, tree polygons the viewer had) during the search: {early:?} of {total} (done at {search_end:.1} s)"
    );
}
