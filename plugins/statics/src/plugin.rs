//! The statics server process (`statics-socp`, `statics-pyramid`); its clients use the SDK's
//! `vtt_node::statics`.

use std::cell::Cell;
use vtt_node::{statics, Lifetime, NodeContext, PluginDescriptor};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};

use vtt_schemas::{
    StaticsBatchRequest, StaticsBatchResponse, StaticsRequest, StaticsResponse, SCHEMA_VERSION,
    STATICS_BATCH_CAPACITY,
};

use crate::pool::Pool;
use crate::{wire, Formulation, FrictionModel, StaticsSolver};

vtt_node::params! {
    /// The params of every statics plugin.
    pub struct StaticsParams {
        /// unknowns of the program: one per member (reduced) or eq. 4's six per member (full); same answers
        pub formulation: String = String::from("reduced"), choices["reduced", "full"];
        /// threads that solve the poses of a batched request, each with its own solver; 0: one per available core
        pub workers: usize = 0, range(0, 256);
        /// solve the program without its cones in closed form first, and use it when it lies inside every friction cone (then it is the optimum); else, or when false, Clarabel
        pub closed_form: bool = true;
    }
}

vtt_node::params! {
    /// The params `statics-pyramid` adds.
    pub struct PyramidParams {
        /// faces of the inscribed friction pyramid
        pub facets: usize = 8, range(3, 64);
    }
}

/// Descriptor of `statics-socp` (pyramid = false) or `statics-pyramid`.
pub fn descriptor(pyramid: bool) -> PluginDescriptor {
    let (name, summary, mut params) = if pyramid {
        (
            "statics-pyramid",
            "statics (eq. 4) with the friction cone replaced by an inscribed pyramid: a QP, slightly conservative",
            PyramidParams::decls(),
        )
    } else {
        (
            "statics-socp",
            "statics (eq. 4) as a second-order cone program with exact friction cones (Clarabel)",
            vec![],
        )
    };
    params.extend(StaticsParams::decls());
    PluginDescriptor {
        name: name.into(),
        kind: "statics".into(),
        summary: summary.into(),
        lifetime: Lifetime::Service,
        inputs: vec![],
        outputs: statics::ports(),
        params,
    }
}

/// The solver a statics plugin's parameter map asks for (`pyramid`: `statics-pyramid`).
pub fn solver(
    params: &vtt_node::Params,
    pyramid: bool,
    robot: Robot,
    limits: ConstraintsConfig,
) -> Result<StaticsSolver, vtt_node::SdkError> {
    let model = if pyramid {
        let facets = PyramidParams::from_params(params)?.facets;
        FrictionModel::Pyramid { facets }
    } else {
        FrictionModel::Cone
    };
    let common = StaticsParams::from_params(params)?;
    let formulation = match common.formulation.as_str() {
        "full" => Formulation::Full,
        _ => Formulation::Reduced,
    };
    Ok(StaticsSolver::new(robot, limits, model)
        .with_formulation(formulation)
        .with_closed_form(common.closed_form))
}

/// The server process body: single questions answered on the main thread, a batch's poses
/// spread over the worker pool.
pub fn run(ctx: &mut NodeContext, pyramid: bool) -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let limits: ConstraintsConfig = ctx.section("constraints")?;
    let solver = solver(&ctx.spec().params, pyramid, robot, limits)?;
    let workers = match StaticsParams::from_params(&ctx.spec().params)?.workers {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let pool = Pool::new(workers, &solver);
    let single = ctx.server::<StaticsRequest, StaticsResponse>(statics::PORT)?;
    let batch = ctx.server::<StaticsBatchRequest, StaticsBatchResponse>(statics::BATCH_PORT)?;
    let (singles, batched, batches) = (Cell::new(0u64), Cell::new(0u64), Cell::new(0u64));
    let one = single.with(|req| {
        singles.set(singles.get() + 1);
        wire::answer(&solver, req)
    });
    let many = batch.with(|b| {
        let r = answer_batch(&pool, b);
        batched.set(batched.get() + u64::from(r.count));
        batches.set(batches.get() + 1);
        r
    });
    vtt_node::serve_all(ctx, &[&one, &many])?;
    ctx.info(&format!(
        "statics: served {} requests and {} batches of {} poses (on {} workers)",
        singles.get(),
        batches.get(),
        batched.get(),
        pool.size()
    ));
    Ok(())
}

/// The answers to batch `b`, item `i` for item `i`; a batch of another schema version or
/// with a count outside 1..=capacity is answered with count 0.
pub fn answer_batch(pool: &Pool, b: &StaticsBatchRequest) -> StaticsBatchResponse {
    let mut resp = StaticsBatchResponse {
        batch_id: b.batch_id,
        ..Default::default()
    };
    let n = b.count as usize;
    if b.schema_version != SCHEMA_VERSION || n == 0 || n > STATICS_BATCH_CAPACITY {
        return resp;
    }
    let answers = pool.answer(&b.items[..n]);
    resp.items[..n].copy_from_slice(&answers);
    resp.count = b.count;
    resp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_batch_is_answered_item_for_item_or_refused_whole() {
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let solver = StaticsSolver::new(robot, ConstraintsConfig::default(), FrictionModel::Cone);
        let pool = Pool::new(2, &solver);
        let mut b = StaticsBatchRequest {
            batch_id: 7,
            count: 3,
            ..Default::default()
        };
        for (i, item) in b.items.iter_mut().take(3).enumerate() {
            item.request_id = 100 + i as u64;
        }
        let r = answer_batch(&pool, &b);
        assert_eq!((r.batch_id, r.count), (7, 3));
        let ids: Vec<u64> = r.items[..3].iter().map(|a| a.request_id).collect();
        assert_eq!(ids, [100, 101, 102]);
        for bad in [
            StaticsBatchRequest { count: 0, ..b },
            StaticsBatchRequest {
                count: STATICS_BATCH_CAPACITY as u32 + 1,
                ..b
            },
            StaticsBatchRequest {
                schema_version: SCHEMA_VERSION + 1,
                ..b
            },
        ] {
            let r = answer_batch(&pool, &bad);
            assert_eq!(
                (r.batch_id, r.count),
                (7, 0),
                "{:?}",
                (bad.count, bad.schema_version)
            );
        }
    }
}
