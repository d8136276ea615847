//! The statics server process (`statics-socp`, `statics-pyramid`); its clients use the SDK's
//! `vtt_node::statics`.

use vtt_node::{statics, Lifetime, NodeContext, ParamDecl, PluginDescriptor};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::{StaticsRequest, StaticsResponse};

use crate::{wire, Formulation, FrictionModel, StaticsSolver};

/// Descriptor of `statics-socp` (pyramid = false) or `statics-pyramid`.
pub fn descriptor(pyramid: bool) -> PluginDescriptor {
    let (name, summary, params) = if pyramid {
        (
            "statics-pyramid",
            "statics (eq. 4) with the friction cone replaced by an inscribed pyramid: a QP, slightly conservative",
            vec![
                ParamDecl::int("facets", 8, 3, 64, "faces of the inscribed friction pyramid"),
                formulation_param(),
            ],
        )
    } else {
        (
            "statics-socp",
            "statics (eq. 4) as a second-order cone program with exact friction cones (Clarabel)",
            vec![formulation_param()],
        )
    };
    PluginDescriptor {
        name: name.into(),
        kind: "statics".into(),
        summary: summary.into(),
        lifetime: Lifetime::Service,
        inputs: vec![],
        outputs: vec![statics::port()],
        params,
    }
}

fn formulation_param() -> ParamDecl {
    ParamDecl::string(
        "formulation",
        "reduced",
        &["reduced", "full"],
        "unknowns of the program: one per member (reduced) or eq. 4's six per member (full); same answers",
    )
}

/// The `formulation` param of a statics plugin's parameter map.
pub fn formulation(
    params: &std::collections::BTreeMap<String, serde_json::Value>,
) -> Result<Formulation, vtt_node::SdkError> {
    Ok(
        match vtt_node::param_from::<String>(params, "formulation")?.as_str() {
            "full" => Formulation::Full,
            _ => Formulation::Reduced,
        },
    )
}

/// The server process body.
pub fn run(ctx: &mut NodeContext, pyramid: bool) -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let limits: ConstraintsConfig = ctx.section("constraints")?;
    let model = if pyramid {
        FrictionModel::Pyramid {
            facets: ctx.param::<i64>("facets")? as usize,
        }
    } else {
        FrictionModel::Cone
    };
    let solver =
        StaticsSolver::new(robot, limits, model).with_formulation(formulation(&ctx.spec().params)?);
    let server = ctx.server::<StaticsRequest, StaticsResponse>(statics::PORT)?;
    ctx.ready();
    let mut served = 0u64;
    server.serve(ctx, |req| {
        served += 1;
        wire::answer(&solver, req)
    })?;
    ctx.info(&format!("statics: served {served} requests"));
    Ok(())
}
