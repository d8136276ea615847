//! `vtt check` on graphs with each kind of error: every message names file, line, column and
//! field (or the `--set` that caused it), and the shipped graphs pass.

use vtt_tests::*;

const GOOD: &str = r#"[terrain]
generator = "flat"

[[node]]
id = "terrain"
plugin = "terrain-slope"
params = { keep_band_fraction = 0.3 }
"#;

fn check_text(name: &str, text: &str, set: &[&str]) -> (bool, String) {
    let dir = scratch(&format!("check_{name}"));
    let path = dir.join("g.toml");
    std::fs::write(&path, text).unwrap();
    let mut args = vec!["check".to_string(), path.display().to_string()];
    for s in set {
        args.push("--set".into());
        args.push(s.to_string());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = run_vtt(&args);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).replace(&path.display().to_string(), "g.toml"),
    )
}

fn probe_node() -> String {
    format!(
        "\n[[node]]\nid = \"probe\"\nplugin = \"terrain-probe\"\nexec = \"{}\"\n",
        bin_dir().join("terrain-probe").display()
    )
}

#[track_caller]
fn expect_error(name: &str, text: &str, set: &[&str], needle: &str) {
    let (ok, err) = check_text(name, text, set);
    assert!(!ok, "{name}: check passed");
    assert!(
        err.contains(needle),
        "{name}: expected {needle:?} in:\n{err}"
    );
}

#[test]
fn a_good_graph_passes() {
    let (ok, err) = check_text("good", GOOD, &[]);
    assert!(ok, "{err}");
    let (ok, err) = check_text("good_probe", &format!("{GOOD}{}", probe_node()), &[]);
    assert!(ok, "{err}");
}

#[test]
fn shipped_graphs_pass() {
    for g in [
        "holes",
        "spikes",
        "hills",
        "holes-no-tc",
        "spikes-no-tc",
        "hills-no-tc",
    ] {
        let o = run_vtt(&["check", &format!("graphs/{g}.toml")]);
        assert!(
            o.status.success(),
            "{g}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn each_kind_of_error_is_located() {
    expect_error("syntax", "[terrain\n", &[], "g.toml:1:");
    expect_error(
        "unknown_key",
        &GOOD.replace("generator", "sedd = 1\ngenerator"),
        &[],
        "g.toml:2:1: sedd: unknown field `sedd`",
    );
    expect_error(
        "unknown_node_key",
        &GOOD.replace("plugin =", "plugn = 1\nplugin ="),
        &[],
        "g.toml:6:1: plugn",
    );
    expect_error(
        "unknown_plugin",
        &GOOD.replace("terrain-slope", "terrain-nope"),
        &[],
        "g.toml:6:10: node.terrain.plugin: unknown plugin \"terrain-nope\"",
    );
    expect_error(
        "unknown_param",
        &GOOD.replace("keep_band_fraction", "keep_band"),
        &[],
        "g.toml:7:24: node.terrain.params.keep_band: plugin terrain-slope has no param `keep_band`",
    );
    expect_error(
        "param_type",
        &GOOD.replace("0.3", "\"high\""),
        &[],
        "node.terrain.params.keep_band_fraction: expected float",
    );
    expect_error(
        "param_range",
        &GOOD.replace("0.3", "7.5"),
        &[],
        "g.toml:7:33: node.terrain.params.keep_band_fraction: must be <= 2",
    );
    expect_error(
        "duplicate_id",
        &format!("{GOOD}\n[[node]]\nid = \"terrain\"\nplugin = \"terrain-none\"\n"),
        &[],
        "duplicate node id \"terrain\"",
    );
    expect_error(
        "bad_id",
        &GOOD.replace("id = \"terrain\"", "id = \"Ter rain\""),
        &[],
        "g.toml:5:6: node.Ter rain.id: node id",
    );
    expect_error(
        "no_producer",
        &format!("[terrain]\ngenerator = \"flat\"\n{}", probe_node()),
        &[],
        "input `vertices` of node `probe` (vtt::TerrainVertex) has no producer",
    );
    expect_error(
        "two_producers",
        &format!(
            "{GOOD}\n[[node]]\nid = \"terrain2\"\nplugin = \"terrain-none\"\n{}",
            probe_node()
        ),
        &[],
        "has several producers (terrain.vertices, terrain2.vertices)",
    );
    expect_error(
        "bad_remap",
        &format!(
            "{GOOD}{}inputs = {{ vertices = \"terrain.nope\" }}\n",
            probe_node()
        ),
        &[],
        "maps to \"terrain.nope\", which no node outputs",
    );
    expect_error(
        "wrong_type_remap",
        &format!(
            "{GOOD}{}inputs = {{ vertices = \"terrain.triangles\" }}\n",
            probe_node()
        ),
        &[],
        "takes vtt::TerrainVertex, but terrain.triangles carries vtt::TerrainTriangle",
    );
    expect_error(
        "section_value",
        &format!("[robot]\nl_nom = -1.0\n{GOOD}"),
        &[],
        "g.toml:1:2: robot: `l_nom` must be a positive number",
    );
    expect_error(
        "terrain_both",
        &GOOD.replace(
            "generator = \"flat\"",
            "generator = \"flat\"\nfile = \"x.obj\"",
        ),
        &[],
        "terrain: give either `generator` or `file`",
    );
    expect_error(
        "missing_exec",
        &GOOD.replace(
            "plugin = \"terrain-slope\"",
            "plugin = \"x\"\nexec = \"./nope\"",
        ),
        &[],
        "node.terrain.exec: plugin executable",
    );
    // A plugin of the graph's [plugins] table: a missing program is located at its entry.
    expect_error(
        "missing_plugin_path",
        &format!(
            "[plugins]\nx = \"./nope\"\n\n{}",
            GOOD.replace("plugin = \"terrain-slope\"", "plugin = \"x\"")
        ),
        &[],
        "g.toml:2:5: plugins.x: plugin executable",
    );
    expect_error(
        "no_nodes",
        "[terrain]\ngenerator = \"flat\"\n",
        &[],
        "the graph has no [[node]]",
    );
}

#[test]
fn overrides_are_checked_too() {
    let (ok, err) = check_text(
        "set_ok",
        GOOD,
        &[
            "terrain.seed=3",
            "node.terrain.plugin=terrain-none",
            "node.terrain.params={}",
        ],
    );
    assert!(ok, "{err}");
    expect_error(
        "set_unknown",
        GOOD,
        &["terrain.sedd=3"],
        "--set terrain.sedd=3: sedd: unknown field",
    );
    expect_error(
        "set_node",
        GOOD,
        &["node.planner.plugin=x"],
        "no node with id \"planner\"",
    );
    expect_error("set_param", GOOD, &["node.terrain.params.keep_band_fraction=9.0"], "--set node.terrain.params.keep_band_fraction=9.0: node.terrain.params.keep_band_fraction: must be <= 2");
    expect_error(
        "set_syntax",
        GOOD,
        &["plan.start=[1.0,"],
        "is not a TOML value",
    );
}

/// Swapping the plugin of a shipped graph is one `--set`: a plugin's own params sit in a
/// section named for it (`params.planner-prt = { ... }`), applied only while that plugin runs.
#[test]
fn a_plugin_swap_is_one_set() {
    let graphs: Vec<_> = std::fs::read_dir(workspace().join("graphs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    assert!(graphs.len() >= 15);
    // The Python graphs' plugins describe themselves through python3.
    let python = python3_runs("the swaps in the Python graphs");
    let graphs = graphs
        .iter()
        .filter(|g| python || !g.to_string_lossy().contains("python"));
    for g in graphs {
        for swap in [
            "node.planner.plugin=planner-astar",
            "node.statics.plugin=statics-pyramid",
            "node.terrain.plugin=terrain-none",
        ] {
            let o = run_vtt(&["check", g.to_str().unwrap(), "--set", swap]);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{} --set {swap}: {err}", g.display());
        }
    }
    let sectioned = |params: &str| {
        format!("[terrain]\ngenerator = \"flat\"\n\n[[node]]\nid = \"terrain\"\nplugin = \"terrain-slope\"\nparams = {params}\n")
    };
    let two = sectioned("{ terrain-slope = { keep_band_fraction = 0.3 }, terrain-none = {} }");
    for set in [&[][..], &["node.terrain.plugin=terrain-none"][..]] {
        let (ok, err) = check_text("sections", &two, set);
        assert!(ok, "{set:?}: {err}");
    }
    expect_error(
        "section_value",
        &sectioned("{ terrain-slope = { keep_band_fraction = 9.0 } }"),
        &[],
        "g.toml:7:51: node.terrain.params.terrain-slope.keep_band_fraction: must be <= 2",
    );
    expect_error(
        "section_name",
        &sectioned("{ terrain-slop = {} }"),
        &[],
        "node.terrain.params.terrain-slop: params section `terrain-slop` names no plugin",
    );
    expect_error(
        "shared_unknown",
        &sectioned("{ facets = 8 }"),
        &[],
        "a param of another plugin goes in a section named for that plugin",
    );
}

/// A section's params reach the plugin it names, and only it: one PRT iteration is a budget
/// PRT runs out of, and A* never sees it.
#[test]
fn a_section_reaches_its_plugin_only() {
    let one = "node.planner.params.planner-prt.max_iterations=1";
    let out = scratch("section_prt");
    let o = launch(
        std::path::Path::new("graphs/holes.toml"),
        &out,
        &["--set", one],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("budget spent"), "{err}");
    let out = scratch("section_astar");
    let swap = "node.planner.plugin=planner-astar";
    let o = launch(
        std::path::Path::new("graphs/holes.toml"),
        &out,
        &["--set", one, "--set", swap],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A plugin directory shared with other programs: only executables carrying the node SDK's
/// mark are plugins, and a program without it is refused by name and never run.
#[test]
fn only_marked_executables_are_plugins_and_others_are_never_run() {
    let dir = scratch("check_plugin_dir");
    let plugins = dir.join("bin");
    std::fs::create_dir_all(&plugins).unwrap();
    let ran = dir.join("ran");
    let script = plugins.join("terrain-script");
    std::fs::write(&script, format!("#!/bin/sh\ntouch {}\n", ran.display())).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    std::os::unix::fs::symlink(
        bin_dir().join("terrain-slope"),
        plugins.join("terrain-slope"),
    )
    .unwrap();
    let path = dir.join("g.toml");
    let vtt_in = |args: &[&str]| {
        vtt()
            .args(args)
            .env("VTT_PLUGIN_DIR", &plugins)
            .output()
            .unwrap()
    };

    let listed = vtt_in(&["plugins", "--json"]);
    assert!(listed.status.success(), "{listed:?}");
    let names: Vec<String> = serde_json::from_slice::<serde_json::Value>(&listed.stdout)
        .unwrap()
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(names, ["terrain-slope"]);

    std::fs::write(&path, GOOD.replace("terrain-slope", "terrain-script")).unwrap();
    let o = vtt_in(&["check", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("terrain-script is not a vtt plugin"), "{err}");
    std::fs::write(&path, GOOD.replace("terrain-slope", "terrain-nope")).unwrap();
    let err =
        String::from_utf8_lossy(&vtt_in(&["check", path.to_str().unwrap()]).stderr).to_string();
    assert!(err.contains("(plugins there: terrain-slope;"), "{err}");
    assert!(!ran.exists(), "a program without the mark was run");
}
