//! Statics request-response messages (paper Sec. II-B, eq. 4).
//!
//! A client (planner, MPT) sends a [`StaticsRequest`]; the statics server answers each with a
//! [`StaticsResponse`] carrying the same `request_id`. A client with many poses to ask about
//! sends them in a [`StaticsBatchRequest`] (up to [`STATICS_BATCH_CAPACITY`]) on the batch
//! service instead, answered by one [`StaticsBatchResponse`], item `i` for request item `i`.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::{Pose, MAX_MEMBERS, MAX_NODES};

/// Bytes of the human-readable reason in a [`StaticsResponse`].
pub const STATICS_TEXT_CAPACITY: usize = 120;

/// "Can this pose stand?": node positions, which nodes touch the ground, and the terrain
/// normal under each of them.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("vtt::StaticsRequest")]
pub struct StaticsRequest {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Bit i set when node i is a ground node (at least one).
    pub ground_mask: u32,
    /// Chosen by the client; echoed in the response.
    pub request_id: u64,
    /// Static friction coefficient at the contacts (dimensionless, > 0).
    pub mu: f64,
    /// Node positions, world frame, metres.
    pub pose: Pose,
    /// Unit terrain normal (pointing out of the ground) under node i; read for ground nodes.
    pub normals: [[f64; 3]; MAX_NODES],
}

impl StaticsRequest {
    /// The request held in the first `size_of::<StaticsRequest>()` bytes of `bytes` (a fuzzer's
    /// input, a recorded regression case), or `None` when there are fewer.
    pub fn from_bytes(bytes: &[u8]) -> Option<Self> {
        let size = std::mem::size_of::<Self>();
        if bytes.len() < size {
            return None;
        }
        let mut req = Self::default();
        // SAFETY: the type is repr(C) of u32, u64 and f64 fields only (no padding, every bit
        // pattern valid), and exactly its size is copied into it.
        unsafe {
            std::ptr::copy_nonoverlapping(
                bytes.as_ptr(),
                (&mut req as *mut Self).cast::<u8>(),
                size,
            );
        }
        Some(req)
    }
}

/// Outcome code of a [`StaticsResponse`].
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StaticsStatus {
    /// Solved; the pose stands (within friction and member force limits).
    Feasible = 0,
    /// Solved or proven infeasible; the pose cannot stand (`reason` says why).
    Infeasible = 1,
    /// The request was malformed (NaN, index out of range, coincident nodes); `text` says how.
    InvalidRequest = 2,
}

impl StaticsStatus {
    /// Decodes the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Feasible),
            1 => Some(Self::Infeasible),
            2 => Some(Self::InvalidRequest),
            _ => None,
        }
    }
}

/// Why a pose cannot stand.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StaticsReason {
    /// Feasible, or the request was invalid.
    None = 0,
    /// No reactions inside the friction cones balance the robot (it slips or tips).
    Friction = 1,
    /// A member's axial force exceeds the tension limit (`worst_member`).
    MemberTension = 2,
    /// A member's axial force exceeds the compression limit (`worst_member`).
    MemberCompression = 3,
    /// The solver stopped without an answer (iteration limit, numerical trouble).
    Solver = 4,
}

impl StaticsReason {
    /// Decodes the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::None),
            1 => Some(Self::Friction),
            2 => Some(Self::MemberTension),
            3 => Some(Self::MemberCompression),
            4 => Some(Self::Solver),
            _ => None,
        }
    }
}

/// The statics answer for one request.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("vtt::StaticsResponse")]
pub struct StaticsResponse {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// [`StaticsStatus`] code.
    pub status: u32,
    /// The request this answers.
    pub request_id: u64,
    /// [`StaticsReason`] code.
    pub reason: u32,
    /// Member with the worst force margin (for member force reasons), else 0.
    pub worst_member: u32,
    /// Member axial forces, newtons, tension positive, in member order.
    pub member_forces: [f64; MAX_MEMBERS],
    /// Ground reaction at node i, newtons, world frame (zero for non-ground nodes).
    pub reactions: [[f64; 3]; MAX_NODES],
    /// ||tangential|| / (mu * normal) at node i (0 for non-ground nodes; > 1 means slipping).
    pub friction_ratio: [f64; MAX_NODES],
    /// Largest entry of `friction_ratio`.
    pub max_friction_ratio: f64,
    /// Largest equilibrium residual of the solution, newtons (or newton-metres).
    pub residual: f64,
    /// Solver time, seconds.
    pub solve_time_s: f64,
    /// Bytes used in `text`.
    pub text_len: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Human-readable detail (UTF-8).
    pub text: [u8; STATICS_TEXT_CAPACITY],
}

impl Default for StaticsResponse {
    fn default() -> Self {
        Self {
            schema_version: crate::SCHEMA_VERSION,
            status: StaticsStatus::InvalidRequest as u32,
            request_id: 0,
            reason: StaticsReason::None as u32,
            worst_member: 0,
            member_forces: [0.0; MAX_MEMBERS],
            reactions: [[0.0; 3]; MAX_NODES],
            friction_ratio: [0.0; MAX_NODES],
            max_friction_ratio: 0.0,
            residual: 0.0,
            solve_time_s: 0.0,
            text_len: 0,
            reserved: 0,
            text: [0; STATICS_TEXT_CAPACITY],
        }
    }
}

impl StaticsResponse {
    /// Sets the detail text (truncated on a character boundary).
    pub fn set_text(&mut self, s: &str) {
        self.text_len = crate::events::copy_truncated(s, &mut self.text) as u32;
    }

    /// The detail text.
    pub fn text(&self) -> String {
        let n = (self.text_len as usize).min(STATICS_TEXT_CAPACITY);
        String::from_utf8_lossy(&self.text[..n]).into_owned()
    }
}

/// Poses one [`StaticsBatchRequest`] carries at most.
pub const STATICS_BATCH_CAPACITY: usize = 128;

/// Many statics questions in one message: items `0..count` are read, the rest ignored.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("vtt::StaticsBatchRequest")]
pub struct StaticsBatchRequest {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Items in use, 1 to [`STATICS_BATCH_CAPACITY`].
    pub count: u32,
    /// Chosen by the client; echoed in the response.
    pub batch_id: u64,
    /// The questions; each item's own `request_id` is echoed in its answer.
    pub items: [StaticsRequest; STATICS_BATCH_CAPACITY],
}

impl Default for StaticsBatchRequest {
    fn default() -> Self {
        Self {
            schema_version: crate::SCHEMA_VERSION,
            count: 0,
            batch_id: 0,
            items: [StaticsRequest::default(); STATICS_BATCH_CAPACITY],
        }
    }
}

/// The answers to a [`StaticsBatchRequest`], in its order: item `i` answers request item `i`.
/// A batch the server refuses as a whole (a bad `count`, another schema version) comes back
/// with `count` 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("vtt::StaticsBatchResponse")]
pub struct StaticsBatchResponse {
    /// [`crate::SCHEMA_VERSION`] of the sender.
    pub schema_version: u32,
    /// Items answered (the request's `count`, or 0 when refused).
    pub count: u32,
    /// The batch this answers.
    pub batch_id: u64,
    /// The answers.
    pub items: [StaticsResponse; STATICS_BATCH_CAPACITY],
}

impl Default for StaticsBatchResponse {
    fn default() -> Self {
        Self {
            schema_version: crate::SCHEMA_VERSION,
            count: 0,
            batch_id: 0,
            items: [StaticsResponse::default(); STATICS_BATCH_CAPACITY],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_reads_back_from_its_bytes() {
        let mut req = StaticsRequest {
            schema_version: crate::SCHEMA_VERSION,
            ground_mask: 0b111,
            request_id: 42,
            mu: 0.5,
            ..StaticsRequest::default()
        };
        req.pose.nodes[3] = [1.0, -2.0, 3.5];
        req.normals[0] = [0.0, 0.0, 1.0];
        // SAFETY: reading the bytes of a plain repr(C) value of integers and floats.
        let bytes = unsafe {
            std::slice::from_raw_parts(
                (&req as *const StaticsRequest).cast::<u8>(),
                std::mem::size_of::<StaticsRequest>(),
            )
        };
        assert_eq!(StaticsRequest::from_bytes(bytes), Some(req));
        assert_eq!(StaticsRequest::from_bytes(&bytes[1..]), None);
    }
}
