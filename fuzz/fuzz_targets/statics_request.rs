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
    let size = std::mem::size_of::<StaticsRequest>();
    if data.len() < size {
        return;
    }
    let mut req = StaticsRequest::default();
    // SAFETY: StaticsRequest is repr(C) of u32, u64 and f64 fields only, for which every bit
    // pattern is valid; exactly size_of bytes are copied into it.
    unsafe {
        std::ptr::copy_nonoverlapping(
            data.as_ptr(),
            (&mut req as *mut StaticsRequest).cast::<u8>(),
            size,
        );
    }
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
