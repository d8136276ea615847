//! What the executor did, written when it ends (arrived, stopped or failed), each file whole
//! or not at all.
//!
//! - `executed.csv`: `t,step,L1..Lm`, one row per executed frame: the lengths commanded.
//! - `executed.json` (format "vtt-executed/1"): `status`, `reason`, `speed`, `steps` done,
//!   `sequence_versions` executed, `switches` [{step, from, to, wall_s, t}], `rollbacks`
//!   [{step, played, wall_s, t, terrain_version, reason}] (steps a terrain version broke
//!   mid-roll, rolled back to polygon `step` after `played` frames), `terrain_versions`
//!   [{version, mesh, known_at_wall_s, known_at_t, hold_index, checked_step_at_wall_s}] (the
//!   mesh file of each, in the out dir; when the step from `hold_index` was held checked on
//!   it), and
//!   `frames` [{wall_s, t, step, phase, ground_nodes, member_forces, sequence_version,
//!   terrain_version (checked against), terrain_in_force, nodes, lengths}]: each frame as
//!   `plan.json` writes it, with when and on which terrain it ran; `t` is the robot's clock
//!   (the frame's time plus the time spent rolling steps back). Metres, newtons, seconds;
//!   world frame, z up.

use std::io::Write;
use std::path::Path;

use serde_json::json;
use vtt_node::files::write_atomic;

use crate::player::Player;

/// The format tag of `executed.json`.
pub const FORMAT: &str = "vtt-executed/1";

/// A terrain version as the executor learnt of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Known {
    /// Version.
    pub version: u32,
    /// Wall seconds since the executor started.
    pub wall_s: f64,
    /// Robot time, seconds.
    pub t: f64,
    /// Index in S of the polygon the robot was to stand on when this version came.
    pub hold: usize,
    /// When the executor first held that polygon's next step whole and checked on this
    /// version (the replanning latency, measured from `wall_s`); `None`: never.
    pub checked_wall_s: Option<f64>,
}

/// `executed.csv` of `p` for a robot of `members` members.
pub fn csv(p: &Player, members: usize) -> Vec<u8> {
    let mut out = Vec::new();
    let _ = write!(out, "t,step");
    for m in 1..=members {
        let _ = write!(out, ",L{m}");
    }
    let _ = writeln!(out);
    for e in &p.executed {
        let f = &e.frame;
        let _ = write!(out, "{},{}", f.t, f.step);
        for l in &f.lengths[..members] {
            let _ = write!(out, ",{l}");
        }
        let _ = writeln!(out);
    }
    out
}

/// `executed.json` of `p` (robot of `nodes` nodes and `members` members), ended with
/// `reason` (none when it arrived).
pub fn json(
    p: &Player,
    (nodes, members): (usize, usize),
    known: &[Known],
    reason: Option<&str>,
) -> serde_json::Value {
    let frames: Vec<serde_json::Value> = (p.executed.iter())
        .map(|e| {
            let f = &e.frame;
            let phase = vtt_schemas::Phase::from_u32(f.phase).map_or("unknown", |p| p.name());
            let ground: Vec<usize> = (0..nodes)
                .filter(|i| f.ground_mask & (1 << i) != 0)
                .collect();
            json!({
                "wall_s": e.wall_s,
                "t": f.t,
                "step": f.step,
                "phase": phase,
                "ground_nodes": ground,
                "member_forces": &f.member_forces[..members],
                "sequence_version": f.sequence_version,
                "terrain_version": f.terrain_version,
                "terrain_in_force": e.terrain_in_force,
                "nodes": &f.pose.nodes[..nodes],
                "lengths": &f.lengths[..members],
            })
        })
        .collect();
    let mut versions: Vec<u32> = p
        .executed
        .iter()
        .map(|e| e.frame.sequence_version)
        .collect();
    versions.dedup();
    json!({
        "format": FORMAT,
        "status": p.status.name(),
        "reason": reason,
        "speed": p.speed,
        "steps": p.executed.last().map_or(0, |e| e.frame.step as usize + 1),
        "sequence_versions": versions,
        "switches": p.switches.iter().map(|s| json!({
            "step": s.step, "from": s.from, "to": s.to, "wall_s": s.wall_s, "t": s.t,
        })).collect::<Vec<_>>(),
        "rollbacks": p.rollbacks.iter().map(|r| json!({
            "step": r.step, "played": r.played, "wall_s": r.wall_s, "t": r.t,
            "terrain_version": r.terrain_version, "reason": r.reason,
        })).collect::<Vec<_>>(),
        "terrain_versions": known.iter().map(|k| json!({
            "version": k.version, "mesh": vtt_node::files::terrain_obj(k.version),
            "known_at_wall_s": k.wall_s, "known_at_t": k.t,
            "hold_index": k.hold, "checked_step_at_wall_s": k.checked_wall_s,
        })).collect::<Vec<_>>(),
        "frames": frames,
    })
}

/// Writes both files into `dir`.
pub fn write(
    dir: &Path,
    p: &Player,
    sizes: (usize, usize),
    known: &[Known],
    reason: Option<&str>,
) -> std::io::Result<()> {
    write_atomic(&dir.join("executed.csv"), &csv(p, sizes.1))?;
    let doc = json(p, sizes, known, reason);
    let text = serde_json::to_vec_pretty(&doc).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("executed.json"), &text)
}
