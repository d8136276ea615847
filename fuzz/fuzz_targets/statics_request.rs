//! The statics server's decoder and solver on raw request bytes (every bit pattern is a valid
//! `StaticsRequest`: it holds only integers and floats). An answer must never panic, and a
//! feasible answer must be finite and in equilibrium.
#![no_main]
use libfuzzer_sys::fuzz_target;
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::StaticsRequest;
use vtt_statics::solve::RESIDUAL_LIMIT;
use vtt_statics::{wire, FrictionModel, StaticsSolver};

fuzz_target!(|data: &[u8]| {
    let Some(req) = StaticsRequest::from_bytes(data) else {
        return;
    };
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let weight = robot.weight();
    let solver = StaticsSolver::new(robot, ConstraintsConfig::default(), FrictionModel::Cone);
    let r = wire::answer(&solver, &req);
    assert_eq!(r.request_id, req.request_id);
    if r.status == 0 {
        assert!(r.residual <= RESIDUAL_LIMIT * (1.0 + weight));
        assert!(r.member_forces.iter().all(|f| f.is_finite()));
    }
});
