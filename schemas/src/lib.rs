//! The vtt wire contract.
//!
//! Every message that crosses a process boundary in a vtt graph is defined here, once, as a
//! `#[repr(C)]` type deriving iceoryx2's `ZeroCopySend` with an explicit, stable `type_name`
//! (`vtt::...`). A plugin written in C++ or Python (iceoryx2 has both bindings) speaks the
//! contract by declaring structs with the same field order and C layout and the same type name.
//!
//! Conventions for every field:
//! - lengths and positions in metres, forces in newtons, times in seconds, angles in radians
//!   unless a name says `_deg`;
//! - the world frame is right-handed with z up; gravity is -z;
//! - `f64` is IEEE-754 binary64, `u32`/`u64` little-endian as on the host (shared memory never
//!   leaves the machine);
//! - fixed-size text is UTF-8 bytes with an explicit length, never NUL-terminated.
//!
//! Compatibility: every service of a graph carries the attribute
//! [`SCHEMA_ATTRIBUTE`] = [`SCHEMA_VERSION`]; opening a service with another version fails at
//! connect time instead of misreading bytes. Bump [`SCHEMA_VERSION`] on any layout change.

pub mod config;
mod events;
pub mod layout;
mod plan;
mod state;
mod statics;
mod terrain;

pub use events::*;
pub use plan::*;
pub use state::*;
pub use statics::*;
pub use terrain::*;

/// Version of this wire contract. Checked at connect time through a service attribute.
/// History: 1 first contract; 2 added `TrajectoryFrame::max_friction_ratio`; 3 added
/// `StepRefusal`, `SupportPolygon::sequence_version` and `replans`,
/// `TrajectoryFrame::sequence_version` (was reserved), and `NodeEvent` text of 1016 bytes (was
/// 240: a failure naming its refused steps was cut); 4 room for 12 nodes and 30 members (was
/// 6 and 12: the eight convex deltahedra up to the icosahedron); 5 `RobotState`,
/// `SupportPolygon::terrain_version` and `stance_index`, `TrajectoryFrame::terrain_version`
/// (the online run: an executor, terrain versions, replanning from the stance).
pub const SCHEMA_VERSION: u32 = 5;

/// Name of the iceoryx2 service attribute that holds [`SCHEMA_VERSION`] (as decimal text).
pub const SCHEMA_ATTRIBUTE: &str = "vtt.schema";

/// Nodes of the robot the wire has room for (the icosahedron's 12; the octahedral VTT uses 6).
/// Slots past the robot's node count are zero.
pub const MAX_NODES: usize = 12;

/// Members of the robot the wire has room for (the icosahedron's 30; the octahedral VTT uses
/// 12). Slots past the robot's member count are zero.
pub const MAX_MEMBERS: usize = 30;

/// Sentinel id meaning "none" (e.g. the parent of the root polygon).
pub const NO_ID: u32 = u32::MAX;

/// Returns the `type_name` a message type is registered with on the wire.
pub fn wire_type_name<T: iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend>(
) -> &'static str {
    // SAFETY: `type_name` only returns a static string; it is unsafe solely because a wrong
    // name would let two incompatible types open the same service.
    unsafe { <T as iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend>::type_name() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_are_explicit_and_namespaced() {
        let names = [
            wire_type_name::<TerrainMeshHeader>(),
            wire_type_name::<TerrainVertex>(),
            wire_type_name::<TerrainTriangle>(),
            wire_type_name::<PlanRequest>(),
            wire_type_name::<SupportPolygon>(),
            wire_type_name::<StepRefusal>(),
            wire_type_name::<Pose>(),
            wire_type_name::<TrajectoryFrame>(),
            wire_type_name::<RobotState>(),
            wire_type_name::<NodeEvent>(),
            wire_type_name::<StaticsRequest>(),
            wire_type_name::<StaticsResponse>(),
            wire_type_name::<StaticsBatchRequest>(),
            wire_type_name::<StaticsBatchResponse>(),
        ];
        for n in names {
            assert!(n.starts_with("vtt::"), "{n}");
        }
        let mut sorted = names.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "type names must be unique");
    }

    #[test]
    fn layouts_are_fixed() {
        // Sizes are part of the contract for foreign-language plugins.
        assert_eq!(core::mem::size_of::<TerrainVertex>(), 24);
        assert_eq!(core::mem::size_of::<TerrainTriangle>(), 16);
        assert_eq!(core::mem::size_of::<Pose>(), 12 * 24);
        assert_eq!(core::mem::align_of::<NodeEvent>(), 8);
        assert_eq!(core::mem::size_of::<StaticsRequest>(), 600);
        assert_eq!(core::mem::size_of::<StaticsResponse>(), 800);
        assert_eq!(core::mem::size_of::<StaticsBatchRequest>(), 16 + 128 * 600);
        assert_eq!(core::mem::size_of::<StaticsBatchResponse>(), 16 + 128 * 800);
    }

    #[test]
    fn event_text_round_trips_and_truncates_on_char_boundary() {
        let e = NodeEvent::new(NodeEventKind::Log, LogLevel::Info, "héllo");
        assert_eq!(e.text(), "héllo");
        let long = "é".repeat(400);
        let e = NodeEvent::new(NodeEventKind::Log, LogLevel::Info, &long);
        assert!(e.text().len() <= EVENT_TEXT_CAPACITY);
        assert!(e.text().chars().all(|c| c == 'é'));
    }
}
