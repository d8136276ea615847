//! Reading a recording back: from a memory sink or an .rrd file into chunks, with the
//! questions tests and scripts ask of them (entities, rows, values).

use std::collections::BTreeSet;
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use rerun::{Component, LineStrips3D, Mesh3D, Scalars};

use crate::scene::PLAN_TIMELINE;

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    /// The file could not be opened.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The bytes are not a recording.
    #[error("{path}: not a readable .rrd: {reason}")]
    Decode {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// The data chunks of one recording, and those of the blueprint that came with it.
pub struct Recording {
    chunks: Vec<Chunk>,
    blueprint: Vec<Chunk>,
}

impl Recording {
    /// From log messages (a memory sink's `take()`); non-data messages are skipped.
    pub fn from_messages(msgs: impl IntoIterator<Item = LogMsg>) -> Result<Self, String> {
        let (mut chunks, mut blueprint) = (Vec::new(), Vec::new());
        for m in msgs {
            if let LogMsg::ArrowMsg(store, arrow) = m {
                let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| e.to_string())?;
                match store.kind() {
                    rerun::StoreKind::Blueprint => blueprint.push(chunk),
                    _ => chunks.push(chunk),
                }
            }
        }
        Ok(Self { chunks, blueprint })
    }

    /// Distinct entity paths and rows over the recording and its blueprint (as `rerun rrd
    /// stats` counts them).
    pub fn counts(&self) -> (usize, usize) {
        let all = || self.chunks.iter().chain(&self.blueprint);
        let paths: BTreeSet<String> = all().map(|c| c.entity_path().to_string()).collect();
        (paths.len(), all().map(Chunk::num_rows).sum())
    }

    /// The names of the views in the blueprint that came with the recording.
    pub fn blueprint_view_names(&self) -> BTreeSet<String> {
        use rerun::external::re_sdk_types::blueprint::archetypes::ViewBlueprint;
        let name = ViewBlueprint::descriptor_display_name();
        self.blueprint
            .iter()
            .flat_map(|c| {
                c.iter_component::<rerun::components::Name>(name.component)
                    .flat_map(|names| names.iter().map(|n| n.to_string()).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// From an .rrd file.
    pub fn read_rrd(path: &Path) -> Result<Self, InspectError> {
        Self::read(path, false)
    }

    /// What a file still being written holds so far: every message up to the first that
    /// does not decode (the one cut off at the end).
    pub fn read_rrd_prefix(path: &Path) -> Result<Self, InspectError> {
        Self::read(path, true)
    }

    fn read(path: &Path, prefix: bool) -> Result<Self, InspectError> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|source| InspectError::Io {
            path: name.clone(),
            source,
        })?;
        let decode = |reason: String| InspectError::Decode {
            path: name.clone(),
            reason,
        };
        let decoded = DecoderApp::decode_lazy(std::io::BufReader::new(file));
        let msgs = if prefix {
            decoded.map_while(Result::ok).collect()
        } else {
            decoded
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| decode(e.to_string()))?
        };
        Self::from_messages(msgs).map_err(decode)
    }

    fn at<'a>(&'a self, entity: &'a str) -> impl Iterator<Item = &'a Chunk> + 'a {
        self.chunks
            .iter()
            .filter(move |c| c.entity_path().to_string().trim_start_matches('/') == entity)
    }

    /// Every entity path with data, without the leading slash.
    pub fn entities(&self) -> BTreeSet<String> {
        self.chunks
            .iter()
            .map(|c| {
                c.entity_path()
                    .to_string()
                    .trim_start_matches('/')
                    .to_string()
            })
            .collect()
    }

    /// Entity paths directly or indirectly under `prefix/`.
    pub fn entities_under(&self, prefix: &str) -> BTreeSet<String> {
        let p = format!("{prefix}/");
        self.entities()
            .into_iter()
            .filter(|e| e.starts_with(&p))
            .collect()
    }

    /// Rows logged at `entity`.
    pub fn rows(&self, entity: &str) -> usize {
        self.at(entity).map(Chunk::num_rows).sum()
    }

    /// True when everything at `entity` is static.
    pub fn is_static(&self, entity: &str) -> bool {
        let mut any = false;
        self.at(entity).all(|c| {
            any = true;
            c.is_static()
        }) && any
    }

    fn component_len<C: Component>(
        &self,
        entity: &str,
        component: rerun::ComponentIdentifier,
    ) -> Vec<usize> {
        self.at(entity)
            .flat_map(|c| {
                c.iter_component::<C>(component)
                    .map(|s| s.len())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// Triangles of the Mesh3D rows at `entity`, one number per row.
    pub fn mesh_triangles(&self, entity: &str) -> Vec<usize> {
        self.component_len::<rerun::components::TriangleIndices>(
            entity,
            Mesh3D::descriptor_triangle_indices().component,
        )
    }

    /// The Mesh3D rows at `entity` logged on `plan_time`: (seconds, triangles), in time order.
    pub fn mesh_versions(&self, entity: &str) -> Vec<(f64, usize)> {
        let mut out = Vec::new();
        for c in self.at(entity) {
            let rows = c.iter_component::<rerun::components::TriangleIndices>(
                Mesh3D::descriptor_triangle_indices().component,
            );
            for (t, r) in plan_seconds(c).into_iter().zip(rows) {
                out.push((t, r.len()));
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// Strips of the LineStrips3D rows at `entity`, one number per row.
    pub fn strips(&self, entity: &str) -> Vec<usize> {
        self.component_len::<rerun::components::LineStrip3D>(
            entity,
            LineStrips3D::descriptor_strips().component,
        )
    }

    /// The scalar series at `entity` as (plan_time seconds, value), in time order.
    pub fn series(&self, entity: &str) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for c in self.at(entity) {
            let times = plan_seconds(c);
            let values = c.iter_component::<rerun::components::Scalar>(
                Scalars::descriptor_scalars().component,
            );
            for (k, v) in values.enumerate() {
                if let (Some(s), Some(&t)) = (v.first(), times.get(k)) {
                    out.push((t, s.0 .0));
                }
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }
}

/// The `plan_time` of each row of chunk `c`, seconds; none when it is not on that timeline.
fn plan_seconds(c: &Chunk) -> Vec<f64> {
    (c.timelines().get(&PLAN_TIMELINE.into()))
        .map(|t| t.times_raw().iter().map(|&ns| ns as f64 * 1e-9).collect())
        .unwrap_or_default()
}
