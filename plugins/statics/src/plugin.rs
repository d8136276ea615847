//! The statics server process (`statics-socp`, `statics-pyramid`); its clients use the SDK's
//! `vtt_node::statics`.

use vtt_node::{statics, Lifetime, NodeContext, PluginDescriptor};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::{StaticsRequest, StaticsResponse};

use crate::{wire, Formulation, FrictionModel, StaticsSolver};

vtt_node::params! {
    /// The params of every statics plugin.
    pub struct StaticsParams {
        /// unknowns of the program: one per member (reduced) or eq. 4's six per member (full); same answers
        pub formulation: String = String::from("reduced"), choices["reduced", "full"];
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
        outputs: vec![statics::port()],
        params,
    }
}

/// The solver settings of a statics plugin's parameter map (`pyramid`: `statics-pyramid`).
pub fn settings(
    params: &vtt_node::Params,
    pyramid: bool,
) -> Result<(FrictionModel, Formulation), vtt_node::SdkError> {
    let model = if pyramid {
        let facets = PyramidParams::from_params(params)?.facets;
        FrictionModel::Pyramid { facets }
    } else {
        FrictionModel::Cone
    };
    let formulation = match StaticsParams::from_params(params)?.formulation.as_str() {
        "full" => Formulation::Full,
        _ => Formulation::Reduced,
    };
    Ok((model, formulation))
}

/// The server process body.
pub fn run(ctx: &mut NodeContext, pyramid: bool) -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let limits: ConstraintsConfig = ctx.section("constraints")?;
    let (model, formulation) = settings(&ctx.spec().params, pyramid)?;
    let solver = StaticsSolver::new(robot, limits, model).with_formulation(formulation);
    let server = ctx.server::<StaticsRequest, StaticsResponse>(statics::PORT)?;
    let mut served = 0u64;
    server.serve(ctx, |req| {
        served += 1;
        wire::answer(&solver, req)
    })?;
    ctx.info(&format!("statics: served {served} requests"));
    Ok(())
}
