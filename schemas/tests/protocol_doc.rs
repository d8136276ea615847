//! `docs/node-protocol.md` is the contract other languages implement: its table of message
//! types must give every wire type's name, size and alignment as the Rust types have them.

use std::mem::{align_of, size_of};

use vtt_schemas::*;

/// (type name, size, alignment) of every wire type.
fn wire_types() -> Vec<(&'static str, usize, usize)> {
    macro_rules! row {
        ($t:ty) => {
            (wire_type_name::<$t>(), size_of::<$t>(), align_of::<$t>())
        };
    }
    vec![
        row!(TerrainMeshHeader),
        row!(TerrainVertex),
        row!(TerrainTriangle),
        row!(PlanRequest),
        row!(Pose),
        row!(SupportPolygon),
        row!(StepRefusal),
        row!(TrajectoryFrame),
        row!(RobotState),
        row!(StaticsRequest),
        row!(StaticsResponse),
        row!(StaticsBatchRequest),
        row!(StaticsBatchResponse),
        row!(NodeEvent),
    ]
}

#[test]
fn the_protocol_page_lists_every_wire_type_as_it_is() {
    let page = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../docs/node-protocol.md"
    ))
    .expect("docs/node-protocol.md");
    for (name, size, align) in wire_types() {
        let row = format!("| `{name}` | {size} | {align} |");
        assert!(page.contains(&row), "the page lacks the row {row}");
    }
    let rows = page.lines().filter(|l| l.starts_with("| `vtt::")).count();
    assert_eq!(
        rows,
        wire_types().len(),
        "the page lists a type the schemas do not have"
    );
    assert!(page.contains(&format!("`{SCHEMA_ATTRIBUTE}` = `{SCHEMA_VERSION}`")));
}
