//! The byte layout of every wire type, as data: field names, offsets, sizes and C types, taken
//! from the compiler (`offset_of!`, `size_of`), never typed in by hand. A recording carries it
//! as each channel's schema so that a reader in any language can decode the bytes, and a test
//! checks that the fields listed cover every byte of their type (a field left out of a list
//! would leave a gap).

use std::mem::{align_of, size_of};

use serde::Serialize;

use crate::*;

/// One field of a wire type.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Field {
    /// Field name, as in the Rust type.
    pub name: &'static str,
    /// Byte offset from the start of the type.
    pub offset: usize,
    /// Size in bytes.
    pub size: usize,
    /// C-like type: a scalar (`u8`, `u32`, `u64`, `f64`) or a wire type name, then array
    /// dimensions outermost first: `f64[6][3]` is six points of three coordinates.
    pub ty: String,
}

/// The layout of one wire type.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Layout {
    /// Wire type name (`vtt::...`).
    pub type_name: &'static str,
    /// Size in bytes.
    pub size: usize,
    /// Alignment in bytes.
    pub align: usize,
    /// Fields in offset order.
    pub fields: Vec<Field>,
}

/// A wire type whose layout is known.
pub trait WireLayout {
    /// Its layout.
    fn layout() -> Layout;
}

/// A type that may be a field of a wire type: its C-like type name.
pub trait FieldType {
    /// `u32`, `f64[3]`, `vtt::Pose`, ...
    fn field_type() -> String;
}

macro_rules! scalar {
    ($($t:ty),*) => {$(
        impl FieldType for $t {
            fn field_type() -> String {
                stringify!($t).into()
            }
        }
    )*};
}
scalar!(u8, u32, u64, f64);

impl<T: FieldType, const N: usize> FieldType for [T; N] {
    fn field_type() -> String {
        let inner = T::field_type();
        let (base, dims) = inner.split_at(inner.find('[').unwrap_or(inner.len()));
        format!("{base}[{N}]{dims}")
    }
}

/// Size and C type of the field that `_get` reads (only its type is used).
fn field_of<S, F: FieldType>(_get: fn(&S) -> &F) -> (usize, String) {
    (size_of::<F>(), F::field_type())
}

macro_rules! layouts {
    ($($t:ident { $($f:ident),* $(,)? })*) => {$(
        impl FieldType for $t {
            fn field_type() -> String {
                wire_type_name::<$t>().into()
            }
        }
        impl WireLayout for $t {
            fn layout() -> Layout {
                let mut fields = vec![$({
                    let (size, ty) = field_of(|s: &$t| &s.$f);
                    Field { name: stringify!($f), offset: std::mem::offset_of!($t, $f), size, ty }
                }),*];
                fields.sort_by_key(|f| f.offset);
                Layout {
                    type_name: wire_type_name::<$t>(),
                    size: size_of::<$t>(),
                    align: align_of::<$t>(),
                    fields,
                }
            }
        }
    )*};
}

layouts! {
    TerrainMeshHeader { schema_version, mesh_id, vertex_count, triangle_count, bounds_min,
        bounds_max, mu, characterized, tile_mm }
    TerrainVertex { p }
    TerrainTriangle { v, class }
    PlanRequest { schema_version, reserved, start, goal, seed }
    Pose { nodes }
    SupportPolygon { schema_version, id, parent_id, in_sequence, sequence_index, sequence_len,
        feet, node_ids, tree_size, planner_s, pose, sequence_version, replans, terrain_version,
        online, stance_index, reserved }
    StepRefusal { schema_version, seq, sequence_version, step, from_id, to_id, from_feet,
        to_feet, frame, kind_count, kinds, margins, revisions, reserved, t }
    TrajectoryFrame { schema_version, step, phase, ground_mask, t, pose, lengths,
        member_forces, last, sequence_version, max_friction_ratio, terrain_version, reserved }
    RobotState { schema_version, status, step, hold_index, sequence_version, terrain_version,
        frame, reserved, t, wall_s, pose, lengths }
    StaticsRequest { schema_version, ground_mask, request_id, mu, pose, normals }
    StaticsResponse { schema_version, status, request_id, reason, worst_member, member_forces,
        reactions, friction_ratio, max_friction_ratio, residual, solve_time_s, text_len,
        reserved, text }
    StaticsBatchRequest { schema_version, count, batch_id, items }
    StaticsBatchResponse { schema_version, count, batch_id, items }
    NodeEvent { schema_version, kind, level, node_id_len, node_id, msgs_in, msgs_out,
        text_len, reserved, text }
}

/// The layout of every wire type.
pub fn all_layouts() -> Vec<Layout> {
    vec![
        TerrainMeshHeader::layout(),
        TerrainVertex::layout(),
        TerrainTriangle::layout(),
        PlanRequest::layout(),
        Pose::layout(),
        SupportPolygon::layout(),
        StepRefusal::layout(),
        TrajectoryFrame::layout(),
        RobotState::layout(),
        StaticsRequest::layout(),
        StaticsResponse::layout(),
        StaticsBatchRequest::layout(),
        StaticsBatchResponse::layout(),
        NodeEvent::layout(),
    ]
}

/// The bytes of wire values, as they are in shared memory.
pub fn bytes_of<T: WireLayout + Copy>(values: &[T]) -> &[u8] {
    // SAFETY: every wire type is `repr(C)` of integers, floats and byte arrays with no
    // padding (every byte is a field: `every_byte_of_every_wire_type_is_a_listed_field`),
    // so all of its bytes are initialised.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast::<u8>(), size_of_val(values)) }
}

/// Wire values read back from their bytes; `None` unless `bytes` holds a whole number of them.
pub fn values_from<T: WireLayout + Copy>(bytes: &[u8]) -> Option<Vec<T>> {
    let size = size_of::<T>();
    if !bytes.len().is_multiple_of(size) {
        return None;
    }
    let read = |chunk: &[u8]| {
        // SAFETY: `chunk` holds `size_of::<T>()` bytes, and every bit pattern is a valid wire
        // value (integers, floats and bytes only); the read makes no alignment assumption.
        unsafe { chunk.as_ptr().cast::<T>().read_unaligned() }
    };
    Some(bytes.chunks_exact(size).map(read).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_byte_of_every_wire_type_is_a_listed_field() {
        for l in all_layouts() {
            let mut end = 0;
            for f in &l.fields {
                assert_eq!(f.offset, end, "{}: a gap before `{}`", l.type_name, f.name);
                end = f.offset + f.size;
            }
            assert_eq!(end, l.size, "{}: bytes after the last field", l.type_name);
        }
    }

    #[test]
    fn field_types_read_as_c_declarations() {
        let l = SupportPolygon::layout();
        let ty = |name: &str| l.fields.iter().find(|f| f.name == name).unwrap().ty.clone();
        assert_eq!(ty("feet"), "f64[3][3]");
        assert_eq!(ty("pose"), "vtt::Pose");
        assert_eq!(ty("id"), "u32");
        assert_eq!(Pose::layout().fields[0].ty, format!("f64[{MAX_NODES}][3]"));
        let items = &StaticsBatchRequest::layout().fields[3];
        assert_eq!(
            items.ty,
            format!("vtt::StaticsRequest[{STATICS_BATCH_CAPACITY}]")
        );
    }

    #[test]
    fn values_come_back_from_their_bytes() {
        let v = [
            TerrainVertex {
                p: [1.0, -2.5, 3.25],
            },
            TerrainVertex {
                p: [0.0, 1e-9, 7.0],
            },
        ];
        let bytes = bytes_of(&v);
        assert_eq!(bytes.len(), 48);
        assert_eq!(&bytes[8..16], &(-2.5f64).to_ne_bytes());
        let back: Vec<TerrainVertex> = values_from(bytes).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1].p, v[1].p);
        assert!(values_from::<TerrainVertex>(&bytes[..47]).is_none());
    }
}
