//! Between [`StaticsRequest`]/[`StaticsResponse`] on the wire and the solver's types. Every
//! field of a request is checked; nothing from another process is trusted.

use glam::DVec3;
use vtt_schemas::{
    StaticsReason, StaticsRequest, StaticsResponse, StaticsStatus, MAX_MEMBERS, MAX_NODES,
    SCHEMA_VERSION,
};

use crate::solve::Infeasibility;
use crate::{StaticsProblem, StaticsResult, StaticsSolver};

/// Decodes a request for a robot of `n` nodes; `Err` says what is malformed.
pub fn problem(req: &StaticsRequest, n: usize) -> Result<StaticsProblem, String> {
    if req.schema_version != SCHEMA_VERSION {
        return Err(format!(
            "schema version {} (expected {SCHEMA_VERSION})",
            req.schema_version
        ));
    }
    if n > MAX_NODES {
        return Err(format!("robot has {n} nodes, the wire carries {MAX_NODES}"));
    }
    if req.ground_mask >> n != 0 {
        return Err(format!(
            "ground mask {:#b} names a node >= {n}",
            req.ground_mask
        ));
    }
    let ground: Vec<usize> = (0..n).filter(|i| req.ground_mask & (1 << i) != 0).collect();
    Ok(StaticsProblem {
        pose: req.pose.nodes[..n]
            .iter()
            .map(|&p| DVec3::from_array(p))
            .collect(),
        normals: ground
            .iter()
            .map(|&g| DVec3::from_array(req.normals[g]))
            .collect(),
        ground,
        mu: req.mu,
    })
}

/// Answers one request with `solver`: malformed requests get `InvalidRequest` with the reason.
pub fn answer(solver: &StaticsSolver, req: &StaticsRequest) -> StaticsResponse {
    let t = std::time::Instant::now();
    let mut resp = StaticsResponse {
        request_id: req.request_id,
        ..Default::default()
    };
    let result = problem(req, solver.robot().n())
        .and_then(|p| solver.solve(&p).map(|r| (p, r)).map_err(|e| e.to_string()));
    match result {
        Err(why) => resp.set_text(&why),
        Ok((p, r)) => fill(&mut resp, &p, &r),
    }
    resp.solve_time_s = t.elapsed().as_secs_f64();
    resp
}

fn fill(resp: &mut StaticsResponse, p: &StaticsProblem, r: &StaticsResult) {
    resp.status = if r.feasible() {
        StaticsStatus::Feasible
    } else {
        StaticsStatus::Infeasible
    } as u32;
    let (reason, member) = match r.infeasible {
        None => (StaticsReason::None, 0),
        Some(Infeasibility::Friction) => (StaticsReason::Friction, 0),
        Some(Infeasibility::MemberTension(m)) => (StaticsReason::MemberTension, m),
        Some(Infeasibility::MemberCompression(m)) => (StaticsReason::MemberCompression, m),
        Some(Infeasibility::Solver) => (StaticsReason::Solver, 0),
    };
    resp.reason = reason as u32;
    resp.worst_member = member as u32;
    if let Some(f) = &r.member_forces {
        for (dst, src) in resp
            .member_forces
            .iter_mut()
            .zip(f.iter().take(MAX_MEMBERS))
        {
            *dst = *src;
        }
    }
    for (k, &g) in p.ground.iter().enumerate() {
        if let (Some(rx), Some(fr)) = (r.reactions.get(k), r.friction_ratio.get(k)) {
            resp.reactions[g] = rx.to_array();
            resp.friction_ratio[g] = *fr;
        }
    }
    resp.max_friction_ratio = r.max_friction_ratio();
    resp.residual = r.residual;
    let text = match r.infeasible {
        None => String::new(),
        Some(Infeasibility::Friction) => {
            "no reactions inside the friction cones balance the robot (slip or tip)".into()
        }
        Some(Infeasibility::MemberTension(m)) | Some(Infeasibility::MemberCompression(m)) => {
            format!(
                "member {m} axial force {:.1} N exceeds its limit",
                r.member_forces.as_ref().map_or(f64::NAN, |f| f[m])
            )
        }
        Some(Infeasibility::Solver) => format!("solver stopped: {}", r.solver_status),
    };
    resp.set_text(&text);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FrictionModel;
    use vtt_robot::wire::request;
    use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};

    fn solver() -> StaticsSolver {
        StaticsSolver::new(
            Robot::new(&RobotConfig::default()).unwrap(),
            ConstraintsConfig::default(),
            FrictionModel::Cone,
        )
    }

    #[test]
    fn round_trip_of_a_feasible_request() {
        let s = solver();
        let pose = s.robot().nominal_pose();
        let req = request(42, &pose, &[0, 1, 2], &[DVec3::Z; 3], 0.5);
        let resp = answer(&s, &req);
        assert_eq!(resp.request_id, 42);
        assert_eq!(
            StaticsStatus::from_u32(resp.status),
            Some(StaticsStatus::Feasible)
        );
        assert!((resp.reactions[1][2] - 98.1).abs() < 1e-6);
        assert_eq!(resp.reactions[4], [0.0; 3]);
        assert!(resp.residual < 1e-8);
    }

    #[test]
    fn garbage_gets_an_error_answer() {
        let s = solver();
        let pose = s.robot().nominal_pose();
        let good = request(1, &pose, &[0, 1, 2], &[DVec3::Z; 3], 0.5);
        let mut cases = vec![];
        let mut r = good;
        r.pose.nodes[2][0] = f64::NAN;
        cases.push(r);
        let mut r = good;
        r.ground_mask = 1 << 9;
        cases.push(r);
        let mut r = good;
        r.schema_version = 99;
        cases.push(r);
        let mut r = good;
        r.pose.nodes[1] = r.pose.nodes[0];
        cases.push(r);
        let mut r = good;
        r.ground_mask = 0;
        cases.push(r);
        for r in cases {
            let resp = answer(&s, &r);
            assert_eq!(
                StaticsStatus::from_u32(resp.status),
                Some(StaticsStatus::InvalidRequest),
                "{r:?}"
            );
            assert!(!resp.text().is_empty());
        }
    }
}
