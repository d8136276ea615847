//! A map too large to send whole travels in tiles: a 200 m x 200 m fBm map (1.28 million
//! triangles, past `tile_above`) is sent ordered by 32 m tiles, the planner and MPT build the
//! BVH of only the tiles they query, and through real processes the plan is the one the same
//! map sent whole gives, bit for bit, even with room for only a few tiles at a time (MPT:
//! three). It verifies against the map rebuilt from the graph.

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

/// Tiles built and held, from a node's last line `terrain in 49 tiles of 32 m: N built in
/// S s, M held`.
fn tiles(log: &str) -> (usize, usize) {
    let line = log
        .lines()
        .rfind(|l| l.contains("terrain in 49 tiles of 32 m: "));
    let words: Vec<&str> = line.unwrap().split(' ').collect();
    let before = |w: &str| words[words.iter().position(|&x| x.starts_with(w)).unwrap() - 1];
    (
        before("built").parse().unwrap(),
        before("held").parse().unwrap(),
    )
}

#[test]
fn a_200_m_map_in_tiles_plans_as_the_whole_map_and_verifies() {
    let dir = scratch("tiles_200m");
    let (tiled, whole) = (dir.join("tiled"), dir.join("whole"));
    let small_cache = [
        "--set",
        "node.planner.params.tile_cache=8",
        "--set",
        "node.mpt.params.tile_cache=3",
    ];
    let o = launch_200(&tiled, &small_cache);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = launch_200(&whole, &["--set", "terrain.tile_above=100000000"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(log(&tiled, "terrain").contains("sent in 7 x 7 tiles of 32 m"));
    assert!(!log(&whole, "terrain").contains("tiles"));
    // Each node holds no more tiles than its cache has room for, and builds again the ones
    // it dropped.
    let (planner, mpt) = (tiles(&log(&tiled, "planner")), tiles(&log(&tiled, "mpt")));
    assert!(planner.1 <= 8 && planner.0 > 8, "planner: {planner:?}");
    assert!(mpt.1 <= 3 && mpt.0 > 3, "MPT: {mpt:?}");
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
