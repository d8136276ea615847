//! `statics-probe`: a test plugin (run through `exec`) that asks the graph's statics server
//! known questions and a burst of repeats (one by one, or in batches with `batched`), and
//! writes the answers and round-trip times to `<out>/statics-probe.json`.

use std::time::{Duration, Instant};

use glam::{DQuat, DVec3};
use vtt_node::statics::{self, StaticsClient};
use vtt_node::{Lifetime, ParamDecl, PluginDescriptor};
use vtt_robot::wire::request;
use vtt_robot::{Robot, RobotConfig};
use vtt_schemas::{StaticsRequest, StaticsResponse, STATICS_BATCH_CAPACITY};

fn descriptor() -> PluginDescriptor {
    PluginDescriptor {
        name: "statics-probe".into(),
        kind: "test".into(),
        summary: "test plugin: asks the statics server known questions".into(),
        lifetime: Lifetime::Task,
        inputs: statics::ports(),
        outputs: vec![],
        params: vec![
            ParamDecl::int("burst", 1000, 0, 1_000_000, "repeated requests timed"),
            ParamDecl::bool(
                "batched",
                false,
                "the burst is asked in batches (one message each)",
            ),
        ],
    }
}

fn summary(r: &StaticsResponse) -> serde_json::Value {
    serde_json::json!({
        "status": r.status,
        "reason": r.reason,
        "reactions": r.reactions,
        "member_forces": r.member_forces,
        "max_friction_ratio": r.max_friction_ratio,
        "residual": r.residual,
        "text": r.text(),
    })
}

fn main() -> std::process::ExitCode {
    vtt_node::run(descriptor(), |ctx| {
        let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
        let client = StaticsClient::open(ctx, Duration::from_secs(5))?;
        let flat = robot.nominal_pose();
        let tilt = DQuat::from_rotation_x(30f64.to_radians());
        let steep: Vec<DVec3> = flat.iter().map(|p| tilt * *p).collect();
        let mut nan = flat.clone();
        nan[5].z = f64::NAN;
        let ground = [0, 1, 2];
        let a = client.ask(ctx, request(0, &flat, &ground, &[DVec3::Z; 3], 0.5))?;
        let b = client.ask(ctx, request(0, &steep, &ground, &[tilt * DVec3::Z; 3], 0.5))?;
        let c = client.ask(ctx, request(0, &nan, &ground, &[DVec3::Z; 3], 0.5))?;
        let after = client.ask(ctx, request(0, &flat, &ground, &[DVec3::Z; 3], 0.5))?;
        // The burst cycles the nominal pose through tilts of 0..=29 degrees, so every answer
        // can be checked against its own question: below atan(0.5) = 26.6 degrees it stands
        // with reactions summing to the weight, above it slips (the 8-face pyramid is
        // conservative down to atan(0.5 cos 22.5) = 24.8 degrees: 24-27 are not judged).
        let burst: i64 = ctx.param("burst")?;
        let batched: bool = ctx.param("batched")?;
        let weight = robot.weight();
        let mut times = Vec::with_capacity(burst as usize);
        let mut solve = Vec::with_capacity(burst as usize);
        let mut mismatches = 0u64;
        let tilt_of = |k: i64| {
            (
                (k % 30) as f64,
                DQuat::from_rotation_x(((k % 30) as f64).to_radians()),
            )
        };
        let question = |k: i64| -> StaticsRequest {
            let q = tilt_of(k).1;
            let pose: Vec<DVec3> = flat.iter().map(|p| q * *p).collect();
            request(0, &pose, &ground, &[q * DVec3::Z; 3], 0.5)
        };
        let clock = Instant::now();
        let chunk = if batched {
            STATICS_BATCH_CAPACITY as i64
        } else {
            1
        };
        let mut answers = Vec::with_capacity(burst as usize);
        for start in (0..burst).step_by(chunk as usize) {
            let reqs: Vec<StaticsRequest> =
                (start..(start + chunk).min(burst)).map(question).collect();
            let t = Instant::now();
            answers.extend(client.ask_many(ctx, &reqs)?);
            times.push(t.elapsed().as_secs_f64());
        }
        for (k, r) in (0..burst).zip(&answers) {
            let deg = tilt_of(k).0;
            solve.push(r.solve_time_s);
            let total = r.reactions[..3]
                .iter()
                .fold(DVec3::ZERO, |s, f| s + DVec3::from_array(*f));
            let right = if deg < 24.0 {
                r.status == 0 && total.distance(DVec3::new(0.0, 0.0, weight)) < 1e-6
            } else if deg > 27.0 {
                r.status == 1
            } else {
                true
            };
            mismatches += u64::from(!right);
        }
        let burst_s = clock.elapsed().as_secs_f64();
        let pct = |v: &mut Vec<f64>, q: f64| {
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            v.get(((v.len() as f64 - 1.0) * q).round() as usize)
                .copied()
                .unwrap_or(0.0)
        };
        let report = serde_json::json!({
            "flat": summary(&a),
            "steep": summary(&b),
            "nan": summary(&c),
            "after_nan": summary(&after),
            "burst": burst,
            "burst_mismatches": mismatches,
            "burst_s": burst_s,
            "round_trip_median_s": pct(&mut times, 0.5),
            "round_trip_p99_s": pct(&mut times, 0.99),
            "solve_median_s": pct(&mut solve, 0.5),
            "solve_p99_s": pct(&mut solve, 0.99),
        });
        std::fs::write(ctx.out_dir().join("statics-probe.json"), report.to_string())?;
        ctx.info(&format!(
            "statics round trip: median {:.1} us, p99 {:.1} us over {burst} ({mismatches} mismatched, {:.0} per second)",
            report["round_trip_median_s"].as_f64().unwrap_or(0.0) * 1e6,
            report["round_trip_p99_s"].as_f64().unwrap_or(0.0) * 1e6,
            burst as f64 / burst_s.max(1e-9)
        ));
        Ok(())
    })
}
