//! The planners on ground they were not written around: fBm landscapes in every heading,
//! stairs, a wall with a gap; and the paper's L_nom-only mode kept exactly.

#[path = "planning/common/mod.rs"]
mod common;

use common::*;
use glam::{DVec2, DVec3};
use vtt_planner::expand::{Adapt, Rejection};
use vtt_planner::polygon::{ccw, find_pose};
use vtt_planner::prt::{plan, PrtParams};
use vtt_planner::registry::{Hooks, SearchParams};
use vtt_planner::{Plan, PlanError};
use vtt_robot::PlanConfig;
use vtt_terrain::TerrainConfig;

fn suite(cfg: TerrainConfig, plan: PlanConfig) -> Setup {
    let mesh = vtt_terrain::plugin::build(&cfg, &plan, std::path::Path::new(".")).unwrap();
    setup_mesh(mesh, true, plan)
}

fn prt(s: &Setup, seed: u64, adapt: Option<Adapt>) -> Result<Plan, PlanError> {
    prt_with(s, seed, adapt, &SearchParams::default())
}

fn prt_with(
    s: &Setup,
    seed: u64,
    adapt: Option<Adapt>,
    search: &SearchParams,
) -> Result<Plan, PlanError> {
    let mut statics = s.statics.clone();
    let mut ex = s.expander(&mut statics);
    if let Some(a) = adapt {
        ex.adapt = a;
    }
    let (start, goal) = s.start_goal();
    plan(
        &mut ex,
        start,
        goal,
        seed,
        &PrtParams::default(),
        search,
        &mut Hooks {
            on_add: &mut |_| {},
            stop: &|| false,
        },
    )
}

/// A start-goal pair `length` metres apart through the centre of the 30 x 20 m terrain at
/// `heading_deg`.
fn pair(heading_deg: f64, length: f64, seed: u64) -> PlanConfig {
    let c = DVec2::new(15.0, 10.0);
    let d = DVec2::from_angle(heading_deg.to_radians()) * length / 2.0;
    PlanConfig {
        start: (c - d).to_array(),
        goal: (c + d).to_array(),
        seed,
    }
}

#[test]
fn fbm_landscapes_plan_in_every_heading() {
    for (hurst, headings) in [
        (1.0, [20.0, 200.0]),
        (0.75, [110.0, 290.0]),
        (0.5, [65.0, 245.0]),
    ] {
        for (k, heading) in headings.into_iter().enumerate() {
            let cfg = TerrainConfig {
                generator: Some("fbm".into()),
                fbm_hurst: hurst,
                seed: 3 + k as u64,
                ..TerrainConfig::default()
            };
            // 12-16 m apart, as long as the 30 x 20 m terrain allows at that heading.
            let s = suite(cfg, pair(heading, 14.0, 1));
            let p =
                prt(&s, 1, None).unwrap_or_else(|e| panic!("hurst {hurst}, {heading} deg: {e}"));
            s.assert_valid(&p);
        }
    }
}

#[test]
fn plans_on_fbm_are_deterministic_for_a_seed() {
    let cfg = TerrainConfig {
        generator: Some("fbm".into()),
        fbm_hurst: 0.5,
        ..TerrainConfig::default()
    };
    let s = suite(cfg, pair(160.0, 14.0, 2));
    assert_eq!(prt(&s, 2, None).unwrap(), prt(&s, 2, None).unwrap());
}

/// Stairs of 0.25 m rises from x = 9 m.
fn stairs() -> TerrainConfig {
    TerrainConfig {
        generator: Some("stairs".into()),
        feature_x: 9.0,
        ..TerrainConfig::default()
    }
}

#[test]
fn stairs_of_a_quarter_metre_are_climbed_up_and_down_by_both_planners() {
    let s = suite(stairs(), PlanConfig::default());
    let p = prt(&s, 1, None).unwrap();
    s.assert_valid(&p);
    let top = p
        .sequence_polygons()
        .iter()
        .map(|q| q.centroid().z)
        .fold(f64::MIN, f64::max);
    assert!(top > 0.7, "the sequence went over the top tread: {top}");
    let a = s.astar().unwrap();
    s.assert_valid(&a);
}

/// PRT's stairs routes wander; made again along their own footholds they take fewer rolls
/// (never more), each still a valid roll from the polygon before, after the same search (its
/// tree kept).
#[test]
fn a_wandering_stairs_route_is_shortened_along_its_own_footholds() {
    let s = suite(stairs(), PlanConfig::default());
    let off = SearchParams {
        shortcut: false,
        ..SearchParams::default()
    };
    let (mut rolls, mut before) = (0, 0);
    for seed in 1..=8 {
        let short = prt_with(&s, seed, None, &SearchParams::default()).unwrap();
        let long = prt_with(&s, seed, None, &off).unwrap();
        s.assert_valid(&short);
        assert_eq!(short.tree[..long.tree.len()], long.tree[..], "seed {seed}");
        assert!(short.sequence.len() <= long.sequence.len(), "seed {seed}");
        rolls += short.sequence.len() - 1;
        before += long.sequence.len() - 1;
    }
    // Today 366 against 400: seed 8 from 67 rolls to 37, seed 2 from 54 to 50.
    assert!(
        rolls < before,
        "{rolls} rolls after shortcuts against {before}"
    );
}

#[test]
fn a_wall_with_a_gap_is_passed_through_the_gap() {
    let cfg = TerrainConfig {
        generator: Some("wall_gap".into()),
        feature_x: 14.75,
        gap_y: 4.0,
        gap_width: 3.0,
        ..TerrainConfig::default()
    };
    let s = suite(cfg, PlanConfig::default());
    let p = prt(&s, 1, None).unwrap();
    s.assert_valid(&p);
    let crossing = p
        .sequence_polygons()
        .into_iter()
        .find(|q| (q.centroid().x - 15.0).abs() < 0.5)
        .expect("a polygon at the wall");
    assert!(
        (crossing.centroid().y - 4.0).abs() < 1.5,
        "{:?}",
        crossing.centroid()
    );
}

#[test]
fn without_adaptation_every_foot_is_reached_at_l_nom_and_posed_to_l_nom() {
    let s = setup("holes", 1, true, PlanConfig::default());
    let fixed = Adapt::new(false, 2.0, 0.3, 2, 1.1, 3.25);
    assert_eq!(fixed.reaches, vec![2.0]);
    let p = prt(&s, 1, Some(fixed)).unwrap();
    s.assert_valid(&p);
    let margin = SearchParams::default().distortion_margin;
    for q in &p.tree[1..] {
        let parent = &p.tree[q.parent.unwrap() as usize];
        let new = (0..3)
            .find(|&k| !parent.nodes.contains(&q.nodes[k]))
            .unwrap();
        for k in (0..3).filter(|&k| k != new) {
            let d = q.feet[new].distance(q.feet[k]);
            assert!(
                (d - 2.0).abs() <= margin + 0.05,
                "polygon {}: edge {d}",
                q.id
            );
        }
        assert_eq!(
            q.pose,
            find_pose(&s.robot, &q.feet, &q.nodes),
            "polygon {}",
            q.id
        );
    }
}

#[test]
fn a_roll_whose_four_foot_stance_bends_a_pivot_too_far_is_refused() {
    let s = setup("flat", 1, false, PlanConfig::default());
    let mut statics = s.statics.clone();
    let mut ex = s.expander(&mut statics);
    let (start, goal) = s.start_goal();
    let parent = ex.start(start, goal).unwrap();
    let c = ex
        .candidates(&parent)
        .into_iter()
        .find(|c| c.edge == 0)
        .unwrap();
    assert!(ex.make(&parent, 0, c.foot, c.node, 1).unwrap().is_ok());
    // The new foot turned about pivot foot 0 until the pivot's members to the back foot and
    // to the new foot are 160 degrees apart (theta_max 155): the new triangle alone, with
    // 100 degrees at that pivot and a 3.06 m edge, stands.
    let (a, back) = (parent.feet[0], parent.feet[2]);
    let u = (back - a).truncate().normalize();
    let side = u.perp_dot((c.foot - a).truncate()).signum();
    let turned = DVec2::from_angle(side * 160f64.to_radians()).rotate(u) * 2.0;
    let (x, y) = (a.x + turned.x, a.y + turned.y);
    let foot = DVec3::new(x, y, ex.validity.terrain.surface_at(x, y).unwrap().p[2]);
    let (feet, nodes) = ccw(
        [parent.feet[0], parent.feet[1], foot],
        [parent.nodes[0], parent.nodes[1], c.node],
    );
    let (_, alone) = ex.pose_and_violations(&feet, &nodes, false).unwrap();
    assert!(alone.is_empty(), "{alone:?}");
    assert_eq!(
        ex.make(&parent, 0, foot, c.node, 1).unwrap(),
        Err(Rejection::Constraint)
    );
}
