//! The start polygon, and the test that the goal can be stood on, as searches: when the
//! nominal face around a point cannot stand (a bump under a member, a foot on a flank), other
//! headings, sizes and offsets of the point inside the polygon are tried, nearest the nominal
//! first. When none stands, the error names the best try (its worst violation, heading, size
//! and centre). With adaptation off only the nominal face facing the goal is tried, as in the
//! paper.

use glam::{DVec2, DVec3};
use vtt_robot::constraints::Margin;
use vtt_schemas::TriangleClass;

use crate::expand::Expander;
use crate::polygon::feet_around;
use crate::{PlanError, Polygon};
use vtt_robot::constraints::describe;

/// Polygon sizes tried, as fractions of the nominal face, in order.
pub const SCALES: [f64; 5] = [1.0, 0.85, 1.15, 0.7, 1.3];
/// Headings tried: this many, evenly spaced, nearest the first heading first.
pub const HEADINGS: usize = 24;
/// Offsets of the point from the polygon's centroid, as a fraction of its inradius.
pub const OFFSET_FRACTION: f64 = 0.5;

/// One try of the search.
struct Try {
    heading: f64,
    scale: f64,
    centre: DVec2,
}

/// A stand found: feet, their nodes and the pose.
type Stand = ([DVec3; 3], [usize; 3], Vec<DVec3>);

impl Expander<'_> {
    /// Checks the goal and builds the start polygon.
    pub fn start(&mut self, start: DVec2, goal: DVec2) -> Result<Polygon, PlanError> {
        let t = self.validity.terrain;
        if t.surface_at(goal.x, goal.y).is_none() {
            return Err(PlanError::GoalOutside(goal.to_array()));
        }
        if t.surface_at(start.x, start.y).is_none() {
            return Err(PlanError::StartOutside(start.to_array()));
        }
        let toward = goal - start;
        let heading = toward.y.atan2(toward.x);
        let (feet, nodes, pose) = match self.root.take() {
            Some(root) => {
                self.from_stance = true;
                self.still_standing(root)?
            }
            None => self
                .stand_around(start, heading)?
                .map_err(PlanError::StartInfeasible)?,
        };
        // Algorithm 1 does not check the goal before it searches.
        let goal_stand = match self.paper {
            true => Ok(()),
            false => self.stand_around(goal, heading)?.map(|_| ()),
        };
        if let Err(why) = goal_stand {
            let excluded = t
                .surface_at(goal.x, goal.y)
                .is_some_and(|s| s.class == TriangleClass::ExcludedSteep);
            return Err(if excluded {
                PlanError::GoalExcluded(goal.to_array())
            } else {
                PlanError::GoalInfeasible(why)
            });
        }
        let p = Polygon {
            id: 0,
            parent: None,
            feet,
            nodes,
            parent_edge: None,
            pose,
        };
        self.record(&p);
        Ok(p)
    }

    /// The robot's own polygon `root` as a start, when it still holds the robot.
    fn still_standing(&mut self, root: Polygon) -> Result<Stand, PlanError> {
        let v = self.violations_of(&root)?;
        if !v.is_empty() {
            return Err(PlanError::StartInfeasible(format!(
                "the polygon the robot stands on no longer holds it: {}",
                describe(&v)
            )));
        }
        Ok((root.feet, root.nodes, root.pose))
    }

    /// The first polygon containing `point` whose pose stands, searched from the nominal face
    /// facing `heading`; `Err` with the best try when none does.
    pub fn stand_around(
        &mut self,
        point: DVec2,
        heading: f64,
    ) -> Result<Result<Stand, String>, PlanError> {
        let tries = self.tries(point, heading);
        let count = tries.len();
        let mut best: Option<(f64, String)> = None;
        for t in tries {
            let robot = self.validity.robot;
            let Some((feet, nodes)) =
                feet_around(robot, self.validity.terrain, t.centre, t.heading, t.scale)
            else {
                continue;
            };
            if feet.iter().any(|f| !self.standable(*f)) {
                continue;
            }
            let (pose, v) = self.pose_and_violations(&feet, &nodes, self.adapt.enabled)?;
            if v.is_empty() {
                return Ok(Ok((feet, nodes, pose)));
            }
            let worst = v.iter().map(|m| m.value).fold(f64::INFINITY, f64::min);
            if best.as_ref().is_none_or(|b| worst > b.0) {
                best = Some((worst, where_(&t, &v)));
            }
        }
        let around = format!(
            "tried {count} polygons around ({:.2}, {:.2})",
            point.x, point.y
        );
        Ok(Err(match best {
            Some((_, b)) => format!("{around}; the best, {b}"),
            None => format!("{around}; none has its feet on standable ground"),
        }))
    }

    fn standable(&self, foot: DVec3) -> bool {
        self.validity
            .terrain
            .surface_at(foot.x, foot.y)
            .is_some_and(|s| s.class.is_standable())
    }

    /// The tries around `point`: sizes, then headings nearest `heading`, then offsets.
    fn tries(&self, point: DVec2, heading: f64) -> Vec<Try> {
        let nominal = Try {
            heading,
            scale: 1.0,
            centre: point,
        };
        if !self.adapt.enabled {
            return vec![nominal];
        }
        let cons = self.validity.cons;
        let l_nom = self.validity.robot.config.l_nom;
        let mut out = Vec::new();
        for scale in SCALES {
            if !(cons.l_min..=cons.l_max).contains(&(scale * l_nom)) {
                continue;
            }
            let inradius = scale * l_nom / (2.0 * 3f64.sqrt());
            for h in 0..HEADINGS {
                // 0, +1, -1, +2, -2, ... steps.
                let k = h.div_ceil(2) as f64 * if h % 2 == 1 { 1.0 } else { -1.0 };
                let turn = heading + k * std::f64::consts::TAU / HEADINGS as f64;
                for o in 0..7 {
                    let shift = if o == 0 {
                        DVec2::ZERO
                    } else {
                        let a = turn + std::f64::consts::TAU * (o - 1) as f64 / 6.0;
                        DVec2::from_angle(a) * OFFSET_FRACTION * inradius
                    };
                    out.push(Try {
                        heading: turn,
                        scale,
                        centre: point + shift,
                    });
                }
            }
        }
        out
    }
}

/// "heading H deg, size S L_nom, centre (x, y), still violates ...".
fn where_(t: &Try, v: &[Margin]) -> String {
    format!(
        "heading {:.0} deg, size {:.2} L_nom, centre ({:.2}, {:.2}), still violates {}",
        t.heading.to_degrees().rem_euclid(360.0),
        t.scale,
        t.centre.x,
        t.centre.y,
        describe(v)
    )
}
