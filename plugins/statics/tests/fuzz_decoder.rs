//! The statics request decoder and solver on arbitrary requests (property test in place of a
//! fuzzer: the request is a fixed-size struct, so every field is generated directly, NaN and
//! infinities included). Nothing may panic; an answer is either a refusal with a reason or a
//! solved pose whose numbers are finite and in equilibrium.

use proptest::prelude::*;
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::{StaticsRequest, SCHEMA_VERSION};
use vtt_statics::{wire, FrictionModel, StaticsSolver};

/// Near-nominal requests (most of which solve) with, in most cases, one field corrupted:
/// a coordinate or normal set to an arbitrary f64 (NaN and infinities included), mu, the
/// ground mask or the schema version arbitrary.
fn request() -> impl Strategy<Value = StaticsRequest> {
    let nominal = Robot::new(&RobotConfig::default()).unwrap().nominal_pose();
    (
        proptest::array::uniform6(proptest::array::uniform3(-0.3..0.3f64)),
        proptest::array::uniform3(-0.2..0.2f64),
        0..7u8,
        any::<f64>(),
        any::<u32>(),
        0..18usize,
        any::<u64>(),
    )
        .prop_map(move |(noise, tilt, corrupt, value, word, at, request_id)| {
            let mut req = StaticsRequest {
                schema_version: SCHEMA_VERSION,
                ground_mask: 0b111,
                request_id,
                mu: 0.5,
                ..Default::default()
            };
            for i in 0..6 {
                for k in 0..3 {
                    // The three ground nodes stay on the plane z = 0.
                    let dz = if i < 3 && k == 2 { 0.0 } else { noise[i][k] };
                    req.pose.nodes[i][k] = nominal[i][k] + dz;
                }
            }
            for g in 0..3 {
                req.normals[g] = [tilt[0], tilt[1], 1.0];
            }
            match corrupt {
                0 => req.pose.nodes[at / 3][at % 3] = value,
                1 => req.normals[(at / 3) % 3][at % 3] = value,
                2 => req.mu = value,
                3 => req.ground_mask = word,
                4 => req.schema_version = word,
                _ => {}
            }
            req
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn any_request_gets_an_answer_and_never_a_panic(req in request()) {
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let solver = StaticsSolver::new(robot, ConstraintsConfig::default(), FrictionModel::Cone);
        let r = wire::answer(&solver, &req);
        prop_assert_eq!(r.request_id, req.request_id);
        match r.status {
            2 => prop_assert!(r.text_len > 0, "a refusal says why"),
            0 => {
                prop_assert!(r.residual < 1e-6, "residual {}", r.residual);
                prop_assert!(r.member_forces.iter().all(|f| f.is_finite()));
                prop_assert!(r.reactions.iter().flatten().all(|f| f.is_finite()));
            }
            1 => {}
            s => prop_assert!(false, "unknown status {}", s),
        }
    }
}

/// The crash `cargo fuzz` found (scripts/fuzz.sh, target statics_request): a node 7e9 m below
/// the others was "solved" out of equilibrium. Such a pose is now refused with the reason.
#[test]
fn regression_a_node_far_away_is_refused() {
    let mut req = StaticsRequest::from_bytes(include_bytes!("regressions/far_node.bin"))
        .expect("a whole request");
    // Recorded under schema version 2 (6 nodes); its rows were moved to the 12-node layout of
    // version 4 (the six unused rows zero), the values unchanged.
    req.schema_version = SCHEMA_VERSION;
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let solver = StaticsSolver::new(robot, ConstraintsConfig::default(), FrictionModel::Cone);
    let r = wire::answer(&solver, &req);
    assert_eq!(r.status, 2, "{}", r.text());
    assert!(r.text().contains("beyond"), "{}", r.text());
}
