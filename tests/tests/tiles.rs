//! A map too large to send whole travels in tiles: a 200 m x 200 m fBm map (1.28 million
//! triangles, past `tile_above`) is sent ordered by 64 m tiles, the planner and MPT build the
//! BVH of only the tiles they query, and through real processes the plan is the one the same
//! map sent whole gives, bit for bit, even with room for only a few tiles at a time (MPT:
//! two). It verifies against the map rebuilt from the graph.

use std::path::Path;

use vtt_tests::*;

/// The 200 m map, a 100 m route across its middle, and `extra` settings.
fn launch_200(out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "--set",
        "terrain.size_x=200",
        "--set",
        "terrain.size_y=200",
        "--set",
        "plan.start=[50, 100]",
        "--set",
        "plan.goal=[150, 100]",
    ];
    args.extend_from_slice(extra);
    launch(Path::new("graphs/fbm-medium.toml"), out, &args)
}

fn log(out: &Path, node: &str) -> String {
    std::fs::read_to_string(out.join(format!("logs/{node}.log"))).unwrap()
}

/// Tiles built, from a node's line `terrain in 16 tiles of 64 m: N built in ...`.
fn built(log: &str) -> usize {
    let line = log
        .lines()
        .rfind(|l| l.contains("terrain in 16 tiles of 64 m"))
        .unwrap();
    let after = line.split("64 m: ").nth(1).unwrap();
    after.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn a_200_m_map_in_tiles_plans_as_the_whole_map_and_verifies() {
    let dir = scratch("tiles_200m");
    let (tiled, whole) = (dir.join("tiled"), dir.join("whole"));
    let small_cache = [
        "--set",
        "node.planner.params.tile_cache=8",
        "--set",
        "node.mpt.params.tile_cache=2",
    ];
    let o = launch_200(&tiled, &small_cache);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = launch_200(&whole, &["--set", "terrain.tile_above=100000000"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(log(&tiled, "terrain").contains("sent in 4 x 4 tiles of 64 m"));
    assert!(!log(&whole, "terrain").contains("tiles"));
    // MPT reads the ground along the route only: fewer tiles than the map has, and with
    // room for two it builds some of them again as the route goes on.
    let (planner, mpt) = (built(&log(&tiled, "planner")), built(&log(&tiled, "mpt")));
    assert!((3..16).contains(&mpt), "MPT built {mpt} tiles");
    assert!(planner >= 3, "the planner built {planner} tiles");
    let lengths = |out: &Path| std::fs::read(out.join("lengths.csv")).unwrap();
    assert!(lengths(&tiled) == lengths(&whole), "lengths.csv differs");
    let (a, b) = (
        read_json(&tiled.join("plan.json")),
        read_json(&whole.join("plan.json")),
    );
    assert_eq!(a["sequence"], b["sequence"]);
    assert_eq!(a["trajectory"], b["trajectory"]);
    assert_eq!(a["stats"]["revisions"], b["stats"]["revisions"]);
    assert_clean(&tiled);
    let graph = tiled.join("graph.toml");
    let v = run_vtt(&[
        "verify",
        tiled.to_str().unwrap(),
        "--graph",
        graph.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&v.stdout).to_string() + &String::from_utf8_lossy(&v.stderr);
    assert!(v.status.success(), "{text}");
}
