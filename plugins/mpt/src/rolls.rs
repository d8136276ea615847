//! The primitives of a truss: one per class of rolls ([`vtt_robot::rolls`]: the classes under
//! the symmetries of the nominal shape, and which rolls can be made at all), and MatchNode
//! (paper Algorithm 2) as that symmetry. A class whose roll cannot be made, or whose primitive
//! cannot be generated, has none: a step of that class is refused. A truss with no primitive
//! at all, or that cannot travel with the ones it has, is refused before any search.

use vtt_robot::rolls::{self, can_roll, symmetry, Roll};
use vtt_robot::{ConstraintsConfig, Robot};

use crate::primitive::{Primitive, PrimitiveError, PrimitiveParams};

/// One class of rolls: its first roll and that roll's primitive, or why it has none.
#[derive(Debug, Clone, PartialEq)]
pub struct RollClass {
    /// The first roll of the class, in the robot's labels.
    pub roll: Roll,
    /// The primitive of `roll`, or why there is none.
    pub primitive: Result<Primitive, String>,
    /// Rolls of the class.
    pub members: usize,
}

/// The primitives of a truss, one per class of rolls.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitives {
    /// The classes; the first is [`Roll::first`]'s.
    pub classes: Vec<RollClass>,
    /// Seconds between frames.
    pub dt: f64,
}

impl Primitives {
    /// Every roll of `robot` sorted into classes, each class's primitive generated. `Err`
    /// naming the topology and each class's reason when no class has a primitive (the truss
    /// cannot roll within Table I without tipping).
    pub fn generate(
        robot: &Robot,
        cons: &ConstraintsConfig,
        params: &PrimitiveParams,
    ) -> Result<Self, PrimitiveError> {
        let first = Primitive::generate(robot, cons, params);
        let mut classes: Vec<RollClass> = Vec::new();
        for (roll, members) in rolls::classes(robot) {
            let primitive = can_roll(robot, cons, roll).and_then(|()| match classes.is_empty() {
                true => first.clone().map_err(|e| e.0),
                false => {
                    let x = robot.standing_on(roll.start);
                    Primitive::generate_roll(robot, cons, params, roll, x).map_err(|e| e.0)
                }
            });
            classes.push(RollClass {
                roll,
                primitive,
                members,
            });
        }
        let why = || {
            classes
                .iter()
                .map(|c| c.describe())
                .collect::<Vec<_>>()
                .join("; ")
        };
        if classes.iter().all(|c| c.primitive.is_err()) {
            return Err(PrimitiveError(rolls::no_roll(robot, &why())));
        }
        let rollable = |r: Roll| {
            (classes.iter()).any(|c| c.primitive.is_ok() && symmetry(robot, c.roll, r).is_some())
        };
        if !rolls::travels(robot, rollable) {
            return Err(PrimitiveError(rolls::cannot_travel(robot, &why())));
        }
        Ok(Self {
            classes,
            dt: params.dt,
        })
    }

    /// MatchNode for `roll`: its class's primitive and `perm`, where `perm[j]` is the robot
    /// node that plays node j of that primitive; `Err` with the reason when the class has no
    /// primitive; `None` when `roll` is no roll of the truss.
    pub fn matching(
        &self,
        robot: &Robot,
        roll: Roll,
    ) -> Option<Result<(&Primitive, Vec<usize>), String>> {
        self.classes.iter().find_map(|c| {
            let perm = symmetry(robot, c.roll, roll)?;
            Some(match &c.primitive {
                Ok(p) => Ok((p, perm)),
                Err(why) => Err(c.describe_with(why)),
            })
        })
    }
}

impl RollClass {
    /// One line: the roll and its frames, or why it has none.
    pub fn describe(&self) -> String {
        match &self.primitive {
            Ok(p) => format!("{}: {} frames", self.roll, p.frames.len()),
            Err(why) => self.describe_with(why),
        }
    }

    fn describe_with(&self, why: &str) -> String {
        format!("{}: {why}", self.roll)
    }
}
