//! One graph across two hosts, honestly separated on one machine: two launches with their
//! own iceoryx2 namespaces (no shared memory in common), linked only by Zenoh on loopback.

use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

use vtt_tests::*;

/// A free loopback TCP port (bound, then released for Zenoh to take).
fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").port()
}

/// The overrides that put the graph's two hosts on loopback port `port`.
fn on_port(port: u16) -> Vec<String> {
    vec![
        format!("hosts.workstation.listen=[\"tcp/127.0.0.1:{port}\"]"),
        format!("hosts.robot.connect=[\"tcp/127.0.0.1:{port}\"]"),
    ]
}

/// `vtt launch graph --host host --out out` with `set`, started.
fn start(graph: &Path, host: &str, out: &Path, set: &[String]) -> Child {
    let mut cmd = vtt();
    cmd.current_dir(workspace())
        .args(["launch", graph.to_str().unwrap(), "--quiet", "--host", host])
        .args(["--out", out.to_str().unwrap()]);
    for s in set {
        cmd.args(["--set", s]);
    }
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd.spawn().expect("start vtt")
}

/// Both hosts of `graph` launched with `set`, outputs in `dir/ws` and `dir/robot`, run to
/// their end: (workstation, robot).
fn run_split(graph: &Path, dir: &Path, set: &[String]) -> (Output, Output) {
    let w = start(graph, "workstation", &dir.join("ws"), set);
    let r = start(graph, "robot", &dir.join("robot"), set);
    (w.wait_with_output().unwrap(), r.wait_with_output().unwrap())
}

/// Both hosts ended well.
fn assert_both_succeeded((w, r): &(Output, Output)) {
    assert!(r.status.success(), "robot: {}", stderr(r));
    assert!(w.status.success(), "workstation: {}", stderr(w));
}

/// `graphs/holes.toml` on this host alone, outputs in `out`.
fn holes_on_one_host(out: &Path) {
    let o = run_vtt(&[
        "launch",
        "graphs/holes.toml",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A plan's JSON without what timing decides.
fn untimed(v: &serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Object(m) => (m.iter())
            .filter(|(k, _)| !k.ends_with("_s") && *k != "statics_round_trips")
            .map(|(k, v)| (k.clone(), untimed(v)))
            .collect(),
        serde_json::Value::Array(a) => a.iter().map(untimed).collect(),
        other => other.clone(),
    }
}

#[test]
fn holes_split_across_two_hosts_plans_the_one_host_plan() {
    let dir = scratch("hosts_holes");
    let graph = workspace().join("graphs/holes-two-hosts.toml");
    let set = on_port(free_port());
    let (ws, robot) = (dir.join("ws"), dir.join("robot"));
    // The robot first: it waits for the workstation it connects to.
    let r = start(&graph, "robot", &robot, &set);
    std::thread::sleep(Duration::from_millis(300));
    let w = start(&graph, "workstation", &ws, &set);
    assert_both_succeeded(&(w.wait_with_output().unwrap(), r.wait_with_output().unwrap()));
    let one = dir.join("one");
    holes_on_one_host(&one);
    let (split, whole) = (
        read_json(&robot.join("plan.json")),
        read_json(&one.join("plan.json")),
    );
    assert_eq!(
        untimed(&split),
        untimed(&whole),
        "the split plan is the one-host plan"
    );
    let lengths = |d: &PathBuf| std::fs::read_to_string(d.join("lengths.csv")).unwrap();
    assert_eq!(lengths(&robot), lengths(&one));
    // The judge, on the terrain the workstation wrote.
    std::fs::copy(ws.join("terrain.obj"), robot.join("terrain.obj")).unwrap();
    let v = run_vtt(&[
        "verify",
        robot.to_str().unwrap(),
        "--graph",
        graph.to_str().unwrap(),
    ]);
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stdout));
    // What crossed: every sequence polygon the planner sent arrived, and the mesh.
    let (a, b) = (
        read_json(&ws.join("summary.json")),
        read_json(&robot.join("summary.json")),
    );
    let (sent, got) = (&a["bridge"]["sent"], &b["bridge"]["received"]);
    for svc in ["planner/sequence", "terrain/vertices", "terrain/triangles"] {
        assert!(sent[svc].as_u64() > Some(0), "{svc}: {a}");
        assert_eq!(sent[svc], got[svc], "{svc}");
    }
    // ... and every trajectory frame went back to the workstation's view.
    let (sent, got) = (&b["bridge"]["sent"], &a["bridge"]["received"]);
    let frames = split["trajectory"]["frames"].as_array().unwrap().len() as u64;
    assert_eq!(sent["mpt/trajectory"].as_u64(), Some(frames));
    assert_eq!(got["mpt/trajectory"].as_u64(), Some(frames));
    assert_eq!(
        a["nodes"].as_object().unwrap().len(),
        4,
        "terrain, statics, planner, viz"
    );
    assert_eq!(
        b["nodes"].as_object().unwrap().len(),
        2,
        "statics-robot, mpt"
    );
    assert_clean(&ws);
    assert_clean(&robot);
}

/// A workstation with the terrain and a robot with a probe that reads it and holds `hold` s.
fn probe_graph(dir: &Path, resolution: f64, hold: f64, wait_s: f64) -> PathBuf {
    let g = format!(
        r#"
[terrain]
generator = "holes"
resolution = {resolution}

[hosts.workstation]
default = true
listen = ["tcp/127.0.0.1:7447"]
wait_s = {wait_s:.1}

[hosts.robot]
connect = ["tcp/127.0.0.1:7447"]
wait_s = {wait_s:.1}

[[node]]
id = "terrain"
plugin = "terrain-none"

[[node]]
id = "probe"
plugin = "terrain-probe"
exec = "{}"
host = "robot"
params = {{ hold_seconds = {hold:.1} }}
"#,
        bin_dir().join("terrain-probe").display()
    );
    let path = dir.join("split.toml");
    std::fs::write(&path, g).unwrap();
    path
}

#[test]
fn a_million_triangles_cross_whole_with_their_header() {
    let dir = scratch("hosts_mesh");
    // 30 m x 20 m at 0.0346 m: 867 x 578 cells, two triangles each.
    let graph = probe_graph(&dir, 0.0346, 0.0, 30.0);
    let set = on_port(free_port());
    assert_both_succeeded(&run_split(&graph, &dir, &set));
    let robot = dir.join("robot");
    let probe = read_json(&robot.join("probe.json"));
    let triangles = probe["triangles"].as_u64().unwrap();
    assert_eq!(triangles, 2 * 867 * 578, "{probe}");
    assert_eq!(probe["vertices"], 868 * 579, "{probe}");
    // The probe rebuilt the mesh from the header and the slices: the field's extent.
    let hi = f64s(&probe["bounds"][1]);
    assert!(
        hi[0] > 29.99 && hi[0] <= 30.0 && hi[1] > 19.99 && hi[1] <= 20.0,
        "{probe}"
    );
    let summary = read_json(&robot.join("summary.json"));
    let latency = &summary["bridge"]["latency_ms"]["terrain/triangles"];
    eprintln!("mesh of {triangles} triangles crossed in {latency} ms");
    assert_eq!(latency["messages"], 1);
    // The probe held the mesh it rebuilt (f64 vertices, u32 triangles): its peak resident
    // set, as the launcher read it at the probe's exit, is at least those bytes.
    let mesh_kib = (868 * 579 * 24 + 2 * 867 * 578 * 12) / 1024;
    let rss = summary["nodes"]["probe"]["peak_rss_kib"].as_u64().unwrap();
    assert!(
        rss >= mesh_kib && rss < 2 << 20,
        "probe {rss} KiB, mesh {mesh_kib} KiB"
    );
    let peak = &summary["peak_rss"];
    let launcher = peak["launcher_kib"].as_u64().unwrap();
    assert_eq!(peak["graph_kib"].as_u64(), Some(launcher + rss), "{peak}");
}

#[test]
fn a_lost_host_is_named_within_2_s_and_nothing_is_left() {
    let dir = scratch("hosts_lost");
    let graph = probe_graph(&dir, 0.25, 60.0, 30.0);
    let set = on_port(free_port());
    let (ws, robot) = (dir.join("ws"), dir.join("robot"));
    let mut w = start(&graph, "workstation", &ws, &set);
    let mut r = start(&graph, "robot", &robot, &set);
    // The robot has the mesh and holds it: its part is running when it is killed.
    let until = Instant::now() + Duration::from_secs(30);
    while !robot.join("probe.json").exists() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        robot.join("probe.json").exists(),
        "the probe never got the mesh"
    );
    let killed = Instant::now();
    r.kill().unwrap();
    let status = r.wait().unwrap();
    assert!(!status.success());
    let mut exited = None;
    while exited.is_none() && killed.elapsed() < Duration::from_secs(10) {
        exited = w.try_wait().unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    let took = killed.elapsed();
    let Some(st) = exited else {
        let _ = w.kill();
        panic!("the workstation did not notice the lost robot in 10 s");
    };
    let out = w.wait_with_output().unwrap();
    assert!(!st.success());
    let err = stderr(&out);
    assert!(
        err.contains("host robot was lost (it carried: terrain/vertices, terrain/triangles)"),
        "{err}"
    );
    assert!(
        took < Duration::from_secs(2),
        "named and stopped after {took:?}"
    );
    assert_clean(&ws);
    // The killed side's launcher cleaned nothing; the next launch's start removes it.
    let pid = r.id();
    holes_on_one_host(&dir.join("next"));
    let theirs: Vec<String> = (vtt_files().into_iter())
        .filter(|f| f.contains(&format!("vtt{pid}_")) || f.contains(&format!("/{pid}_")))
        .collect();
    assert!(theirs.is_empty(), "{theirs:?}");
}

#[test]
fn a_stopped_host_stops_the_other_and_both_clean_up() {
    let dir = scratch("hosts_stopped");
    let graph = probe_graph(&dir, 0.25, 60.0, 30.0);
    let set = on_port(free_port());
    let (ws, robot) = (dir.join("ws"), dir.join("robot"));
    let w = start(&graph, "workstation", &ws, &set);
    let r = start(&graph, "robot", &robot, &set);
    let until = Instant::now() + Duration::from_secs(30);
    while !robot.join("probe.json").exists() && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    let stopped = Instant::now();
    // SAFETY: a signal to our own child.
    unsafe { libc::kill(r.id() as i32, libc::SIGTERM) };
    let (r, w) = (r.wait_with_output().unwrap(), w.wait_with_output().unwrap());
    let took = stopped.elapsed();
    assert!(!r.status.success() && !w.status.success());
    let err = stderr(&w);
    assert!(
        err.contains("host robot failed: interrupted: the graph was stopped"),
        "{err}"
    );
    assert!(took < Duration::from_secs(5), "both stopped after {took:?}");
    assert_clean(&ws);
    assert_clean(&robot);
}

#[test]
fn a_host_that_never_comes_is_named_after_wait_s() {
    let dir = scratch("hosts_never");
    let graph = probe_graph(&dir, 0.25, 0.0, 1.0);
    let ws = dir.join("ws");
    let t = Instant::now();
    let o = start(&graph, "workstation", &ws, &on_port(free_port()))
        .wait_with_output()
        .unwrap();
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("host robot never came: waited 1 s"), "{err}");
    assert!(t.elapsed() < Duration::from_secs(10));
    assert_clean(&ws);
}

#[test]
fn check_says_what_crosses_and_refuses_statics_across_hosts() {
    let o = run_vtt(&["check", "graphs/holes-two-hosts.toml"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        out.contains("host robot: nodes statics-robot, mpt; sends mpt/refusal -> workstation"),
        "{out}"
    );
    assert!(
        out.contains("receives planner/sequence <- workstation, terrain/vertices <- workstation"),
        "{out}"
    );
    let check = |set: &[&str]| {
        let mut a = vec!["check", "graphs/holes-two-hosts.toml"];
        for s in set {
            a.extend(["--set", s]);
        }
        run_vtt(&a)
    };
    let o = check(&["node.mpt.inputs.statics=\"statics.statics\""]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("node.mpt.inputs.statics: node `mpt` on host robot asks statics/statics on host workstation: request-response does not cross hosts"), "{}", stderr(&o));
    let o = check(&["node.mpt.host=\"moon\""]);
    assert!(
        stderr(&o).contains("no [hosts.moon] (hosts: robot, workstation)"),
        "{}",
        stderr(&o)
    );
    let o = check(&["hosts.workstation.listen=[\"tcp/0.0.0.0:7447\"]"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout)
        .contains("warning: hosts.workstation.listen: tcp/0.0.0.0:7447 is beyond loopback"));
    let o = check(&["hosts.robot.connect=[\"udp/1.2.3.4\"]"]);
    assert!(
        stderr(&o).contains("is not a Zenoh endpoint (tcp/<address>:<port> or tls/"),
        "{}",
        stderr(&o)
    );
}

/// PEM files in `dir`: a certificate authority `ca` and, per host, a certificate it signs for
/// `127.0.0.1` and `localhost` (valid from yesterday to tomorrow) and its key. Paths by host:
/// `[hosts.<host>.tls]` as an inline TOML table.
fn certificates(dir: &Path, ca: &str, hosts: &[&str]) -> Vec<String> {
    use rcgen::{BasicConstraints, CertificateParams, IsCa, Issuer, KeyPair, SanType};
    let day = std::time::Duration::from_secs(86_400);
    let now = std::time::SystemTime::now();
    let valid = |p: &mut CertificateParams| {
        p.not_before = (now - day).into();
        p.not_after = (now + day).into();
    };
    let mut params = CertificateParams::new(Vec::new()).unwrap();
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    valid(&mut params);
    let ca_key = KeyPair::generate().unwrap();
    let ca_pem = params.self_signed(&ca_key).unwrap().pem();
    let issuer = Issuer::new(params, ca_key);
    let ca_path = dir.join(format!("{ca}.pem"));
    std::fs::write(&ca_path, ca_pem).unwrap();
    let mut tables = Vec::new();
    for host in hosts {
        let mut p = CertificateParams::new(vec!["localhost".into()]).unwrap();
        (p.subject_alt_names).push(SanType::IpAddress([127, 0, 0, 1].into()));
        valid(&mut p);
        let key = KeyPair::generate().unwrap();
        let cert = p.signed_by(&key, &issuer).unwrap();
        let (cert_path, key_path) = (
            dir.join(format!("{ca}-{host}.pem")),
            dir.join(format!("{ca}-{host}-key.pem")),
        );
        std::fs::write(&cert_path, cert.pem()).unwrap();
        std::fs::write(&key_path, key.serialize_pem()).unwrap();
        tables.push(format!(
            "hosts.{host}.tls={{ ca = {:?}, cert = {:?}, key = {:?} }}",
            ca_path.display().to_string(),
            cert_path.display().to_string(),
            key_path.display().to_string()
        ));
    }
    tables
}

/// The overrides that link the two hosts by TLS on loopback port `port`.
fn on_tls_port(port: u16) -> Vec<String> {
    vec![
        format!("hosts.workstation.listen=[\"tls/127.0.0.1:{port}\"]"),
        format!("hosts.robot.connect=[\"tls/127.0.0.1:{port}\"]"),
    ]
}

#[test]
fn over_mutual_tls_the_split_plans_the_one_host_plan() {
    let dir = scratch("hosts_tls");
    let graph = workspace().join("graphs/holes-two-hosts.toml");
    let mut set = on_tls_port(free_port());
    set.extend(certificates(&dir, "ca", &["workstation", "robot"]));
    let o = run_vtt(&[&["check", graph.to_str().unwrap()][..], &sets(&set)].concat());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("; mutual TLS"),
        "{out}{}",
        stderr(&o)
    );
    assert!(!out.contains("warning"), "{out}");
    assert_both_succeeded(&run_split(&graph, &dir, &set));
    let (ws, robot, one) = (dir.join("ws"), dir.join("robot"), dir.join("one"));
    holes_on_one_host(&one);
    let plan = |d: &Path| untimed(&read_json(&d.join("plan.json")));
    assert_eq!(
        plan(&robot),
        plan(&one),
        "the plan over TLS is the one-host plan"
    );
    assert_clean(&ws);
    assert_clean(&robot);
}

#[test]
fn over_tls_a_host_whose_certificate_another_ca_signed_is_refused() {
    let dir = scratch("hosts_tls_stranger");
    let graph = probe_graph(&dir, 0.25, 0.0, 3.0);
    // Each host has its TLS files, but from two authorities: neither trusts the other.
    let mut set = on_tls_port(free_port());
    set.extend(certificates(&dir, "ours", &["workstation"]));
    set.extend(certificates(&dir, "theirs", &["robot"]));
    let (w, r) = run_split(&graph, &dir, &set);
    let (ws, robot) = (dir.join("ws"), dir.join("robot"));
    for (o, other) in [(&w, "robot"), (&r, "workstation")] {
        assert!(!o.status.success());
        let err = stderr(o);
        assert!(
            err.contains(&format!("host {other} never came: waited 3 s")),
            "{err}"
        );
        assert!(err.contains("over TLS a host is refused unless its certificate is signed"));
    }
    assert!(!robot.join("probe.json").exists(), "no mesh crossed");
    assert_clean(&ws);
    assert_clean(&robot);
}

#[test]
fn check_refuses_a_tls_endpoint_without_its_files() {
    let dir = scratch("hosts_tls_check");
    let graph = workspace().join("graphs/holes-two-hosts.toml");
    let check =
        |set: &[String]| run_vtt(&[&["check", graph.to_str().unwrap()][..], &sets(set)].concat());
    let o = check(&on_tls_port(7447));
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("hosts.workstation.listen: tls/127.0.0.1:7447: a tls/ endpoint needs [hosts.workstation.tls] (ca, cert, key)"), "{err}");
    std::fs::write(dir.join("plain.txt"), "not a certificate").unwrap();
    let missing = dir.join("missing.pem");
    let mut set = on_tls_port(7447);
    set.push(format!(
        "hosts.workstation.tls={{ ca = {:?}, cert = {:?}, key = {:?} }}",
        missing.display().to_string(),
        dir.join("plain.txt").display().to_string(),
        missing.display().to_string()
    ));
    let err = stderr(&check(&set));
    assert!(
        err.contains("hosts.workstation.tls.ca: cannot read"),
        "{err}"
    );
    assert!(
        err.contains("hosts.workstation.tls.cert:") && err.contains("is not a PEM file"),
        "{err}"
    );
}

/// `--set` before each override.
fn sets(set: &[String]) -> Vec<&str> {
    set.iter().flat_map(|s| ["--set", s.as_str()]).collect()
}
