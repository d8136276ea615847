//! Whose limits a plan is judged by: the graph's `[robot]` and `[constraints]` (and its
//! terrain, rebuilt), or the paper's Table I. Never the plan's own: a plan whose recorded
//! limits are looser than the judge's is reported, one finding per limit.

use vtt::graph::Graph;
use vtt_robot::{ConstraintsConfig, RobotConfig};
use vtt_terrain::TerrainMesh;

/// The limits, robot and (when known) terrain a plan is checked against.
#[derive(Debug, Clone)]
pub struct Judge {
    /// Robot model.
    pub robot: RobotConfig,
    /// Limits.
    pub cons: ConstraintsConfig,
    /// The terrain the plan must have been made on; `None`: the written `terrain.obj`.
    pub terrain: Option<TerrainMesh>,
    /// What the judge is, for messages: "Table I" or the graph's path.
    pub source: String,
}

impl Judge {
    /// The paper's Table I and the default robot; the plan's own `terrain.obj`.
    pub fn table_one() -> Self {
        Self {
            robot: RobotConfig::default(),
            cons: ConstraintsConfig::default(),
            terrain: None,
            source: "Table I".into(),
        }
    }

    /// The limits and robot of graph `g`, its terrain rebuilt (without terrain
    /// characterization, which changes classes, not geometry).
    pub fn from_graph(g: &Graph) -> Result<Self, String> {
        let f = &g.file;
        let mesh = vtt_terrain::plugin::build(&f.terrain, &f.plan, &g.dir())
            .map_err(|e| format!("{}: [terrain]: {e}", g.path.display()))?;
        Ok(Self {
            robot: f.robot.clone(),
            cons: f.constraints.clone(),
            terrain: Some(mesh),
            source: g.path.display().to_string(),
        })
    }
}

/// How a limit may be loosened: a lower bound lowered or an upper bound raised.
enum Bound {
    Lower,
    Upper,
}

/// Every limit of `plan` looser than `judge`'s, as "name: plan p, judge j".
pub fn loosened(plan: &ConstraintsConfig, judge: &ConstraintsConfig) -> Vec<String> {
    use Bound::*;
    let limits = [
        ("l_min", Lower, plan.l_min, judge.l_min),
        ("l_max", Upper, plan.l_max, judge.l_max),
        (
            "theta_min_deg",
            Lower,
            plan.theta_min_deg,
            judge.theta_min_deg,
        ),
        (
            "theta_max_deg",
            Upper,
            plan.theta_max_deg,
            judge.theta_max_deg,
        ),
        ("kappa_min", Lower, plan.kappa_min, judge.kappa_min),
        ("f_comp", Upper, plan.f_comp, judge.f_comp),
        ("f_tens", Upper, plan.f_tens, judge.f_tens),
        ("mu", Upper, plan.mu, judge.mu),
        (
            "stability_margin",
            Lower,
            plan.stability_margin,
            judge.stability_margin,
        ),
        (
            "contact_tolerance",
            Upper,
            plan.contact_tolerance,
            judge.contact_tolerance,
        ),
        (
            "max_frame_step",
            Upper,
            plan.max_frame_step,
            judge.max_frame_step,
        ),
    ];
    limits
        .into_iter()
        .filter(|(_, bound, p, j)| match bound {
            Lower => p < j,
            Upper => p > j,
        } || p.is_nan())
        .map(|(name, _, p, j)| format!("limit {name} is looser in the plan ({p}) than the judge's ({j})"))
        .collect()
}

/// Every robot parameter of the plan that differs from the judge's robot.
pub fn robot_differences(plan: &RobotConfig, judge: &RobotConfig) -> Vec<String> {
    let fields = [
        ("l_nom", plan.l_nom, judge.l_nom),
        ("node_mass", plan.node_mass, judge.node_mass),
        ("member_mass", plan.member_mass, judge.member_mass),
        (
            "member_com_fraction",
            plan.member_com_fraction,
            judge.member_com_fraction,
        ),
        (
            "member_diameter",
            plan.member_diameter,
            judge.member_diameter,
        ),
        ("gravity", plan.gravity, judge.gravity),
    ];
    let mut out: Vec<String> = fields
        .into_iter()
        .filter(|(_, p, j)| (p - j).abs() > 1e-12 || p.is_nan())
        .map(|(name, p, j)| format!("robot {name} differs: plan {p}, judge {j}"))
        .collect();
    let members = |c: &RobotConfig| {
        vtt_robot::Topology::from_config(c)
            .map(|t| t.members)
            .unwrap_or_default()
    };
    if members(plan) != members(judge) {
        out.push("robot members differ from the judge's".into());
    }
    out
}

/// True when `a` and `b` are the same surface: the same triangles, each by its corners'
/// coordinates (exactly: OBJ writes them in full precision) in the same turning order, in any
/// order and vertex numbering (the OBJ reader numbers vertices as the faces use them).
pub fn same_mesh(a: &TerrainMesh, b: &TerrainMesh) -> bool {
    let canonical = |m: &TerrainMesh| {
        let mut tris: Vec<[[u64; 3]; 3]> = m
            .triangles
            .iter()
            .map(|t| {
                let c = t.map(|v| m.vertices[v as usize].map(f64::to_bits));
                let first = (0..3).min_by_key(|&k| c[k]).unwrap_or(0);
                [c[first], c[(first + 1) % 3], c[(first + 2) % 3]]
            })
            .collect();
        tris.sort_unstable();
        tris
    };
    a.triangles.len() == b.triangles.len() && canonical(a) == canonical(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn a_written_terrain_reads_back_as_the_same_mesh_and_another_does_not() {
        let g = vtt::graph::Graph::load(Path::new("../graphs/holes.toml"), &[]).unwrap();
        let judge = Judge::from_graph(&g).unwrap();
        let built = judge.terrain.unwrap();
        let path = std::env::temp_dir().join(format!("vtt-judge-{}.obj", std::process::id()));
        std::fs::write(&path, built.to_obj()).unwrap();
        let read =
            vtt_terrain::load::load(&path, &vtt_terrain::load::MapOptions::default()).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert!(same_mesh(&built, &read));
        let g = vtt::graph::Graph::load(
            Path::new("../graphs/holes.toml"),
            &["terrain.seed=2".into()],
        )
        .unwrap();
        let other = Judge::from_graph(&g).unwrap().terrain.unwrap();
        assert!(!same_mesh(&other, &read));
    }
}
